"""Shared pieces of the studies: the twin experiment on a cached truth, markdown tables, figure saving."""

from __future__ import annotations

import atexit
import hashlib
import shutil
import tempfile
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ggfit import campaign
from ggfit.estimation.fit import ANGLES, FitOptions
from ggfit.estimation.measurements import readings_from_record
from ggfit.experiment.plots import save_figure
from ggfit.experiment.twin import TwinFit, exact_readings, observe_truth, twin_fit
from ggfit.model.cases import Case
from ggfit.model.dynamics import Physics
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.observe import schedule
from ggfit.simulation.simulate import simulate
from ggfit.support.files import write_files

FULL_COUNT = 100  # the paper's 100 observations, 0.3 rad apart
REDUCED_COUNT = 40  # smoke-test size
ERROR_HEADER = [f"{stat} {n}" for stat in ("rms", "max") for n in ANGLES]
PREDICTION_HEADER = [*ERROR_HEADER, "max pointing", *(f"sd {n}" for n in ANGLES)]
PANELS = ((1, "pitch"), (0, "roll"), (2, "yaw"))  # (column, angle) in the paper's panel order, figures 3, 5 and 7


def observed(case: Case, instruments, seed: int, count: int, physics: Physics | None = None):
    """The record of the truth (Table 1 actual, simulated once: `simulate.TRUTHS`) read with seed: (record, truth)."""
    truth = simulate(ACTUAL, case, schedule(case, count), physics=physics)
    (record,), _ = observe_truth([case], instruments, seed, count, physics=physics, trajectories=[truth])
    return record, truth


def simulated_fit(case: Case, instruments=("sun",), options: FitOptions = FitOptions(), count: int = FULL_COUNT,
                  seed: int = 1, values=None, physics: Physics | None = None, check: bool = True) -> TwinFit:
    """twin.twin_fit of one record on the cached truth (Table 1 actual); values: readings to fit instead (e.g.
    noise-free); check=False skips the observability check (a record of the same geometry passed it)."""
    return twin_fit([case], instruments, options, count, seed, values=values, physics=physics, check=check,
                    trajectories=[simulate(ACTUAL, case, schedule(case, count), physics=physics)],
                    truth_at=lambda _, t_s: simulate(ACTUAL, case, t_s, physics=physics).x)


_TABLES: list = []  # this process's folder of campaign tables, made once and removed at exit


def seed_rows(case_name: str, unknowns: str, seeds, count: int = FULL_COUNT, instruments: str = "sun",
              truth: str = "actual", consider: bool = False) -> dict:
    """{seed: the campaign's table row} of one group of simulated fits (`ggfit campaign`, in this process).

    truth: "actual" (Table 1) or "hidden:N"; case_name "II+I" a joint fit (record k with seed + k). The table
    lives for the process, so studies sharing a group fit each seed once (a campaign skips the fits it holds).
    """
    if not _TABLES:
        _TABLES.append(tempfile.mkdtemp(prefix="ggfit-study-seeds-"))
        atexit.register(shutil.rmtree, _TABLES[0], True)
    spec = campaign.CampaignSpec(cases=(case_name,), instruments=(instruments,), unknowns=(unknowns,),
                                 seeds=tuple(seeds), count=count, truth=truth, consider=consider,
                                 edit_sigma=None)  # every reading, as the paper's fits and simulated_fit
    name = hashlib.sha256(repr(spec).encode()).hexdigest()[:16]
    rows = campaign.run_campaign(spec, Path(_TABLES[0]) / f"{name}.csv", scheduler="serial", progress=False)
    by_key = {row["key"]: row for row in rows}
    return {fit.seed: by_key[fit.key] for fit in spec.fits()}


def noise_free_values(case: Case, instruments, count: int, seed: int = 1, physics: Physics | None = None) -> np.ndarray:
    """The record's readings without instrument error: the truth's own exact predictions (rad), in reading order."""
    record, _ = observed(case, instruments, seed, count, physics)
    return exact_readings(readings_from_record(record, instruments), case, ACTUAL, physics)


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


def figure(size) -> Figure:
    """A headless figure of size (width, height) inches, constrained layout."""
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def error_cells(errors: dict, stats=("rms", "max")) -> list:
    """The ERROR_HEADER cells (deg, 3 decimals) of {stat: {roll, pitch, yaw}} attitude errors."""
    return [f"{errors[stat][n]:.3f}" for stat in stats for n in ANGLES]


def prediction_cells(summary: dict) -> list:
    """The PREDICTION_HEADER cells (deg) of a Prediction.summary(); '-' for a band not computed."""
    sd = summary["mean_sigma_deg"]
    return [*error_cells(summary, ("rms_deg", "max_deg")), f"{summary['max_pointing_deg']:.3f}",
            *("-" if sd[n] is None else f"{sd[n]:.3f}" for n in ANGLES)]


def plot_prediction(ax, prediction, col: int) -> None:
    """One angle's prediction error against hours, with its 1-sigma band where it was computed."""
    h, sd = (prediction.t_s - prediction.t_s[0]) / 3600.0, prediction.sigma_deg[:, col]
    if np.all(np.isfinite(sd)):
        ax.fill_between(h, -sd, sd, color="C1", alpha=0.25, lw=0)
    ax.plot(h, prediction.error_deg[:, col], lw=0.8)


def error_axes(ax, angle: str | None = None, ls: str = "--") -> None:
    """An attitude-error panel: the paper's +-0.1 deg as lines, a grid, and the angle's label (None: none)."""
    for y in (-0.1, 0.1):
        ax.axhline(y, color="0.6", lw=0.6, ls=ls)
    ax.grid(alpha=0.3)
    if angle is not None:
        ax.set_ylabel(f"{angle} error, deg")


def publish(out_dir, name: str, title: str, doc: str, fig, table: str, verdict: str) -> str:
    """Write name.png (if fig) and name.md, print the verdict, and return the report section (its question: the second
    paragraph of the study's docstring)."""
    png, _ = write_outputs(out_dir, name, fig, table)
    print(verdict)
    return section(title, doc.strip().split("\n\n")[1], None if fig is None else png, table, verdict)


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
