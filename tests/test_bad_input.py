"""Every bad input and every interrupt: one clear line on stderr, a non-zero exit, nothing lost (issue 12).

Each case asserts the exit status, that stderr is a single line with no traceback, and that no
output file was created or changed. The interrupt tests send SIGINT to a real `ggfit` process.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

import ggfit
from ggfit.cli import main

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
    "duplicate rows": (lambda ls: ls + [ls[-1]], "duplicate"),
    "a single reading": (lambda ls: ls[: _header_end(ls) + 2], "readings"),
    "fewer readings than unknowns": (lambda ls: ls[: _header_end(ls) + 4], "readings"),
    "huge time span": (lambda ls: ls + [ls[-1].replace(ls[-1].split(",")[0], "1e9", 1)], "span"),
    "byte-order mark": (lambda ls: ["\ufeff" + ls[0], *ls[1:]], "byte-order mark"),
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
    elapsed = time.perf_counter() - start
    err = _one_line_error(capsys, status, EXIT_USAGE, "--max-readings")
    assert elapsed < 30.0, (elapsed, err)  # a generous bound on a shared machine; the benchmark gives the time


# --- 3. solver trouble -------------------------------------------------------------------------

def test_failed_fit_says_why_in_one_line_and_prints_no_standard_errors(record, capsys):
    # One IPOPT iteration cannot converge from the zero guess: exit 1, no "+/-" in the report.
    status = main(["fit", "--case", "I", "--observations", str(record), "--max-iter", "1"])
    captured = capsys.readouterr()
    assert status == EXIT_FAILED
    assert "+/-" not in captured.out and "nan" not in captured.out.lower()
    assert "NaN detected" not in captured.err and "RuntimeWarning" not in captured.err
    assert len(captured.err.strip().splitlines()) == 1 and "did not converge" in captured.err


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
    # --plot needs a simulated truth: refused before the fit runs, and the JSON is not written.
    out = tmp_path / "fit.json"
    status = main(["fit", "--case", "I", "--observations", str(record), "--json", str(out), "--plot", str(tmp_path / "p.png")])
    _one_line_error(capsys, status, EXIT_USAGE, "--plot")
    assert list(tmp_path.iterdir()) == []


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
    (["simulate", "--case", "I", "--orbits", "1e9", "--out", "OUT"], "--orbits"),
    (["simulate", "--case", "I", "--orbits", "nan", "--out", "OUT"], "--orbits"),
    (["predict", "--fit", "FIT", "--case", "I", "--start-hours", "nan"], "--start-hours"),
    (["predict", "--fit", "FIT", "--case", "I", "--hours", "1e9"], "--hours"),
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
    short_state = dict(data)
    for key in ("x0", "initial_state", "state"):
        if key in short_state:
            short_state[key] = short_state[key][:3]
    return {
        "empty": b"",
        "truncated": good[: len(good) // 2],
        "not utf-8": b"\xff\xfe" + good,
        "wrong schema": json.dumps({"hello": 1}).encode(),
        "a list": b"[1, 2, 3]",
        "nan parameter": nan_param.encode(),
        "schema from the future": json.dumps({**data, "schema_version": 999}).encode(),
    }


@pytest.mark.parametrize("variant", ["empty", "truncated", "not utf-8", "wrong schema", "a list", "nan parameter",
                                     "schema from the future"])
def test_predict_refuses_a_bad_fit_file_naming_it(variant, tmp_path, fit_json, capsys):
    bad = tmp_path / "bad.json"
    bad.write_bytes(_fit_variants(fit_json)[variant])
    status = main(["predict", "--fit", str(bad), "--case", "II", "--hours", "1", "--no-bands"])
    _one_line_error(capsys, status, EXIT_USAGE, "bad.json")


# --- 6. the catch-all ----------------------------------------------------------------------------

def test_unexpected_exception_is_one_line_with_a_debug_hint(monkeypatch, capsys):
    import ggfit.cli as cli

    def explode(*_args, **_kwargs):
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(cli, "build_parser", explode)
    status = main(["modes"])
    err = _one_line_error(capsys, status, EXIT_INTERNAL, "--debug")
    assert "ZeroDivisionError" in err


# --- 1. interrupts ---------------------------------------------------------------------------------

def _interrupt(argv, wait_for: str, tmp_path: Path, delay_s: float = 0.0):
    """Start ggfit, wait until stderr shows wait_for, send SIGINT, return (status, stderr)."""
    source = str(Path(ggfit.__file__).resolve().parents[1])  # this checkout, whatever the cwd
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "GGFIT_PROGRESS": "1", "PYTHONPATH": source}
    proc = subprocess.Popen([sys.executable, "-m", "ggfit", *argv], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    seen = []
    deadline = time.monotonic() + 300.0
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        seen.append(line)
        if wait_for in line:
            time.sleep(delay_s)
            proc.send_signal(signal.SIGINT)
            break
    _out, rest = proc.communicate(timeout=120)
    return proc.returncode, "".join(seen) + rest


@pytest.mark.slow
@pytest.mark.parametrize(("stage", "delay_s"), [("simulating the truth", 0.5), ("solving", 0.3)])
def test_sigint_stops_promptly_and_leaves_no_file(stage, delay_s, tmp_path):
    out = tmp_path / "fit.json"
    out.write_text("{}", encoding="utf-8")  # an earlier result that must survive
    status, err = _interrupt(["fit", "--case", "I", "--json", str(out)], stage, tmp_path, delay_s)
    assert status == EXIT_INTERRUPTED, err
    last = err.strip().splitlines()[-1]
    assert last == "ggfit: interrupted" and "Traceback" not in err, err
    assert out.read_text(encoding="utf-8") == "{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fit.json"]
