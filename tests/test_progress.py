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


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_on_a_terminal_one_line_is_rewritten_and_an_interruption_ends_it(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    out = _Terminal()
    try:
        with progress.Progress("campaign", 3, out, quiet_s=0.0) as p:
            for done in (1, 2):
                now[0] += 1.0
                p.step(done, "fits")
            raise KeyboardInterrupt
    except KeyboardInterrupt:
        out.write("ggfit: interrupted\n")  # what the command line prints next
    text = out.getvalue()
    assert text == "\rggfit: campaign: 1/3 fits (1 s)\rggfit: campaign: 2/3 fits (2 s)\nggfit: interrupted\n"
    assert text.splitlines()[-1] == "ggfit: interrupted"  # on a line of its own


def test_a_campaign_off_a_terminal_writes_plain_lines_and_ends_with_done(monkeypatch, capsys):
    from ggfit import campaign

    now = [0.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    monkeypatch.setattr(campaign.time, "perf_counter", lambda: now[0])
    bar = campaign._Bar(2)
    with bar.progress:
        for converged in (1, 0):
            now[0] += 2.0
            bar.update({"converged": converged})
    assert capsys.readouterr().err.splitlines() == [
        "ggfit: campaign: 1/2 fits, 0 failed, 0.50 fits/s, 2 s left (2 s)",
        "ggfit: campaign: 2/2 fits, 1 failed, 0.50 fits/s, 0 s left (4 s)",
        "ggfit: campaign: done (4 s)",
    ]


def test_stage_lines_only_when_asked(monkeypatch, capsys):
    monkeypatch.delenv(progress.ENV_PROGRESS, raising=False)
    progress.stage("solving")
    monkeypatch.setenv(progress.ENV_PROGRESS, "1")
    progress.stage("solving")
    assert capsys.readouterr().err == "ggfit: solving\n"
