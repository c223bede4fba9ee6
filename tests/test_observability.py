"""Observability (TN D-5592, "Observability") and its agreement with the fit's standard errors."""

from __future__ import annotations

import numpy as np
import pytest

from ggfit.estimation.fit import FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.experiment.observability import gamma_sweep, observability_report, report_from_fitter, sweep_case
from ggfit.model.cases import CASES
from ggfit.model.satellite import ACTUAL
from ggfit.model.unknowns import PAPER_FACTORS as DISPLAY_FACTOR
from ggfit.model.unknowns import parse_unknowns
from ggfit.simulation.observe import simulate_record

NINE = parse_unknowns("alpha,d,m")
SIX = parse_unknowns("alpha,m")


def test_sweep_case_puts_the_sunline_at_gamma():
    # node = 90 - gamma with the sun on x: the polar orbit's normal (sin node, -cos node, 0) is gamma from x.
    for gamma in (0.0, 30.0, 60.0, 90.0):
        assert sweep_case(CASES["I"], gamma).sun_orbit_angle_deg() == pytest.approx(gamma, abs=1e-9)


def test_sunline_along_orbit_normal_is_rank_deficient_for_nine():
    # Paper: with the orbit plane normal to the sunline the nine are unobservable by any instruments.
    # A rotation about the sunline (pitch axis) is invisible to a sun sensor, and d along the sunline
    # gives no solar torque: alpha_2 and d_2 are exact null directions; the d-alpha confusion the paper
    # names (here d_3 with alpha_1) is a further direction about 1e-7 of the largest.
    rep = observability_report(sweep_case(CASES["I"], 0.0), ("sun",), NINE)
    assert rep.rank <= 7
    assert not rep.full_rank and np.all(np.isinf(rep.cr_std))
    null = [max(d, key=lambda k: abs(d[k])) for s, d in rep.weak_directions[:2]]
    assert set(null) == {"alpha_2", "d_2"}
    assert rep.weak_directions[2][0] / rep.singular_values[0] < 1e-6
    # Paper: sun sensors alone cannot solve even the six (two angles for three steady offsets).
    assert not observability_report(sweep_case(CASES["I"], 0.0), ("sun",), SIX).full_rank
    # Paper: and no instrument combination restores the nine.
    assert not observability_report(sweep_case(CASES["I"], 0.0), ("sun", "horizon", "damper"), NINE).full_rank


def test_case_I_sun_alone_is_full_rank():
    # Paper: "solar aspect measurements alone will provide sufficient information" (sunline in the orbit plane).
    for unknowns, n in ((NINE, 9), (SIX, 6)):
        rep = observability_report(CASES["I"], ("sun",), unknowns)
        assert rep.rank == n
        assert np.all(np.isfinite(rep.cr_std))
    # The six are far better conditioned than the nine (d_1, d_3 are the weak directions in case I).
    assert (
        observability_report(CASES["I"], ("sun",), SIX).condition
        < 0.1 * observability_report(CASES["I"], ("sun",), NINE).condition
    )


def test_horizon_alone_leaves_steady_yaw_weakest():
    # Paper: the horizon scanner cannot sense yaw. With the exact H the steady yaw offset alpha_3 is the
    # weakest direction, and its CR std is more than ten times that from the sun sensors.
    hor = observability_report(CASES["I"], ("horizon",), NINE)
    sun = observability_report(CASES["I"], ("sun",), NINE)
    _s, direction = hor.weak_directions[0]
    assert abs(direction["alpha_3"]) > 0.99
    assert hor.cr_std[2] > 10 * sun.cr_std[2]


def test_information_parts_add_up():
    # trace(H'H) is a sum over rows, so the shares of the instruments and of the orbits each sum to one.
    rep = observability_report(CASES["I"], ("sun", "horizon"), NINE, count=60)
    assert sum(p.share for p in rep.by_instrument) == pytest.approx(1.0, rel=1e-12)
    assert sum(p.share for p in rep.by_orbit) == pytest.approx(1.0, rel=1e-12)
    assert sum(p.rows for p in rep.by_orbit) == rep.h.shape[0]


def test_poorer_conditioning_near_the_orbit_normal():
    # Paper: poorly conditioned "even when the orbit normal was as far as 30 deg from the sunline";
    # alpha_3's CR std at 30 deg is many times that at 90 deg (paper's first estimate: -5.45 vs -0.575 deg).
    # (The overall condition number barely moves, 4.6e3 vs 4.3e3: at 90 deg it is set by d_1 instead.)
    sweep = gamma_sweep([30.0, 90.0], NINE)
    assert sweep.cr_std[0, 2] > 10 * sweep.cr_std[1, 2]
    units = observability_report(CASES["I"], ("sun",), NINE).to_json()["units"]  # the sweep names them alike
    assert sweep.to_json()["units"] == units == ["deg"] * 3 + ["m"] * 3 + ["Wb m"] * 3
    assert "CR std in alpha_1 deg," in sweep.text() and "m_3 Wb m" in sweep.text()


def test_cramer_rao_equals_fit_stderr():
    # Same record, same unknowns, H at the fitted parameters' own steady motion: the report's CR std must
    # be the fit's Gauss-Newton standard error (both sqrt(diag((H'H)^-1)) with the readings' variances).
    case = CASES["I"]
    record, _ = simulate_record(ACTUAL, case, ("sun",), 1, 100)
    fitter = Fitter(fitting_model(case), readings_from_record(record, ("sun",)), FitOptions(unknowns=NINE))
    result = fitter.run()
    assert result.converged
    rep = report_from_fitter(fitter, case, ("sun",), result.params)
    np.testing.assert_allclose(rep.cr_std, result.stderr * DISPLAY_FACTOR, rtol=1e-6)


def test_report_json_round_trips_numbers():
    rep = observability_report(CASES["I"], ("sun",), SIX, count=40)
    data = rep.to_json()
    assert data["rank"] == 6 and data["readings"] == rep.h.shape[0]
    assert data["cramer_rao_std"]["alpha_1"] == pytest.approx(rep.cr_std[0])


def test_the_truth_is_named_and_chosen_as_fit_chooses_it_at_both_doors(tmp_path, capsys):
    """As `ggfit fit`, the record is simulated from Table 1 actual unless --truth-satellite (truth=) names another,
    whatever the fitting satellite; the report, its JSON and the sweep's name it, alike at both doors."""
    import json

    import ggfit
    from ggfit.cli import main
    from tests.test_one_path import _same

    capsys.readouterr()
    assert main(["observability", "--count", "40", "--satellite", "actual", "--truth-satellite", "assumed",
                 "--json", "-"]) == 0
    cli = json.loads(capsys.readouterr().out)
    api = ggfit.observability_report("I", count=40, satellite="actual", truth="assumed")
    _same(cli, api.to_json())
    assert cli["truth_satellite"] == "assumed" and "truth satellite assumed" in api.text().splitlines()[0]
    default = ggfit.observability_report("I", count=40, satellite="actual").to_json()
    assert default["truth_satellite"] == "actual"  # fit's default too (cli/_arguments.truth_satellite_argument)
    assert default["singular_values"][0] != pytest.approx(cli["singular_values"][0], rel=1e-3)  # 58.5 vs 41.2
    assert main(["observability", "--count", "20", "--gamma", "90", "--truth-satellite", "assumed",
                 "--json", str(tmp_path / "g.json")]) == 0
    sweep = json.loads((tmp_path / "g.json").read_text(encoding="utf-8"))
    assert sweep["truth_satellite"] == "assumed" and sweep["satellite"] == "assumed"
    assert main(["observability", "--count", "20", "--truth-satellite", str(tmp_path / "none.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ggfit: error:")
