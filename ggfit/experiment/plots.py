"""Figures. Matplotlib's Agg canvas directly (no pyplot, no global backend switch), degrees on axes."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ggfit.model import environment as env
from ggfit.model.cases import Case
from ggfit.simulation.simulate import Trajectory

SHADOW_COLOR = "0.85"


def shadow_spans_orbits(case: Case, t0_s: float, t1_s: float) -> list[tuple[float, float]]:
    """(start, end) of each shadow pass in [t0, t1], in orbits, from the exact cylinder edges."""
    period = case.orbit.period_s
    edges = np.r_[t0_s, env.shadow_boundaries(case, t0_s, t1_s), t1_s]
    mids = 0.5 * (edges[:-1] + edges[1:])
    dark = ~env.is_sunlit(case, mids)
    return [(a / period, b / period) for a, b, d in zip(edges[:-1], edges[1:], dark) if d]


def trajectory_figure(trajectory: Trajectory, case: Case, title: str = "") -> Figure:
    """Roll, pitch, yaw and damper angle (deg) against orbits, the Earth's shadow shaded."""
    fig = Figure(figsize=(8.0, 7.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 1, sharex=True)
    orbits = trajectory.orbits
    series = (
        ("roll (deg)", trajectory.attitude_deg[:, 0]),
        ("pitch (deg)", trajectory.attitude_deg[:, 1]),
        ("yaw (deg)", trajectory.attitude_deg[:, 2]),
        ("damper (deg)", trajectory.damper_deg),
    )
    spans = shadow_spans_orbits(case, float(trajectory.t_s[0]), float(trajectory.t_s[-1]))
    for ax, (label, values) in zip(axes, series):
        for k, (a, b) in enumerate(spans):
            ax.axvspan(a, b, color=SHADOW_COLOR, lw=0, label="Earth's shadow" if k == 0 else None)
        ax.plot(orbits, values, lw=1.0, color="C0")
        ax.set_ylabel(label)
        ax.grid(True, lw=0.3)
    axes[-1].set_xlabel("time (orbits)")
    axes[-1].set_xlim(orbits[0], orbits[-1])
    if spans:
        axes[0].legend(loc="upper right", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def save_figure(fig: Figure, path, fmt: str = "png", dpi: int = 110) -> None:
    """Write a figure (path may lack the extension: the format is given)."""
    fig.savefig(path, format=fmt, dpi=dpi)


def attitude_error_figure(orbits, error_deg, title: str = "") -> Figure:
    """The paper's figure 3: errors in pitch, roll and yaw against orbits (deg)."""
    fig = Figure(figsize=(8, 6))
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    for ax, (col, name) in zip(axes, ((1, "pitch"), (0, "roll"), (2, "yaw"))):
        ax.plot(orbits, error_deg[:, col], ".-", lw=0.8, ms=3)
        ax.axhline(0.1, color="0.6", lw=0.6, ls="--")
        ax.axhline(-0.1, color="0.6", lw=0.6, ls="--")
        ax.set_ylabel(f"{name} error, deg")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("orbits")
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    return fig


def fit_figure(result, tables, periods_s, errors=None, title: str = "") -> Figure:
    """A fit of any record: O-C residuals (deg) per instrument against orbits (edited readings as
    crosses), the fitted roll, pitch, yaw, and with a truth the attitude error (orbits, (N, 3) deg)."""
    instruments = list(dict.fromkeys(name for t in tables for name in t.instrument.tolist()))
    rows = len(instruments) + 1 + (errors is not None)
    fig = Figure(figsize=(8.0, 2.2 * rows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(rows, 1, sharex=True))
    several = len(tables) > 1
    for ax, name in zip(axes, instruments):
        for k, (table, period) in enumerate(zip(tables, periods_s)):
            rows_k = table.instrument == name
            for edited, marker in ((False, "."), (True, "x")):
                sel = rows_k & (table.edited == edited)
                if np.any(sel):
                    label = ("edited" if edited else "kept") + (f", record {k + 1}" if several else "")
                    ax.plot(table.time_s[sel] / period, table.o_minus_c_deg[sel], marker, ms=4, ls="none",
                            color=f"C{k}" if not edited else "C3", label=label)
        ax.set_ylabel(f"{name} O-C ({'nT' if name == 'magnetometer' else 'deg'})")  # nT in the deg columns
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper right", fontsize="small")
    ax = axes[len(instruments)]
    for k, (record, period) in enumerate(zip(result.records, periods_s)):
        orbits = record.t_s[record.data_start:] / period
        for i, name in enumerate(("roll", "pitch", "yaw")):
            ax.plot(orbits, np.degrees(record.x_nodes[record.data_start:, i]), lw=1.0, color=f"C{i}",
                    label=name if k == 0 else None)
    ax.set_ylabel("fitted attitude (deg)")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper right", fontsize="small")
    if errors is not None:
        orbits, err = errors
        for i, name in enumerate(("roll", "pitch", "yaw")):
            axes[-1].plot(orbits, err[:, i], ".-", lw=0.8, ms=3, color=f"C{i}", label=name)
        axes[-1].set_ylabel("fitted - true (deg)")
        axes[-1].grid(True, lw=0.3)
        axes[-1].legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time (orbits)")
    if title:
        fig.suptitle(title)
    return fig
