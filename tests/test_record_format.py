"""docs/record-format.md: its example record, read from the page itself, is accepted by `ggfit fit --observations`."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np

from ggfit.cli import main
from ggfit.io.record import FILE_COLUMNS, read_record

DOC = Path(__file__).resolve().parent.parent / "docs" / "record-format.md"


def _block(marker: str) -> str:
    match = re.search(rf"<!-- {marker} -->\s*```\w*\n(.*?)```", DOC.read_text(encoding="utf-8"), re.DOTALL)
    assert match, f"no {marker} block in {DOC}"
    return match.group(1)


def test_the_documented_example_is_read_and_fitted(tmp_path, capsys):
    path = tmp_path / "example.csv"
    path.write_text(_block("record-example"), encoding="utf-8")
    record = read_record(path)
    assert set(record.instrument) == {"sun", "horizon", "damper"} and record.metadata["epoch_utc"]
    argv = shlex.split(_block("record-example-command").strip())
    assert argv[:2] == ["ggfit", "fit"]
    argv = [str(path) if a == "example.csv" else a for a in argv[1:]]
    assert main(argv) == 0
    report = capsys.readouterr().out
    assert "status            = converged" in report and "[[Residuals]]" in report


def test_the_page_names_every_column_and_required_key():
    text = DOC.read_text(encoding="utf-8")
    for name in (*FILE_COLUMNS["2"], "format_version", "instruments", "case", "epoch_utc"):
        assert f"`{name}`" in text, name


def test_observe_writes_the_magnetometer_in_field_nt_and_fit_reads_it(tmp_path):
    """`ggfit observe --instruments sun,magnetometer` writes format 2 with the nT under field_nt and variance_nt2
    (the angle cells of those rows empty); `ggfit fit --observations` of it equals ggfit.fit of the record."""
    import json

    import ggfit
    from tests.test_one_path import _same

    path, out = tmp_path / "mag.csv", tmp_path / "fit.json"
    assert main(["observe", "--instruments", "sun,magnetometer", "--count", "30", "--out", str(path)]) == 0
    lines = path.read_text(encoding="utf-8").splitlines()
    assert "# format_version: 2" in lines and ",".join(FILE_COLUMNS["2"]) in lines
    rows = [line.split(",") for line in lines if ",magnetometer," in line]
    assert len(rows) == 90 and all(r[5] == r[7] == "" and float(r[10]) > 1e4 for r in rows)  # 100 nT noise: 1e4 nT^2
    record = read_record(path)
    assert np.allclose(record.field_nt[record.instrument == "magnetometer"], [float(r[9]) for r in rows], rtol=0,
                       atol=0)
    assert main(["fit", "--case", "I", "--observations", str(path), "--json", str(out)]) == 0
    api = ggfit.fit(str(path), case="I")
    _same(json.loads(out.read_text()), api.to_json(api.provenance(1, str(path), "alpha,d,m", "steady",
                                                                  "multiple-shooting", 3.0)))
