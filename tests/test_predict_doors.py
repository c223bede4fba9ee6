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


@pytest.fixture(scope="module")
def no_consider(tmp_path_factory):
    """A converged fit of case I (40 sun readings) made without a consider analysis, as a JSON and a TwinFit."""
    out = tmp_path_factory.mktemp("plain") / "f.json"
    assert main(["fit", "--case", "I", "--count", "40", "--no-consider", "--json", str(out)]) == 0
    return out, ggfit.fit("I", count=40, consider=False)


def test_default_bands_of_a_fit_without_consider_are_its_noise_bands_at_both_doors(no_consider, capsys):
    """The default is the widest bands the fit has: a fit made without a consider analysis is predicted with its noise
    bands, and the report says so; consider bands asked for are refused alike."""
    path, twin = no_consider
    capsys.readouterr()
    assert main(["predict", "--fit", str(path), "--hours", "1"]) == 0
    assert "bands: noise" in capsys.readouterr().out
    for fitted in (twin, path):
        assert ggfit.predict(fitted, hours=1).prediction.bands == "noise"
        with pytest.raises(GGFitError, match=r"consider bands need a fit with a consider analysis"):
            ggfit.predict(fitted, hours=1, bands="consider")
    assert main(["predict", "--fit", str(path), "--hours", "1", "--bands", "consider"]) == 2
    assert "consider bands need a fit with a consider analysis" in capsys.readouterr().err


def test_continue_mode_stays_in_the_fits_geometry_at_both_doors(no_consider, capsys):
    path, twin = no_consider
    capsys.readouterr()
    assert main(["predict", "--fit", str(path), "--mode", "continue", "--case", "II", "--hours", "1",
                 "--no-bands"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "continue mode carries the fit's final state on in its own geometry, case I" in err[0]
    for fitted in (twin, path):
        with pytest.raises(GGFitError, match="its own geometry, case I, not case II"):
            ggfit.predict(fitted, case="II", mode="continue", hours=1, bands=False)
    own = ggfit.predict(twin, case="I", mode="continue", hours=1, bands=False).prediction  # its own case: continued
    assert own.mode == "continue" and own.t_s[0] >= twin.result.only.t_s[-1]
    assert main(["predict", "--fit", str(path), "--mode", "continue", "--hours", "1", "--no-bands"]) == 0


def test_public_names_take_a_case_name_and_refuse_in_one_line(tmp_path):
    """ggfit.twin_fit and ggfit.observability_report take a case as ggfit.fit does (a preset's name); a bad case,
    instrument or missing fit JSON is one GGFitError line, not an AttributeError or FileNotFoundError."""
    by_name = ggfit.twin_fit("I", count=40, options=ggfit.FitOptions(consider=False)).result
    by_case = ggfit.twin_fit(ggfit.CASES["I"], count=40, options=ggfit.FitOptions(consider=False)).result
    assert by_name.params.tolist() == by_case.params.tolist()
    report = ggfit.observability_report("I", "sun", "alpha,d,m", count=20)
    assert report.rank == ggfit.observability_report(ggfit.CASES["I"], ("sun",), count=20).rank
    for call, message in ((lambda: ggfit.twin_fit("V"), "unknown case 'V'"),
                          (lambda: ggfit.twin_fit(3), "expected a Case, a preset's name"),
                          (lambda: ggfit.observability_report("I", "sunn"), "instruments: expected distinct names"),
                          (lambda: ggfit.load_fit(tmp_path / "nosuch.json"), "no such file"),
                          (lambda: ggfit.load_fit(tmp_path), "not a file")):
        with pytest.raises(GGFitError, match=message) as raised:
            call()
        assert "\n" not in str(raised.value)


def test_a_fit_that_reached_a_flagged_minimum_is_predicted_with_its_status_noted(no_consider, tmp_path, capsys):
    """A status other than plain "converged" that still reached a minimum (here undetermined) is predicted, the
    report and its JSON naming it, at both doors alike."""
    import json

    path, _ = no_consider
    data = json.loads(path.read_text(encoding="utf-8"))
    data["status"] = "converged but undetermined: alpha_3 beyond the satellite's values"
    flagged = tmp_path / "flagged.json"
    flagged.write_text(json.dumps(data), encoding="utf-8")
    capsys.readouterr()
    assert main(["predict", "--fit", str(flagged), "--hours", "1", "--bands", "noise"]) == 0
    note = "note: the fit predicted from is converged but undetermined: alpha_3 beyond the satellite's values"
    assert note in capsys.readouterr().out
    api = ggfit.predict(flagged, hours=1, bands="noise")
    assert note in api.summary() and api.prediction.to_json()["fit_status"] == data["status"]
    plain = ggfit.predict(path, hours=1, bands="noise")
    assert "note:" not in plain.summary() and plain.prediction.to_json()["fit_status"] == "converged"


def test_a_prediction_names_its_satellite_and_is_dated_as_its_csv_at_both_doors(no_consider, tmp_path, capsys):
    """prediction.json carries the fit's epoch (epoch_utc) and, dated, the CSV's time_utc column; the report and
    the JSON name the fitted satellite as the fit report does (a preset, or the file), at both doors alike."""
    import csv
    import json

    record = tmp_path / "obs.csv"
    assert main(["observe", "--case", "I", "--count", "40", "--epoch", "2026-03-20T12:00:00", "--out",
                 str(record)]) == 0
    fit = tmp_path / "fit.json"
    assert main(["fit", "--observations", str(record), "--case", "I", "--satellite", "actual", "--no-consider",
                 "--json", str(fit)]) == 0
    capsys.readouterr()
    out = {k: tmp_path / f"p.{k}" for k in ("json", "csv")}
    assert main(["predict", "--fit", str(fit), "--hours", "1", "--no-bands", "--json", str(out["json"]),
                 "--csv", str(out["csv"])]) == 0
    assert "satellite actual" in capsys.readouterr().out.splitlines()[0]
    dated = json.loads(out["json"].read_text(encoding="utf-8"))
    rows = list(csv.DictReader(out["csv"].read_text(encoding="utf-8").splitlines()))
    epoch = json.loads(fit.read_text(encoding="utf-8"))["provenance"]["epoch_utc"][0]
    assert dated["epoch_utc"] == epoch == "2026-03-20T12:00:00.000000Z" and dated["satellite"] == "actual"
    assert list(dated["attitude"]) == list(rows[0])  # the CSV's columns, time_utc after time_s
    assert dated["attitude"]["time_utc"] == [r["time_utc"] for r in rows]
    assert dated["attitude"]["time_utc"][0].startswith("2026-03-20T12:00:00")
    api = ggfit.predict(ggfit.fit(str(record), case="I", satellite="actual", consider=False), hours=1, bands=False)
    assert api.prediction.to_json()["epoch_utc"] == dated["epoch_utc"] and "satellite actual" in api.summary()
    assert api.prediction.to_json()["attitude"]["time_utc"] == dated["attitude"]["time_utc"]
    path, twin = no_consider  # undated: epoch_utc null, no time_utc; the satellite the fit's default
    for plain in (ggfit.predict(path, hours=1, bands=False), ggfit.predict(twin, hours=1, bands=False)):
        undated = plain.prediction.to_json()
        assert undated["epoch_utc"] is None and "time_utc" not in undated["attitude"]
        assert undated["satellite"] == "assumed" and "satellite assumed" in plain.summary()
