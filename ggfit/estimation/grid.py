"""The node grid of the fit: observation times, shadow boundaries, at most 0.3 rad apart.

Nodes sit at every observation time (the paper's schedule: one every 0.3 rad of arc) and at every shadow entry
and exit, so each interval is wholly lit or wholly dark.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ggfit.estimation.measurements import Readings
from ggfit.model import environment as env
from ggfit.model.cases import Case
from ggfit.model.constants import OBSERVATION_ARC_RAD
from ggfit.simulation.integrators import Stepping
from ggfit.support.arrays import unique_sorted

MERGE_S = 1e-3  # nodes closer than this are one node (s)


@dataclass(frozen=True, kw_only=True)
class Discretization:
    """How every record is integrated, by either method (the fields both method values share)."""

    # one Dormand-Prince 5 step per <= 0.3 rad interval: within 2e-4 deg of CVODES over five orbits (test_physics)
    scheme: str = "dp5"
    steps_per_interval: int = 1
    settle_orbits: float = 20.0  # unobserved orbits before the data for `steady` (< 0.001 deg transient)

    def __post_init__(self):
        self.stepping  # noqa: B018 (checks the scheme and the steps)

    @property
    def stepping(self) -> Stepping:
        """How every interval (and the last FINE_ORBITS of the settle) is integrated."""
        return Stepping(self.scheme, self.steps_per_interval)


@dataclass(frozen=True)
class Grid:
    t_s: np.ndarray  # (N,) node times
    lit: np.ndarray  # (N-1,) sunlit fraction on each interval (0 or 1)
    group_nodes: tuple  # per readings group, (K,) node index of each reading
    data_start: int  # index of the first node at or after the first reading


def build_grid(case: Case, readings: Readings) -> Grid:
    """Nodes from the first reading to the last."""
    times = readings.times
    t_start, t_end = float(times[0]), float(times[-1])
    n = case.orbit.mean_motion_rad_s
    count = max(1, math.ceil((t_end - t_start) * n / OBSERVATION_ARC_RAD - 1e-9))
    base = np.linspace(t_start, t_end, count + 1)
    edges = env.shadow_boundaries(case, t_start, t_end)
    merged = np.sort(np.r_[base, times, edges])
    keep = np.r_[True, np.diff(merged) > MERGE_S]
    nodes = merged[keep]
    for tk in times:  # readings land exactly on a node
        nodes[np.argmin(np.abs(nodes - tk))] = tk
    nodes = unique_sorted(nodes)
    mid = 0.5 * (nodes[:-1] + nodes[1:])
    lit = env.is_sunlit(case, mid).astype(float)
    group_nodes = tuple(np.searchsorted(nodes, g.t_s) for g in readings.groups)
    for g, idx in zip(readings.groups, group_nodes):
        assert np.allclose(nodes[idx], g.t_s)
    return Grid(t_s=nodes, lit=lit, group_nodes=group_nodes, data_start=int(np.searchsorted(nodes, times[0])))
