"""Where the fit starts: --guess in the report's units or from a fit JSON, and a tumbling
guess."""

import json

import numpy as np
import pytest

from ggfit.cli import main
from ggfit.model.unknowns import parse_guess
from ggfit.support.errors import GGFitError


def test_guess_is_read_in_report_units():
    guess = parse_guess("alpha_3=-5,d_1=0.5,m_3=-3e-5", 9)
    assert guess[2] == pytest.approx(np.radians(-5.0)) and guess[3] == 0.5 and guess[8] == -3e-5
    assert np.count_nonzero(guess) == 3


@pytest.mark.parametrize("text", ["alpha_4=1", "alpha_1", "m_1=big", "d_2=nan"])
def test_bad_guess_is_refused(text):
    with pytest.raises(GGFitError):
        parse_guess(text, 9)


def test_guess_from_fit_json_and_a_tumbling_guess(tmp_path, capsys):
    """Case IV, seed 4. The fit JSON's parameters restart the fit at its own optimum (at most 3 iterations);
    the guess alpha_2=5,m_2=-3e-5 makes the assumed satellite tumble (2900 deg), which the fit says, starting its
    nodes from the zero-guess reference instead of refusing the readings as unobservable."""
    fit_json = tmp_path / "fit.json"
    assert main(["fit", "--case", "IV", "--seed", "4", "--json", str(fit_json)]) == 0
    first = json.loads(fit_json.read_text())
    again = tmp_path / "again.json"
    assert main(["fit", "--case", "IV", "--seed", "4", "--guess", str(fit_json), "--json", str(again)]) == 0
    second = json.loads(again.read_text())
    assert second["iterations"] <= 3
    np.testing.assert_allclose(second["parameters"]["m_Wbm"], first["parameters"]["m_Wbm"], rtol=1e-4, atol=1e-10)
    capsys.readouterr()
    # the start from the tumbling guess fails and is run only to reach the restart from zero: 30 IPOPT iterations
    # (not 100, 3.6 s of CPU fewer); the fit from zero takes 4
    main(["fit", "--case", "IV", "--seed", "4", "--guess", "alpha_2=5,m_2=-3e-5", "--max-iter", "30", "--json", "-"])
    out = capsys.readouterr().out
    assert "the guess's own motion tumbles" in out and "not observable" not in out
