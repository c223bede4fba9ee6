"""Figures. Matplotlib's Agg canvas directly (no pyplot, no global backend switch), degrees on axes."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ggfit.model import environment as env
from ggfit.model.cases import Case
from ggfit.model.instruments import INSTRUMENTS
from ggfit.simulation.simulate import Trajectory

SHADOW_COLOR = "0.85"


def new_figure(figsize, title: str = "") -> Figure:
    """A constrained-layout figure on its own Agg canvas, titled when a title is given."""
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    if title:
        fig.suptitle(title)
    return fig


def shadow_spans_orbits(case: Case, t0_s: float, t1_s: float) -> list[tuple[float, float]]:
    """(start, end) of each shadow pass in [t0, t1], in orbits, from the exact cylinder edges."""
    period = case.orbit.period_s
    edges = np.r_[t0_s, env.shadow_boundaries(case, t0_s, t1_s), t1_s]
    mids = 0.5 * (edges[:-1] + edges[1:])
    dark = ~env.is_sunlit(case, mids)
    return [(a / period, b / period) for a, b, d in zip(edges[:-1], edges[1:], dark) if d]


def trajectory_figure(trajectory: Trajectory, case: Case, title: str = "") -> Figure:
    """Roll, pitch, yaw and damper angle (deg) against orbits, the Earth's shadow shaded."""
    fig = new_figure((8.0, 7.5), title)
    axes = fig.subplots(4, 1, sharex=True)
    orbits = trajectory.orbits
    series = (("roll (deg)", trajectory.attitude_deg[:, 0]), ("pitch (deg)", trajectory.attitude_deg[:, 1]),
              ("yaw (deg)", trajectory.attitude_deg[:, 2]), ("damper (deg)", trajectory.damper_deg))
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
    return fig


def save_figure(fig: Figure, path, fmt: str = "png", dpi: int = 110) -> None:
    """Write a figure (path may lack the extension: the format is given)."""
    fig.savefig(path, format=fmt, dpi=dpi)


CLIP_MARGIN = 0.15  # fraction of the kept readings' range added above and below a residual panel


def _channel_label(name: str, head: int, component: int) -> str:
    spec = INSTRUMENTS.get(name)
    value = spec.labels[component - 1] if spec is not None and len(spec.labels) >= component else f"{component}"
    return f"head {head} {value}" if spec is not None and len(spec.heads) > 1 else value


def _residual_panel(ax, tables, periods_s, name: str) -> None:
    """O-C of one instrument: a colour per channel (head and angle) and record, the axis scaled to the kept readings;
    edited readings drawn as red crosses at their value, or clipped to the frame edge (open triangles) beyond it;
    the band of +-1 sigma of a reading (the median of the kept readings' own)."""
    several = len(tables) > 1
    kept_values = np.concatenate([t.o_minus_c_deg[(t.instrument == name) & ~t.edited] for t in tables])
    if kept_values.size:
        low, high = float(np.min(kept_values)), float(np.max(kept_values))
        pad = max(CLIP_MARGIN * (high - low), 1e-3)
        low, high = low - pad, high + pad
    else:
        low, high = -1.0, 1.0
    colour = 0
    edited_t, edited_v = [], []
    for k, (table, period) in enumerate(zip(tables, periods_s)):
        rows = table.instrument == name
        channels = dict.fromkeys(zip(table.head[rows].tolist(), table.component[rows].tolist()))
        for head, component in sorted(channels):
            sel = rows & (table.head == head) & (table.component == component)
            kept = sel & ~table.edited
            label = _channel_label(name, head, component) + (f", record {k + 1}" if several else "")
            ax.plot(table.time_s[kept] / period, table.o_minus_c_deg[kept], ".", ms=3.5, ls="none",
                    color=f"C{colour % 10}", label=label)
            colour += 1
            cut = sel & table.edited
            edited_t.append(table.time_s[cut] / period)
            edited_v.append(table.o_minus_c_deg[cut])
    t_cut, v_cut = np.concatenate(edited_t), np.concatenate(edited_v)
    inside = (v_cut >= low) & (v_cut <= high)
    if np.any(inside):
        ax.plot(t_cut[inside], v_cut[inside], "x", ms=6, color="red", ls="none", label="edited")
    for sign, edge, marker in ((1.0, high, "^"), (-1.0, low, "v")):
        beyond = sign * v_cut > sign * edge
        if np.any(beyond):
            ax.plot(t_cut[beyond], np.full(int(np.sum(beyond)), edge), marker, ms=7, mfc="none", color="red",
                    ls="none", clip_on=False, label=f"edited, beyond the frame ({int(np.sum(beyond))})")
    unit = "nT" if name == "magnetometer" else "deg"  # a magnetometer's nT stand in the deg columns
    sigmas = np.concatenate([t.sigma_deg[(t.instrument == name) & ~t.edited] for t in tables])
    if sigmas.size:
        sd = float(np.median(sigmas))
        ax.axhspan(-sd, sd, color="0.9", lw=0, zorder=0, label=f"+-1 sigma of a reading (median, {sd:.3g} {unit})")
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_ylim(low, high)
    ax.set_ylabel(f"{name} O-C ({unit})")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="x-small", borderaxespad=0.0)


def fit_figure(result, tables, periods_s, errors=None, title: str = "") -> Figure:
    """A fit of any record against orbits: O-C residuals (deg) per instrument, a colour per channel, scaled to the
    kept readings; the fitted roll, pitch, yaw with their 1-sigma bands; with a truth the attitude error (orbits,
    (N, 3) deg) within the same bands."""
    instruments = list(dict.fromkeys(name for t in tables for name in t.instrument.tolist()))
    rows = len(instruments) + 1 + (errors is not None)
    fig = new_figure((9.0, 2.3 * rows + 0.6), title)
    axes = np.atleast_1d(fig.subplots(rows, 1, sharex=True))
    for ax, name in zip(axes, instruments):
        _residual_panel(ax, tables, periods_s, name)
    sigmas = list(result.attitude_sigma_deg)
    ax = axes[len(instruments)]
    for k, (record, period) in enumerate(zip(result.records, periods_s)):
        orbits = record.t_s[record.data_start:] / period
        sd = sigmas[k] if k < len(sigmas) and len(sigmas[k]) == len(orbits) else None
        for i, name in enumerate(("roll", "pitch", "yaw")):
            angle = np.degrees(record.x_nodes[record.data_start:, i])
            if sd is not None:
                ax.fill_between(orbits, angle - sd[:, i], angle + sd[:, i], color=f"C{i}", alpha=0.4, lw=0,
                                label="1-sigma" if k == 0 and i == 0 else None)
            ax.plot(orbits, angle, lw=1.0, color=f"C{i}", label=name if k == 0 else None)
    ax.set_ylabel("fitted attitude (deg)")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="x-small", borderaxespad=0.0)
    if errors is not None:
        orbits, err = errors
        for i, name in enumerate(("roll", "pitch", "yaw")):
            axes[-1].plot(orbits, err[:, i], ".-", lw=0.8, ms=3, color=f"C{i}", label=name)
        if len(sigmas) == 1 and len(sigmas[0]) == len(orbits):
            for i in range(3):
                axes[-1].fill_between(orbits, -sigmas[0][:, i], sigmas[0][:, i], color=f"C{i}", alpha=0.15, lw=0,
                                      label="1-sigma" if i == 0 else None)
        axes[-1].set_ylabel("fitted - true (deg)")
        axes[-1].grid(True, lw=0.3)
        axes[-1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="x-small", borderaxespad=0.0)
    axes[-1].set_xlabel("time (orbits)")
    return fig
