"""The truth simulation: CVODES at tight tolerances from near equilibrium, past the transient.

Time t = 0 is the start of the requested span; the run starts `settle_orbits` orbits earlier
at the undisturbed equilibrium so that the transient has died out by t = 0 (see
`SETTLE_ORBITS`).
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import platform
import tempfile
import zipfile
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ggfit.model.cases import Case
from ggfit.model.compiled import cache_dir
from ggfit.model.dynamics import TRUTH_SHADOW_WIDTH_M, Physics, shared_model
from ggfit.model.environment import is_sunlit
from ggfit.model.equilibrium import equilibrium_state
from ggfit.model.satellite import Satellite
from ggfit.simulation.integrators import CVODES_OPTIONS, cvodes_propagate
from ggfit.support.runtime import progress

ENV_NO_TRUTH_CACHE = "GGFIT_NO_TRUTH_CACHE"
TRUTH_CACHE_VERSION = "1"  # bump when the truth's integration (pieces, restarts) changes
SETTLE_ORBITS = 25  # slowest mode (2.4 orbits): 25 orbits leave < 2e-4 deg of the start-up transient (measured)


@dataclass(frozen=True)
class Trajectory:
    """A simulated time history on a grid. States in SI; angles in rad."""

    t_s: np.ndarray  # (N,)
    x: np.ndarray  # (N, 8)
    sunlit: np.ndarray  # (N,) 1 in sunlight, 0 in shadow
    period_s: float

    @property
    def orbits(self) -> np.ndarray:
        return self.t_s / self.period_s

    @property
    def attitude_deg(self) -> np.ndarray:
        """(N, 3) roll, pitch, yaw in degrees."""
        return np.degrees(self.x[:, 0:3])

    @property
    def damper_deg(self) -> np.ndarray:
        return np.degrees(self.x[:, 6])

    def summary_text(self) -> str:
        """Mean and peak |angle| of roll, pitch, yaw and the damper (deg), one row each."""
        angles = {"roll": self.attitude_deg[:, 0], "pitch": self.attitude_deg[:, 1], "yaw": self.attitude_deg[:, 2],
                  "damper": self.damper_deg}
        rows = [f"{'angle':<8}{'mean_deg':>12}{'peak_abs_deg':>14}"]
        rows += [f"{n:<8}{float(np.mean(v)):>12.4f}{float(np.max(np.abs(v))):>14.4f}" for n, v in angles.items()]
        return "\n".join(rows)


def truth_physics(bending_moves_mass: bool = False) -> Physics:
    """The truth's physics: the paper's (rigid, bending on the solar geometry only) with a near-hard shadow edge."""
    return Physics(shadow_width_m=TRUTH_SHADOW_WIDTH_M, bending_moves_mass=bending_moves_mass)


def simulate(
    satellite: Satellite,
    case: Case,
    t_s,
    params=None,
    settle_orbits: float = SETTLE_ORBITS,
    physics: Physics | None = None,
) -> Trajectory:
    """Truth: start at equilibrium settle_orbits before t = 0, integrate by CVODES, sample at t_s."""
    physics = truth_physics() if physics is None else physics
    model = shared_model(satellite, case, physics)
    params = np.zeros(model.n_unknowns) if params is None else np.asarray(params, dtype=float)
    t_s = np.asarray(t_s, dtype=float)
    t_start = -settle_orbits * model.period_s
    x0 = equilibrium_state(model, params[0:3])  # the truth model takes the nine: its bias is the satellite's own
    grid = np.r_[t_start, t_s] if t_s[0] > t_start else t_s
    progress("simulating the truth")
    x = _cached_truth(model, case, x0, t_start, grid, params)
    if t_s[0] > t_start:
        x = x[1:]
    lit = is_sunlit(case, t_s).astype(float)
    return Trajectory(t_s=t_s, x=x, sunlit=lit, period_s=model.period_s)


def _truth_key(model, case: Case, x0, t_start: float, grid, params) -> str:
    """SHA-256 of all a CVODES truth depends on: the model's serialized SX right-hand side, the
    geometry (shadow pieces), start, output times, unknowns, CVODES options, CasADi version, platform."""
    return states_key(model, case, x0, [t_start], grid, params)


def _cached_truth(model, case: Case, x0, t_start: float, grid, params) -> np.ndarray:
    """cvodes_propagate, kept on disk beside the compiled model (`compiled.cache_dir()/truths`).

    A process that simulates a truth already simulated (the same model, geometry, times and
    unknowns: every `ggfit fit --case I`) loads its bytes instead of 0.3-0.45 s of CVODES (see
    `cached_states`). GGFIT_NO_TRUTH_CACHE=1 turns it off.
    """
    return cached_states(_truth_key(model, case, x0, t_start, grid, params), len(grid),
                         lambda: cvodes_propagate(model, x0, t_start, grid, params))


def cached_states(key: str, rows: int, compute) -> np.ndarray:
    """compute() -> (rows, 8) truth states, kept on disk under key (a SHA-256 of all they depend on).

    The file holds the states and their SHA-256; one that does not match (truncated, corrupt) is
    computed again and rewritten, never used; written to a temporary file and renamed.
    GGFIT_NO_TRUTH_CACHE=1 computes every time.
    """
    if os.environ.get(ENV_NO_TRUTH_CACHE, "").strip() not in ("", "0"):
        return compute()
    path = cache_dir() / "truths" / f"{key[:40]}.npz"
    try:
        with np.load(io.BytesIO(path.read_bytes())) as data:
            x = np.array(data["x"])
            if x.shape == (rows, 8) and hashlib.sha256(x.tobytes()).hexdigest() == str(data["sha256"]):
                return x
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        pass
    x = compute()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, prefix=".truth-", suffix=".npz", delete=False) as tmp:
            np.savez(tmp, x=x, sha256=np.array(hashlib.sha256(x.tobytes()).hexdigest()))
        os.chmod(tmp.name, 0o644)
        os.replace(tmp.name, path)
    except OSError:
        pass  # a read-only cache folder: simulate every time
    return x


def states_key(model, case: Case, *arrays) -> str:
    """SHA-256 of a truth computation by CVODES from the model in a geometry and the given arrays (states, times)."""
    parts = [model.f_lit.serialize().encode(), repr(case).encode(), *(np.asarray(a, float).tobytes() for a in arrays),
             repr(sorted(CVODES_OPTIONS.items())).encode(), ca.__version__.encode(), platform.platform().encode(),
             TRUTH_CACHE_VERSION.encode()]
    return hashlib.sha256(b"\0".join(parts)).hexdigest()


def orbit_grid(case: Case, orbits: float, points_per_orbit: int = 200) -> np.ndarray:
    """A uniform time grid over `orbits` orbits starting at t = 0 (s)."""
    count = math.ceil(orbits * points_per_orbit) + 1
    return np.linspace(0.0, orbits * case.orbit.period_s, count)


def trajectory_csv(trajectory, case_label: str, satellite_label: str, settle_orbits: float) -> str:
    """The text of `ggfit simulate`'s trajectory.csv: a commented header, angles in deg, rates in rad/s."""
    header = [
        "# ggfit simulate: true attitude motion (NASA TN D-5592 model, CVODES)",
        f"# case: {case_label}",
        f"# satellite: {satellite_label}",
        (f"# settle_orbits: {settle_orbits:g} "
         f"(start at the undisturbed equilibrium {settle_orbits:g} orbits before t = 0)"),
        f"# period_s: {trajectory.period_s:.6f}",
        "# roll, pitch, yaw: 3-2-1 Euler angles of the body b relative to the orbit frame o;",
        ("# rate_1..3: inertial angular velocity of the main body in b; damper: hinge angle delta; "
         "sunlit: 1 lit, 0 shadow"),
        ("time_s,orbit,roll_deg,pitch_deg,yaw_deg,rate_1_rad_s,rate_2_rad_s,rate_3_rad_s,"
         "damper_deg,damper_rate_rad_s,sunlit"),
    ]
    x = trajectory.x
    rows = []
    for k in range(len(trajectory.t_s)):
        values = (
            trajectory.t_s[k],
            trajectory.orbits[k],
            *np.degrees(x[k, 0:3]),
            *x[k, 3:6],
            math.degrees(x[k, 6]),
            x[k, 7],
        )
        rows.append(",".join(f"{v:.12g}" for v in values) + f",{int(trajectory.sunlit[k])}")
    return "\n".join(header + rows) + "\n"


def case_label(case) -> str:
    """One line naming a case's geometry."""
    return (
        f"{case.name} (node {case.orbit.node_deg:g} deg, sun longitude {case.sun.ecliptic_longitude_deg:g} deg, "
        f"sunline {case.sun_orbit_angle_deg():.1f} deg from the orbit normal)"
    )
