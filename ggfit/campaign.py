"""Campaigns: many simulated fits of one kind, on Dask or in this process, into one CSV table (docs/campaigns.md).

A campaign is seeds x cases x truths x instrument sets x unknown sets (`CampaignSpec`); `fit_row` runs one
`FitSpec` (observe the truth with the seed, fit, compare) into one row of the `Table`. Within a group (everything
but the seed) each process reuses the truth and the built fit, and every fit starts from the estimate of the
group's first seed (its "pilot", fitted from zero), so a row does not depend on the worker or the order.
Truths: "actual" (Table 1, attitude errors only), "assumed" (the fitting satellite, unknowns zero) and "hidden:N"
(`perturbed.draw` of the fitting satellite); against the last two, z = (estimate - truth) / stderr too.
"""

from __future__ import annotations

import contextlib
import csv
import importlib.util
import io
import logging
import math
import os
import signal
import socket
import sys
import time
import tomllib
import zlib
from collections import Counter
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np

from ggfit.estimation.editing import DEFAULT_EDIT_SIGMA
from ggfit.estimation.fit import FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.estimation.multistart import explore_minima
from ggfit.experiment.fit_file import sha256_text
from ggfit.experiment.twin import (
    ANGLES,
    compare,
    error_stats,
    fit_readings,
    observe_truth,
    record_error_deg,
    truth_from,
)
from ggfit.io import checks
from ggfit.io.config import dumps, parse_satellite
from ggfit.io.record_checks import RecordLimits, check_schedule_span
from ggfit.model import compiled
from ggfit.model.cases import CASES
from ggfit.model.instruments import INSTRUMENTS, parse_instruments
from ggfit.model.perturbed import draw, reading_biases, true_unknowns, truth_sensitivity
from ggfit.model.satellite import ACTUAL, ASSUMED, SATELLITES, Satellite
from ggfit.model.unknowns import N_PAPER, NAMES, PAPER_FACTORS, UNKNOWNS, parse_unknowns
from ggfit.simulation.observe import schedule, sun_in_body
from ggfit.simulation.simulate import simulate
from ggfit.support.errors import GGFitError
from ggfit.support.progress import Progress
from ggfit.support.runtime import check_interrupted, interrupt_signal

HIDDEN = "hidden:"  # "hidden:N": the satellite perturbed.draw(fitting satellite, N)
AXES = ANGLES
TIMING_COLUMNS = ("wall_s", "cpu_s")  # differ from run to run; everything else is reproducible
CONNECT_TIMEOUT_S = 5  # a scheduler's address that answers nothing in this time is refused
CHECK_COLUMN = "row_crc32"  # the table's last column: CRC-32 of the rest of the line (Table)
# Forked on Linux, a local cluster's workers inherit the compiled model and each group's built fit (its first seed is
# fitted here first); elsewhere (macOS, Windows) forking a threaded process is unsafe, so they are spawned.
WORKER_START_METHOD = "fork" if sys.platform.startswith("linux") else "spawn"
WORKER_CONFIG = {
    "distributed.worker.multiprocessing-method": WORKER_START_METHOD,
    "distributed.worker.profile.enabled": False,  # its sampling thread takes the GIL every 10 ms of every fit
    "distributed.worker.preload": ["ggfit.campaign"],  # dask_setup: a spawned worker is quiet on Ctrl-C too
}


@dataclass(frozen=True)
class FitSpec:
    """One fit of a campaign."""

    case: str
    instruments: str  # comma-separated, e.g. "sun,horizon"
    unknowns: str  # as --unknowns, e.g. "alpha,d,m"
    seed: int
    count: int = 100
    initial_state: str = "steady"
    truth: str = "actual"  # actual, assumed or hidden:N
    pilot_seed: int | None = None  # the group's first seed, whose estimate starts the others
    consider: bool = False  # also the consider standard errors (cse_, zc_ columns)
    satellite: str = "assumed"  # the fitting satellite: a Table 1 preset, or the file it was read from
    satellite_toml: str = ""  # a file's satellite as config.dumps writes it (a worker needs no file); "" a preset
    edit_sigma: float | None = DEFAULT_EDIT_SIGMA  # sigma editing's k, as fit --edit-sigma; None: every reading kept

    @property
    def group(self) -> str:
        own = "" if self.satellite == "assumed" else f" satellite={self.satellite}"
        if self.satellite_toml:  # the content too: an edited file is another group
            own += f"@{sha256_text(self.satellite_toml)[:12]}"
        own += "" if self.edit_sigma is None else f" edit_sigma={self.edit_sigma:g}"  # off: no editing named
        return (f"case={self.case} instruments={self.instruments} unknowns={self.unknowns} count={self.count} "
                f"initial={self.initial_state} truth={self.truth}" + (" consider" if self.consider else "") + own)

    @property
    def cases(self) -> tuple:
        """The geometries of the fit's records: one, or several for a joint fit ("II+I")."""
        return tuple(self.case.split("+"))

    @property
    def key(self) -> str:
        return f"{self.group} seed={self.seed}"


@dataclass(frozen=True)
class CampaignSpec:
    cases: tuple = ("I",)  # each a case, or cases joined by "+" for a joint fit
    instruments: tuple = ("sun",)  # instrument sets, each comma-separated
    unknowns: tuple = ("alpha,d,m",)
    seeds: tuple = (1, 2, 3)
    count: int = 100  # observation times per record
    initial_state: str = "steady"
    truth: tuple = ("actual",)  # truths (parse_truths); a string is parsed
    consider: bool = False
    satellite: str = "assumed"  # the fitting satellite, as fit --satellite: a Table 1 preset or a TOML file
    edit_sigma: float | str | None = DEFAULT_EDIT_SIGMA  # as fit --edit-sigma: k, or None / "off" for no editing

    def __post_init__(self):
        """Every value checked by the checks the command line and the API use (io.checks), each named."""
        if isinstance(self.truth, str) or (isinstance(self.truth, (list, tuple))
                                           and all(isinstance(t, str) for t in self.truth)):
            text = self.truth if isinstance(self.truth, str) else ",".join(self.truth)
            object.__setattr__(self, "truth", parse_truths(text))
        if not isinstance(self.satellite, str):
            raise GGFitError(f"campaign: satellite: expected a preset's name or a TOML file, got "
                             f"{checks.shown(self.satellite)}")
        object.__setattr__(self, "_fitting", _named("satellite", checks.satellite, self.satellite))
        if self.satellite.lower() in SATELLITES:
            object.__setattr__(self, "satellite", self.satellite.lower())
        for name, check in (("cases", lambda v: checks.name_list(v, "case")),
                            ("instruments", lambda v: checks.name_list(v, "instrument set")
                             if isinstance(v, (list, tuple)) else (v,)),
                            ("unknowns", lambda v: checks.name_list(v, "unknown set") if isinstance(v, (list, tuple))
                             else (v,)),
                            ("seeds", checks.seeds), ("count", checks.count), ("consider", checks.flag),
                            ("edit_sigma", checks.edit_sigma)):
            object.__setattr__(self, name, _named(name, check, getattr(self, name)))
        for group in (*self.instruments, *self.unknowns):
            if not isinstance(group, str):
                raise GGFitError(f"campaign: expected sets as texts like 'sun,horizon', got {group!r}")
        for joint in self.cases:
            for case in joint.split("+"):
                if case not in CASES:
                    raise GGFitError(f"campaign: unknown case {case!r} in {joint!r}; one of {', '.join(CASES)}, "
                                     "or several joined by + for a joint fit")
                check_schedule_span(CASES[case], self.count, RecordLimits(), "give a smaller count")  # as fit
        for group in self.instruments:
            if not group or any(n not in INSTRUMENTS for n in group.split(",")):
                raise GGFitError(f"campaign: instrument set {group!r}: use names from {', '.join(INSTRUMENTS)}")
        for text in self.unknowns:
            parse_unknowns(text)
        if self.initial_state not in ("steady", "free"):
            raise GGFitError(f"campaign: initial state must be steady or free, not {self.initial_state!r}")
        if not self.truth:
            raise GGFitError("campaign: give at least one truth")
        for name in self.truth:
            check_truth_name(name)

    def fits(self) -> list[FitSpec]:
        first = min(self.seeds)
        text = "" if self.satellite in SATELLITES else dumps(self._fitting, "the fitting satellite")  # as the fit JSON
        return [FitSpec(case, inst, unk, seed, self.count, self.initial_state, truth, pilot_seed=first,
                        consider=self.consider, satellite=self.satellite, satellite_toml=text,
                        edit_sigma=self.edit_sigma)
                for case in self.cases for truth in self.truth for inst in self.instruments for unk in self.unknowns
                for seed in self.seeds]

    @property
    def has_truth_vector(self) -> bool:
        return any(name != "actual" for name in self.truth)


def parse_truths(text: str) -> tuple:
    """'actual', 'assumed', 'hidden:N' or 'hidden:N-M', comma-separated -> truth names (each checked)."""
    names = []
    for part in (p.strip() for p in str(text).split(",") if p.strip()):
        if part.startswith(HIDDEN):
            names += [f"{HIDDEN}{n}" for n in _named("hidden satellites", checks.seeds, part.removeprefix(HIDDEN))]
        else:
            names.append(part)
    for name in names:
        check_truth_name(name)
    if repeated := sorted({name for name in names if names.count(name) > 1}):
        raise GGFitError(f"campaign: truth: give each truth once (each would be fitted twice and counted twice), "
                         f"{', '.join(repeated)} repeated in {checks.shown(text)}")
    return tuple(names)


@dataclass
class Workspace:
    """What one process keeps between a campaign's fits (each Dask worker its own; trajectories: `simulate.TRUTHS`)."""

    fitters: dict = field(default_factory=dict)  # (group, readings' layout) -> the built Fitter
    pilots: dict = field(default_factory=dict)  # (group, pilot seed) -> its estimate (None if it failed)
    hidden: dict = field(default_factory=dict)  # (N, satellite) -> perturbed.draw(satellite, N), or why not physical
    satellites: dict = field(default_factory=dict)  # a FitSpec's satellite_toml -> the Satellite

    def clear(self) -> None:
        """Forget everything, as a new process would."""
        for kept in (self.fitters, self.pilots, self.hidden, self.satellites):
            kept.clear()


WORKSPACE = Workspace()


def _hidden(name: str, satellite: Satellite) -> tuple:
    """perturbed.draw(satellite, N), once per process; GGFitError (its rows "refused: ...") if the draw is not
    physical (a nearly planar satellite can draw moments that break the triangle inequality)."""
    number, hidden = int(name.removeprefix(HIDDEN)), WORKSPACE.hidden
    key = (number, satellite)
    if key not in hidden:
        try:
            hidden[key] = draw(satellite, number)
        except GGFitError as exc:
            hidden[key] = GGFitError(f"truth {name}: the drawn satellite is not physical: {exc}")
    if isinstance(hidden[key], GGFitError):
        raise hidden[key]
    return hidden[key]


def fitting_satellite(spec: FitSpec) -> Satellite:
    """The satellite a fit's model is built on (its unknowns added): a Table 1 preset, or the spec's TOML text."""
    if not spec.satellite_toml:
        return SATELLITES[spec.satellite]
    kept = WORKSPACE.satellites
    if spec.satellite_toml not in kept:
        kept[spec.satellite_toml] = parse_satellite(spec.satellite_toml, spec.satellite)
    return kept[spec.satellite_toml]


def check_truth_name(name: str) -> None:
    """GGFitError naming the choices unless name is actual, assumed or hidden:N."""
    if name not in ("actual", "assumed") and not (name.startswith(HIDDEN) and name.removeprefix(HIDDEN).isdigit()):
        raise GGFitError(f"campaign: truth must be actual, assumed or hidden:N (a drawn satellite), not {name!r}")


def truth_satellite(name: str, fitting: Satellite = ASSUMED) -> Satellite:
    """The satellite a truth name simulates: actual, the fitting satellite (assumed), or one drawn from it."""
    check_truth_name(name)
    if name.startswith(HIDDEN):
        return _hidden(name, fitting)[0]
    return ACTUAL if name == "actual" else fitting


def true_values(name: str, selection, fitting: Satellite = ASSUMED) -> np.ndarray | None:
    """The truth's value (SI) of each chosen unknown, or None (Table 1 actual has no vector of the unknowns);
    NaN for a chosen unknown the truth does not define."""
    if name == "actual":
        return None
    if name == "assumed":
        return np.zeros(len(selection))
    satellite, drawn = _hidden(name, fitting)
    nine = true_unknowns(satellite, fitting)  # alpha: the tilt of its principal axes from the fitting satellite's
    return np.array([nine[i] if i < len(nine) else drawn.get(NAMES[i], math.nan) for i in selection])


def moving_truth_covariance(analysis, selection, satellite: Satellite, fitting: Satellite = ASSUMED) -> np.ndarray:
    """(k, k) covariance of the chosen unknowns' error against true_unknowns(satellite, fitting), whose truth moves
    with the considered rows by T = d true_unknowns / d row (perturbed.truth_sensitivity): P + (S + T) C (S + T)'
    (the consider covariance P + S C S' holds the truth still, but alpha's truth, the principal tilt, moves with the
    rows that move the estimate). A reading bias, a reflectivity and a bending radius move no mass, so no truth."""
    k = len(selection)
    rows = [j for j, q in enumerate(analysis.quantities)
            if q.row is not None and not q.name.startswith(("reflectivity_", "bending_"))]
    nine = [p for p, i in enumerate(selection) if i < N_PAPER]
    moved = analysis.sensitivity[:k].copy()
    t = truth_sensitivity(satellite, [analysis.quantities[j].name for j in rows], fitting)
    moved[np.ix_(nine, rows)] += t[[selection[p] for p in nine]]
    return analysis.noise_covariance[:k, :k] + (moved * analysis.sigmas**2) @ moved.T


def _named(name: str, check, value):
    """check(value), its GGFitError as 'campaign: NAME: ...'."""
    return checks.labelled(f"campaign: {name}", check, value)


def load_spec(path) -> CampaignSpec:
    """A CampaignSpec from TOML, its keys the fields; truth a text as --truth or a list, satellite relative to the
    spec's folder."""
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise GGFitError(f"{path}: not valid TOML ({exc})") from None
    known = {f.name for f in fields(CampaignSpec)}
    if unknown := sorted(set(data) - known):
        raise GGFitError(f"{path}: unknown keys {', '.join(unknown)}; known: {', '.join(sorted(known))}")
    try:
        if isinstance(data.get("truth"), list):
            data["truth"] = ",".join(str(t) for t in data["truth"])
        if "truth" in data and not isinstance(data["truth"], str):
            raise GGFitError(f"campaign: truth: expected a text like 'actual,hidden:1-3' or a list, got "
                             f"{checks.shown(data['truth'])}")
        if "initial_state" in data and not isinstance(data["initial_state"], str):
            raise GGFitError(f"campaign: initial_state: must be steady or free, got {checks.shown(data['initial_state'])}")
        for name in ("instruments", "unknowns"):
            if name in data:
                data[name] = _sets(name, data[name])
        if isinstance(data.get("satellite"), str) and data["satellite"].lower() not in SATELLITES:
            data["satellite"] = str(Path(path).parent / data["satellite"])  # a file beside the spec, as a case's
        return CampaignSpec(**data)
    except GGFitError as exc:
        raise GGFitError(f"{path}: {exc}") from None


def _sets(name: str, value) -> tuple:
    """A spec's instrument or unknown sets: one text, or a list of texts or of lists of names."""
    if isinstance(value, str):
        return (value,)
    if isinstance(value, list) and value and all(
            isinstance(v, str) or (isinstance(v, list) and v and all(isinstance(n, str) for n in v)) for v in value):
        return tuple(v if isinstance(v, str) else ",".join(v) for v in value)
    example = "sun,horizon" if name == "instruments" else "alpha,d,m"
    raise GGFitError(f"campaign: {name}: expected a text or a list of sets like '{example}', got "
                     f"{checks.shown(value)}")


def spec_from(path=None, cases: str | None = None, instruments=None, unknowns=None, seeds: str | None = None,
              count: int | None = None, initial_state: str | None = None, truth: str | None = None,
              consider: bool | None = None, satellite: str | None = None,
              edit_sigma: str | float | None = None) -> CampaignSpec:
    """The spec of `ggfit campaign`: the TOML at path (default CampaignSpec()), each flag not None over it;
    edit_sigma as --edit-sigma takes it (k or 'off')."""
    spec = load_spec(path) if path else CampaignSpec()
    given = {
        "cases": _named("--cases", lambda v: checks.name_list(v, "case"), cases) if cases is not None else None,
        "instruments": tuple(",".join(parse_instruments(s)) for s in instruments) if instruments else None,
        "unknowns": tuple(unknowns) if unknowns else None,
        "seeds": _named("--seeds", checks.seeds, seeds) if seeds is not None else None,
        "count": count, "initial_state": initial_state, "truth": parse_truths(truth) if truth else None,
        "consider": consider, "satellite": satellite,
    }
    spec = replace(spec, **{k: v for k, v in given.items() if v is not None})
    if edit_sigma is not None:  # 'off' is given too, as None
        spec = replace(spec, edit_sigma=_named("--edit-sigma", checks.edit_sigma, edit_sigma))
    return spec


def _truth(spec: FitSpec, case_name: str):
    """(truth on the schedule, its sun vectors in the body frame) in one geometry, both from the truth cache."""
    case, satellite = CASES[case_name], truth_satellite(spec.truth, fitting_satellite(spec))
    truth = simulate(satellite, case, schedule(case, spec.count))
    return truth, sun_in_body(satellite, case, truth)


def _truth_at(spec: FitSpec, case_name: str, t_s: np.ndarray) -> np.ndarray:
    """The truth at t_s continued from the observed one (no second settle; kept in the truth cache)."""
    return truth_from(_truth(spec, case_name)[0], t_s, truth_satellite(spec.truth, fitting_satellite(spec)),
                      CASES[case_name])


def _fitter(spec: FitSpec, readings) -> Fitter:
    """The group's built fit on these readings, reused while they have the same times and instruments."""
    layout = tuple((g.key, g.t_s.tobytes()) for r in readings for g in r.groups)
    key, fitters = (spec.group, layout), WORKSPACE.fitters
    if key in fitters:  # the last seed's fit on these readings, with every function built so far
        fitters[key] = fitters[key].with_readings(readings)
    else:
        selection = parse_unknowns(spec.unknowns)
        options = FitOptions(unknowns=selection, initial_state=spec.initial_state, consider=spec.consider)
        models = [fitting_model(CASES[name], fitting_satellite(spec), unknowns=selection) for name in spec.cases]
        fitters[key] = Fitter(models, list(readings), options)
    return fitters[key]


def _readings(spec: FitSpec, seed: int) -> list:
    """The readings of each record: record k of the fit read with seed + k (twin.observe_truth on the group's truth)."""
    fitting, instruments = fitting_satellite(spec), tuple(spec.instruments.split(","))
    truths = [_truth(spec, name) for name in spec.cases]
    biases = reading_biases(fitting, int(spec.truth.removeprefix(HIDDEN))) if spec.truth.startswith(HIDDEN) else None
    records, _ = observe_truth([CASES[name] for name in spec.cases], instruments, seed, spec.count,
                               truth_satellite(spec.truth, fitting), trajectories=[t for t, _ in truths],
                               sun_b=[s for _, s in truths], biases=biases)
    return [readings_from_record(record, instruments) for record in records]


def _pilot_estimate(spec: FitSpec):
    """The estimate of the group's first seed, fitted from zero (None if it failed): where the others start."""
    if spec.pilot_seed is None or spec.pilot_seed == spec.seed:
        return None
    key, pilots = (spec.group, spec.pilot_seed), WORKSPACE.pilots
    if key not in pilots:
        readings = _readings(spec, spec.pilot_seed)
        try:
            result = _fitted(spec, _fitter(spec, readings), readings, None)
            pilots[key] = result.params if result.converged else None
        except GGFitError:
            pilots[key] = None
    return pilots[key]


def _fitted(spec: FitSpec, fitter: Fitter, readings: list, guess):
    """The fit of the fitter's readings from guess (None: from zero, with the observability check) and its search of
    other minima, with sigma editing at spec.edit_sigma as `ggfit fit` edits (twin.fit_readings): the pilot's fit is
    the same whether this process fitted the pilot's row or only its estimate."""
    if spec.edit_sigma is not None:
        return fit_readings(fitter, edit_sigma=spec.edit_sigma, guess=guess)
    data = [r.stacked() for r in readings]
    return explore_minima(fitter, data, fit_readings(fitter, data, guess=guess, check=guess is None))


def fit_row(spec: FitSpec, compile: bool | None = None, cache_dir: str | None = None) -> dict:
    """Simulate, read with the seed, fit and compare: one table row (a dict of str/float/int)."""
    compiled.configure(compile, cache_dir)
    start, cpu = time.perf_counter(), time.process_time()
    row = {"key": spec.key, **{k: v for k, v in asdict(spec).items() if k not in ("pilot_seed", "satellite_toml")}}
    row["consider"] = int(spec.consider)
    row["edit_sigma"] = "off" if spec.edit_sigma is None else spec.edit_sigma
    try:
        guess = _pilot_estimate(spec)
        readings = _readings(spec, spec.seed)
        result = _fitted(spec, _fitter(spec, readings), readings, guess)
    except GGFitError as exc:
        row.update(status=f"refused: {str(exc).splitlines()[0]}", converged=0)
        return _finish(row, start, cpu)
    if spec.seed == spec.pilot_seed:
        WORKSPACE.pilots[(spec.group, spec.seed)] = result.params if result.converged else None
    row.update(status=result.status, converged=int(result.converged), iterations=result.iterations, cost=result.cost,
               reduced_chi2=result.reduced_chi2, edited=result.editing.edited if result.editing else 0,
               start="pilot estimate" if guess is not None else "zero",
               warning=(result.warnings or ("",))[0])
    result, truths = compare(result, lambda k, t_s: _truth_at(spec, spec.cases[k], t_s))
    errors = [record_error_deg(part, truth) for part, truth in zip(result.records, truths)]
    _error_columns(row, "", np.vstack(errors))
    if len(errors) > 1:
        for k, error in enumerate(errors, start=1):
            _error_columns(row, f"record{k}_", error)
    fitting = fitting_satellite(spec)
    true = true_values(spec.truth, result.selection, fitting)
    consider_se = result.consider_stderr if spec.consider else None
    moving_se = None
    if consider_se is not None and result.consider is not None and spec.truth.startswith(HIDDEN):
        moving = moving_truth_covariance(result.consider, result.selection, truth_satellite(spec.truth, fitting),
                                         fitting)
        moving_se = np.sqrt(np.clip(np.diag(moving), 0.0, None))
    for j, i in enumerate(result.selection):
        factor = UNKNOWNS[i].factor
        row[value_column("est", i)] = float(result.params[i]) * factor
        row[value_column("se", i)] = float(result.stderr[i]) * factor
        if consider_se is not None:
            row[value_column("cse", i)] = float(consider_se[i]) * factor
        if true is not None and math.isfinite(true[j]):
            error = result.params[i] - true[j]
            row[value_column("z", i)] = float(error / result.stderr[i])
            if consider_se is not None:
                row[value_column("zc", i)] = float(error / consider_se[i])
            if moving_se is not None and i < N_PAPER:
                row[value_column("zt", i)] = float(error / moving_se[j])
    return _finish(row, start, cpu)


def _error_columns(row: dict, prefix: str, error_deg: np.ndarray) -> None:
    """RMS and max |fitted - truth| (deg) of roll, pitch, yaw over the rows of error_deg (N, 3)."""
    stats = error_stats(error_deg)
    for stat in ("rms", "max"):
        for axis in AXES:
            row[f"{prefix}{stat}_{axis}_deg"] = stats[stat][axis]


def _finish(row: dict, start: float, cpu: float) -> dict:
    row["wall_s"] = time.perf_counter() - start
    row["cpu_s"] = time.process_time() - cpu
    return row


def columns(spec: CampaignSpec) -> list[str]:
    """The table's columns: every column any row of this campaign can have."""
    names = ["key", "case", "instruments", "unknowns", "seed", "count", "initial_state", "truth", "consider",
             "edit_sigma", "status", "converged", "iterations", "cost", "reduced_chi2", "edited", "start", "warning"]
    names += [] if spec.satellite == "assumed" else ["satellite"]  # a table of Table 1 assumed keeps its columns
    records = max(len(c.split("+")) for c in spec.cases)
    for prefix in ("", *(f"record{k}_" for k in range(1, records + 1) if records > 1)):
        names += [f"{prefix}{stat}_{axis}_deg" for stat in ("rms", "max") for axis in AXES]
    chosen = sorted({i for text in spec.unknowns for i in parse_unknowns(text)})
    wanted = {"est": True, "se": True, "cse": spec.consider, "z": spec.has_truth_vector,
              "zc": spec.consider and spec.has_truth_vector}
    names += [value_column(prefix, i) for prefix, on in wanted.items() if on for i in chosen]
    if spec.consider and any(name.startswith(HIDDEN) for name in spec.truth):
        names += [value_column("zt", i) for i in chosen if i < N_PAPER]
    return [*names, *TIMING_COLUMNS]


UNIT_SUFFIX = {"deg": "_deg", "m": "_m", "Wb m": "_wb_m", "kg m^2": "_kg_m2", "N m/rad": "_n_m_per_rad",
               "N m s/rad": "_n_m_s_per_rad", "1": ""}
SCALED_PREFIXES = ("est", "se", "cse")  # in the display unit of the table of unknowns, named in the column


def value_column(prefix: str, i: int) -> str:
    """The column of unknown i under prefix: est_alpha_1_deg, se_d_2_m, cse_m_3_wb_m; z_, zc_, zt_ are ratios."""
    suffix = UNIT_SUFFIX[UNKNOWNS[i].unit] if prefix in SCALED_PREFIXES else ""
    return f"{prefix}_{NAMES[i]}{suffix}"


def row_estimate(row: dict) -> tuple[np.ndarray, np.ndarray]:
    """(estimate, standard error) of a table row's nine (alpha, d, m): one the fit did not choose is held at zero,
    with a NaN standard error."""
    return np.nan_to_num(row_values(row, "est")), row_values(row, "se")


def row_values(row: dict, prefix: str) -> np.ndarray:
    """A table row's prefix_ columns (est, se, cse, z, zc, zt) of the nine (alpha, d, m), in SI; NaN where empty."""
    texts = [row.get(value_column(prefix, i), "") for i in range(N_PAPER)]
    values = np.array([float(text) if text != "" else np.nan for text in texts])
    return values / PAPER_FACTORS if prefix in SCALED_PREFIXES else values


class Table:
    """The CSV table of a campaign: read the rows that are whole, append complete lines.

    Each line ends in a CRC-32 of the rest (CHECK_COLUMN): a line cut short is not done and its fit is made
    again. The file is created with its first row. A table without the check column is read by cell count.
    """

    def __init__(self, path, header: list[str]):
        self.path, self.columns = Path(path), list(header)
        self.header = [*self.columns, CHECK_COLUMN]
        if self.path.exists() and self.path.stat().st_size > 0:
            data = self.path.read_bytes()
            if not data.endswith(b"\n"):  # a write killed half-way: cut its incomplete last line
                with self.path.open("r+b") as handle:
                    handle.truncate(data.rfind(b"\n") + 1)
            with self.path.open(newline="", encoding="utf-8") as handle:
                found = next(csv.reader(handle), [])
            if found == self.columns:
                self.header = self.columns  # a table from before the check column
            elif found != self.header:
                raise GGFitError(
                    f"{self.path}: its columns are not this campaign's; use another --out or the same spec")
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)

    def _whole(self, line: str) -> list | None:
        """The cells of one line if it is a whole row (every column, the check matching), else None."""
        try:
            cells = next(csv.reader([line]))
        except (csv.Error, StopIteration):
            return None
        whole = len(cells) == len(self.header) and (
            self.header[-1] != CHECK_COLUMN or cells[-1] == _crc(line[: line.rstrip().rfind(",")]))
        return cells if whole else None

    def _lines(self) -> list[str]:
        if not self.path.exists():
            return []
        return self.path.read_text(encoding="utf-8").splitlines()[1:]

    def rows(self) -> list[dict]:
        """The whole rows, without the check column."""
        wholes = (self._whole(line) for line in self._lines())
        return [dict(zip(self.columns, cells)) for cells in wholes if cells is not None]

    def damaged(self) -> int:
        """Lines that are not whole rows (their fits are made again)."""
        return sum(1 for line in self._lines() if line.strip() and self._whole(line) is None)

    def done(self) -> set:
        return {row["key"] for row in self.rows()}

    def append(self, row: dict) -> None:
        """One row, written as one complete line by one write (with the header if the file is new)."""
        check_interrupted()  # no row after a signal, even one a library swallowed
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        if not self.path.exists() or self.path.stat().st_size == 0:
            writer.writerow(self.header)
        start = buffer.tell()
        writer.writerow([_cell(row.get(name, "")) for name in self.columns])
        text = buffer.getvalue()
        if self.header[-1] == CHECK_COLUMN:
            text = f"{text[:-1]},{_crc(text[start:-1])}\n"
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, text.encode("utf-8"))  # one write of whole lines
            os.fsync(fd)
        finally:
            os.close(fd)


def _crc(text: str) -> str:
    return f"{zlib.crc32(text.encode('utf-8')):08x}"


def _cell(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return " ".join(str(value).splitlines())  # one line per row


class _Bar:
    """The campaign's progress line (`Progress`): fits done, failures, fits per second, time left."""

    def __init__(self, total: int):
        self.progress, self.done, self.failed = Progress("campaign", total, quiet_s=0.0), 0, 0

    def update(self, row: dict) -> None:
        self.done += 1
        self.failed += 0 if int(row.get("converged", 0)) else 1
        rate = self.done / max(time.perf_counter() - self.progress.start, 1e-9)
        left = (self.progress.total - self.done) / rate
        self.progress.step(self.done, f"fits, {self.failed} failed, {rate:.2f} fits/s, {left:.0f} s left")


def run_campaign(spec: CampaignSpec, out, scheduler: str = "local", workers: int | None = None,
                 limit: int | None = None, compile: bool | None = None, cache_dir: str | None = None,
                 progress: bool = True) -> list[dict]:
    """Run the fits not yet in the table `out`; returns every row of the table afterwards.

    scheduler: "local" (a Dask cluster of `workers` processes, default one per core), "serial" (this process)
    or a Dask scheduler's address "tcp://host:port"; limit: stop after this many new fits.
    """
    if workers is not None:
        workers = _named("workers", checks.workers, workers)
    if limit is not None:
        limit = _named("limit", checks.positive_int, limit)
    if not isinstance(scheduler, str) or (scheduler not in ("local", "serial") and not scheduler.startswith("tcp://")):
        raise GGFitError(f"campaign: scheduler must be local, serial or tcp://host:port, not {scheduler!r}")
    table = Table(out, columns(spec))
    done = table.done()
    if (damaged := table.damaged()) and progress:
        print(f"campaign: {damaged} line(s) of {out} are not whole rows; their fits are made again", file=sys.stderr)
    todo = [f for f in spec.fits() if f.key not in done][:limit]  # limit None: every one
    bar = _Bar(len(todo)) if progress and todo else None
    with bar.progress if bar is not None else contextlib.nullcontext():  # the line ended, if interrupted too
        if scheduler == "serial":
            for fit in todo:
                _record(table, bar, fit_row(fit, compile, cache_dir))
        else:
            _run_on_dask(todo, table, bar, scheduler, workers, compile, cache_dir)
    return table.rows()


def _record(table: Table, bar, row: dict) -> None:
    table.append(row)
    if bar is not None:
        bar.update(row)


def _run_on_dask(todo, table, bar, scheduler, workers, compile, cache_dir) -> None:
    if importlib.util.find_spec("distributed") is None:
        raise GGFitError("campaign: Dask is not installed; pip install 'ggfit[campaign]' (or use --scheduler serial)")
    if todo and scheduler != "local":
        _reachable(scheduler)  # before Dask's import, the compile and the first fits: a wrong address at once
    import dask
    from dask.distributed import Client, LocalCluster, as_completed

    if not todo:
        return
    folder = cache_dir or str(compiled.cache_dir())
    if compile is not False and compiled.compile_requested():
        for (name, unknowns), fit in {(c, f.unknowns): f for f in todo for c in f.cases}.items():  # before the workers
            compiled.kernels(fitting_model(CASES[name], fitting_satellite(fit), unknowns=parse_unknowns(unknowns)))
    forked = scheduler == "local" and WORKER_START_METHOD == "fork"
    if forked:  # each group's first fit here (its truth, built problem and pilot estimate), which the workers inherit
        groups = {}
        for fit in todo:
            groups.setdefault(fit.group, fit)
        firsts = list(groups.values())
        for fit in firsts:
            _record(table, bar, fit_row(fit, compile, folder))
        todo = [fit for fit in todo if fit not in firsts]
        if not todo:
            return
    # for the cluster's whole life: a killed worker is restarted by the same method
    with dask.config.set(WORKER_CONFIG), _quiet_forks(forked):
        if scheduler == "local":
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                   dashboard_address=":0")
            client = Client(cluster)
        else:
            cluster, client = None, _connect(Client, scheduler)
        try:
            # Ordered by group, so a worker's later fits of a group reuse its built problem.
            futures = [client.submit(fit_row, fit, compile, folder, retries=2, pure=False) for fit in todo]
            for _, row in as_completed(futures, with_results=True):  # results gathered by the client's loop
                _record(table, bar, row)
        except BaseException:
            if interrupt_signal() is not None:
                _silence_dask()
            raise
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


_QUIET_FORKS: list = []  # [True] while a local cluster forks its processes; the at-fork hook is registered once


def _quiet_child() -> None:
    """In a process forked for the local cluster (its nannies and workers): `dask_setup`."""
    if _QUIET_FORKS and _QUIET_FORKS[-1]:
        dask_setup(None)


def dask_setup(worker) -> None:
    """Dask's preload hook (WORKER_CONFIG), in each process of the local cluster: a Ctrl-C (the terminal sends it to
    the whole group) is the client's to act on, closing the cluster, so here it only turns Dask's logs off; SIGTERM
    ends the process at once (its default)."""
    with contextlib.suppress(ValueError):  # not the process's main thread: its handlers stay as they are
        signal.signal(signal.SIGINT, lambda *_: _silence_dask())
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _silence_dask() -> None:
    """Dask's logs off (and tornado's, its event loop): after a Ctrl-C, closing the cluster mid-task logs cancelled
    tasks, lost heartbeats and closed streams. Dask's logging config gives some children a level of their own
    (tornado.application at ERROR, which a closed stream's gather reaches), so every one of them is set."""
    names = [name for name in logging.root.manager.loggerDict if name.split(".")[0] in ("distributed", "tornado")]
    for name in {"distributed", "tornado", "tornado.application", *names}:
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


@contextlib.contextmanager
def _quiet_forks(active: bool):
    """A block in which the local cluster's forked nannies and workers (and theirs) are `_quiet_child`."""
    if not _QUIET_FORKS:
        os.register_at_fork(after_in_child=_quiet_child)
        _QUIET_FORKS.append(False)
    _QUIET_FORKS.append(active)
    try:
        yield
    finally:
        _QUIET_FORKS.pop()


def _reachable(address: str) -> None:
    """GGFitError unless something accepts a connection at the scheduler's address (a refusal is said at once)."""
    try:
        where = urlsplit(address)
        socket.create_connection((where.hostname, where.port), timeout=CONNECT_TIMEOUT_S).close()
    except (OSError, ValueError) as exc:
        raise GGFitError(f"campaign: no Dask scheduler at {address} ({exc}); start one (dask scheduler) or use "
                         "--scheduler local") from None


def _connect(client_type, address: str):
    """A client of the scheduler at address, or one line saying it did not answer in CONNECT_TIMEOUT_S."""
    try:
        return client_type(address, timeout=f"{CONNECT_TIMEOUT_S}s")
    except (OSError, TimeoutError) as exc:
        raise GGFitError(f"campaign: the Dask scheduler at {address} did not answer within {CONNECT_TIMEOUT_S} s "
                         f"({exc}); is it a Dask scheduler?") from None


def summary(rows: list[dict], spec: CampaignSpec | None = None) -> str:
    """Per group: convergence rate, median and spread (half the 16-84 % range) of the attitude errors and of z;
    with spec, only the rows of its fits."""
    if spec is not None:
        keys = {f.key for f in spec.fits()}
        rows = [r for r in rows if r["key"] in keys]
    groups: dict = {}
    for row in rows:
        groups.setdefault(row["key"].rsplit(" seed=", 1)[0], []).append(row)
    lines = []
    for group, members in sorted(groups.items()):
        ok = [r for r in members if str(r["converged"]) == "1"]
        lines.append(f"{group}: {len(ok)}/{len(members)} converged")
        failed = Counter(str(r["status"]) for r in members if str(r["converged"]) != "1")
        lines += [f"  not converged ({n}): {status[:160]}" for status, n in failed.most_common()]
        edited = [int(r["edited"]) for r in ok if str(r.get("edited", "")).isdigit()]
        if any(edited):
            lines.append(f"  sigma editing: {sum(1 for n in edited if n)} of {len(edited)} fits edited readings "
                         f"(at most {max(edited)})")
        for stat in ("rms", "max"):
            parts = [f"{axis} {_median_spread([float(r[f'{stat}_{axis}_deg']) for r in ok])}" for axis in AXES]
            lines.append(f"  {stat} attitude error (deg, median +- spread): " + ", ".join(parts))
        for prefix, label in (("z_", "z = (estimate - truth)/stderr"),
                              ("zc_", "zc = (estimate - truth)/consider stderr"),
                              ("zt_", "zt = (estimate - truth)/stderr with the truth moving with the considered rows")):
            zs = sorted({k for r in ok for k in r if k.startswith(prefix) and r[k] != ""})
            if zs:
                parts = [f"{k[len(prefix):]} {_median_spread([float(r[k]) for r in ok])}" for k in zs]
                lines.append(f"  {label}: " + ", ".join(parts))
    return "\n".join(lines)


def _median_spread(values) -> str:
    if not values:
        return "-"
    lo, mid, hi = np.percentile(values, [16, 50, 84])
    return f"{mid:.3g} +- {(hi - lo) / 2:.2g}"
