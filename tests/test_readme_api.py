"""The README's "From Python" example runs as written, and its results read like the CLI report."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import ggfit

README = Path(__file__).resolve().parents[1] / "README.md"


def _example() -> str:
    section = README.read_text(encoding="utf-8").split("## From Python", 1)[1].split("\n## ", 1)[0]
    return re.search(r"```python\n(.*?)```", section, re.DOTALL).group(1)


def test_readme_example_runs_and_reads_like_the_report():
    code = _example()
    assert len(code.strip().splitlines()) == 5
    out = io.StringIO()
    namespace: dict = {}
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(README), "exec"), namespace)  # noqa: S102 (the README's own example)
    assert "[[Unknowns]]" in out.getvalue() and "[[Residuals]]" in out.getvalue()
    result, prediction = namespace["result"], namespace["prediction"]
    assert result.result.converged and result.record.metadata["epoch_utc"].startswith("1970-03-21")
    assert "<pre>" in result._repr_html_() and "prediction for case I" in prediction.summary()
    assert ggfit.__version__ and callable(ggfit.fit)
