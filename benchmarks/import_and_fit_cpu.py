"""Benchmark: the CPU of a whole `ggfit fit --case I` process, this tree against an older one, in one run.

Each run is a fresh process (`python -m ggfit fit --case I`) whose CPU (user + system, its
reaped children such as gcc included) is read from `os.wait4`. The two trees alternate run by run,
each with PYTHONPATH pointing at it and its own cache folder:

- warm: the compiled model and the truth cached; Python's bytecode cached too, as `pip install .`
  leaves it (each tree its own PYTHONPYCACHEPREFIX);
- warm, no bytecode: the same with PYTHONDONTWRITEBYTECODE=1 (every module compiled from source);
- cold: an empty GGFIT_CACHE_DIR every run (the model compiled, the truth simulated). The old tree
  fits on a quickly built first library and leaves its final one building in a detached process as
  it exits: that build's CPU is not the process's and is not counted here (it is waited for, untimed).

The old tree is a git worktree at --old (made with `git worktree add --detach` of --commit if missing).

    python benchmarks/import_and_fit_cpu.py [--repeats 7] [--cold-repeats 2] [--old /tmp/old-tree]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
TARGET_WARM_CPU_S = 0.6
COMMAND = ("-m", "ggfit", "fit", "--case", "I")


def run_once(tree: Path, cache: Path, pycache: Path | None) -> tuple[float, float]:
    """(CPU s, wall s) of one `ggfit fit --case I` process of this tree."""
    env = dict(os.environ, PYTHONPATH=str(tree), GGFIT_CACHE_DIR=str(cache))
    env.pop("PYTHONPYCACHEPREFIX", None)
    if pycache is None:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    else:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(pycache)
    start = time.perf_counter()
    child = subprocess.Popen([sys.executable, *COMMAND], env=env, cwd=tempfile.gettempdir(),
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    err = child.stderr.read().decode(errors="replace")
    child.stderr.close()
    if child.returncode != 0:
        raise SystemExit(f"{tree}: ggfit fit --case I exited with {child.returncode}:\n{err[-2000:]}")
    return usage.ru_utime + usage.ru_stime, wall


def wait_for_background_builds(cache: Path, timeout_s: float = 300.0) -> None:
    """The old tree's detached final build leaves a lock file while it runs: wait until none is left."""
    end = time.time() + timeout_s
    while list(cache.glob("*.upgrading")) and time.time() < end:
        time.sleep(0.1)


def old_tree(path: Path, commit: str) -> Path:
    if not (path / "ggfit" / "__init__.py").exists():
        subprocess.run(["git", "-C", str(HERE), "worktree", "add", "--detach", str(path), commit], check=True,
                       stdout=subprocess.DEVNULL)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="warm runs per tree and kind (default 7)")
    parser.add_argument("--cold-repeats", type=int, default=2, help="cold runs per tree (default 2)")
    parser.add_argument("--old", type=Path, default=Path("/tmp/old-tree"), help="the older tree (a git worktree)")
    parser.add_argument("--commit", default="033c2f5", help="the older tree's commit, if --old must be made")
    args = parser.parse_args()
    if args.repeats < 1 or args.cold_repeats < 0:
        parser.error("--repeats must be at least 1 and --cold-repeats at least 0")
    trees = {"old": old_tree(args.old, args.commit), "new": HERE}
    kinds = ("warm", "warm, no bytecode") + (("cold",) if args.cold_repeats else ())
    cpu = {(t, k): [] for t in trees for k in kinds}
    wall = {(t, k): [] for t in trees for k in kinds}
    with tempfile.TemporaryDirectory(prefix="ggfit-bench-") as scratch:
        scratch = Path(scratch)
        caches = {t: scratch / f"cache-{t}" for t in trees}
        pycaches = {t: scratch / f"pyc-{t}" for t in trees}
        for t, tree in trees.items():  # fill each tree's caches (model, truth, bytecode), untimed
            run_once(tree, caches[t], pycaches[t])
            wait_for_background_builds(caches[t])
            run_once(tree, caches[t], pycaches[t])
        for k in range(max(args.repeats, args.cold_repeats)):
            for t, tree in trees.items():
                if k < args.repeats:
                    for kind, pycache in (("warm", pycaches[t]), ("warm, no bytecode", None)):
                        c, w = run_once(tree, caches[t], pycache)
                        cpu[t, kind].append(c)
                        wall[t, kind].append(w)
                if k < args.cold_repeats:
                    cold = scratch / f"cold-{t}-{k}"
                    c, w = run_once(tree, cold, pycaches[t])
                    cpu[t, "cold"].append(c)
                    wall[t, "cold"].append(w)
                    wait_for_background_builds(cold)
    print(f"ggfit fit --case I, one process each: medians of {args.repeats} warm and {args.cold_repeats} cold runs "
          f"per tree, interleaved; old = {args.old} ({args.commit}), new = {HERE}")
    print(f"{'':<20}{'old CPU s':>10}{'new CPU s':>10}{'new/old':>9}{'old wall s':>11}{'new wall s':>11}")
    med = {key: statistics.median(v) for key, v in cpu.items()}
    for kind in kinds:
        o, n = med["old", kind], med["new", kind]
        print(f"{kind:<20}{o:>10.3f}{n:>10.3f}{n / o:>9.3f}"
              f"{statistics.median(wall['old', kind]):>11.3f}{statistics.median(wall['new', kind]):>11.3f}")
    warm = med["new", "warm"]
    print(f"warm CPU runs, new: {' '.join(f'{x:.3f}' for x in cpu['new', 'warm'])}; "
          f"old: {' '.join(f'{x:.3f}' for x in cpu['old', 'warm'])}")
    print(f"target: warm at most {TARGET_WARM_CPU_S} s of CPU: {'met' if warm <= TARGET_WARM_CPU_S else 'not met'} "
          f"({warm:.3f} s)")


if __name__ == "__main__":
    main()
