"""Records with an epoch (issue 11 section 3): observe --epoch, fit and predict round trip, AEM export."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from aem_readers import read_v2_xyz

from ggfit.cli import main
from ggfit.estimation.editing import fit_with_editing
from ggfit.experiment.twin import fit_observations
from ggfit.io.dates import case_at_epoch, fixed_sun_error_deg, record_epoch
from ggfit.io.ephemeris import parse_epoch_utc, seconds_between, utc_after
from ggfit.io.record import read_record
from ggfit.model.cases import CASES

EPOCH_TEXT = "1970-03-21T00:00:00"
EPOCH = parse_epoch_utc(EPOCH_TEXT)


def _aem_angles_deg(path):
    return read_v2_xyz(path)


@pytest.fixture(scope="module")
def dated(tmp_path_factory):
    d = tmp_path_factory.mktemp("dated")
    record = d / "obs.csv"
    assert main(["observe", "--case", "I", "--instruments", "sun", "--epoch", EPOCH_TEXT, "--out", str(record)]) == 0
    assert main(["fit", "--case", "I", "--observations", str(record), "--json", str(d / "fit.json"),
                 "--aem", str(d / "fit.aem"), "--residuals", str(d / "res.csv")]) == 0
    assert main(["predict", "--fit", str(d / "fit.json"), "--case", "I", "--hours", "2", "--no-bands",
                 "--json", str(d / "pred.json"), "--csv", str(d / "pred.csv"), "--aem", str(d / "pred.aem")]) == 0
    return d


def test_the_epoch_round_trips_through_observe_fit_and_predict(dated):
    assert record_epoch(read_record(dated / "obs.csv")) == EPOCH
    fit = json.loads((dated / "fit.json").read_text())
    assert fit["provenance"]["epoch_utc"] == ["1970-03-21T00:00:00.000000Z"] and fit["status"] == "converged"
    pred = json.loads((dated / "pred.json").read_text())
    rows = list(csv.DictReader((dated / "pred.csv").read_text().splitlines()))
    assert len(rows) == pred["points"] == len(pred["attitude"]["time_s"])
    assert list(rows[0])[:2] == ["time_s", "time_utc"] and rows[0]["time_utc"] == "1970-03-21T00:00:00.000000"
    assert float(rows[-1]["yaw_deg"]) == pytest.approx(pred["attitude"]["yaw_deg"][-1], abs=1e-12)
    meta, angles = _aem_angles_deg(dated / "pred.aem")
    assert meta["start_time"] == "1970-03-21T00:00:00.000000"
    assert meta["stop_time"] == utc_after(EPOCH, pred["attitude"]["time_s"][-1])[0]  # 2 h, UTC of 1970 (ERFA)
    want = np.c_[[pred["attitude"][f"{n}_deg"] for n in ("roll", "pitch", "yaw")]].T
    np.testing.assert_allclose(angles, want, rtol=0, atol=1e-9)  # deg, the target


def test_fit_aem_equals_the_fitted_attitude(dated):
    record = read_record(dated / "obs.csv")
    case = case_at_epoch(CASES["I"], record_epoch(record))
    one = fit_with_editing(fit_observations([case], [record], ("sun",))).only
    _, angles = _aem_angles_deg(dated / "fit.aem")
    np.testing.assert_allclose(angles, np.degrees(one.x_nodes[one.data_start:, :3]), rtol=0, atol=1e-9)


def test_the_epoch_gives_the_dates_sun_and_greenwich_angle():
    case = case_at_epoch(CASES["I"], EPOCH)
    # Astronomical Almanac low precision at 1970 March 21.0 UTC: the sun 0.04 deg before the equinox
    assert case.sun.ecliptic_longitude_deg == pytest.approx(359.9598, abs=1e-3)
    assert case.field.greenwich_angle_deg == pytest.approx(178.0958, abs=1e-3)  # IAU 1982 GMST
    # the sun held at the epoch, as the paper holds it: 0.39 deg off after five orbits of 1400 km
    assert fixed_sun_error_deg(EPOCH, 5 * CASES["I"].orbit.period_s) == pytest.approx(0.392, abs=0.002)


def test_aem_without_an_epoch_is_refused_before_the_fit(tmp_path, capsys):
    assert main(["fit", "--case", "I", "--aem", str(tmp_path / "x.aem")]) == 2
    assert "epoch" in capsys.readouterr().err and not (tmp_path / "x.aem").exists()


def test_a_dated_case_moves_its_sun_with_the_ephemeris():
    # The case at an epoch carries the sun's longitude and its rate: over five orbits the linear sun stays
    # within 1e-3 deg of the ephemeris (measured 4e-5 deg), the model's sunline follows it, and the shadow
    # edges are those of the sun at each edge's own time (a fixed sun would put them up to 2.7 s off).
    import math

    import numpy as np

    from ggfit.io.dates import case_at_epoch
    from ggfit.io.ephemeris import julian_date, parse_epoch_utc, sun_longitude_deg
    from ggfit.model.cases import CASES, sun_direction_i
    from ggfit.model.dynamics import build_model
    from ggfit.model.environment import is_sunlit, shadow_boundaries
    from ggfit.model.satellite import ASSUMED

    epoch = parse_epoch_utc("1970-03-21T00:00:00")
    case = case_at_epoch(CASES["I"], epoch)
    span = 5 * case.orbit.period_s
    drift = case.sun.longitude_deg(span) - sun_longitude_deg(julian_date(epoch) + span / 86400.0)
    assert abs((drift + 180.0) % 360.0 - 180.0) < 1e-3
    model = build_model(ASSUMED, case)
    x = np.r_[0.0, 0.0, 0.0, 0.0, -case.orbit.mean_motion_rad_s, 0.0, 0.0, 0.0]
    s_i = sun_direction_i(case.sun, span)
    from ggfit.model.dynamics import euler_321
    from ggfit.model.environment import orbit_frame

    c_bi = np.array(euler_321(x[0:3])) @ np.array(orbit_frame(span, case.orbit))
    np.testing.assert_allclose(np.array(model.sun_body(span, x)).ravel(), c_bi @ s_i, atol=1e-12)
    for edge in shadow_boundaries(case, 0.0, span):
        lit = is_sunlit(case, [edge - 1e-3, edge + 1e-3])
        assert lit[0] != lit[1]
    assert math.degrees(math.acos(float(sun_direction_i(case.sun) @ s_i))) > 0.3


def test_the_greenwich_angle_and_stamps_are_right_across_the_2016_leap_second():
    """From 2016-12-31T23:00:00 to the UTC label 2017-01-01T01:00:00 the Earth turns through 7201 s, not 7200:
    UT1 - UTC steps from -0.41 s to +0.59 s at the leap (IERS Bulletin C 52). The model's angle from the epoch
    over the elapsed time (seconds_between) is the Greenwich angle of UT1 at the end; a uniform count is 1 s off."""
    import math

    from ggfit.io.ephemeris import greenwich_angle_deg, julian_date
    from ggfit.model import constants as c

    start, end = parse_epoch_utc("2016-12-31T23:00:00"), parse_epoch_utc("2017-01-01T01:00:00")
    elapsed = seconds_between(start, end)
    assert elapsed == pytest.approx(7201.0, abs=1e-6)
    assert utc_after(start, [7199.0, 3600.0, 3601.0, elapsed]) == [
        "2017-01-01T00:59:58.000000", "2016-12-31T23:59:60.000000", "2017-01-01T00:00:00.000000",
        "2017-01-01T01:00:00.000000"]
    dut1_before, dut1_after = -0.4089, 0.5911  # s, UT1 - UTC either side of the leap
    at_start = greenwich_angle_deg(julian_date(start) + dut1_before / 86400.0)
    true_end = greenwich_angle_deg(julian_date(end) + dut1_after / 86400.0)

    def gap(seconds):
        return abs((at_start + math.degrees(c.EARTH_RATE_RAD_S * seconds) - true_end + 180.0) % 360.0 - 180.0)

    assert gap(elapsed) < 1e-4  # deg: the model's and IAU 1982's rates differ by 4e-5 deg over 2 h
    assert gap(7200.0) > 4e-3  # deg: a uniform UTC count is one second (0.0042 deg) behind the Earth


def test_a_dated_records_residuals_carry_utc_labels(dated):
    rows = list(csv.DictReader((dated / "res.csv").read_text().splitlines()))
    assert list(rows[0])[:3] == ["time_s", "time_utc", "instrument"]
    from datetime import datetime

    labels = utc_after(EPOCH, [float(r["time_s"]) for r in rows])  # time_s is written to 1 us
    gaps = [abs((datetime.fromisoformat(r["time_utc"]) - datetime.fromisoformat(x)).total_seconds())
            for r, x in zip(rows, labels)]
    assert max(gaps) <= 2e-6 and [r["time_utc"] for r in rows] == sorted(r["time_utc"] for r in rows)


def test_a_24_h_prediction_of_a_users_dated_record_has_no_truth_and_draws_the_bands(dated, capsys):
    """A fit of a record read from a file has no truth: predict reports the attitude and its bands, not an error
    against a simulation, and its figure draws the attitude with its 1- and 2-sigma bands."""
    from ggfit.experiment.predict import load_fit, prediction_figure, prediction_times, propagate_fitted

    capsys.readouterr()
    argv = ["predict", "--fit", str(dated / "fit.json"), "--case", "I", "--hours", "24", "--bands", "noise",
            "--json", str(dated / "pred24.json"), "--plot", str(dated / "pred24.png")]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "no truth given" in out and "err" not in out and "in_1sigma" not in out and "truth" not in out.split(";")[0]
    pred = json.loads((dated / "pred24.json").read_text())
    assert pred["truth"] is None and "rms_deg" not in pred and "inside_1sigma" not in pred
    assert pred["hours"] == pytest.approx(24.0) and all(v > 0 for v in pred["mean_sigma_deg"].values())
    assert (dated / "pred24.png").stat().st_size > 0
    fitted = load_fit(dated / "fit.json")
    case = case_at_epoch(CASES["I"], EPOCH)
    p = propagate_fitted(fitted, case, prediction_times(case, fitted, "steady", 2.0, 20), bands="noise", truth_satellite=None)
    fig = prediction_figure(p)
    for ax, name in zip(fig.axes, ("roll", "pitch", "yaw")):
        assert ax.get_ylabel() == f"{name} (deg)"
        bands = [c for c in ax.collections if c.get_label() in ("1-sigma", "2-sigma")]
        assert len(bands) == 2
        assert any(c.get_label() == "fitted record" for c in ax.patches)  # the data span, shaded


def test_a_simulated_fit_is_predicted_against_the_truth_ggfit_made(tmp_path, capsys):
    assert main(["fit", "--case", "I", "--json", str(tmp_path / "fit.json")]) == 0
    capsys.readouterr()
    assert main(["predict", "--fit", str(tmp_path / "fit.json"), "--case", "I", "--hours", "2", "--no-bands",
                 "--json", str(tmp_path / "p.json")]) == 0
    assert "against the truth actual" in capsys.readouterr().out
    assert json.loads((tmp_path / "p.json").read_text())["truth"] == "actual"


def test_aem_version_1_and_the_object_names_from_the_command_line(dated, capsys):
    from aem_readers import read_v1

    path = dated / "v1.aem"
    assert main(["predict", "--fit", str(dated / "fit.json"), "--case", "I", "--hours", "1", "--no-bands",
                 "--aem", str(path), "--aem-version", "1", "--object-name", "GGSAT 1", "--object-id", "1969-041A"]) == 0
    capsys.readouterr()
    meta, epochs, angles = read_v1(path)
    assert (meta.object_name, meta.object_id) == ("GGSAT 1", "1969-041A") and path.read_text().startswith(
        "CCSDS_AEM_VERS = 1.0\n")
    assert epochs[0] == "1970-03-21T00:00:00.000000" and angles.shape[1] == 3
