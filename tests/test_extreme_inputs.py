"""Extreme and odd inputs: the fit JSON's unknowns read back as written, and what the doors refuse."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ggfit.model.unknowns import GROUPS, NAMES, SCALES, carried, from_json, parse_guess, parse_unknowns, to_json
from ggfit.support.errors import GGFitError

# every --unknowns the CLI takes: the paper's default, each group added to it, each single name added to it
SETS = ["alpha,d,m", "alpha,m", *(f"alpha,d,m,{g}" for g in GROUPS), *(f"alpha,d,m,{n}" for n in NAMES)]


@pytest.mark.parametrize("text", SETS)
def test_every_unknown_set_reads_back_as_written(text):
    length = carried(parse_unknowns(text))
    values = np.random.default_rng(7).normal(size=length) * SCALES[:length]
    values[length - 1] = np.nan  # a stderr the fit could not give: written null, read NaN
    back = from_json(json.loads(json.dumps(to_json(values, length))))
    assert back.shape == (length,)
    np.testing.assert_allclose(back, values, rtol=1e-12, atol=0.0)  # float round trip through display units


def test_a_fit_with_the_inertia_unknowns_is_a_guess(tmp_path):
    length = carried(parse_unknowns("alpha,d,m,inertia"))
    values = np.arange(1.0, length + 1.0) * SCALES[:length]
    path = tmp_path / "fit.json"
    path.write_text(json.dumps({"parameters": to_json(values, length)}))
    np.testing.assert_allclose(parse_guess(str(path), length), values, rtol=1e-12)
    np.testing.assert_allclose(parse_guess(str(path), 9), values[:9], rtol=1e-12)


def test_a_fit_json_written_when_the_hub_shared_the_inertia_key_reads():
    length = NAMES.index("dI22_hub") + 1
    values = np.arange(1.0, length + 1.0)
    block = to_json(values, length)
    old = {k: v for k, v in block.items() if k != "hub_inertia_kg_m2"}
    old["inertia_kg_m2"] = block["inertia_kg_m2"] + block["hub_inertia_kg_m2"]
    np.testing.assert_allclose(from_json(old), values, rtol=1e-12)


@pytest.mark.parametrize("edit, text", [
    (lambda b: b.update(inertia_kg_m2=[1.0, 2.0, 3.0, 4.0]), "inertia_kg_m2: expected a list of 2 numbers"),
    (lambda b: b.update(d_m=[1.0]), "d_m: expected a list of 3 numbers"),
    (lambda b: b.update(m_Wbm="x"), "m_Wbm: expected a list"),
    (lambda b: b.update(alpha_deg=[0.0, "1", 0.0]), "alpha_2 must be a number or null"),
    (lambda b: b.pop("damper_bias_deg"), "expected the keys"),
])
def test_a_damaged_unknowns_block_is_one_line(edit, text):
    block = to_json(np.zeros(12), 12)
    edit(block)
    with pytest.raises(GGFitError, match=text) as caught:
        from_json(block)
    assert "\n" not in str(caught.value)


def test_a_cvodes_failure_is_one_line_at_its_time_and_cvodes_says_nothing(capfd):
    from ggfit.model.cases import CASES
    from ggfit.model.dynamics import build_model
    from ggfit.model.satellite import ACTUAL
    from ggfit.simulation.integrators import cvodes_propagate

    model = build_model(ACTUAL, CASES["I"])
    spin = np.r_[0.0, 0.0, 0.0, 1e300, 0.0, 0.0, 0.0, 0.0]  # rad/s: its square overflows the torques
    with pytest.raises(GGFitError) as caught:
        cvodes_propagate(model, spin, 0.0, np.array([0.0, 600.0]))
    assert str(caught.value).startswith("the truth's integration (CVODES) failed between t = 0 s and 600 s: CV_")
    out, err = capfd.readouterr()
    assert err == "" and out == ""  # before: CasADi's NaN warning on stderr, then a RuntimeError


def test_a_fit_the_fixed_steps_cannot_follow_is_one_line(tmp_path, capfd):
    from ggfit.cli import main
    from ggfit.io import config
    from ggfit.model.cases import CASES

    path = tmp_path / "high.toml"  # 20000 km, within the magnetopause: solar pressure outweighs the gravity gradient
    path.write_text(config.dumps(CASES["I"]).replace("altitude_m = 1400000.0", "altitude_m = 2e7"))
    assert main(["fit", "--case", str(path), "--count", "20", "--instruments", "sun"]) == 2  # before: LinAlgError, 70
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ggfit: error: the fitting model's motion from its equilibrium is not "
                                               "finite: its fixed Runge-Kutta steps cannot follow it"), err
