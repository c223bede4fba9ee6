"""Shared pieces of the studies: a simulated fit, markdown tables, figure saving."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..cases import Case
from ..files import write_files
from ..fit import FitOptions, FitResult, Fitter
from ..plots import save_figure
from ..twin import record_error_deg, twin_fit

FULL_COUNT = 100  # the paper's 100 observations, 0.3 rad apart
REDUCED_COUNT = 40  # smoke-test size


@dataclass(frozen=True)
class SimulatedFit:
    case: Case
    instruments: tuple
    result: FitResult
    truth_x: np.ndarray  # truth at result.t_s[data_start:]
    fitter: Fitter

    @property
    def error_deg(self) -> np.ndarray:
        return record_error_deg(self.result.only, self.truth_x)

    @property
    def orbits(self) -> np.ndarray:
        return self.result.t_s[self.result.data_start:] / self.case.orbit.period_s


def simulated_fit(
    case: Case,
    instruments=("sun",),
    options: FitOptions = FitOptions(),
    count: int = FULL_COUNT,
    seed: int = 1,
    values=None,
) -> SimulatedFit:
    """Observe the truth (Table 1 actual) and fit it; attitude error against the truth attached."""
    twin = twin_fit(case, instruments, options, count, seed, values=values)
    return SimulatedFit(case, twin.instruments, twin.result, twin.truths[0], twin.fitter)


def markdown_table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def write_outputs(out_dir, stem: str, fig, table: str) -> tuple[Path, Path]:
    """Write stem.png (if fig) and stem.md into out_dir through the one file writer."""
    out = Path(out_dir)
    png, md = out / f"{stem}.png", out / f"{stem}.md"
    files = {md.name: lambda p: p.write_text(table + "\n", encoding="utf-8")}
    if fig is not None:
        files[png.name] = lambda p: save_figure(fig, p, "png")
    write_files(out, files)
    return png, md


def section(title: str, question: str, png: Path | None, table: str, verdict: str) -> str:
    parts = [f"## {title}", "", question, ""]
    if png is not None:
        parts += [f"![{title}]({png.name})", ""]
    parts += [table, "", verdict, ""]
    return "\n".join(parts)


def fmt(v, digits=3) -> str:
    if v is None or not np.isfinite(v):
        return "-"
    return f"{v:.{digits}g}"
