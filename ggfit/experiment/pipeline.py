"""The commands' work without their parsing and printing: what `ggfit simulate`, `observe`, `fit` and
`observability` compute once cli.py has parsed the options (presets and files resolved, lists split).

A fit's options from the flags, its records read and checked, the simulated or recorded fit with
the provenance of its JSON, its AEM and its figure; the truth's CSV and plot; an observation record
dated at its epoch (shared with `ggfit.observe`); the observability report or sweep. cli.py prints
and writes what these return; campaign.py merges a campaign's flags into its spec.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from ggfit.estimation.editing import fit_with_editing
from ggfit.estimation.fit import FitOptions, FitResult, Fitter
from ggfit.estimation.shooting import ShootingOptions
from ggfit.experiment.fit_file import sha256_text
from ggfit.experiment.twin import error_series, fit_observations, twin_fit
from ggfit.io.aem import aem_text
from ggfit.io.dates import case_at_epoch, epoch_metadata, record_epoch
from ggfit.io.ephemeris import format_epoch_utc
from ggfit.io.record import format_record, read_record
from ggfit.io.record_checks import RecordLimits, check_record_for_fit, check_size_before_reading
from ggfit.model.dynamics import N_STATES
from ggfit.model.satellite import SATELLITES
from ggfit.model.unknowns import parse_prior, parse_unknowns
from ggfit.simulation.observe import observe
from ggfit.simulation.simulate import SETTLE_ORBITS, Trajectory, case_label, orbit_grid, simulate, trajectory_csv
from ggfit.support.errors import GGFitError


def satellite_label(name: str) -> str:
    """A satellite as the outputs name it: a Table 1 preset in lower case, a file as given."""
    return name.lower() if name.lower() in SATELLITES else name


@dataclass(frozen=True)
class Simulation:
    """The truth of `ggfit simulate`: its trajectory, the CSV text and the figure of it."""

    trajectory: Trajectory
    csv_text: str
    figure: object
    satellite_label: str


def simulation(satellite, case, satellite_name: str, orbits: float, points_per_orbit: int) -> Simulation:
    """The truth over orbits from t = 0 (after SETTLE_ORBITS settle orbits), points_per_orbit samples an orbit."""
    from ggfit.experiment.plots import trajectory_figure

    trajectory = simulate(satellite, case, orbit_grid(case, orbits, points_per_orbit))
    label = satellite_label(satellite_name)
    text = trajectory_csv(trajectory, case_label(case), label, SETTLE_ORBITS)
    title = f"case {case.name}, satellite {label}: truth after {SETTLE_ORBITS} settle orbits"
    return Simulation(trajectory, text, trajectory_figure(trajectory, case, title), label)


def observed_record(satellite, case, instruments, seed: int, count: int, variance: str = "b4", physics=None,
                    epoch=None) -> tuple:
    """(record, truth): the truth observed in case (already at the epoch), the epoch's date in the record's header."""
    record, truth = observe(satellite, case, instruments, seed, count, variance=variance, physics=physics)
    if epoch is not None:
        record = replace(record, metadata={**record.metadata, **epoch_metadata(epoch)})
    return record, truth


def fit_options(method: str, unknowns: str, initial_state: str, prior: str = "", hessian: str = "gauss-newton",
                max_iter: int | None = None, consider: bool = True, starts: int = 0) -> FitOptions:
    """The FitOptions of `ggfit fit`: unknowns and prior parsed; max_iter bounds IPOPT or the quasilinearization;
    consider: also the consider covariance (on by default for the command); starts: seeded starts (multistart.py,
    0: only when the fit is weak)."""
    shooting = ShootingOptions(hessian=hessian)
    quasilinear = FitOptions.max_iter_quasilinear
    if max_iter is not None:
        shooting, quasilinear = replace(shooting, max_iter=max_iter), max_iter
    return FitOptions(
        method=method,
        unknowns=parse_unknowns(unknowns),
        initial_state=initial_state,
        prior=parse_prior(prior),
        shooting=shooting,
        max_iter_quasilinear=quasilinear,
        consider=consider,
        starts=starts,
    )


def checked_records(paths, cases, instruments, options: FitOptions, limits: RecordLimits) -> list:
    """Each record (one per case), read and checked against its case (at its epoch), the unknowns and the limits."""
    if len(paths) != len(cases):
        raise GGFitError(f"--observations gives {len(paths)} record(s) for {len(cases)} case(s); give one per case")
    n_unknowns = len(options.unknowns) + (N_STATES if options.initial_state == "free" else 0)
    for path in paths:
        check_size_before_reading(path, limits)
    records = [read_record(p) for p in paths]
    for path, record, case in zip(paths, records, cases):
        check_record_for_fit(record, path, case_at_epoch(case, record_epoch(record)), n_unknowns, instruments, limits)
    return records


@dataclass(frozen=True)
class FitRun:
    """A fit as `ggfit fit` runs it: the result, the truth at each record's data nodes (None for
    records read from files), the Fitter, and per record its SHA-256 and its epoch (or None)."""

    result: FitResult
    truths: tuple | None
    fitter: Fitter
    hashes: list
    epochs: list

    def provenance(self, cases, instruments, seed, observations, unknowns: str, initial_state: str, method: str,
                   edit_sigma) -> dict:
        """What the fit JSON records of how the fit was made (seed None for records read from files)."""
        return {"cases": [c.name for c in cases], "instruments": list(instruments),
                "seed": None if observations else seed, "observations": observations,
                "unknowns": unknowns, "initial_state": initial_state, "method": method,
                "edit_sigma": edit_sigma, "record_sha256": self.hashes,
                "epoch_utc": [None if e is None else format_epoch_utc(e) for e in self.epochs]}

    def aem(self) -> str:
        """The fitted attitude over the data span of the one record as a CCSDS AEM, at its epoch."""
        one = self.result.only
        return aem_text(one.t_s[one.data_start:], one.x_nodes[one.data_start:, :3], self.epochs[0])

    def figure(self, cases, title: str):
        """Residuals, fitted attitude and (simulated) the attitude error against orbits (the paper's figure 3)."""
        from ggfit.experiment.plots import fit_figure

        errors = None if self.truths is None else error_series(self.result, self.truths, cases)
        periods = [case.orbit.period_s for case in cases]
        return fit_figure(self.result, self.result.extra["residual_tables"], periods, errors, title)


def simulated_fit(cases, instruments, options: FitOptions, count: int, seed: int, variance: str, physics,
                  edit_sigma, guess, truth) -> FitRun:
    """The truth observed in each case (seed + k for record k) and fitted (twin.twin_fit)."""
    twin = twin_fit(cases, instruments, options, count, seed, variance, physics=physics, edit_sigma=edit_sigma,
                    guess=guess, truth=truth)
    hashes = [sha256_text(format_record(o)) for o in twin.observations]
    return FitRun(twin.result, twin.truths, twin.fitter, hashes, [None] * len(cases))


def records_fit(paths, records, cases, instruments, options: FitOptions, edit_sigma, guess) -> FitRun:
    """Records read from paths (see `checked_records`), one per case, fitted, each case at its record's epoch."""
    epochs = [record_epoch(r) for r in records]
    cases = [case_at_epoch(case, epoch) for case, epoch in zip(cases, epochs)]
    fitter = fit_observations(cases, records, instruments, options)
    hashes = [sha256_text(Path(p).read_text(encoding="utf-8")) for p in paths]
    return FitRun(fit_with_editing(fitter, edit_sigma, guess=guess), None, fitter, hashes, epochs)


def observability(case, instruments, unknowns, initial_state: str, count: int, seed: int, gammas=None):
    """The observability report of a simulated record in case, or with gammas (deg) its sweep of the sunline angle."""
    from ggfit.experiment.observability import gamma_sweep, observability_report

    if gammas is not None:
        return gamma_sweep(gammas, unknowns, instruments, base=case, count=count, seed=seed,
                           initial_state=initial_state)
    return observability_report(case, instruments, unknowns, initial_state, count, seed)


__all__ = [
    "FitRun", "Simulation", "checked_records", "fit_options", "observability", "observed_record", "records_fit",
    "satellite_label", "simulated_fit", "simulation",
]
