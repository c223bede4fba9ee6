"""Joint fits of records in two geometries sharing the unknowns (TN D-5592, figure 8)."""

import json
from dataclasses import replace

import numpy as np
import pytest

from ggfit.estimation.fit import FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.estimation.shooting import MultipleShooting
from ggfit.model import cases
from ggfit.model.satellite import ACTUAL
from ggfit.model.unknowns import PAPER_SCALES as UNKNOWN_SCALES
from ggfit.simulation.observe import simulate_record
from ggfit.support.errors import GGFitError

P_TRUE = np.array([np.radians(0.05), np.radians(0.2), np.radians(0.3), 0.1, -0.05, 0.08, -1.3e-6, 0.7e-6, -2.3e-6])
FAST = MultipleShooting(settle_orbits=12.0)  # twins need only the same settle on both sides


@pytest.fixture(scope="module")
def pairs():
    out = []
    for name, seed in (("II", 1), ("I", 2)):
        case = cases.CASES[name]
        record, _ = simulate_record(ACTUAL, case, ("sun",), seed=seed, count=30)
        out.append((fitting_model(case), readings_from_record(record, ("sun",))))
    return out


def exact_readings(record, params) -> np.ndarray:
    return record.predicted(params)


def test_one_record_joint_fit_is_the_ordinary_fit(pairs):
    # Case I alone (30 observations of case II alone are too ill-conditioned to converge: alpha_3).
    options = FitOptions(method=FAST)
    joint = Fitter.from_pairs(pairs[1:], options).run()
    single = Fitter(*pairs[1], options).run()
    assert joint.converged and single.converged
    assert joint.cost == pytest.approx(single.cost, rel=1e-12)
    np.testing.assert_allclose(joint.params, single.params, rtol=0, atol=1e-9 * UNKNOWN_SCALES.max())
    np.testing.assert_allclose(joint.stderr, single.stderr, rtol=1e-9)


def test_noise_free_joint_twin_recovers_the_unknowns_from_two_geometries(pairs):
    options = FitOptions(method=replace(FAST, tol=1e-12))
    fitter = Fitter.from_pairs(pairs, options)
    data = [(exact_readings(f, P_TRUE), f.readings.stacked()[1]) for f in fitter.records]
    result = fitter.run(data=data, guess=P_TRUE + np.array([3, -4, 5, 3, -3, 4, 3, -3, 5]) * UNKNOWN_SCALES)
    assert result.converged
    np.testing.assert_allclose((result.params - P_TRUE) / UNKNOWN_SCALES, 0.0, atol=1e-6)
    # Each part's residuals are its own readings, and both match to rounding.
    assert [len(p.residuals) for p in result.records] == [f.readings.count for f in fitter.records]
    assert max(np.max(np.abs(p.residuals)) for p in result.records) < 1e-6


@pytest.mark.parametrize("initial_state", ["steady", "free"])
def test_joint_information_adds(pairs, initial_state):
    # The joint H'H is the sum of the records' (plus the free initial states): every standard error of
    # the shared unknowns is no larger than from either record alone (1e-9 for rounding).
    options = FitOptions(initial_state=initial_state, method=FAST)
    fitter = Fitter.from_pairs(pairs, options)
    h = fitter.jacobian([f.reference(np.zeros(9)) for f in fitter.records], np.zeros(9))
    joint_sd = np.sqrt(np.diag(np.linalg.inv(h.T @ h)))[:9]
    best_alone = np.full(9, np.inf)
    for f in fitter.records:
        hk = f.jacobian(f.reference(np.zeros(9)), np.zeros(9))
        alone_sd = np.sqrt(np.diag(np.linalg.inv(hk.T @ hk)))[:9]
        assert np.all(joint_sd <= alone_sd * (1 + 1e-9))
        best_alone = np.minimum(best_alone, alone_sd)
    assert np.any(joint_sd < 0.9 * best_alone)  # and the second geometry really adds something


def test_joint_fit_refuses_the_baseline_method_and_no_records(pairs):
    with pytest.raises(GGFitError, match="multiple shooting"):
        Fitter.from_pairs(pairs, FitOptions(method="quasilinearization"))
    with pytest.raises(GGFitError, match="at least one"):
        Fitter.from_pairs([], FitOptions())


@pytest.mark.slow
def test_joint_fit_command_writes_shared_unknowns_and_each_record(tmp_path, capsys):
    from ggfit.cli import main

    out = tmp_path / "joint.json"
    assert main(["fit", "--case", "II,I", "--count", "30", "--json", str(out), "--plot", str(tmp_path / "j.png")]) == 0
    data = json.loads(out.read_text())
    assert data["status"] == "converged" and data["method"] == "multiple-shooting (joint)"
    assert [r["case"] for r in data["records"]] == ["II", "I"]
    assert all(
        r["attitude_error_deg"]["rms"]["pitch"] < 0.5 for r in data["records"]
    )  # a few times the 0.23 deg reading sd at most
    assert data["n_readings"] == sum(r["n_readings"] for r in data["records"])
    assert (tmp_path / "j.png").stat().st_size > 1000
    printed = capsys.readouterr().out
    assert "case II:" in printed and "case I:" in printed
    # Bad pairing of records and cases: one line, exit 2, nothing written.
    bad = tmp_path / "bad.json"
    assert main(["fit", "--case", "II,I", "--observations", str(tmp_path / "a.csv"), "--json", str(bad)]) == 2
    assert main(["fit", "--case", "II,I", "--method", "quasilinearization", "--json", str(bad)]) == 2
    assert not bad.exists()
