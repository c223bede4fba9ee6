"""Each study at its reduced size, plus the predict module's bands (TN D-5592, figures 3 and 7)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ggfit.cli import main
from ggfit.experiment.predict import FittedSatellite, propagate_fitted
from ggfit.model.cases import CASES
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.simulate import simulate
from ggfit.studies import STUDIES, run_study


def test_predict_with_zero_covariance_has_zero_band_and_matches_simulate():
    # The steady fitted satellite with p = 0 is the assumed satellite settled exactly as the truth is;
    # with a zero covariance the 1-sigma band is zero.
    case = CASES["I"]
    t = np.linspace(0.0, 3000.0, 11)
    fitted = FittedSatellite(np.zeros(9), (6,), np.zeros((1, 1)))
    pred = propagate_fitted(fitted, case, t)
    assert np.max(pred.sigma_deg) == 0.0
    np.testing.assert_allclose(pred.truth, simulate(ACTUAL, case, t).x, rtol=0, atol=1e-12)
    # Table 1 assumed and actual differ, so the prediction error is not zero but stays below 5 deg.
    assert 0.0 < np.max(np.abs(pred.error_deg)) < 5.0


def test_band_scales_with_sigma():
    # The band is linear in the standard deviation: doubling sigma doubles it (finite differences are linear).
    case = CASES["I"]
    t = np.linspace(0.0, 3000.0, 6)
    one = propagate_fitted(FittedSatellite(np.zeros(9), (8,), np.array([[1e-12]])), case, t, bands=True)
    two = propagate_fitted(FittedSatellite(np.zeros(9), (8,), np.array([[4e-12]])), case, t, bands=True)
    np.testing.assert_allclose(two.sigma_deg, 2 * one.sigma_deg, rtol=1e-9)
    assert np.all(one.sigma_deg[:, 2] > 0)  # a 1e-6 Wb m dipole along 3 moves the yaw


@pytest.mark.slow
def test_fit_json_to_predict_command(tmp_path, capsys):
    # ggfit fit --json then ggfit predict --fit: the prediction of the fit's own geometry over its data
    # span reproduces the fit's attitude error within 0.05 deg (steady motion from the same parameters).
    fit_json = tmp_path / "fit.json"
    assert main(["fit", "--case", "I", "--count", "60", "--json", str(fit_json)]) == 0
    fit = json.loads(fit_json.read_text())
    out = tmp_path / "pred.json"
    assert (
        main(
            [
                "predict",
                "--fit",
                str(fit_json),
                "--case", "I", "--hours", "2", "--no-bands", "--json",
                str(out),
                "--plot",
                str(tmp_path / "p.png"),
            ]
        )
        == 0
    )
    pred = json.loads(out.read_text())
    assert pred["max_deg"]["pitch"] < fit["attitude_error_deg"]["max"]["pitch"] + 0.05
    assert (tmp_path / "p.png").stat().st_size > 1000


@pytest.mark.slow
@pytest.mark.parametrize("name", STUDIES)
def test_study_reduced(name, tmp_path):
    text = run_study(name, tmp_path, reduced=True)
    assert (tmp_path / f"{name}.md").exists() and text.startswith("## ")
    table = (tmp_path / f"{name}.md").read_text()
    if name == "gamma_sweep":
        # Paper: the nine are unobservable at gamma = 0; the table reports rank 7 there and 9 at 90 deg.
        assert "| 0 | 7/9 |" in table and "| 90 | 9/9 |" in table
    elif name == "fig3_estimation_errors":
        # Even with 40 observations the sun-alone fit converges and keeps its pitch error below 0.5 deg.
        row = next(line for line in table.splitlines() if line.startswith("| sun |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[1] == "converged" and float(cells[6]) < 0.5
    elif name == "first_estimates_table":
        # The dipole dominates the first estimate in both geometries: m_2 comes out positive as in the
        # paper (+0.58e-6, +0.67e-6 Wb m).
        row = next(line for line in table.splitlines() if line.startswith("| m_2 |"))
        ours = [c.split("+/-")[0].strip() for c in row.strip("|").split("|")[2::2]]
        assert all(float(v.replace("e-6", "")) > 0 for v in ours)
        # Table 1's products read as product integrals (docs/model.md, issue 9): the alpha of the paper's table
        # keep its signs in at least 10 of the 12 entries (0 of 12 with the tensor-element reading), every m
        # in all 12; this study runs the paper's 100 observations even when reduced.
        signs = next(line for line in table.splitlines() if line.startswith("Signs as the paper's"))
        alpha_agree, alpha_total = (int(v) for v in signs.split("alpha ")[1].split(",")[0].split(" of "))
        assert alpha_total == 12 and alpha_agree >= 10
        assert "m 12 of 12" in signs
    elif name == "fig7_prediction":
        # Pointing from the Omega = 60 six-unknown estimate predicted to within 1 deg over 3 hours.
        row = next(line for line in table.splitlines() if line.startswith("| II (alpha,m) |"))
        assert float(row.strip("|").split("|")[9]) < 1.0
        # Model error alone (the fit of the truth's exact readings) keeps both predictions' pointing within
        # the paper's 0.1 deg over 3 hours (0.018, 0.035 deg measured).
        floors = [line for line in table.splitlines() if "| noise-free floor |" in line]
        assert len(floors) == 2 and all(float(r.strip("|").split("|")[2]) < 0.1 for r in floors)
    elif name == "fig8_9_joint_fit":
        # The joint estimate's noise-free predictions midway (III, IV) keep the pointing within the
        # paper's fit-sized errors: below 0.12 deg over 3 hours (0.049, 0.062 deg measured).
        floor = next(line for line in table.splitlines() if line.startswith("| noise-free floor |"))
        cells = [c.strip() for c in floor.strip("|").split("|")]
        assert float(cells[2]) < 0.12 and float(cells[4]) < 0.12
    elif name == "rigid_body_premise":
        # A truth whose bending moves its tip masses has sunlit-only products of inertia that no unknown
        # of the rigid fitting model can hold: it adds model error to every noise-free prediction
        # (+0.12 to +0.60 deg of pointing over 3 hours measured).
        rows = [[c.strip() for c in line.strip("|").split("|")] for line in table.splitlines()
                if "-> " in line and "truth" in line]
        rigid = {r[0]: float(r[2]) for r in rows if r[1].startswith("rigid")}
        bending = {r[0]: float(r[2]) for r in rows if r[1].startswith("bending")}
        assert len(rigid) == len(bending) == 4 and all(bending[k] > rigid[k] for k in rigid)
    elif name == "inertia_unknown":
        # Noise-free, the cost profile over (dI11, dI33) is lowest at Table 1's actual pair (offset 0, 0).
        noise_free = table.split("noise-free:")[1].split("seed 1:")[0]
        row = next(line for line in noise_free.splitlines() if line.startswith("| +0 |"))
        assert [c.strip() for c in row.strip("|").split("|")][2] == "0"
    elif name == "steady_vs_free":
        # Freeing eight initial states cannot shrink the standard errors (more unknowns, same data).
        rows = [line for line in table.splitlines() if line.startswith(("| alpha_", "| d_", "| m_"))]
        assert all(float(r.split("|")[3]) >= float(r.split("|")[2]) * (1 - 1e-9) for r in rows)
    elif name == "season":
        # k = 2 over the half-year (lambda 45 and 135, 20 readings each, seed 1) predicts 3 h of both geometries
        # within 0.25 deg of pointing (0.158 deg measured; a fit gone wrong misses by degrees)
        row = next(line for line in table.splitlines() if line.startswith("| worst geometry |"))
        assert float(row.strip("|").split("|")[1].split("(")[0]) < 0.25
    elif name == "successive":
        # Three records (days 0, 15, 30; 40 readings) converge; the interpolation of days 0 and 30 predicts 3 h
        # of day 15 within 0.5 deg of pointing (0.249 measured; its own estimate 0.203)
        assert "Fit status over all records and seeds: converged." in table
        row = next(line for line in table.splitlines() if line.startswith("| interpolated |"))
        assert float(row.strip("|").split("|")[2].split("(")[0]) < 0.5
    assert (tmp_path / f"{name}.png").exists() or name == "first_estimates_table"


def test_bending_moves_mass_switch_changes_the_truth_only(tmp_path, capsys):
    # --bending-moves-mass (observe, fit, predict) makes the simulated actual satellite's bending move its
    # tip masses: the same seed then reads a different truth in sunlight (its inertia changes there).
    plain, bent = tmp_path / "plain.csv", tmp_path / "bent.csv"
    assert main(["observe", "--case", "I", "--count", "12", "--instruments", "sun", "--out", str(plain)]) == 0
    assert main(["observe", "--case", "I", "--count", "12", "--instruments", "sun", "--bending-moves-mass",
                 "--out", str(bent)]) == 0
    assert plain.read_text() != bent.read_text()
    capsys.readouterr()
    for command in ("observe", "fit", "predict"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        assert "--bending-moves-mass" in capsys.readouterr().out


def test_study_list_and_unknown_name(capsys):
    assert main(["study", "--list"]) == 0
    out = capsys.readouterr().out
    assert len(out.splitlines()) == len(STUDIES) and all(n in out for n in STUDIES)
    assert main(["study", "nonsense", "--out", "/tmp/ggfit-nonexistent-study"]) == 2


def test_study_seed_spreads_are_campaign_fits_of_the_studys_records():
    """The seed spreads of figures 3 and 7 come from `ggfit campaign` (studies._common.seed_rows): seed 2 of the
    case I, nine-unknown group equals the study's own fit of that record, started from zero, within 0.01 of a
    standard error (the campaign starts it from seed 1's estimate; both stop at IPOPT's tolerance), and a second
    request fits nothing again (the process's table already holds the group)."""
    from ggfit import campaign
    from ggfit.studies import _common
    from ggfit.studies._protocol import single_fit

    rows = _common.seed_rows("I", "alpha,d,m", (1, 2), count=40)
    estimate, stderr = campaign.row_estimate(rows[2])
    own = single_fit("I", "alpha,d,m", 2, 40)
    assert rows[2]["converged"] == "1" and own.converged
    assert np.all(np.abs(estimate - own.params[:9]) / own.stderr[:9] < 0.01)
    np.testing.assert_allclose(stderr, own.stderr[:9], rtol=1e-3)
    again = _common.seed_rows("I", "alpha,d,m", (1, 2), count=40)
    assert [again[s]["wall_s"] for s in (1, 2)] == [rows[s]["wall_s"] for s in (1, 2)]  # read back, not refitted


def test_figure_8_9_seed_spread_is_the_campaigns_joint_fit_of_the_same_records():
    """Figures 8-9's seeds after the first come from `ggfit campaign`'s joint II+I fits (`_protocol.seed_joint`):
    seed 2's records' attitude errors and its midway prediction equal the study's own joint fit of the same records
    (`joint_run`, started from zero) within 1e-3 deg (the estimates differ by under 0.01 standard error)."""
    from ggfit.studies._protocol import joint_run, seed_joint

    records, singles, predictions = seed_joint(2, 20, 3.0, with_singles=False, seeds=(1, 2))
    own = joint_run(2, 20, 3.0)
    assert singles is None
    for mine, theirs in zip(records, own.joint.records):
        for stat in ("rms", "max"):
            for n in ("roll", "pitch", "yaw"):
                assert abs(mine[stat][n] - theirs.attitude_error_deg[stat][n]) < 1e-3
    for target, p in predictions.items():
        assert abs(p.summary()["max_pointing_deg"] - own.predictions[target].summary()["max_pointing_deg"]) < 1e-3
