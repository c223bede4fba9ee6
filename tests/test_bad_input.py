"""Every bad input and every interrupt: one clear line on stderr, a non-zero exit, nothing lost.

Each case asserts the exit status, that stderr is a single line with no traceback, and that no
output file was created or changed. The interrupt tests send SIGINT to a real `ggfit` process.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
import os
import signal
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ggfit
from ggfit.cli import main
from ggfit.io.record import COLUMNS, read_record
from ggfit.model import compiled

EXIT_USAGE, EXIT_FAILED, EXIT_INTERNAL, EXIT_INTERRUPTED = 2, 1, 70, 130


@pytest.fixture(scope="module")
def record(tmp_path_factory) -> Path:
    """A small case I sun record (30 observation times)."""
    path = tmp_path_factory.mktemp("rec") / "obs.csv"
    assert main(["observe", "--case", "I", "--instruments", "sun", "--count", "30", "--out", str(path)]) == 0
    return path


@pytest.fixture(scope="module")
def fit_json(tmp_path_factory, record) -> Path:
    path = tmp_path_factory.mktemp("fit") / "fit.json"
    assert main(["fit", "--case", "I", "--observations", str(record), "--json", str(path)]) == 0
    return path


def _snapshot(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir() if p.is_file()}


def _one_line_error(capsys, status, want_status, want_text):
    err = capsys.readouterr().err.strip()
    assert status == want_status, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert want_text in err, err
    return err


def _edited(record: Path, tmp_path: Path, edit) -> Path:
    lines = record.read_text(encoding="utf-8").splitlines()
    path = tmp_path / "edited.csv"
    path.write_text("\n".join(edit(lines)) + "\n", encoding="utf-8")
    return path


def _header_end(lines):
    return next(i for i, line in enumerate(lines) if line.startswith("time_s,"))


# --- 2. records whose content is wrong ---------------------------------------------------------

RECORD_EDITS = {
    "another case": (lambda ls: [ln.replace("# case: I", "# case: II") for ln in ls], "record is of case II"),
    "a repeated reading amid others": (lambda ls: [*ls[:-4], ls[-5], *ls[-4:]], "duplicate"),
    "duplicate rows": (lambda ls: ls + [ls[-1]], "duplicate"),
    "a single reading": (lambda ls: ls[: _header_end(ls) + 2], "readings"),
    "fewer readings than unknowns": (lambda ls: ls[: _header_end(ls) + 4], "readings"),
    "huge time span": (lambda ls: ls + [ls[-1].replace(ls[-1].split(",")[0], "1e9", 1)], "span"),
    "count disagrees with angle": (lambda ls: [*ls[:-1], _bad_count(ls[-1])], "count"),
}


def _bad_count(line: str) -> str:
    cells = line.split(",")
    cells[3] = str(int(cells[3]) + 40 if int(cells[3]) < 60 else int(cells[3]) - 40)
    return ",".join(cells)


@pytest.mark.parametrize("name", sorted(RECORD_EDITS))
def test_record_whose_content_is_wrong_is_refused_in_one_line(name, record, tmp_path, capsys):
    edit, text = RECORD_EDITS[name]
    bad = _edited(record, tmp_path, edit)
    out = tmp_path / "fit.json"
    status = main(["fit", "--case", "I", "--observations", str(bad), "--json", str(out)])
    _one_line_error(capsys, status, EXIT_USAGE, text)
    assert not out.exists()


def test_too_few_values_for_free_initial_state_is_refused(record, tmp_path, capsys):
    # 8 sun readings (16 values) suffice for the 9 unknowns but not for 9 + 8 with a free initial state.
    bad = _edited(record, tmp_path, lambda ls: ls[: _header_end(ls) + 9])
    status = main(["fit", "--case", "I", "--observations", str(bad), "--initial-state", "free"])
    _one_line_error(capsys, status, EXIT_USAGE, "17 unknowns")


def test_a_byte_order_mark_is_read_as_the_same_record(record, tmp_path):
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + record.read_bytes())
    a, b = read_record(record), read_record(bom)
    assert all(np.array_equal(getattr(a, c), getattr(b, c), equal_nan=c != "instrument") for c in COLUMNS)


def test_the_limits_are_lifted_by_their_options(record, tmp_path, capsys):
    # 46 readings over 1.4 orbits: refused by --max-readings 10 and --max-span-orbits 1, each naming its option.
    for option, value in (("--max-readings", "10"), ("--max-span-orbits", "1")):
        status = main(["fit", "--case", "I", "--observations", str(record), option, value])
        _one_line_error(capsys, status, EXIT_USAGE, option)


def test_options_of_a_simulated_record_are_named_as_unused_with_a_record(record, capsys):
    # --seed, --count and --truth-satellite shape a simulated record: with --observations they did nothing, silently
    status = main(["fit", "--case", "I", "--observations", str(record), "--seed", "5", "--count", "7",
                   "--truth-satellite", "assumed"])
    err = capsys.readouterr().err
    assert status == 0, err
    assert "ggfit: note: --seed, --count, --truth-satellite shape a simulated record only" in err, err


def test_sun_reading_in_shadow_is_refused(record, tmp_path, capsys):
    # Case I enters the shadow near u = 150 deg: a sun reading at 0.45 orbit is in the dark.
    def edit(lines):
        row = lines[_header_end(lines) + 1].split(",")
        row[0] = str(0.45 * 6828.9)
        return [*lines, ",".join(row)]

    status = main(["fit", "--case", "I", "--observations", str(_edited(record, tmp_path, edit))])
    _one_line_error(capsys, status, EXIT_USAGE, "shadow")


def test_a_million_rows_are_read_fast_and_refused_by_the_size_limit(record, tmp_path, capsys):
    lines = record.read_text(encoding="utf-8").splitlines()
    head, row = lines[: _header_end(lines) + 1], lines[_header_end(lines) + 1].split(",")
    body = [",".join([f"{k * 0.01:.2f}", *row[1:]]) for k in range(1_000_000)]
    big = tmp_path / "big.csv"
    big.write_text("\n".join(head + body) + "\n", encoding="utf-8")
    start = time.perf_counter()
    status = main(["fit", "--case", "I", "--observations", str(big)])
    refused_s = time.perf_counter() - start
    _one_line_error(capsys, status, EXIT_USAGE, "--max-readings")
    start = time.perf_counter()
    assert len(read_record(big)) == 1_000_000
    read_s = time.perf_counter() - start
    # Generous bounds on 2 shared cores (measured there: 0.5 s to refuse, 12.5 s to read, 35 s row by row).
    assert refused_s < 10.0 and read_s < 60.0, (refused_s, read_s)


# --- 3. solver trouble -------------------------------------------------------------------------

@pytest.mark.parametrize("extra", [[], ["--unknowns", "alpha,m"], ["--initial-state", "free"]])
def test_failed_fit_says_why_in_one_line_and_prints_no_standard_errors(extra, record, tmp_path, capsys):
    # One IPOPT iteration cannot converge from the zero guess: exit 1, no "+/-" in the report.
    out = tmp_path / "fit.json"
    status = main(["fit", "--case", "I", "--observations", str(record), "--max-iter", "1", "--json", str(out), *extra])
    captured = capsys.readouterr()
    assert status == EXIT_FAILED
    assert "+/-" not in captured.out and "nan" not in captured.out.lower()
    assert "NaN detected" not in captured.err and "RuntimeWarning" not in captured.err
    said = [line for line in captured.err.strip().splitlines() if line != compiled.COMPILING]  # a cold cache's note
    assert len(said) == 1 and "did not converge" in said[0], captured.err
    assert json.loads(out.read_text(encoding="utf-8"))["status"] != "converged"


def test_a_poor_fit_says_so_on_stderr_and_a_prior_on_an_unknown_not_fitted_is_refused(record, capsys):
    # three alpha alone cannot explain the record (reduced chi-square 13): exit 1 said nothing on stderr; a prior on
    # d_1 when only alpha is fitted did nothing, silently
    status = main(["fit", "--case", "I", "--observations", str(record), "--unknowns", "alpha"])
    err = capsys.readouterr().err
    said = [line for line in err.strip().splitlines() if line != compiled.COMPILING]
    assert status == EXIT_FAILED and len(said) == 1 and said[0].startswith("ggfit: converged but poor"), err
    status = main(["fit", "--case", "I", "--observations", str(record), "--unknowns", "alpha", "--prior", "d_1=0:1"])
    _one_line_error(capsys, status, EXIT_USAGE, "--prior: d_1: not among the unknowns fitted")


# --- 4. output paths ---------------------------------------------------------------------------

def test_json_onto_the_input_record_is_refused(record, tmp_path, capsys):
    copy = tmp_path / "obs.csv"
    copy.write_bytes(record.read_bytes())
    before = _snapshot(tmp_path)
    status = main(["fit", "--case", "I", "--observations", str(copy), "--json", str(copy)])
    _one_line_error(capsys, status, EXIT_USAGE, "input")
    assert _snapshot(tmp_path) == before


def test_output_that_is_a_symlink_or_fifo_is_refused(record, tmp_path, capsys):
    target = tmp_path / "target.json"
    target.write_text("{}", encoding="utf-8")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    for out in (link, fifo):
        status = main(["fit", "--case", "I", "--observations", str(record), "--json", str(out)])
        _one_line_error(capsys, status, EXIT_USAGE, "not a regular file")
    assert target.read_text(encoding="utf-8") == "{}" and link.is_symlink()
    assert stat.S_ISFIFO(fifo.stat().st_mode)


def test_refusal_after_parsing_writes_nothing(record, tmp_path, capsys):
    # --aem needs a record with an epoch: refused before the fit runs, and neither the JSON nor the plot is written.
    out = tmp_path / "fit.json"
    status = main(["fit", "--case", "I", "--observations", str(record), "--json", str(out),
                   "--plot", str(tmp_path / "p.png"), "--aem", str(tmp_path / "fit.aem")])
    _one_line_error(capsys, status, EXIT_USAGE, "--aem needs")
    assert list(tmp_path.iterdir()) == []


def test_predict_json_onto_its_fit_file_and_observe_onto_a_symlink_are_refused(fit_json, tmp_path, capsys):
    copy = tmp_path / "fit.json"
    copy.write_bytes(fit_json.read_bytes())
    link = tmp_path / "obs.csv"
    link.symlink_to(copy)
    before = _snapshot(tmp_path)
    status = main(["predict", "--fit", str(copy), "--case", "I", "--json", str(copy)])
    _one_line_error(capsys, status, EXIT_USAGE, "would overwrite the input")
    status = main(["observe", "--case", "I", "--count", "5", "--out", str(link)])
    _one_line_error(capsys, status, EXIT_USAGE, "not a regular file")
    assert _snapshot(tmp_path) == before and link.is_symlink()


def _unwritable_folder(tmp_path: Path) -> Path:
    """A folder in which no file can be created: a read-only one, or (as root, whom modes do not stop) /sys."""
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    for candidate in (folder, Path("/sys")):
        try:
            fd, probe = tempfile.mkstemp(dir=candidate)
        except OSError:
            return candidate
        os.close(fd)
        os.unlink(probe)
    pytest.skip("no folder here refuses a new file")


OUTPUT_REFUSALS = {
    "observe --out -": (["observe", "--case", "I", "--count", "5", "--out", "-"], "--out -"),
    "campaign --out -": (["campaign", "--scheduler", "serial", "--seeds", "1", "--count", "5", "--out", "-"],
                         "--out -"),
    "simulate --out -": (["simulate", "--case", "I", "--orbits", "0.1", "--out", "-"], "--out -"),
    "study --out -": (["study", "fig3_estimation_errors", "--reduced", "--out", "-"], "--out -"),
    "fit --json ''": (["fit", "--case", "I", "--count", "30", "--json", ""], "--json: the file name is empty"),
    "simulate --out ''": (["simulate", "--case", "I", "--orbits", "0.1", "--out", ""], "--out: the folder name is empty"),
    "predict --object-name ''": (["predict", "--fit", "FIT", "--hours", "1", "--aem", "p.aem", "--object-name", ""],
                                 "argument --object-name: AEM OBJECT_NAME must be one line"),
    "fit --json in a read-only folder": (["fit", "--case", "I", "--count", "30", "--json", "RO/fit.json"],
                                         "--json RO/fit.json: cannot write in RO"),
    "observe --out in a read-only folder": (["observe", "--case", "I", "--count", "5", "--out", "RO/obs.csv"],
                                            "--out RO/obs.csv: cannot write in RO"),
    "simulate --out below a read-only folder": (["simulate", "--case", "I", "--orbits", "0.1", "--out", "RO/a/b"],
                                                "--out RO/a/b: cannot write in RO"),
    "predict --csv in a read-only folder": (["predict", "--fit", "FIT", "--hours", "1", "--no-bands", "--csv",
                                             "RO/p.csv"], "--csv RO/p.csv: cannot write in RO"),
}


@pytest.mark.parametrize("name", sorted(OUTPUT_REFUSALS))
def test_stdout_for_a_file_or_an_unwritable_folder_is_refused_before_any_work(name, fit_json, tmp_path, monkeypatch,
                                                                               capsys):
    # '-' would be a file or folder named '-', an empty name no output at all or the current folder; a folder that
    # refuses a new file was found only after the work (the fit's report printed), naming a temporary file
    argv, text = OUTPUT_REFUSALS[name]
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    folder = str(_unwritable_folder(tmp_path)) if "RO" in text else ""
    argv = [a.replace("RO", folder) if a.startswith("RO/") else str(fit_json) if a == "FIT" else a for a in argv]
    status = main(argv)
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert status == EXIT_USAGE and len(err.splitlines()) == 1 and text.replace("RO", folder) in err, err
    assert captured.out == "" and list(work.iterdir()) == []


@pytest.mark.parametrize(("extra", "text"), [(["--cases", "I,I"], "give each case once"),
                                             (["--instruments", "sun", "--instruments", "sun"],
                                              "give each instrument set once")])
def test_a_campaign_refuses_a_repeated_case_or_set(extra, text, tmp_path, capsys):
    # the same fit was run twice, two rows under one key, and the summary counted both ("2/2 converged")
    out = tmp_path / "table.csv"
    status = main(["campaign", "--scheduler", "serial", "--seeds", "1", "--count", "30", "--out", str(out), *extra])
    _one_line_error(capsys, status, EXIT_USAGE, text)
    assert not out.exists()


def test_horizon_of_a_record_of_ones_own_compares_with_no_truth(fit_json, capsys):
    # the fit of a record read from a file has no truth: horizon took Table 1's actual satellite as one
    from ggfit import cli

    for command in ("predict", "horizon"):
        assert cli.build_parser().parse_args([command, "--fit", "f.json"]).truth_satellite is None
    status = main(["horizon", "--fit", str(fit_json), "--days", "1", "--no-bands"])
    _one_line_error(capsys, status, EXIT_USAGE, "no truth to compare with")
    status = main(["horizon", "--fit", str(fit_json), "--days", "1", "--no-truth", "--truth-satellite", "actual"])
    _one_line_error(capsys, status, EXIT_USAGE, "--no-truth with --truth-satellite")  # the truth was dropped silently
    for command, span in (("predict", "--hours"), ("horizon", "--days")):  # the bands asked for were dropped silently
        status = main([command, "--fit", str(fit_json), span, "1", "--no-bands", "--bands", "noise"])
        _one_line_error(capsys, status, EXIT_USAGE, "--no-bands with --bands noise")
        status = main([command, "--fit", str(fit_json), span, "1", "--bending-moves-mass"])  # no truth to bend
        _one_line_error(capsys, status, EXIT_USAGE, "--bending-moves-mass bends a simulated truth")


def test_written_files_have_the_usual_mode(tmp_path):
    old = os.umask(0o022)
    try:
        out = tmp_path / "obs.csv"
        assert main(["observe", "--case", "I", "--instruments", "sun", "--count", "5", "--out", str(out)]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o644


# --- 5. numbers that are not sane ---------------------------------------------------------------

NUMBER_CASES = [
    (["fit", "--case", "I", "--count", "30", "--prior", "d_1=nan:1"], "d_1"),
    (["fit", "--case", "I", "--count", "30", "--prior", "d_1=0:inf"], "d_1"),
    (["fit", "--case", "I", "--count", "30", "--seed", "-1"], "--seed"),
    (["observe", "--case", "I", "--count", "1000000000", "--out", "OUT"], "--count"),
    (["predict", "--fit", "FIT", "--case", "I", "--points-per-orbit", "100000000"], "--points-per-orbit"),
    (["simulate", "--case", "I", "--orbits", "1e9", "--out", "OUT"], "--orbits"),
    (["simulate", "--case", "I", "--orbits", "nan", "--out", "OUT"], "--orbits"),
    (["predict", "--fit", "FIT", "--case", "I", "--start-hours", "nan"], "--start-hours"),
    (["predict", "--fit", "FIT", "--case", "I", "--hours", "1e9"], "--hours"),
    (["predict", "--fit", "FIT", "--case", "I", "--start-hours", "-1e6"], "in -100000..100000 h, got -1e+06"),
]


@pytest.mark.parametrize(("argv", "text"), NUMBER_CASES)
def test_numbers_are_checked_where_they_enter(argv, text, tmp_path, fit_json, capsys):
    argv = [str(tmp_path / "out") if a == "OUT" else str(fit_json) if a == "FIT" else a for a in argv]
    status = main(argv)
    _one_line_error(capsys, status, EXIT_USAGE, text)
    assert list(tmp_path.iterdir()) == []


def _fit_variants(fit_json: Path) -> dict:
    good = fit_json.read_bytes()
    data = json.loads(good)
    nan_param = json.dumps({**data, "parameters": {**data["parameters"], "d_m": [float("nan")] * 3}})
    short_state = {**data, "final_state": data["final_state"][:3]}
    return {
        "empty": b"",
        "truncated": good[: len(good) // 2],
        "not utf-8": b"\xff\xfe" + good,
        "wrong schema": json.dumps({"hello": 1}).encode(),
        "a list": b"[1, 2, 3]",
        "nan parameter": nan_param.encode(),
        "wrong-length state": json.dumps(short_state).encode(),
        "unknowns not names": json.dumps({**data, "unknowns": "alpha"}).encode(),
    }


@pytest.mark.parametrize("variant", ["empty", "truncated", "not utf-8", "wrong schema", "a list", "nan parameter",
                                     "wrong-length state", "unknowns not names"])
def test_predict_refuses_a_bad_fit_file_naming_it(variant, tmp_path, fit_json, capsys):
    bad = tmp_path / "bad.json"
    bad.write_bytes(_fit_variants(fit_json)[variant])
    status = main(["predict", "--fit", str(bad), "--case", "II", "--hours", "1", "--no-bands"])
    _one_line_error(capsys, status, EXIT_USAGE, "bad.json")


# --- 6. the catch-all ----------------------------------------------------------------------------

@pytest.mark.parametrize("error", [ZeroDivisionError("boom"), ValueError("math domain error"), KeyError("x")])
def test_unexpected_exception_is_one_line_with_a_debug_hint(error, monkeypatch, capsys):
    from ggfit.io import config

    def explode(*_args, **_kwargs):
        raise error

    monkeypatch.setattr(config, "resolve_case", explode)
    status = main(["modes"])
    err = _one_line_error(capsys, status, EXIT_INTERNAL, "--debug")
    assert type(error).__name__ in err


def test_debug_shows_the_traceback(monkeypatch):
    from ggfit.io import config

    monkeypatch.setattr(config, "resolve_case", lambda *_: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        main(["--debug", "modes"])


def test_the_projects_errors_carry_their_context(record, tmp_path, capsys):
    status = main(["modes", "--case", str(tmp_path / "missing.toml")])
    _one_line_error(capsys, status, EXIT_USAGE, "missing.toml")
    status = main(["fit", "--case", "I,II", "--observations", str(tmp_path / "a.csv")])
    _one_line_error(capsys, status, EXIT_USAGE, "--observations")
    status = main(["fit", "--case", "I", "--count", "30", "--instruments", ""])  # as observe and ggfit.fit refuse it
    _one_line_error(capsys, status, EXIT_USAGE, "--instruments")
    status = main(["fit", "--case", "I,I", "--observations", f"{record},{record}"])  # its readings counted twice
    _one_line_error(capsys, status, EXIT_USAGE, "given twice")
    status = main(["fit", "--case", "I", "--count", "30", "--method", "quasilinearization", "--hessian", "exact"])
    _one_line_error(capsys, status, EXIT_USAGE, "--hessian exact is IPOPT's")  # it was ignored silently


# --- 1. interrupts ---------------------------------------------------------------------------------

def _interrupt(argv, wait_for: str, tmp_path: Path, signum: int):
    """Start ggfit, send signum when stderr shows 'ggfit: wait_for'; (status, stderr, seconds to stop)."""
    source = str(Path(ggfit.__file__).resolve().parents[1])  # this checkout, whatever the cwd
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "GGFIT_PROGRESS": "1", "PYTHONPATH": source,
           "GGFIT_NO_TRUTH_CACHE": "1"}  # the truth is simulated, not loaded, so SIGINT can land in CVODES
    # SIGINT at its default, as from a terminal: pytest may run as a background job, which starts with SIGINT
    # ignored, and ggfit keeps an ignored signal ignored
    default = "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); sys.argv[0] = 'ggfit'; " \
              "runpy.run_module('ggfit', run_name='__main__')"
    proc = subprocess.Popen([sys.executable, "-c", default, *argv], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    seen, sent = [], time.monotonic()
    deadline = time.monotonic() + 300.0
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        seen.append(line)
        if line.strip() == f"ggfit: {wait_for}":
            proc.send_signal(signum)
            sent = time.monotonic()
            break
    _out, rest = proc.communicate(timeout=120)
    return proc.returncode, "".join(seen) + rest, time.monotonic() - sent


INTERRUPTS = {
    "SIGINT in the truth simulation": (["fit", "--case", "I"], "simulating the truth", signal.SIGINT),
    "SIGINT in IPOPT": (["fit", "--case", "I"], "solving", signal.SIGINT),
    "SIGTERM in IPOPT": (["fit", "--case", "I", "--unknowns", "alpha,m"], "solving", signal.SIGTERM),
    "SIGINT in a study": (["study", "fig3_estimation_errors", "--reduced", "--out", "study"], "solving", signal.SIGINT),
    "SIGINT in a campaign": (["campaign", "--scheduler", "serial", "--seeds", "1-3", "--out", "campaign.csv"],
                             "solving", signal.SIGINT),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(INTERRUPTS))
def test_a_signal_stops_promptly_and_leaves_no_file(name, tmp_path):
    argv, stage, signum = INTERRUPTS[name]
    out = tmp_path / "fit.json"
    out.write_text("{}", encoding="utf-8")  # an earlier result that must survive
    argv = [*argv, "--json", str(out)] if argv[0] == "fit" else argv
    start = time.monotonic()
    status, err, stopped_s = _interrupt(argv, stage, tmp_path, signum)
    assert status == 128 + signum, err
    last = err.strip().splitlines()[-1]
    assert last == "ggfit: interrupted" and "Traceback" not in err, err
    assert stopped_s < 20.0, (stopped_s, time.monotonic() - start)
    assert out.read_text(encoding="utf-8") == "{}"
    left = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if not p.is_dir())
    # a campaign stopped in its first fit leaves no table (the header is written with the first row)
    assert left == ["fit.json"]


# --- property-based: random values end as the project's error or a success, never anything else ---------

_JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=10) | st.dictionaries(st.text(max_size=8), inner, max_size=5),
    max_leaves=20,
)
_VALUE_TEXT = (st.floats().map(repr) | st.integers().map(str) | st.text(max_size=12).filter(lambda t: t[:1] != "-")
               | st.sampled_from(["1e9", "1e400", "nan", "-inf", "0", "1_0", "0x10", "\u0661"]))
NUMERIC_OPTIONS = [
    (["simulate", "--case", "I", "--out", "o"], "--orbits"),
    (["simulate", "--case", "I", "--orbits", "1", "--out", "o"], "--points-per-orbit"),
    (["observe", "--out", "o"], "--count"), (["observe", "--out", "o"], "--seed"), (["fit"], "--max-iter"),
    (["fit"], "--max-readings"), (["fit"], "--max-span-orbits"), (["predict", "--fit", "f"], "--hours"),
    (["predict", "--fit", "f"], "--start-hours"), (["campaign", "--out", "o"], "--workers"),
]

BOUNDS = {"--orbits": (0, 1000), "--points-per-orbit": (1, 10_000), "--count": (1, 100_000), "--hours": (0, 1000),
          "--start-hours": (-1e5, 1e5)}


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(NUMERIC_OPTIONS), _VALUE_TEXT)
def test_numeric_options_parse_to_a_sane_value_or_refuse(option, text):
    from ggfit import cli

    prefix, name = option
    try:
        args = cli.build_parser().parse_args([*prefix, name, text])
    except cli._UsageError as exc:
        assert name in str(exc) and "\n" not in str(exc)
        return
    value = getattr(args, name.removeprefix("--").replace("-", "_"))
    low, high = BOUNDS.get(name, (0, math.inf))
    assert math.isfinite(value) and low <= value <= high, (name, text, value)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([["modes", "--case"], ["template", "case", "--preset"], ["template", "satellite", "--preset"],
                        ["fit", "--observations", "a.csv,b.csv", "--prior"],
                        ["fit", "--observations", "a.csv,b.csv", "--unknowns"],
                        ["fit", "--observations", "a.csv,b.csv", "--instruments"]]),
       st.text(max_size=20).filter(lambda t: t[:1] != "-"))
def test_cli_text_values_end_as_the_projects_error_or_success(prefix, text):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = main([*prefix, text])
    assert status in (0, EXIT_USAGE), err.getvalue()
    assert len(err.getvalue().strip().splitlines()) <= 1 and "Traceback" not in err.getvalue()


def _mutated_fit(data: dict, key: str, value):
    out = dict(data)
    out[key] = value
    return out


@settings(max_examples=120, deadline=None)
@given(st.data())
def test_fit_json_reader_gives_a_sane_fit_or_the_projects_error(fit_json, tmp_path_factory, data):
    from ggfit.experiment.predict import load_fit
    from ggfit.support.errors import GGFitError

    good = json.loads(fit_json.read_bytes())
    doc = data.draw(_JSON | st.sampled_from(sorted(good)).flatmap(
        lambda key: _JSON.map(lambda value: _mutated_fit(good, key, value))))
    path = tmp_path_factory.mktemp("fuzz") / "fit.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    try:
        fitted = load_fit(path)
    except GGFitError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc)
        return
    assert np.all(np.isfinite(fitted.params)) and len(fitted.params) >= 9
    assert fitted.final_state is None or fitted.final_state.shape == (8,)
