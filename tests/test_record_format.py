"""docs/record-format.md: its example record, read from the page itself, is accepted by `ggfit fit --observations`."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

from ggfit.cli import main
from ggfit.io.record import COLUMNS, read_record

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
    for name in (*COLUMNS, "format_version", "instruments", "case", "epoch_utc"):
        assert f"`{name}`" in text, name
