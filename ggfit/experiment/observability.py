"""Observability of the unknowns from a schedule of readings (TN D-5592, "Observability").

The paper's test is that H'H (its "HH^T") be nonsingular. H is the exact weighted Jacobian of the readings (rows
over each reading's standard deviation) with respect to the chosen unknowns [and the eight initial states if free],
at the reference trajectory of p = 0 (the paper's first iteration) on a simulated record's schedule, or at a fit's
solution (`at=`). Columns are in the nominal scales of `unknowns.py` for the rank and condition, so the tolerance
compares like with like; the Cramer-Rao standard deviations sqrt(diag((H'H)^-1)) are in deg, m, Wb m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ggfit.estimation.fit import RANK_TOLERANCE, FitOptions, Fitter
from ggfit.estimation.measurements import Readings
from ggfit.experiment.twin import fit_observations, given_case, named_satellite
from ggfit.io import checks
from ggfit.model.cases import CASES, Case, with_geometry
from ggfit.model.satellite import ACTUAL
from ggfit.model.unknowns import NAMES, PAPER, UNKNOWNS
from ggfit.simulation.observe import simulate_record
from ggfit.support.errors import GGFitError


def row_labels(readings: Readings) -> tuple[np.ndarray, np.ndarray]:
    """(time_s, instrument) of each scalar reading, in the order of `Readings.stacked`."""
    times, names = [], []
    for g in readings.groups:
        times.append(np.repeat(g.t_s, g.dim))
        names += [g.key[0]] * (len(g.t_s) * g.dim)
    return np.concatenate(times), np.array(names)


def cramer_rao(h_scaled: np.ndarray) -> np.ndarray:
    """sqrt(diag((H'H)^-1)) in the nominal scales; inf where H'H is singular."""
    s = np.linalg.svd(h_scaled, compute_uv=False)
    if s.size == 0 or s[-1] < RANK_TOLERANCE * s[0] or h_scaled.shape[0] < h_scaled.shape[1]:
        return np.full(h_scaled.shape[1], math.inf)
    return np.sqrt(np.clip(np.diag(np.linalg.inv(h_scaled.T @ h_scaled)), 0, None))


@dataclass(frozen=True)
class Part:
    """The information one instrument or one orbit of readings contributes."""

    label: str
    rows: int
    trace: float  # trace of H_part' H_part, columns in nominal scales
    share: float  # trace / trace of the whole H
    cr_alone: np.ndarray  # CR std (display units) with this part alone; inf if it alone is rank deficient


@dataclass(frozen=True)
class ObservabilityReport:
    case_name: str
    gamma_deg: float  # sunline's angle to the orbit normal
    instruments: tuple
    initial_state: str
    names: tuple  # z columns
    units: tuple
    h: np.ndarray  # weighted exact H, SI columns (readings x z)
    rank: int
    singular_values: np.ndarray  # of H in nominal scales
    condition: float
    # ((singular value, {name: component}), ...) of the smallest singular values, unit vectors in nominal scales
    weak_directions: tuple
    correlation: np.ndarray
    cr_std: np.ndarray  # display units (deg, m, Wb m); inf where unobservable
    by_instrument: tuple = ()
    by_orbit: tuple = ()
    satellite: str = "assumed"  # the fitting satellite as named: a Table 1 preset, a file, or "given"
    truth_satellite: str = "actual"  # the satellite the record was simulated from, named likewise

    @property
    def full_rank(self) -> bool:
        return self.rank == len(self.names)

    def to_json(self) -> dict:
        def num(v):
            v = float(v)
            return v if math.isfinite(v) else None

        def part(p: Part):
            return {"label": p.label, "rows": p.rows, "trace": num(p.trace), "share": num(p.share),
                    "cr_alone": {n: num(v) for n, v in zip(self.names, p.cr_alone)}}

        return {"case": self.case_name, "satellite": self.satellite, "truth_satellite": self.truth_satellite,
                "gamma_deg": self.gamma_deg,
                "instruments": list(self.instruments), "initial_state": self.initial_state,
                "unknowns": list(self.names), "units": list(self.units), "readings": int(self.h.shape[0]),
                "rank": self.rank, "rank_tolerance": RANK_TOLERANCE,
                "singular_values": [float(s) for s in self.singular_values], "condition": num(self.condition),
                "weak_directions": [{"singular_value": float(s), "direction": {k: float(v) for k, v in d.items()}}
                                    for s, d in self.weak_directions],
                "cramer_rao_std": {n: num(v) for n, v in zip(self.names, self.cr_std)},
                "correlation": [[num(v) for v in row] for row in self.correlation],
                "by_instrument": [part(p) for p in self.by_instrument],
                "by_orbit": [part(p) for p in self.by_orbit]}

    def text(self) -> str:
        lines = [
            (f"case {self.case_name}, satellite {self.satellite}: sunline {self.gamma_deg:.1f} deg from the orbit "
             f"normal; instruments {','.join(self.instruments)}; initial state {self.initial_state}; record "
             f"simulated from the truth satellite {self.truth_satellite}"),
            (f"{self.h.shape[0]} scalar readings, {len(self.names)} unknowns: rank {self.rank} (tolerance "
             f"{RANK_TOLERANCE:g} relative, nominal scales), condition {self.condition:.4g}"),
            "singular values (nominal scales): " + " ".join(f"{s:.3g}" for s in self.singular_values),
            "",
            f"{'unknown':<10}{'CR std':>12}  unit",
        ]
        for n, v, u in zip(self.names, self.cr_std, self.units):
            lines.append(f"{n:<10}{v:>12.4g}  {u}")
        lines += ["", "weakest directions (unit vectors in nominal scales; components > 0.1):"]
        for s, d in self.weak_directions:
            comps = " ".join(f"{v:+.2f} {k}" for k, v in sorted(d.items(), key=lambda kv: -abs(kv[1])) if abs(v) > 0.1)
            lines.append(f"  s = {s:.3g}: {comps}")
        k = len(self.names)
        lines += ["", "correlation:", " " * 10 + "".join(f"{n:>9}" for n in self.names)]
        for n, row in zip(self.names, self.correlation):
            lines.append(f"{n:<10}" + "".join(f"{v:>9.3f}" for v in row[:k]))
        for title, parts in (("by instrument", self.by_instrument), ("by orbit", self.by_orbit)):
            lines += ["", f"information {title} (share of trace H'H in nominal scales; CR std with that part alone):"]
            lines.append(f"{'part':<12}{'rows':>6}{'share':>8}" + "".join(f"{n:>10}" for n in self.names))
            for p in parts:
                lines.append(f"{p.label:<12}{p.rows:>6}{p.share:>8.3f}" + "".join(f"{v:>10.3g}" for v in p.cr_alone))
        return "\n".join(lines)


def _part(label, h_scaled, rows, total, display_over_scale) -> Part:
    hp = h_scaled[rows]
    tr = float(np.sum(hp**2))
    return Part(label, int(np.sum(rows)), tr, tr / total if total > 0 else math.nan,
                cramer_rao(hp) * display_over_scale)


def report_from_fitter(fitter: Fitter, case: Case, instruments, params=None, x_nodes=None,
                       n_weak: int = 3) -> ObservabilityReport:
    """The report for a built Fitter, at (params, x_nodes) or at the reference of params (default p = 0)."""
    params = np.zeros(fitter.n_params) if params is None else np.asarray(params, dtype=float)
    x_nodes = fitter.reference(params) if x_nodes is None else x_nodes
    h = fitter.jacobian(x_nodes, params)
    scales = fitter.nominal_scales()
    names = fitter.z_names()
    known = [UNKNOWNS[NAMES.index(n)] if n in NAMES else None for n in names]  # None: an initial state
    factor = np.array([1.0 if u is None else u.factor for u in known])  # SI to display units
    units = ["rad or rad/s" if u is None else u.unit for u in known]
    hs = h * scales[None, :]
    _, s, vt = np.linalg.svd(hs, full_matrices=False)
    rank = int(np.sum(s >= RANK_TOLERANCE * s[0]))
    condition = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
    weak = tuple(
        (float(s[j]), {n: float(v) for n, v in zip(names, vt[j])})
        for j in range(len(s) - 1, max(len(s) - 1 - n_weak, -1), -1)
    )
    display_over_scale = scales * factor
    cr = cramer_rao(hs) * display_over_scale
    if np.all(np.isfinite(cr)):
        cov = np.linalg.inv(hs.T @ hs)
        sd = np.sqrt(np.diag(cov))
        corr = cov / np.outer(sd, sd)
    else:
        corr = np.full((len(names), len(names)), math.nan)
    total = float(np.sum(hs**2))
    t_rows, inst_rows = (np.concatenate(c) for c in zip(*(row_labels(r.readings) for r in fitter.records)))
    by_inst = tuple(_part(name, hs, inst_rows == name, total, display_over_scale) for name in dict.fromkeys(inst_rows))
    orbit = np.floor(t_rows / case.orbit.period_s).astype(int)
    by_orbit = tuple(_part(f"orbit {k}", hs, orbit == k, total, display_over_scale) for k in np.unique(orbit))
    return ObservabilityReport(case_name=case.name, gamma_deg=float(case.sun_orbit_angle_deg()),
                               instruments=tuple(instruments), initial_state=fitter.options.initial_state,
                               names=tuple(names), units=tuple(units), h=h, rank=rank, singular_values=s,
                               condition=condition, weak_directions=weak, correlation=corr, cr_std=cr,
                               by_instrument=by_inst, by_orbit=by_orbit)


def observability_report(case, instruments=("sun",), unknowns=PAPER, initial_state: str = "steady",
                         count: int = 100, seed: int = 1, at=None, satellite=None,
                         truth="actual") -> ObservabilityReport:
    """Observability of `unknowns` (as --unknowns or indices) from the readings of `instruments` on a record of `case`
    (a Case, a preset's name or a TOML file) simulated as `ggfit fit` does, from `truth` (default Table 1 actual, as
    fit --truth-satellite) with seed: H at the reference of p = 0 of the fitting model on `satellite`, or at `at`, a
    FitResult on the same record. satellite, truth: a Satellite, a Table 1 preset's name or a TOML file (satellite
    default Table 1 assumed)."""
    case = given_case(case)
    instruments = checks.labelled("instruments", checks.instruments, instruments)
    unknowns = checks.labelled("unknowns", checks.unknowns, unknowns)
    fitting, named = named_satellite(satellite)
    simulated, truth_named = named_satellite(truth, "truth") if truth is not None else (ACTUAL, "actual")
    record, _ = simulate_record(simulated, case, instruments, seed, count)
    options = FitOptions(method="quasilinearization", unknowns=tuple(unknowns), initial_state=initial_state)
    fitter = fit_observations([case], [record], instruments, options, satellite=fitting)
    report = (report_from_fitter(fitter, case, instruments) if at is None
              else report_from_fitter(fitter, case, instruments, at.params, at.x_nodes))
    return replace(report, satellite=named, truth_satellite=truth_named)


@dataclass(frozen=True)
class GammaSweep:
    gammas_deg: np.ndarray
    names: tuple
    condition: np.ndarray  # (G,)
    rank: np.ndarray  # (G,)
    cr_std: np.ndarray  # (G, k) display units
    units: tuple = ()  # of each unknown's CR std, as the single report's (deg, m, Wb m)
    satellite: str = "assumed"  # the fitting satellite and the truth, named as the single report names them
    truth_satellite: str = "actual"

    def to_json(self) -> dict:
        return {"satellite": self.satellite, "truth_satellite": self.truth_satellite,
                "gamma_deg": self.gammas_deg.tolist(), "unknowns": list(self.names), "units": list(self.units),
                "condition": [float(c) if math.isfinite(c) else None for c in self.condition],
                "rank": self.rank.tolist(),
                "cramer_rao_std": {n: [float(v) if math.isfinite(v) else None for v in self.cr_std[:, j]]
                                   for j, n in enumerate(self.names)}}

    def text(self) -> str:
        lines = [f"satellite {self.satellite}; record simulated from the truth satellite {self.truth_satellite}",
                 f"{'gamma_deg':>10}{'rank':>6}{'condition':>12}" + "".join(f"{n:>10}" for n in self.names)]
        for g, r, c, row in zip(self.gammas_deg, self.rank, self.condition, self.cr_std):
            lines.append(f"{g:>10.1f}{r:>6d}{c:>12.4g}" + "".join(f"{v:>10.3g}" for v in row))
        if self.units:
            lines.append("CR std in " + ", ".join(f"{n} {u}" for n, u in zip(self.names, self.units)))
        return "\n".join(lines)


def parse_gammas(text: str) -> list[float]:
    """'30,60,90' -> sunline angles to the orbit normal (deg), each in 0..180."""
    try:
        gammas = [float(g) for g in text.split(",") if g.strip()]
    except ValueError:
        raise GGFitError(f"--gamma: expected comma-separated numbers, got {text!r}") from None
    if not gammas or not all(0.0 <= g <= 180.0 for g in gammas):
        raise GGFitError(f"--gamma: angles must lie in 0..180 deg, got {text!r}")
    return gammas


def sweep_case(base: Case, gamma_deg: float) -> Case:
    """base with the node at 90 - gamma, the sun along x (longitude 0): the polar orbit's normal (sin node,
    -cos node, 0) is then gamma from the sunline."""
    return with_geometry(base, node_deg=90.0 - gamma_deg, sun_longitude_deg=0.0)


def gamma_sweep(gammas_deg, unknowns=PAPER, instruments=("sun",), base: Case | None = None, count: int = 100,
                seed: int = 1, initial_state: str = "steady", satellite=None, truth="actual") -> GammaSweep:
    """Condition number and CR std of each unknown against gamma (sunline to orbit normal), the fitting model on
    satellite, the record simulated from truth (as `observability_report`)."""
    base = CASES["I"] if base is None else base
    gammas = np.asarray(gammas_deg, dtype=float)
    reports = [observability_report(sweep_case(base, g), instruments, unknowns, initial_state, count, seed,
                                    satellite=satellite, truth=truth) for g in gammas]
    return GammaSweep(gammas, tuple(reports[-1].names), np.array([r.condition for r in reports]),
                      np.array([r.rank for r in reports], dtype=int), np.array([r.cr_std for r in reports]),
                      tuple(reports[-1].units), reports[-1].satellite, reports[-1].truth_satellite)


__all__ = ["GammaSweep", "ObservabilityReport", "Part", "cramer_rao", "gamma_sweep", "observability_report",
           "parse_gammas", "report_from_fitter", "sweep_case"]
