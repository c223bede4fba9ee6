"""`ggfit predict` and `ggfit.predict` (and the API's other public names) behave alike: one line at both doors."""

from __future__ import annotations

import warnings

import pytest

import ggfit
from ggfit.cli import main
from ggfit.support.errors import GGFitError


@pytest.fixture(scope="module")
def failed(tmp_path_factory):
    """A fit of case I on 3 observation times: too few to determine alpha, d, m (status "failed: singular ..."); one
    start (the search of other minima of a weak fit takes 7 s)."""
    out = tmp_path_factory.mktemp("failed") / "f.json"
    assert main(["fit", "--case", "I", "--count", "3", "--starts", "1", "--json", str(out)]) == 1
    return out, ggfit.fit("I", count=3, starts=1)


def test_a_fit_that_did_not_converge_is_not_predicted_at_either_door(failed, capsys):
    path, twin = failed
    assert twin.result.status.startswith("failed")
    capsys.readouterr()
    for bands in ([], ["--bands", "noise"], ["--no-bands"]):
        assert main(["predict", "--fit", str(path), "--hours", "2", *bands]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "did not converge, so it has no estimate to predict from" in err[0]
        assert "singular information" in err[0]  # its status, named
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy RuntimeWarning on the way to the refusal
        for fitted in (twin, path, str(path)):
            with pytest.raises(GGFitError, match="did not converge, so it has no estimate to predict from"):
                ggfit.predict(fitted, hours=2)
        with pytest.raises(GGFitError, match="did not converge"):
            ggfit.load_fit(path)
