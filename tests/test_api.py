"""docs/api.md's example runs as written and its named attributes exist; misuse of ggfit.fit and ggfit.predict
gives one line (a GGFitError) and paths are taken alike as text or Path."""

from __future__ import annotations

import contextlib
import io
import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import ggfit
from ggfit.cli import main
from ggfit.io.config import dumps
from ggfit.io.record_checks import RecordLimits
from ggfit.support.errors import GGFitError

DOC = Path(__file__).resolve().parents[1] / "docs" / "api.md"


@pytest.fixture(scope="module")
def example() -> dict:
    """The namespace after docs/api.md's python block ran (its print captured)."""
    code = re.search(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.DOTALL).group(1)
    namespace: dict = {}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(DOC), "exec"), namespace)  # noqa: S102 (the document's own example)
    namespace["printed"] = out.getvalue()
    return namespace


def test_the_example_prints_the_report_and_its_named_attributes_exist(example):
    assert "[[Unknowns]]" in example["printed"] and "[[Residuals]]" in example["printed"]
    assert example["result"].result.converged
    named = re.findall(r"`((?:result|prediction|record)\.[\w.]+)`( is None)?", DOC.read_text(encoding="utf-8"))
    assert named, "the document names no attribute of its example's results"
    for expression, is_none in named:  # each as the text says: it exists, and is None where it says so
        value = eval(expression, example)  # the document's own names
        assert (value is None) == bool(is_none), expression


def _one_line(call, match: str):
    with pytest.raises(GGFitError, match=match) as caught:
        call()
    assert "\n" not in str(caught.value) and len(str(caught.value)) < 200, str(caught.value)


def test_misuse_gives_one_line(example, tmp_path):
    record, result = example["record"], example["result"]
    _one_line(lambda: ggfit.fit("I", method=None), "method: expected one of multiple-shooting")
    _one_line(lambda: ggfit.fit(tmp_path / "none.csv"), "none.csv'?: no such file")
    _one_line(lambda: ggfit.fit(str(tmp_path / "none.csv")), "no such file")
    _one_line(lambda: ggfit.predict(record), "expected a TwinFit .* got ObservationRecord")
    _one_line(lambda: ggfit.predict(result.result), "got FitResult")
    _one_line(lambda: ggfit.predict(tmp_path / "none.json"), "fit JSON .*: no such file")
    _one_line(lambda: ggfit.predict("I"), "no such file")
    _one_line(lambda: ggfit.predict(tmp_path), "not a file")
    _one_line(lambda: ggfit.fit(tmp_path / "fit.json"), "is a fit JSON, which ggfit.predict takes")
    _one_line(lambda: result.summary(min_correlation="x"), "min_correlation: expected a number")
    _one_line(lambda: ggfit.fit_report(result), "expected a FitResult .* got TwinFit")
    _one_line(lambda: ggfit.fit_report(result.result, truth="x"), "truth: expected 9 numbers")
    own = replace(record, metadata={**record.metadata, "case": "mine"})  # a case of one's own TOML file
    _one_line(lambda: ggfit.fit(own), "header names case 'mine', not a preset: give case=")


def test_a_path_is_taken_as_its_text_is(example, tmp_path):
    """A case TOML as a Path is a case (not a record), a record ending .CSV a record, both refused before a fit."""
    text = dumps(ggfit.CASES["I"]).replace("altitude_m = 1400000.0", "altitude_m = -5.0")
    (tmp_path / "bad.toml").write_text(text, encoding="utf-8")
    for given in (tmp_path / "bad.toml", str(tmp_path / "bad.toml")):
        _one_line(lambda given=given: ggfit.fit(given), "altitude_m")
    upper = tmp_path / "obs.CSV"
    ggfit.write_record(example["record"], upper)
    for given in (upper, str(upper)):
        _one_line(lambda given=given: ggfit.fit(given, case="II"), "record is of case I")


def test_the_api_takes_the_commands_prior_and_observe_variance(tmp_path, capsys):
    """ggfit.fit(prior=) is `ggfit fit --prior` and ggfit.observe(variance=) is `ggfit observe --variance`."""
    fit_json = tmp_path / "fit.json"
    assert main(["fit", "--case", "I", "--count", "40", "--prior", "d_1=0:0.5", "--no-consider",
                 "--json", str(fit_json)]) in (0, 1)
    cli = json.loads(fit_json.read_text(encoding="utf-8"))["parameters"]["d_m"][0]
    api = ggfit.fit("I", count=40, prior="d_1=0:0.5", consider=False).result.params[3]
    assert api == pytest.approx(cli, rel=1e-12, abs=1e-15)  # the JSON's metres: the same fit
    assert abs(ggfit.fit("I", count=40, consider=False).result.params[3] - api) > 0.1  # a prior of 0.5 m moves d_1
    _one_line(lambda: ggfit.fit("I", prior=0.5), "prior: expected a text")
    unfitted = "dI11: not among the unknowns fitted (alpha_1, "  # refused alike at both doors, before any fit
    _one_line(lambda: ggfit.fit("I", count=20, prior="dI11=0:100"), f"prior: {re.escape(unfitted)}")
    assert main(["fit", "--case", "I", "--count", "20", "--prior", "dI11=0:100"]) == 2
    assert f"--prior: {unfitted}" in capsys.readouterr().err
    record = tmp_path / "exact.csv"
    assert main(["observe", "--case", "II", "--instruments", "sun", "--count", "20", "--variance", "exact",
                 "--out", str(record)]) == 0
    observed = ggfit.observe("II", instruments="sun", count=20, variance="exact")
    assert np.array_equal(ggfit.read_record(record).variance_1_deg2, observed.variance_1_deg2)
    assert not np.allclose(ggfit.observe("II", instruments="sun", count=20).variance_1_deg2, observed.variance_1_deg2)


def test_a_case_given_by_keyword_is_the_case_simulated():
    """ggfit.fit(case="II") simulates case II (it fitted case I, the first argument's default), and a case given
    twice is refused; both refused here before a fit by a record limit."""
    small = RecordLimits(max_readings=5)
    _one_line(lambda: ggfit.fit(case="II", count=20, limits=small), "the simulated record of case II:")
    _one_line(lambda: ggfit.fit(count=20, limits=small), "the simulated record of case I:")
    _one_line(lambda: ggfit.fit("I", case="II"), "case= is a record's geometry")
