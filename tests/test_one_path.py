"""One path from a record to a prediction: the command line and the API give the same numbers."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest

import ggfit
from ggfit.cli import main
from ggfit.io.dates import case_at_epoch
from ggfit.io.ephemeris import parse_epoch_utc
from ggfit.model.cases import CASES
from ggfit.support.errors import GGFitError

EPOCH = "1970-06-21T00:00:00"  # a sunline 90 days from case I's fixed one, so a dropped epoch shows
TIMING = {"wall_s", "ggfit_version"}  # differ from run to run; every other number must agree
REFUSED_WITHIN_S = 10.0  # a refused record ends before the fit starts (it spent 100 s in editing refits)


def _numbers(data, path=""):
    """Every number (and string) of a JSON document by its path, timing and versions left out."""
    if isinstance(data, dict):
        return {k: v for key, value in data.items() if key not in TIMING
                for k, v in _numbers(value, f"{path}/{key}").items()}
    if isinstance(data, list):
        return {k: v for i, value in enumerate(data) for k, v in _numbers(value, f"{path}[{i}]").items()}
    return {path: data}


def _same(a: dict, b: dict) -> None:
    left, right = _numbers(a), _numbers(b)
    assert left.keys() == right.keys()
    differ = [k for k in left if left[k] != right[k]
              and not (isinstance(left[k], float) and math.isnan(left[k]) and math.isnan(right[k]))]
    assert differ == [], differ[:5]


@pytest.fixture(scope="module")
def cli_and_api(tmp_path_factory):
    """A dated sun + horizon record of case I fitted by `ggfit fit` and by `ggfit.fit`, and predicted by both."""
    d = tmp_path_factory.mktemp("one_path")
    record = d / "obs.csv"
    assert main(["observe", "--case", "I", "--instruments", "sun,horizon", "--count", "60", "--epoch", EPOCH,
                 "--out", str(record)]) == 0
    fit_json, pred_json = d / "fit.json", d / "pred.json"
    assert main(["fit", "--case", "I", "--observations", str(record), "--json", str(fit_json)]) == 0
    assert main(["predict", "--fit", str(fit_json), "--hours", "2", "--no-bands", "--json", str(pred_json)]) == 0
    api = ggfit.fit(str(record), case="I")
    return d, record, json.loads(fit_json.read_text()), json.loads(pred_json.read_text()), api


def test_the_cli_and_the_api_fit_one_record_to_the_same_numbers(cli_and_api):
    _, record, cli_fit, _, api = cli_and_api
    assert cli_fit["provenance"]["instruments"] == ["sun", "horizon"]  # the record's header, not a default of sun
    provenance = api.provenance(1, str(record), "alpha,d,m", "steady", "multiple-shooting", 3.0)
    _same(cli_fit, api.to_json(provenance))


def test_the_cli_and_the_api_predict_to_the_same_numbers(cli_and_api):
    d, _, _, cli_pred, api = cli_and_api
    _same(cli_pred, ggfit.predict(d / "fit.json", hours=2, bands=False).prediction.to_json())
    from_fit = ggfit.predict(api, hours=2, bands=False).prediction.to_json()
    assert from_fit["case"] == cli_pred["case"] and from_fit["gamma_deg"] == cli_pred["gamma_deg"]
    for angle in ("roll", "pitch", "yaw"):  # the JSON's parameters in deg: the last bits of a round trip only
        assert np.allclose(from_fit["attitude"][f"{angle}_deg"], cli_pred["attitude"][f"{angle}_deg"],
                           rtol=0, atol=1e-9)


def test_predict_without_a_case_predicts_the_fits_own_case_at_its_epoch(cli_and_api):
    d, _, _, cli_pred, api = cli_and_api
    own = case_at_epoch(CASES["I"], parse_epoch_utc(EPOCH))
    assert cli_pred["case"] == "I"
    assert cli_pred["gamma_deg"] == pytest.approx(own.sun_orbit_angle_deg(), abs=1e-12)
    assert abs(cli_pred["gamma_deg"] - CASES["I"].sun_orbit_angle_deg()) > 1.0  # the epoch moved the sunline
    named = d / "named.json"
    assert main(["predict", "--fit", str(d / "fit.json"), "--case", "I", "--hours", "2", "--no-bands",
                 "--json", str(named)]) == 0
    _same(cli_pred, json.loads(named.read_text()))  # --case I at the fit's epoch: the same prediction
    for case in (None, "I"):  # the API keeps the record's epoch whether or not the case is given
        assert ggfit.predict(api, case=case, hours=2, bands=False).prediction.gamma_deg == cli_pred["gamma_deg"]


def test_predict_without_a_case_predicts_the_users_own_case_not_a_preset_of_its_name(cli_and_api, tmp_path):
    """The fit JSON carries each record's case as TOML, so a case file named "I" (as the template names it) with
    another orbit, or named "mine", is predicted in itself: not swapped for the preset I, not refused."""
    from dataclasses import replace

    from ggfit.experiment.pipeline import prediction_case
    from ggfit.io.config import dumps

    d, _, cli_fit, _, _ = cli_and_api
    epoch = parse_epoch_utc(EPOCH)
    assert prediction_case(d / "fit.json") == (case_at_epoch(CASES["I"], epoch), epoch)
    for name in ("I", "mine"):
        own = replace(CASES["I"], name=name, orbit=replace(CASES["I"].orbit, altitude_m=1.3e6, node_deg=30.0))
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps({**cli_fit, "provenance": {**cli_fit["provenance"], "cases": [name]},
                                    "case_toml": [dumps(case_at_epoch(own, epoch))]}))
        case, _ = prediction_case(path)
        assert (case.name, case.orbit.altitude_m, case.orbit.node_deg) == (name, 1.3e6, 30.0)


def test_instruments_narrow_the_records_own_with_a_note(cli_and_api, capsys):
    d, record, _, _, _ = cli_and_api
    capsys.readouterr()
    assert main(["fit", "--case", "I", "--observations", str(record), "--instruments", "sun",
                 "--json", str(d / "sun.json")]) == 0
    assert "note: fitting the sun readings of" in capsys.readouterr().err
    assert json.loads((d / "sun.json").read_text())["provenance"]["instruments"] == ["sun"]
    assert main(["fit", "--case", "I", "--observations", str(record), "--instruments", "damper"]) == 2
    assert "no damper readings" in capsys.readouterr().err


def test_the_api_makes_the_record_checks(tmp_path):
    record = tmp_path / "obs_II.csv"
    assert main(["observe", "--case", "II", "--instruments", "sun", "--count", "40", "--out", str(record)]) == 0
    start = time.perf_counter()
    with pytest.raises(GGFitError, match="record is of case II"):
        ggfit.fit(ggfit.read_record(record), case="I")
    with pytest.raises(GGFitError, match="record is of case II"):
        ggfit.fit(str(record), case="I")
    assert time.perf_counter() - start < REFUSED_WITHIN_S


def test_a_joint_fit_is_predicted_in_a_case_given(tmp_path):
    from ggfit.experiment.pipeline import prediction_case

    joint = tmp_path / "joint.json"
    joint.write_text(json.dumps({"provenance": {"cases": ["II", "I"], "epoch_utc": [None, None]}}))
    with pytest.raises(GGFitError, match="joint fit of cases II, I: give the case"):
        prediction_case(joint)
    case, epoch = prediction_case(joint, "III")
    assert case == CASES["III"] and epoch is None
