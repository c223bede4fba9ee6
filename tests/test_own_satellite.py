"""A satellite of one's own as the fitting model: `ggfit fit --satellite`, `ggfit.fit(satellite=)`, and the fit
JSON that records it so predict and horizon propagate that satellite, not Table 1's assumed one."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

import ggfit
from ggfit.cli import main
from ggfit.estimation.fit import FitOptions
from ggfit.estimation.measurements import readings_from_record
from ggfit.estimation.shooting import MultipleShooting
from ggfit.experiment.horizon import horizon
from ggfit.experiment.predict import FittedSatellite, load_fit, steady_attitude
from ggfit.experiment.twin import exact_readings, fit_observations, observe_truth, twin_fit
from ggfit.io import config
from ggfit.model.cases import CASES
from ggfit.model.satellite import ASSUMED
from ggfit.model.unknowns import SCALES

CASE = CASES["I"]
BOOM_M, TIP_KG = 33.0, 1.2  # Table 1 assumed: 30 m booms with 0.727 kg tips
BOOM_SIGMA_M = 0.8  # the file's own [tolerances] boom_length_m (Table 1's default 0.5 m)
SAME_DEG = 1e-9  # a prediction and a direct propagation of the same model: the JSON's round trip of the unknowns
TIGHT = FitOptions(method=replace(MultipleShooting(), tol=1e-12), consider=False)
GUESS = np.array([3, -4, 5, 3, -3, 4, 3, -3, 5]) * SCALES[:9]  # the fit starts 3-5 nominal scales off


def _edited(text: str, old: str, new: str, count: int) -> str:
    assert text.count(old) == count, old
    return text.replace(old, new)


@pytest.fixture(scope="module")
def own(tmp_path_factory):
    """(path, Satellite): Table 1 assumed with 33 m booms, 1.2 kg tips and a 0.8 m boom-length tolerance."""
    text = config.dumps(ASSUMED)
    text = _edited(text, "\nlength_m = 30.0", f"\nlength_m = {BOOM_M}", 4)
    text = _edited(text, "\ntip_mass_kg = 0.727", f"\ntip_mass_kg = {TIP_KG}", 4)
    text = _edited(text, "\nboom_length_m = 0.5", f"\nboom_length_m = {BOOM_SIGMA_M}", 1)
    path = tmp_path_factory.mktemp("own") / "own.toml"
    path.write_text(text)
    satellite = config.load_satellite(path)
    assert all(b.length_m == BOOM_M and b.tip_mass_kg == TIP_KG for b in satellite.booms)
    return path, satellite


@pytest.fixture(scope="module")
def fitted(own, tmp_path_factory):
    """`ggfit fit --satellite own.toml --truth-satellite own.toml --json` of case I (seed 1), its JSON and path."""
    path, _ = own
    out = tmp_path_factory.mktemp("fit") / "fit.json"
    status = main(["fit", "--case", "I", "--satellite", str(path), "--truth-satellite", str(path),
                   "--json", str(out)])
    assert status == 0
    return out, json.loads(out.read_text())


def test_a_noise_free_twin_of_ones_own_satellite_recovers_its_unknowns(own):
    """Readings of own.toml's fitting model at zero unknowns, fitted through the twin path on own.toml from 3-5
    nominal scales off: zero to 1e-6 of each nominal scale (measured 5e-12); the same readings fitted on Table 1
    assumed end 1.8e-2 of d_1's scale away (the satellite is the one used)."""
    _, satellite = own
    records, _ = observe_truth([CASE], ("sun",), 1, 100, satellite)
    values = fit_observations([CASE], records, ("sun",), TIGHT, satellite=satellite).records[0].predicted(np.zeros(9))
    run = twin_fit([CASE], ("sun",), TIGHT, values=values, truth=satellite, satellite=satellite, guess=GUESS)
    assert run.result.converged and run.satellite == satellite
    assert FittedSatellite.from_result(run.result).satellite == satellite  # what ggfit.predict(run) propagates
    np.testing.assert_allclose(run.result.params / SCALES[:9], 0.0, atol=1e-6)
    assumed = twin_fit([CASE], ("sun",), TIGHT, values=values, truth=satellite, check=False, guess=GUESS)
    assert assumed.satellite == ASSUMED
    assert np.max(np.abs(assumed.result.params / SCALES[:9])) > 1e-3


def test_the_simulated_truth_of_ones_own_satellite_is_recovered(own):
    """Instrument-free readings of own.toml's simulated truth (CVODES, settled 25 orbits): the unknowns within 5e-5 of
    their nominal scales (measured 8.5e-6, d_3: the fit's DP5 steps are 9e-5 deg from CVODES)."""
    _, satellite = own
    records, _ = observe_truth([CASE], ("sun",), 1, 100, satellite)
    values = exact_readings(readings_from_record(records[0], ("sun",)), CASE, satellite)
    run = twin_fit([CASE], ("sun",), TIGHT, values=values, truth=satellite, satellite=satellite, guess=GUESS)
    assert run.result.converged
    np.testing.assert_allclose(run.result.params / SCALES[:9], 0.0, atol=5e-5)


def test_the_fit_json_records_the_fitting_satellite(own, fitted):
    path, satellite = own
    _, data = fitted
    provenance = data["provenance"]
    assert provenance["satellite"] == str(path) and provenance["truth_satellite"] == str(path)
    assert config.parse_satellite(data["satellite_toml"]) == satellite
    assert len(provenance["satellite_sha256"]) == 64
    assert load_fit(fitted[0]).satellite == satellite


def test_the_consider_analysis_takes_the_fitting_satellites_tolerances(fitted):
    quantities = {q["name"]: q for q in fitted[1]["consider"]["quantities"]}
    lengths = [q for name, q in quantities.items() if name.startswith("length_")]
    assert lengths and all(q["sigma"] == BOOM_SIGMA_M and q["unit"] == "m" for q in lengths), lengths


def test_the_cli_and_the_api_fit_a_record_on_ones_own_satellite_to_the_same_numbers(own, tmp_path):
    from tests.test_one_path import _same

    path, _ = own
    record, out = tmp_path / "obs.csv", tmp_path / "fit.json"
    assert main(["observe", "--case", "I", "--satellite", str(path), "--instruments", "sun,horizon", "--count", "60",
                 "--out", str(record)]) == 0
    assert main(["fit", "--case", "I", "--satellite", str(path), "--observations", str(record),
                 "--json", str(out)]) == 0
    api = ggfit.fit(str(record), case="I", satellite=str(path))
    provenance = api.provenance(1, str(record), "alpha,d,m", "steady", "multiple-shooting", 3.0, None, str(path))
    _same(json.loads(out.read_text()), api.to_json(provenance))


def _attitude(pred: dict) -> tuple[np.ndarray, np.ndarray]:
    a = pred["attitude"]
    return np.array(a["time_s"]), np.column_stack([a["roll_deg"], a["pitch_deg"], a["yaw_deg"]])


def test_predict_of_the_fit_propagates_ones_own_satellite(own, fitted, tmp_path, capsys):
    """`ggfit predict --fit` equals the own satellite propagated with the fitted unknowns (to 1e-9 deg) and differs
    from Table 1 assumed with the same unknowns by more than 1e-3 deg (longer booms: more solar torque)."""
    _, satellite = own
    capsys.readouterr()
    assert main(["predict", "--fit", str(fitted[0]), "--hours", "2", "--no-bands", "--json", "-"]) == 0
    t, attitude = _attitude(json.loads(capsys.readouterr().out))
    params = load_fit(fitted[0]).params
    direct = np.degrees(steady_attitude(CASE, params, t, satellite=satellite)[:, :3])
    assert np.max(np.abs(attitude - direct)) < SAME_DEG
    assumed = np.degrees(steady_attitude(CASE, params, t, satellite=ASSUMED)[:, :3])
    assert np.max(np.abs(attitude - assumed)) > 1e-3
    _, api = _attitude(ggfit.predict(fitted[0], hours=2, bands=False).prediction.to_json())
    assert np.max(np.abs(api - direct)) < SAME_DEG


def _old_json(fitted, path):
    """The fit JSON as ggfit wrote it before it recorded the fitting satellite (schema 2)."""
    data = dict(fitted[1], schema_version=2)
    del data["satellite_toml"]
    data["provenance"] = {k: v for k, v in data["provenance"].items() if k not in ("satellite", "satellite_sha256")}
    path.write_text(json.dumps(data))
    return path


def test_a_fit_json_without_a_satellite_predicts_table_1_assumed(fitted, tmp_path, capsys):
    """A fit JSON of schema 2 (written before the fitting satellite was recorded) keeps meaning Table 1 assumed."""
    old = _old_json(fitted, tmp_path / "old.json")
    assert load_fit(old).satellite == ASSUMED
    capsys.readouterr()
    assert main(["predict", "--fit", str(old), "--hours", "2", "--no-bands", "--json", "-"]) == 0
    t, attitude = _attitude(json.loads(capsys.readouterr().out))
    direct = np.degrees(steady_attitude(CASE, load_fit(old).params, t)[:, :3])
    assert np.max(np.abs(attitude - direct)) < SAME_DEG


def test_horizon_of_the_fit_propagates_ones_own_satellite(own, fitted):
    """horizon rebuilds the fitting model from the fit JSON's satellite: its first day differs from the same fit
    read as Table 1 assumed."""
    own_fit = load_fit(fitted[0])
    as_assumed = replace(own_fit, satellite=ASSUMED)
    a = horizon(own_fit, CASE, days=1.0, points_per_orbit=10, bands=None, truth_satellite=own[1])
    b = horizon(as_assumed, CASE, days=1.0, points_per_orbit=10, bands=None, truth_satellite=own[1])
    assert a.to_json() != b.to_json()


def test_ggfit_horizon_of_the_fit_json_propagates_its_satellite(own, fitted, tmp_path, capsys):
    """`ggfit horizon --fit` of the JSON is horizon() of its own satellite; of the old JSON, Table 1 assumed's."""
    old = _old_json(fitted, tmp_path / "old.json")
    days = []
    for path in (fitted[0], old):
        capsys.readouterr()
        assert main(["horizon", "--fit", str(path), "--days", "1", "--points-per-orbit", "10", "--no-bands",
                     "--truth-satellite", str(own[0]), "--json", "-"]) == 0
        days.append(json.loads(capsys.readouterr().out)["per_day"])
    direct = horizon(load_fit(fitted[0]), CASE, days=1.0, points_per_orbit=10, bands=None, truth_satellite=own[1])
    assert days[0] == direct.to_json()["per_day"] and days[0] != days[1], (days, direct.to_json()["per_day"])


def test_an_edited_satellite_in_the_fit_json_is_refused(fitted, tmp_path, capsys):
    data = dict(fitted[1])
    data["satellite_toml"] = data["satellite_toml"].replace(f"length_m = {BOOM_M}", "length_m = 31.0", 1)
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(data))
    assert main(["predict", "--fit", str(edited), "--hours", "1", "--no-bands"]) != 0
    err = capsys.readouterr().err.strip()
    assert "satellite_sha256" in err and len(err.splitlines()) == 1, err


def test_the_satellite_may_not_be_the_json_output(own, tmp_path, capsys):
    copy = tmp_path / "own.toml"
    copy.write_bytes(own[0].read_bytes())
    status = main(["fit", "--count", "30", "--satellite", str(copy), "--json", str(copy)])
    err = capsys.readouterr().err.strip()
    assert status != 0 and "would overwrite the input" in err and len(err.splitlines()) == 1, err
    assert copy.read_bytes() == own[0].read_bytes()


def test_an_unknown_satellite_is_one_line(capsys):
    assert main(["fit", "--count", "30", "--satellite", "nowhere.toml"]) != 0
    err = capsys.readouterr().err.strip()
    assert "nowhere.toml: cannot read" in err and len(err.splitlines()) == 1, err
    with pytest.raises(ggfit.GGFitError, match="satellite"):
        ggfit.fit("I", satellite=math.pi)


# --- the same satellite at every door: observability, the campaign, the report -------------------------------


def test_observability_of_ones_own_satellite_is_the_same_at_every_door(own, capsys):
    """`ggfit observability --satellite own.toml` and ggfit.observability_report(satellite=) (a file or the
    Satellite) give the same report, which differs from Table 1 assumed's (longer booms: other H)."""
    from tests.test_one_path import _same

    path, satellite = own
    capsys.readouterr()
    assert main(["observability", "--satellite", str(path), "--count", "40", "--json", "-"]) == 0
    cli = json.loads(capsys.readouterr().out)
    _same(cli, ggfit.observability_report(CASE, count=40, satellite=str(path)).to_json())
    given = ggfit.observability_report(CASE, count=40, satellite=satellite).to_json()
    assert given["satellite"] == "given" and cli["satellite"] == str(path)
    _same(cli, {**given, "satellite": str(path)})
    assumed = ggfit.observability_report(CASE, count=40).to_json()
    assert assumed["singular_values"] != cli["singular_values"]


def _estimate(parameters: dict) -> np.ndarray:
    """The nine unknowns of a fit JSON's parameters, in its display units (deg, m, Wb m)."""
    return np.r_[parameters["alpha_deg"], parameters["d_m"], parameters["m_Wbm"]]


def test_a_campaign_on_ones_own_satellite_fits_as_the_cli_and_the_api_do(own, tmp_path):
    """A spec naming own.toml (beside it) with truths actual and assumed: each row is `ggfit fit --satellite own.toml`
    of the same record (truth actual, or --truth-satellite own.toml) and ggfit.fit(satellite=) to 1e-9 of a
    standard error (the same fit; the table's cells are repr of floats in display units), attitude errors to 1e-9
    deg; and the group names the satellite and its content."""
    import csv

    from ggfit import campaign

    path, _ = own
    (tmp_path / "sat.toml").write_bytes(path.read_bytes())
    spec = tmp_path / "c.toml"
    spec.write_text('cases = ["I"]\nseeds = "1"\ncount = 40\ntruth = ["actual", "assumed"]\nsatellite = "sat.toml"\n')
    table = tmp_path / "t.csv"
    assert main(["campaign", "--spec", str(spec), "--scheduler", "serial", "--out", str(table)]) == 0
    with table.open(newline="") as handle:
        rows = {r["truth"]: r for r in csv.DictReader(handle)}
    assert set(rows) == {"actual", "assumed"} and all(r["satellite"] == str(tmp_path / "sat.toml") for r in rows.values())
    assert "satellite=" in rows["actual"]["key"] and "@" in rows["actual"]["key"]
    for truth, row in rows.items():
        out = tmp_path / f"{truth}.json"
        truth_satellite = "actual" if truth == "actual" else str(path)
        assert main(["fit", "--count", "40", "--satellite", str(path), "--truth-satellite", truth_satellite,
                     "--edit-sigma", "off", "--no-consider", "--json", str(out)]) == 0
        cli = json.loads(out.read_text())
        api = ggfit.fit("I", count=40, satellite=str(path), edit_sigma=None, consider=False).result
        columns = [campaign.value_column("est", i) for i in range(9)]
        stderr = np.array([float(row[campaign.value_column("se", i)]) for i in range(9)])
        row_estimate = np.array([float(row[c]) for c in columns])
        assert np.all(np.abs(row_estimate - _estimate(cli["parameters"])) < 1e-9 * stderr), truth
        if truth == "actual":
            factors = np.array([u.factor for u in campaign.UNKNOWNS[:9]])
            assert np.all(np.abs(row_estimate - api.params[:9] * factors) < 1e-9 * stderr)
        for axis in campaign.AXES:
            assert abs(float(row[f"max_{axis}_deg"]) - cli["attitude_error_deg"]["max"][axis]) < 1e-9
    assert all(abs(float(rows["assumed"][f"z_{n}"])) < 5 for n in ("alpha_1", "d_2", "m_3"))  # the own truth's zero


@pytest.fixture(scope="module")
def bad_satellites(tmp_path_factory):
    """A satellite file that is not there, and one whose boom is 0 m long."""
    d = tmp_path_factory.mktemp("bad")
    broken = d / "broken.toml"
    broken.write_text(_edited(config.dumps(ASSUMED), "\nlength_m = 30.0", "\nlength_m = 0.0", 4))
    return [str(d / "nowhere.toml"), str(broken)]


@pytest.mark.parametrize("door", [["fit", "--count", "30"], ["observability", "--count", "30"],
                                  ["campaign", "--seeds", "1", "--count", "30", "--scheduler", "serial"]])
def test_a_bad_satellite_is_one_line_and_exit_2_at_every_door(bad_satellites, door, tmp_path, capsys):
    for bad in bad_satellites:
        capsys.readouterr()
        out = ["--out", str(tmp_path / "t.csv")] if door[0] == "campaign" else []
        assert main([*door, "--satellite", bad, *out]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("ggfit: error:") and "toml" in err[0], err
    assert not (tmp_path / "t.csv").exists()


def test_a_bad_satellite_is_refused_by_the_api_and_the_spec(bad_satellites, tmp_path, capsys):
    from ggfit import campaign

    for bad in bad_satellites:
        for call, keywords in ((ggfit.observability_report, {"case": CASE, "count": 30}),
                               (ggfit.fit, {"count": 30}), (campaign.CampaignSpec, {})):
            with pytest.raises(ggfit.GGFitError, match="satellite") as caught:
                call(satellite=bad, **keywords)
            assert len(str(caught.value).splitlines()) == 1
        spec = tmp_path / "c.toml"
        spec.write_text(f"satellite = {json.dumps(bad)}\n")
        capsys.readouterr()
        assert main(["campaign", "--spec", str(spec), "--out", str(tmp_path / "t.csv")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("ggfit: error:"), err


def test_the_report_names_the_fitting_satellite_and_the_truth(own, tmp_path, capsys):
    """The text report names the fitting satellite as given (a preset, or the file) and, of a twin, the truth; the
    API's provenance names them likewise without being told."""
    path, satellite = own
    twin = ggfit.fit("I", count=30, satellite=str(path))
    assert f"    satellite         = {path}\n    truth satellite   = actual\n" in twin.summary()
    provenance = twin.provenance(1, None, "alpha,d,m", "steady", "multiple-shooting", 3.0)
    assert provenance["satellite"] == str(path) and provenance["truth_satellite"] == "actual"
    assert "    satellite         = given\n" in ggfit.fit("I", count=30, satellite=satellite).summary()
    record = tmp_path / "obs.csv"
    assert main(["observe", "--instruments", "sun", "--out", str(record)]) == 0
    capsys.readouterr()
    assert main(["fit", "--observations", str(record)]) == 0
    report = capsys.readouterr().out
    assert "    satellite         = assumed\n" in report and "truth satellite" not in report
    observability = ggfit.observability_report(CASE, count=30, satellite=str(path))
    assert observability.satellite == str(path) and f"satellite {path}:" in observability.text().splitlines()[0]
    assert ggfit.observability_report(CASE, count=30).to_json()["satellite"] == "assumed"


def test_the_api_predicts_a_twin_against_its_own_truth(own, fitted, capsys):
    """ggfit.predict of a twin whose truth is own.toml compares with own.toml, as `ggfit predict --fit` of its JSON
    does (its provenance's truth_satellite): the same truth named, the same errors to 1e-9 deg."""
    path, _ = own
    twin = twin_fit([CASE], ("sun",), satellite=str(path), truth=str(path), edit_sigma=3.0)
    api = ggfit.predict(twin, hours=2, bands=False).prediction.to_json()
    capsys.readouterr()
    assert main(["predict", "--fit", str(fitted[0]), "--hours", "2", "--no-bands", "--json", "-"]) == 0
    cli = json.loads(capsys.readouterr().out)
    assert api["truth"] == cli["truth"] == str(path)
    for kind in ("rms_deg", "max_deg"):
        for angle, value in cli[kind].items():
            assert abs(api[kind][angle] - value) < SAME_DEG, (kind, angle)


def test_a_twin_of_a_truth_given_as_a_satellite_predicts_without_a_truth(own, tmp_path, capsys):
    """A truth passed as a Satellite object is named "given" in the fit JSON, which cannot rebuild it: `ggfit
    predict --fit` of that JSON then compares with no truth (not with Table 1 actual)."""
    _, satellite = own
    twin = twin_fit([CASE], ("sun",), count=30, truth=satellite, satellite=satellite)
    provenance = twin.provenance(1, None, "alpha,d,m", "steady", "multiple-shooting", None)
    assert provenance["truth_satellite"] == "given" == provenance["satellite"]
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(twin.to_json(provenance)))
    capsys.readouterr()
    assert main(["predict", "--fit", str(path), "--hours", "1", "--no-bands", "--json", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["truth"] is None


def test_the_campaign_may_not_write_over_its_specs_satellite(own, tmp_path, capsys):
    satellite = tmp_path / "sat.toml"
    satellite.write_bytes(own[0].read_bytes())
    spec = tmp_path / "c.toml"
    spec.write_text('seeds = "1"\ncount = 30\nsatellite = "sat.toml"\n')
    capsys.readouterr()
    assert main(["campaign", "--spec", str(spec), "--scheduler", "serial", "--out", str(satellite)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "would overwrite the input" in err[0], err
    assert satellite.read_bytes() == own[0].read_bytes()
