"""Progress lines: quiet for short work, then on stderr with the step and the elapsed time."""

from __future__ import annotations

import io

from ggfit.support import progress


def test_short_work_is_quiet_and_long_work_reports(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    out = io.StringIO()
    p = progress.Progress("predict", 3, out)
    for t, done in ((1.0, 1), (2.0, 2), (10.0, 3), (10.5, 3), (12.0, 3)):
        now[0] = t
        p.step(done, "m_3" if t == 10.0 else "")  # quiet before 3 s, then at most once a second
    now[0] = 13.0
    p.finish()
    assert out.getvalue().splitlines() == [
        "ggfit: predict: 3/3 m_3 (10 s)", "ggfit: predict: 3/3 (12 s)", "ggfit: predict: done (13 s)",
    ]


def test_quiet_work_leaves_no_last_line():
    out = io.StringIO()
    p = progress.Progress("fit", 2, out)
    p.step(1)
    p.finish()
    assert out.getvalue() == ""
