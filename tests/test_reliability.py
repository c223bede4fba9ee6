"""Nothing an input names is overwritten, a signal is never swallowed, every door checks alike.

Each case asserts the exit status, one line on stderr with no traceback, and which files exist
afterwards. The signal tests run a real `ggfit` process (python -m ggfit) and send it signals.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import ggfit
from ggfit import campaign
from ggfit.cli import build_parser, main
from ggfit.cli._arguments import INPUT_OPTIONS
from ggfit.io.record_checks import RecordLimits
from ggfit.support.errors import GGFitError

EXIT_USAGE, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_BROKEN_PIPE = 2, 1, 130, 141
SOURCE = str(Path(ggfit.__file__).resolve().parents[1])  # this checkout, whatever the cwd


def _one_line_error(capsys, status, want_status, want_text) -> str:
    err = capsys.readouterr().err.strip()
    assert status == want_status, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert want_text in err, err
    return err


def _hashes(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir() if p.is_file()}


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> dict:
    """One file of each kind an option reads: a record, a fit JSON, a case, a satellite, a campaign spec."""
    d = tmp_path_factory.mktemp("inputs")
    files = {"record": d / "obs.csv", "fit": d / "fit.json", "case": d / "case.toml", "satellite": d / "sat.toml",
             "spec": d / "spec.toml"}
    assert main(["observe", "--case", "I", "--instruments", "sun", "--count", "30", "--out", str(files["record"])]) == 0
    assert main(["fit", "--case", "I", "--observations", str(files["record"]), "--json", str(files["fit"])]) == 0
    for kind in ("case", "satellite"):
        text = subprocess.run([sys.executable, "-m", "ggfit", "template", kind], capture_output=True, text=True,
                              check=True, env={**os.environ, "PYTHONPATH": SOURCE}).stdout
        files[kind].write_text(text, encoding="utf-8")
    files["spec"].write_text('seeds = "1-2"\ncount = 20\n', encoding="utf-8")
    return files


# --- 1. an output that is an input ---------------------------------------------------------------

FILE_METAVARS = ("FILE", ".json", ".JSON")


def test_every_option_that_can_name_a_file_is_an_input_outputs_are_checked_against():
    """Each option whose value may be a file the command reads is in INPUT_OPTIONS (so no output may replace it)."""
    parser = build_parser()
    commands = next(a for a in parser._actions if a.dest == "command").choices
    readers = set()
    for sub in commands.values():
        for action in sub._actions:
            metavar = str(action.metavar or "")
            if any(m in metavar for m in FILE_METAVARS) and action.dest != "out":
                readers.add(action.dest)
    assert readers, "no file options found: the metavar convention changed"
    assert readers <= set(INPUT_OPTIONS), readers - set(INPUT_OPTIONS)


# (command argv, input option, kind of file it reads, output option)
OVERWRITES = [
    *[(["fit", "--count", "30"], opt, kind, out) for opt, kind in
      (("--case", "case"), ("--truth-satellite", "satellite"), ("--satellite", "satellite"), ("--guess", "fit"),
       ("--observations", "record"))
      for out in ("--json", "--residuals", "--plot", "--aem")],
    *[(["predict", "--hours", "1", "--no-bands"], opt, kind, out) for opt, kind in
      (("--fit", "fit"), ("--case", "case"), ("--truth-satellite", "satellite"))
      for out in ("--json", "--csv", "--plot", "--aem")],
    *[(["horizon", "--days", "1", "--no-bands"], "--fit", "fit", out) for out in ("--json", "--csv", "--plot")],
    (["observe", "--count", "5"], "--case", "case", "--out"),
    (["observe", "--count", "5"], "--satellite", "satellite", "--out"),
    (["observability", "--count", "20"], "--case", "case", "--json"),
    (["campaign", "--scheduler", "serial"], "--spec", "spec", "--out"),
]


@pytest.mark.parametrize(("argv", "option", "kind", "output"), OVERWRITES,
                         ids=[f"{a[0]} {o} {out}" for a, o, _, out in OVERWRITES])
def test_no_output_may_replace_any_input(argv, option, kind, output, inputs, tmp_path, capsys):
    copy = tmp_path / inputs[kind].name
    copy.write_bytes(inputs[kind].read_bytes())
    needed = {"predict": ["--fit", str(inputs["fit"])]} if argv[0] == "predict" and option != "--fit" else {}
    before = _hashes(tmp_path)
    status = main([*argv, *needed.get(argv[0], []), option, str(copy), output, str(copy)])
    _one_line_error(capsys, status, EXIT_USAGE, "would overwrite the input")
    assert _hashes(tmp_path) == before


def test_simulate_into_a_folder_holding_its_input_is_refused(inputs, tmp_path, capsys):
    copy = tmp_path / "trajectory.csv"  # the satellite file under the name simulate writes
    copy.write_bytes(inputs["satellite"].read_bytes())
    before = _hashes(tmp_path)
    status = main(["simulate", "--case", "I", "--orbits", "1", "--satellite", str(copy), "--out", str(tmp_path)])
    _one_line_error(capsys, status, EXIT_USAGE, "would overwrite the input")
    assert _hashes(tmp_path) == before


@pytest.mark.parametrize("argv", [
    ["fit", "--count", "30", "--json", "SAME", "--residuals", "SAME"],
    ["fit", "--count", "30", "--json", "./SAME", "--plot", "SAME"],
    ["predict", "--fit", "FIT", "--hours", "1", "--no-bands", "--json", "SAME", "--csv", "SAME"],
])
def test_two_outputs_onto_one_path_are_refused(argv, inputs, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = [str(inputs["fit"]) if a == "FIT" else a.replace("SAME", "same.out") for a in argv]
    status = main(argv)
    _one_line_error(capsys, status, EXIT_USAGE, "the same file as")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv", [["fit", "--count", "30", "--residuals", "-"],
                                  ["predict", "--fit", "FIT", "--hours", "1", "--csv", "-"]])
def test_stdout_is_for_json_only(argv, inputs, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status = main([str(inputs["fit"]) if a == "FIT" else a for a in argv])  # before: a file named '-'
    _one_line_error(capsys, status, EXIT_USAGE, "only --json writes to stdout")
    assert list(tmp_path.iterdir()) == []


# --- 2. signals ------------------------------------------------------------------------------------

def _env(**extra) -> dict:
    return {**os.environ, "PYTHONUNBUFFERED": "1", "PYTHONPATH": SOURCE, **extra}


AS_FROM_A_TERMINAL = """
import runpy, signal, sys
for name in ("SIGINT", "SIGTERM", "SIGHUP"):
    signal.signal(getattr(signal, name), signal.SIG_{disposition})
sys.argv[0] = "ggfit"
runpy.run_module("ggfit", run_name="__main__")
"""


def _ggfit(argv, disposition: str = "DFL") -> list:
    """`python -m ggfit argv` with the stop signals at their defaults, as a terminal starts a command (pytest may
    run as a background job, which starts with SIGINT ignored, and ggfit keeps an ignored signal ignored), or
    with disposition "IGN" all ignored, as `nohup` and a script's background job start it."""
    return [sys.executable, "-c", AS_FROM_A_TERMINAL.format(disposition=disposition), *argv]


def _start(argv, cwd: Path, **extra):
    return subprocess.Popen(_ggfit(argv), cwd=cwd, env=_env(GGFIT_PROGRESS="1", **extra),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(proc, stage: str) -> list:
    seen = []
    while True:
        line = proc.stderr.readline()
        if not line:
            raise AssertionError(f"ggfit ended before 'ggfit: {stage}': {''.join(seen)}")
        seen.append(line)
        if line.strip() == f"ggfit: {stage}":
            return seen


FIT = ["fit", "--case", "I", "--count", "40", "--json", "out.json", "--residuals", "res.csv"]


@pytest.mark.slow
def test_a_signal_after_solving_wins_in_every_shot(tmp_path):
    """A sweep of delays after 'ggfit: solving', over the whole rest of the run (the consider model's build, the
    report, the writes, the exit): a shot that lands before the work is done exits 128 + signal; no output is
    created or replaced after the signal in any shot. (Measured on main before: 9 of 20 shots exit 0 with
    out.json replaced.)"""
    start = _start(FIT, tmp_path)
    _wait_for(start, "solving")
    t0 = time.monotonic()
    start.communicate(timeout=300)
    rest_s = time.monotonic() - t0
    assert start.returncode == 0
    delays = np.linspace(0.0, 1.1 * rest_s, 14)
    interrupted, finished, first_interrupted = 0, 0, False
    for k, delay in enumerate(delays):
        signum = (signal.SIGINT, signal.SIGTERM)[k % 2]
        (tmp_path / "out.json").write_text("{}", encoding="utf-8")  # an earlier result that must survive
        (tmp_path / "res.csv").unlink(missing_ok=True)
        proc = _start(FIT, tmp_path)
        _wait_for(proc, "solving")
        time.sleep(delay)
        sent_ns = time.time_ns()
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
        out, res = tmp_path / "out.json", tmp_path / "res.csv"
        replaced = [p.name for p in (out, res) if p.exists() and p.read_bytes() != b"{}"]
        late = [name for name in replaced if (tmp_path / name).stat().st_mtime_ns >= sent_ns]
        assert not late, (delay, signum, late, err)
        assert {p.name for p in tmp_path.iterdir()} <= {"out.json", "res.csv"}  # no temporary file left
        assert "Traceback" not in err, err
        if proc.returncode == 128 + signum:
            interrupted += 1
            first_interrupted = first_interrupted or k == 0
            assert err.strip().splitlines()[-1] == "ggfit: interrupted", err
        else:  # the signal came after the last output was written and the process was ending
            assert proc.returncode == 0 and sorted(replaced) == ["out.json", "res.csv"], (delay, proc.returncode, err)
            finished += 1
    # Every shot was checked above; the count only shows the sweep reached the work (a loaded machine may end the
    # later runs sooner than the timed one, so more shots may land after the last write: that is not a failure).
    assert interrupted >= 3 and first_interrupted, (interrupted, finished)


@pytest.mark.slow
def test_a_second_ctrl_c_does_not_break_the_clean_up(tmp_path):
    """Two SIGINTs 3 ms apart (a user pressing twice): the second is only recorded, so the first one's clean-up
    (temporary files removed) runs whole. (Measured on main before: of 8 delays, 2 tracebacks, 2 killed by the
    signal, 1 exit 0 with the outputs written.)"""
    argv = [*FIT, "--plot", "plot.png"]
    for delay in (0.0, 0.1, 0.2, 0.3):
        (tmp_path / "out.json").write_text("{}", encoding="utf-8")
        for name in ("res.csv", "plot.png"):
            (tmp_path / name).unlink(missing_ok=True)
        proc = _start(argv, tmp_path)
        _wait_for(proc, "solving")
        time.sleep(delay)
        sent_ns = time.time_ns()
        proc.send_signal(signal.SIGINT)
        time.sleep(0.003)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        left = sorted(p.name for p in tmp_path.iterdir())
        assert "Traceback" not in err, err
        written = [n for n in left if (tmp_path / n).read_bytes() != b"{}"]
        assert all((tmp_path / n).stat().st_mtime_ns < sent_ns for n in written), (delay, written)  # before it
        assert set(left) <= {"out.json", "res.csv", "plot.png"}, left  # no temporary file
        if proc.returncode != 0:  # 0: done before the first signal
            assert proc.returncode == EXIT_INTERRUPTED and err.strip().splitlines()[-1] == "ggfit: interrupted", err


@pytest.mark.parametrize("stage", ["simulating the truth", "solving"])
def test_sighup_stops_like_sigint_and_leaves_no_file(stage, tmp_path):
    """A closed terminal (SIGHUP): exit 129, one line, the earlier result kept (before: killed, -1)."""
    (tmp_path / "out.json").write_text("{}", encoding="utf-8")
    proc = _start(FIT, tmp_path, GGFIT_NO_TRUTH_CACHE="1")
    _wait_for(proc, stage)
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGHUP and err.strip().splitlines()[-1] == "ggfit: interrupted", err
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"] and (tmp_path / "out.json").read_text() == "{}"


def test_a_signal_ignored_from_the_start_stays_ignored(tmp_path):
    """`nohup ggfit ...` or a script's background job starts with SIGHUP or SIGINT ignored: ggfit keeps it so
    (as Python does for SIGINT) and the work is done."""
    proc = subprocess.Popen(_ggfit(FIT, "IGN"), cwd=tmp_path, env=_env(GGFIT_PROGRESS="1"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for(proc, "solving")
    proc.send_signal(signal.SIGINT)
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert json.loads((tmp_path / "out.json").read_text())["status"] == "converged"


def test_ctrl_c_while_ggfit_loads_is_one_line_and_exit_130(tmp_path):
    """The handlers are installed before CasADi, numpy and the commands are imported (ggfit.__main__)."""
    for delay in (0.0, 0.1, 0.3):
        proc = _start(["modes"], tmp_path)
        _wait_for(proc, "loading")
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
        if proc.returncode == 0:  # loaded and ran before the signal: the machine was fast
            continue
        assert proc.returncode == EXIT_INTERRUPTED and err.strip() == "ggfit: interrupted" and out == "", (delay, err)


def test_a_closed_stdout_pipe_is_quiet_and_exit_141(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "ggfit", "modes", "--json"], cwd=tmp_path, env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # the reader is gone before ggfit writes (as `ggfit ... | head -0`)
    with proc.stderr:
        err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert proc.returncode == EXIT_BROKEN_PIPE and err == "", err


def test_a_signal_recorded_but_swallowed_stops_every_write(tmp_path, monkeypatch):
    """A signal a library swallowed (CasADi does, in its type conversions) is still in the record: the writer
    refuses to rename, the campaign table takes no row, and stdout takes no text."""
    from ggfit.support import files, runtime

    monkeypatch.setattr(runtime, "_received", [signal.SIGINT])
    with pytest.raises(runtime.Interrupted):
        files.write_text(tmp_path / "a.txt", "text")
    table = campaign.Table(tmp_path / "t.csv", ["key"])
    with pytest.raises(runtime.Interrupted):
        table.append({"key": "x"})
    with pytest.raises(runtime.Interrupted):
        runtime.progress("a stage")
    assert list(tmp_path.iterdir()) == []


def test_a_swallowed_signal_ends_the_command_as_interrupted(tmp_path, monkeypatch, capsys):
    """The command's own work ends normally after a swallowed signal: main still exits 128 + signal, and the JSON
    that the work would write is not written."""
    from ggfit.experiment import pipeline
    from ggfit.support import runtime

    real = pipeline.observed_record

    def swallowed(*args, **kwargs):
        runtime._received.append(signal.SIGTERM)
        return real(*args, **kwargs)

    monkeypatch.setattr(pipeline, "observed_record", swallowed)
    status = main(["observe", "--count", "5", "--out", str(tmp_path / "obs.csv")])
    assert status == 128 + signal.SIGTERM
    assert capsys.readouterr().err.strip() == "ggfit: interrupted"
    assert list(tmp_path.iterdir()) == []


# --- 3. campaigns -----------------------------------------------------------------------------------

TINY = campaign.CampaignSpec(cases=("I",), instruments=("sun",), seeds=(1, 2, 3), count=40)

SPEC_CASES = {
    "no case": (["--cases", ","], "give at least one case"),
    "seeds a": ('seeds = ["a"]\n', "seeds"),
    "seeds 5": ("seeds = 5\n", "seeds"),
    "count many": ('count = "many"\n', "count"),
    "seeds unbounded": (["--seeds", "1-1000000000"], "more than 100000 seeds"),
    "seeds backwards": (["--seeds", "5-1"], "runs backwards"),
    "consider yes": ('consider = "yes"\n', "true or false"),
    "instruments empty": ("instruments = []\n", "instruments"),
    "count 2200": (["--count", "2200"], "--max-span-orbits"),
    "unknowns a number": ("unknowns = 5\n", "unknowns"),
}


@pytest.mark.parametrize("name", sorted(SPEC_CASES))
def test_bad_campaign_values_are_one_line_and_exit_2(name, tmp_path, capsys):
    given, text = SPEC_CASES[name]
    if isinstance(given, str):
        spec = tmp_path / "spec.toml"
        spec.write_text(given, encoding="utf-8")
        given = ["--spec", str(spec)]
    start = time.monotonic()
    status = main(["campaign", "--scheduler", "serial", "--out", str(tmp_path / "t.csv"), *given])
    _one_line_error(capsys, status, EXIT_USAGE, text)
    assert time.monotonic() - start < 10.0 and not (tmp_path / "t.csv").exists()


def test_a_row_cut_short_but_ending_in_a_newline_is_not_done(tmp_path):
    out = tmp_path / "table.csv"
    campaign.run_campaign(TINY, out, scheduler="serial", limit=2, progress=False)
    lines = out.read_text(encoding="utf-8").splitlines()
    cut = ",".join(lines[-1].split(",")[:25])  # 25 of the row's cells, then a newline
    out.write_text("\n".join([*lines[:-1], cut]) + "\n", encoding="utf-8")
    table = campaign.Table(out, campaign.columns(TINY))
    assert len(table.rows()) == 1 and table.damaged() == 1
    rows = campaign.run_campaign(TINY, out, scheduler="serial", progress=False)
    keys = [r["key"] for r in rows]
    assert sorted(keys) == sorted(f.key for f in TINY.fits()) and all(r["converged"] == "1" for r in rows)
    assert campaign.Table(out, campaign.columns(TINY)).damaged() == 1  # the cut line is kept, and skipped
    # a whole row whose cell was changed fails its check too
    lines = out.read_text(encoding="utf-8").splitlines()
    lines[1] = lines[1].replace(",1,", ",0,", 1)
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert campaign.Table(out, campaign.columns(TINY)).damaged() == 2


def test_an_unreachable_scheduler_is_said_at_once_and_leaves_no_table(tmp_path, capsys):
    start = time.monotonic()
    status = main(["campaign", "--scheduler", "tcp://127.0.0.1:9", "--seeds", "1", "--out", str(tmp_path / "t.csv")])
    elapsed = time.monotonic() - start
    _one_line_error(capsys, status, EXIT_USAGE, "no Dask scheduler at tcp://127.0.0.1:9")
    assert elapsed < 10.0 and list(tmp_path.iterdir()) == []  # measured before: 30 s and a header-only table


def test_interrupted_is_on_its_own_line_after_the_progress_line(tmp_path, monkeypatch, capsys):
    real, calls = campaign.fit_row, []

    def fit_then_ctrl_c(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            os.kill(os.getpid(), signal.SIGINT)  # the handler main installed raises here
        return real(*args, **kwargs)

    monkeypatch.setattr(campaign, "fit_row", fit_then_ctrl_c)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # as from a terminal, also under nohup
    try:
        status = main(["campaign", "--scheduler", "serial", "--seeds", "1-3", "--count", "40",
                       "--out", str(tmp_path / "t.csv")])
    finally:
        signal.signal(signal.SIGINT, previous)
    err = capsys.readouterr().err
    assert status == EXIT_INTERRUPTED
    assert err.splitlines()[-2].startswith("ggfit: campaign: 1/3 fits") and err.endswith("\nggfit: interrupted\n"), \
        repr(err)
    assert len(campaign.Table(tmp_path / "t.csv", campaign.columns(TINY)).rows()) == 1


QUIET_CAMPAIGN = """
import signal, sys
signal.signal(signal.SIGINT, signal.SIG_DFL)  # as from a terminal (see _ggfit)
from ggfit import campaign
campaign.WORKER_START_METHOD = campaign.WORKER_CONFIG["distributed.worker.multiprocessing-method"] = {method!r}
from ggfit.__main__ import run
sys.argv = ["ggfit", "campaign", "--seeds", "1-12", "--count", "40", "--workers", "2", "--out", {out!r}]
run()
"""


@pytest.mark.slow
@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_ctrl_c_in_a_local_cluster_campaign_is_quiet(method, tmp_path):
    """Ctrl-C goes to the whole process group: the workers, forked or spawned, only turn Dask's logs off (the
    client closes them), so stderr holds the progress line and 'ggfit: interrupted' only (measured before: 36-38
    lines of worker tracebacks forked, 64 spawned)."""
    pytest.importorskip("dask.distributed")
    out = tmp_path / "t.csv"
    proc = subprocess.Popen([sys.executable, "-c", QUIET_CAMPAIGN.format(method=method, out=str(out))],
                            cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and not (out.exists() and len(out.read_text().splitlines()) >= 4):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == EXIT_INTERRUPTED, err
    lines = [line for line in err.replace("\r", "\n").splitlines() if line.strip()]
    assert [line for line in lines if not line.startswith("ggfit: campaign: ")] == ["ggfit: interrupted"], err
    table = campaign.Table(out, campaign.columns(campaign.CampaignSpec(seeds=tuple(range(1, 13)), count=40)))
    assert table.damaged() == 0 and len(table.rows()) >= 3


# --- 4. results that should not be accepted -----------------------------------------------------------

def test_editing_that_leaves_too_few_readings_fails_saying_so(capsys):
    status = main(["fit", "--case", "I", "--count", "30", "--no-consider", "--edit-sigma", "0.001"])
    captured = capsys.readouterr()
    assert status == EXIT_FAILED  # before: exit 0, "converged", reduced chi-square 0 over no reading
    assert "failed: sigma editing at 0.001 x RMS would keep 0 of 46 values, fewer than 23" in captured.out
    assert len(captured.err.strip().splitlines()) == 1 and "sigma editing" in captured.err


def test_the_simulated_path_has_the_limits_of_the_record_path(capsys):
    start = time.monotonic()
    status = main(["fit", "--case", "I", "--count", "100000"])  # before: still simulating after 60 s
    _one_line_error(capsys, status, EXIT_USAGE, "--max-span-orbits")
    assert time.monotonic() - start < 10.0
    status = main(["fit", "--case", "I", "--count", "2200"])  # 105 orbits: before, fitted
    _one_line_error(capsys, status, EXIT_USAGE, "105 orbits")
    status = main(["fit", "--case", "I", "--count", "100", "--max-readings", "10"])
    _one_line_error(capsys, status, EXIT_USAGE, "70 readings, more than --max-readings 10")


def test_the_api_checks_the_record_as_the_command_line_does(tmp_path):
    path = tmp_path / "obs_II.csv"
    assert main(["observe", "--case", "II", "--instruments", "sun", "--count", "30", "--out", str(path)]) == 0
    with pytest.raises(GGFitError, match="record is of case II, not --case I"):
        ggfit.fit(str(path), case="I")  # before: 100 s of editing refits, then numpy's LinAlgError
    with pytest.raises(GGFitError, match="record is of case II"):
        ggfit.fit(ggfit.read_record(path), case="I")
    with pytest.raises(GGFitError, match="--max-span-orbits"):
        ggfit.fit("I", count=2200)


def test_a_guess_far_outside_the_satellite_is_refused(inputs, tmp_path, capsys):
    status = main(["fit", "--case", "I", "--count", "30", "--guess", "d_1=-1e6"])  # before: LinAlgError, exit 70
    _one_line_error(capsys, status, EXIT_USAGE, "far beyond what the satellite could have (|d_1| <= 2 m)")
    data = json.loads(inputs["fit"].read_text(encoding="utf-8"))
    data["parameters"]["m_Wbm"][2] = 1.0  # 10 000 times the plausible dipole
    wild = tmp_path / "wild.json"
    wild.write_text(json.dumps(data), encoding="utf-8")
    status = main(["fit", "--case", "I", "--count", "30", "--guess", str(wild)])
    _one_line_error(capsys, status, EXIT_USAGE, "--guess m_3=1 Wb m")


# --- 5. one check for every door ----------------------------------------------------------------------

def _cli_reason(argv, capsys) -> str:
    status = main(argv)
    err = _one_line_error(capsys, status, EXIT_USAGE, "error")
    match = re.search(r"argument --[\w-]+: (.*) \(see '", err) or re.search(r"--[\w-]+: (.*)$", err)
    assert match, err
    return match.group(1)


def _api_reason(call) -> str:
    with pytest.raises(GGFitError) as caught:
        call()
    message = str(caught.value)
    assert "\n" not in message
    return message.split(": ", 2)[-1] if message.startswith("campaign: ") else message.split(": ", 1)[1]


SAME_VALUES = {
    "count too large": (["fit", "--count", "10000000"], lambda: ggfit.fit("I", count=10**7)),
    "count zero": (["fit", "--count", "0"], lambda: ggfit.fit("I", count=0)),
    "count not a number": (["observe", "--count", "many", "--out", "o.csv"], lambda: ggfit.observe(count="many")),
    "seed negative": (["fit", "--seed", "-1"], lambda: ggfit.fit("I", seed=-1)),
    "edit sigma negative": (["fit", "--edit-sigma", "-1"], lambda: ggfit.fit("I", edit_sigma=-1)),
    "edit sigma nan": (["fit", "--edit-sigma", "nan"], lambda: ggfit.fit("I", edit_sigma=float("nan"))),
    "edit sigma text": (["fit", "--edit-sigma", "x"], lambda: ggfit.fit("I", edit_sigma="x")),
    "empty epoch": (["observe", "--epoch", "", "--out", "o.csv"], lambda: ggfit.observe(epoch="")),
    "hours": (["predict", "--fit", "f.json", "--hours", "1e9"], lambda: ggfit.predict("f.json", case="I", hours=1e9)),
    "points per orbit": (["predict", "--fit", "f.json", "--points-per-orbit", "0"],
                         lambda: ggfit.predict("f.json", case="I", points_per_orbit=0)),
    "campaign seeds": (["campaign", "--out", "t.csv", "--seeds", "1-1000000000"],
                       lambda: campaign.CampaignSpec(seeds="1-1000000000")),
    "campaign count": (["campaign", "--out", "t.csv", "--count", "0"], lambda: campaign.CampaignSpec(count=0)),
    "instruments": (["fit", "--instruments", "moon"], lambda: ggfit.fit("I", instruments="moon")),
    "campaign workers": (["campaign", "--out", "t.csv", "--workers", "100000"],
                         lambda: campaign.run_campaign(TINY, "t.csv", workers=100000)),
}


@pytest.mark.parametrize("name", sorted(SAME_VALUES))
def test_the_command_line_and_the_api_refuse_a_value_with_the_same_reason(name, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv, call = SAME_VALUES[name]
    assert _cli_reason(argv, capsys) == _api_reason(call)
    assert list(tmp_path.iterdir()) == []


API_VALUES = {
    "unknowns a number": (lambda: ggfit.fit("I", unknowns=5), "unknowns: expected"),
    "instruments a number": (lambda: ggfit.observe(instruments=5), "instruments: expected"),
    "consider a text": (lambda: ggfit.fit("I", consider="yes"), "consider: must be true or false"),
    "limits not limits": (lambda: ggfit.fit("I", limits=5), "limits: expected a RecordLimits"),
    "limits of no readings": (lambda: ggfit.fit("I", limits=RecordLimits(0)), "max_readings: must be at least 1"),
    "satellite not a preset": (lambda: ggfit.observe(satellite="x"), "unknown satellite 'x'"),
    "epoch a number": (lambda: ggfit.observe(epoch=5), "epoch: expected an ISO 8601"),
    "count a bool": (lambda: ggfit.fit("I", count=True), "count: expected a whole number, got True"),
}


@pytest.mark.parametrize("name", sorted(API_VALUES))
def test_the_api_refuses_values_of_the_wrong_kind_in_one_line(name):
    call, text = API_VALUES[name]  # before: TypeError, AttributeError, or (consider="yes") a fit
    with pytest.raises(GGFitError, match=re.escape(text)) as caught:
        call()
    assert "\n" not in str(caught.value)


# --- 6. messages -------------------------------------------------------------------------------------

def test_a_fit_json_with_a_numeric_epoch_is_refused_naming_it(inputs, tmp_path, capsys):
    data = json.loads(inputs["fit"].read_text(encoding="utf-8"))
    data["provenance"]["epoch_utc"] = [5]
    bad = tmp_path / "numeric.json"
    bad.write_text(json.dumps(data), encoding="utf-8")
    status = main(["predict", "--fit", str(bad), "--case", "I", "--hours", "1", "--no-bands"])
    _one_line_error(capsys, status, EXIT_USAGE, "numeric.json: provenance epoch_utc")  # before: AttributeError


def test_a_malformed_record_epoch_names_the_file(inputs, tmp_path, capsys):
    text = inputs["record"].read_text(encoding="utf-8").replace("# case: I", "# epoch_utc: 1970-13-45\n# case: I")
    bad = tmp_path / "dated.csv"
    bad.write_text(text, encoding="utf-8")
    status = main(["fit", "--case", "I", "--observations", str(bad)])
    _one_line_error(capsys, status, EXIT_USAGE, f"{bad}: header epoch_utc")


def test_an_empty_epoch_is_refused(tmp_path, capsys):
    status = main(["observe", "--count", "5", "--epoch", "", "--out", str(tmp_path / "o.csv")])
    _one_line_error(capsys, status, EXIT_USAGE, "--epoch")  # before: exit 0, an undated record
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("argv", "text"), [
    (["fit", "--count", "20", "--observations", ""], "--observations gives 0 record(s)"),
    (["observability", "--count", "20", "--gamma", ""], "--gamma"),
])
def test_an_empty_value_is_not_taken_as_no_value(argv, text, capsys):
    status = main(argv)  # before: the simulated fit, the report without a sweep
    _one_line_error(capsys, status, EXIT_USAGE, text)


def test_a_fit_jsons_bad_key_stays_on_one_line():
    from ggfit.model.unknowns import from_json, to_json

    block = {**to_json(np.zeros(9), 9), "\n" + "x" * 500: 1}
    with pytest.raises(GGFitError) as caught:
        from_json(block)
    message = str(caught.value)
    assert "\n" not in message and "'\\nxxx" in message and len(message) < 400


def test_silencing_dask_reaches_the_loggers_its_config_gives_a_level():
    """Dask's logging config sets tornado.application to ERROR on its own, so silencing its parent alone left the
    client's 'Exception in callback ... Stream is closed' of a gather cut by Ctrl-C on stderr (seen once in CI)."""
    pytest.importorskip("distributed")
    names = ("distributed", "distributed.client", "tornado", "tornado.application")
    before = {name: logging.getLogger(name).level for name in logging.root.manager.loggerDict}
    try:
        assert logging.getLogger("tornado.application").level == logging.ERROR  # Dask's own setting
        campaign._silence_dask()
        assert not any(logging.getLogger(name).isEnabledFor(logging.CRITICAL) for name in names)
    finally:
        for name, level in before.items():
            logging.getLogger(name).setLevel(level)
