"""The studies: each reproduces one figure or table of TN D-5592 (see each module's docstring).

Each study is a module with ``main(out_dir, reduced=False) -> str`` that writes a PNG and a small
markdown table into out_dir and returns a markdown section; ``run_all`` writes them all and a
``report.md``. ``reduced=True`` runs a small version (fewer observations, shorter spans) for tests.
"""

from __future__ import annotations

import importlib
import time
from pathlib import Path

from ggfit.support.errors import GGFitError
from ggfit.support.files import write_text
from ggfit.support.progress import Progress

STUDIES = (
    "fig3_estimation_errors", "fig4_observation_count", "fig5_6_iterations", "first_estimates_table", "fig7_prediction",
    "fig8_9_joint_fit", "gamma_sweep", "steady_vs_free", "data_span", "cases_overview", "rigid_body_premise",
    "inertia_unknown", "consider_coverage", "season", "successive", "eccentricity", "magnetometer",
)


def describe(name: str) -> str:
    """The first line of a study's docstring."""
    return (_module(name).__doc__ or "").strip().splitlines()[0]


def _module(name: str):
    if name not in STUDIES:
        raise GGFitError(f"unknown study {name!r}: choose from {', '.join(STUDIES)}")
    return importlib.import_module(f"{__name__}.{name}")


def run_study(name: str, out_dir, reduced: bool = False) -> str:
    return _module(name).main(out_dir, reduced=reduced)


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


__all__ = ["STUDIES", "describe", "run_all", "run_study"]
