"""The studies' registry and shared protocol: each study is a script in the project's ``studies/`` folder.

Each script reproduces one figure or table of TN D-5592 (or a geometry beyond it), opens with the
question it answers, and has ``main(out_dir, reduced=False) -> str``, which writes a PNG and a small
markdown table into out_dir and returns a markdown section; ``run_all`` writes them all and a
``report.md``. ``reduced=True`` runs a small version (fewer observations, shorter spans) for tests.
The scripts live in the source checkout (``studies/`` beside ``ggfit/``); ``GGFIT_STUDIES_DIR``
points elsewhere. Their shared protocol is ``ggfit.studies._common`` and ``_protocol``.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import time
from pathlib import Path

from ggfit.support.errors import GGFitError
from ggfit.support.files import write_text
from ggfit.support.progress import Progress

STUDIES = ("fig3_estimation_errors", "fig4_observation_count", "fig5_6_iterations", "first_estimates_table",
           "fig7_prediction", "fig8_9_joint_fit", "gamma_sweep", "steady_vs_free", "data_span", "cases_overview",
           "rigid_body_premise", "inertia_unknown", "consider_coverage", "season", "successive", "eccentricity",
           "magnetometer")


def studies_dir() -> Path:
    """The folder of the study scripts: $GGFIT_STUDIES_DIR, the source checkout's studies/, or ./studies."""
    candidates = [os.environ.get("GGFIT_STUDIES_DIR"), Path(__file__).resolve().parents[2] / "studies",
                  Path.cwd() / "studies"]
    for folder in candidates:
        if folder and (Path(folder) / f"{STUDIES[0]}.py").is_file():
            return Path(folder)
    raise GGFitError("the study scripts were not found: run from the source checkout (its studies/ folder) "
                     "or set GGFIT_STUDIES_DIR")


def load_study(name: str):
    """The study script `name` as a module (loaded once per process)."""
    if name not in STUDIES:
        raise GGFitError(f"unknown study {name!r}: choose from {', '.join(STUDIES)}")
    key = f"ggfit_study_{name}"
    if key not in sys.modules:
        spec = importlib.util.spec_from_file_location(key, studies_dir() / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[key] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[key]
            raise
    return sys.modules[key]


def describe(name: str) -> str:
    """The first line of a study's docstring."""
    return (load_study(name).__doc__ or "").strip().splitlines()[0]


def run_study(name: str, out_dir, reduced: bool = False) -> str:
    return load_study(name).main(out_dir, reduced=reduced)


def run_all(out_dir, reduced: bool = False, names=STUDIES) -> Path:
    """Run the studies and write out_dir/report.md with every figure and table."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sections = [f"# ggfit studies of NASA TN D-5592{' (reduced size)' if reduced else ''}", ""]
    progress = Progress("study all", len(names))
    for k, name in enumerate(names):
        start = time.perf_counter()
        sections.append(run_study(name, out, reduced))
        sections.append(f"_{name}: {time.perf_counter() - start:.1f} s_\n")
        progress.step(k + 1, name)
    progress.finish()
    path = out / "report.md"
    write_text(path, "\n".join(sections))
    return path


def script_main(main) -> None:
    """A study script run by itself: `python studies/NAME.py [OUT_DIR] [--reduced]` (headless)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))


__all__ = ["STUDIES", "describe", "load_study", "run_all", "run_study", "script_main", "studies_dir"]
