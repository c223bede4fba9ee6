"""The truth simulation: CVODES at tight tolerances from the undisturbed equilibrium `settle_orbits` orbits
before t = 0, the start of the requested span, so that the transient has died out by then."""

from __future__ import annotations

import hashlib
import io
import math
import os
import platform
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ggfit.model.cases import Case
from ggfit.model.compiled import cache_dir
from ggfit.model.dynamics import N_UNKNOWNS, TRUTH_SHADOW_WIDTH_M, Physics, shared_model
from ggfit.model.environment import is_sunlit
from ggfit.model.equilibrium import equilibrium_state
from ggfit.model.satellite import Satellite
from ggfit.simulation.integrators import CVODES_OPTIONS, cvodes_propagate
from ggfit.support.errors import GGFitError
from ggfit.support.files import write_file
from ggfit.support.model_cache import Memo
from ggfit.support.runtime import progress

ENV_NO_TRUTH_CACHE = "GGFIT_NO_TRUTH_CACHE"
SETTLE_ORBITS = 25  # the slowest mode decays in 2.4 orbits: 25 leave < 2e-4 deg of the start-up transient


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


def simulate(satellite: Satellite, case: Case, t_s, params=None, settle_orbits: float = SETTLE_ORBITS,
             physics: Physics | None = None, truths: TruthCache | None = None) -> Trajectory:
    """Truth: start at equilibrium settle_orbits before t = 0, integrate by CVODES, sample at t_s; kept in
    `truths` (default `TRUTHS`), the model built only when it is not there."""
    physics = truth_physics() if physics is None else physics
    truths = TRUTHS if truths is None else truths
    params = np.zeros(N_UNKNOWNS) if params is None else np.asarray(params, dtype=float)
    t_s = np.asarray(t_s, dtype=float)
    t_start = -settle_orbits * case.orbit.period_s
    grid = np.r_[t_start, t_s] if t_s[0] > t_start else t_s

    def compute():
        model = shared_model(satellite, case, physics)
        x0 = equilibrium_state(model, params[0:3])  # the truth model takes the nine: its bias is the satellite's own
        return cvodes_propagate(model, x0, t_start, grid, params)

    progress("simulating the truth")
    x = truths.states(truths.key("simulate", satellite, case, physics, t_start, grid, params), len(grid), compute)
    if t_s[0] > t_start:
        x = x[1:]
    lit = is_sunlit(case, t_s).astype(float)
    return Trajectory(t_s=t_s, x=x, sunlit=lit, period_s=case.orbit.period_s)


# The modules whose code computes a truth: their source is part of every truth's key (no version to bump).
TRUTH_MODULES = ("model/constants.py", "model/cases.py", "model/satellite.py", "model/orbit.py",
                 "model/along_orbit.py", "model/environment.py", "model/dynamics.py", "model/equilibrium.py",
                 "model/unknowns.py", "simulation/integrators.py", "simulation/simulate.py")
_PACKAGE = Path(__file__).resolve().parents[1]


class TruthCache:
    """The truths (CVODES states) of a process: in memory, and on disk under `cache_dir()/truths`.

    A truth is keyed by a SHA-256 of all it depends on (`key`), the source of the modules that compute
    it included, so a change to any invalidates it with no version to bump. A file holds the states and
    their SHA-256; one that does not match is computed again and rewritten, never used.
    GGFIT_NO_TRUTH_CACHE=1 leaves the disk out.
    """

    def __init__(self, size: int = 64):
        self._memory = Memo(size)
        self._code: dict = {}  # file -> SHA-256 of its source, read once

    def key(self, *parts, code=()) -> str:
        """SHA-256 of the parts (objects by repr, arrays by bytes) and of the truth's code (TRUTH_MODULES, code)."""
        files = [_PACKAGE / name for name in TRUTH_MODULES] + [Path(f) for f in code]
        for f in files:
            if f not in self._code:
                self._code[f] = hashlib.sha256(f.read_bytes()).hexdigest()
        blobs = [np.asarray(p, float).tobytes() if isinstance(p, np.ndarray | list) else repr(p).encode()
                 for p in parts]
        blobs += [repr(sorted(CVODES_OPTIONS.items())).encode(), ca.__version__.encode(), sys.platform.encode(),
                  platform.machine().encode()]
        blobs += [self._code[f].encode() for f in files]
        return hashlib.sha256(b"\0".join(blobs)).hexdigest()

    def clear(self) -> None:
        """Forget the truths in memory (those on disk stay), as a new process would."""
        self._memory.clear()

    def states(self, key: str, rows: int, compute, columns: int = 8) -> np.ndarray:
        """compute() -> (rows, columns) states, kept under key in memory and on disk (a copy each call)."""
        return self._memory.get((key, rows), lambda: self._on_disk(key, (rows, columns), compute)).copy()

    @staticmethod
    def _on_disk(key: str, shape: tuple, compute) -> np.ndarray:
        if os.environ.get(ENV_NO_TRUTH_CACHE, "").strip() not in ("", "0"):
            return compute()
        path = cache_dir() / "truths" / f"{key[:40]}.npz"
        try:
            with np.load(io.BytesIO(path.read_bytes())) as data:
                x = np.array(data["x"])
                if x.shape == shape and hashlib.sha256(x.tobytes()).hexdigest() == str(data["sha256"]):
                    return x
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
            pass
        x = compute()

        def write(tmp):
            with open(tmp, "wb") as out:
                np.savez(out, x=x, sha256=np.array(hashlib.sha256(x.tobytes()).hexdigest()))

        try:
            write_file(path, write)
        except (OSError, GGFitError):
            pass  # a read-only cache folder: simulate every time
        return x


TRUTHS = TruthCache()  # this process's truths (simulate's default)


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
        values = (trajectory.t_s[k], trajectory.orbits[k], *np.degrees(x[k, 0:3]), *x[k, 3:6], math.degrees(x[k, 6]),
                  x[k, 7])
        rows.append(",".join(f"{v:.12g}" for v in values) + f",{int(trajectory.sunlit[k])}")
    return "\n".join(header + rows) + "\n"


def case_label(case) -> str:
    """One line naming a case's geometry."""
    return (f"{case.name} (node {case.orbit.node_deg:g} deg, sun longitude {case.sun.ecliptic_longitude_deg:g} deg, "
            f"sunline {case.sun_orbit_angle_deg():.1f} deg from the orbit normal)")
