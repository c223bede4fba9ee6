"""The checks of every value a user gives, shared by the command line, the API (api.py) and the campaign's spec.

Each takes the value as given (text, a TOML value or a Python object) and returns it converted, or raises a
one-line GGFitError naming no option: the command line puts ``argument --NAME:`` before it, the API and the
spec ``NAME:`` (`labelled`), so a bad value gets the same reason at every door.
"""

from __future__ import annotations

import math
import numbers
import os

import numpy as np

from ggfit.model.constants import OBSERVATION_ARC_RAD
from ggfit.model.unknowns import UNKNOWNS
from ggfit.support.errors import GGFitError

MAX_COUNT = 100_000  # observation times of a simulated record (the paper: at most 100)
MAX_ORBITS = 1000.0  # simulate --orbits: 79 days, 200 000 samples at the default rate
MAX_HOURS = 1000.0  # predict --hours: 530 orbits of CVODES per propagation, 2k + 1 of them with bands
MAX_START_HOURS = 1.0e5  # predict --start-hours: 11 years either side of the case's t = 0
MAX_POINTS_PER_ORBIT = 10_000
MAX_WORKERS = 256  # processes of a local Dask cluster: far beyond the cores of one machine, short of a fork bomb
MAX_SEED = 2**63 - 1  # numpy's default_rng takes any whole number >= 0; this keeps seed + k an int64
MAX_SEEDS = 100_000  # seeds of one campaign: 100 000 rows is days of fits; a longer list is a typo
GUESS_PLAUSIBLE_FACTOR = 10.0  # a guess beyond 10 x what the satellite could have is refused (Unknown.plausible)


def shown(value, limit: int = 60) -> str:
    """A value as a message shows it: repr (on one line), cut to about limit characters."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def labelled(name: str, check, value):
    """check(value), its GGFitError prefixed with name ('count: ...'): how the API and the spec call a check."""
    try:
        return check(value)
    except GGFitError as exc:
        raise GGFitError(f"{name}: {exc}") from None


def whole(value, low: int = 0, high: int | None = None, what: str = "") -> int:
    """A whole number in low..high, from an int or its text (not a bool, not a float)."""
    if isinstance(value, str):
        try:
            number = int(value.strip())
        except ValueError:
            raise GGFitError(f"expected a whole number, got {shown(value)}") from None
    elif isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)):
        number = int(value)
    else:
        raise GGFitError(f"expected a whole number, got {shown(value)}")
    if number < low:
        raise GGFitError(f"must be at least {low}, got {number}")
    if high is not None and number > high:
        raise GGFitError(f"at most {high}{' ' + what if what else ''}, got {number}")
    return number


def _float(value) -> float:
    """A number (perhaps not finite) from a number or its text (not a bool); GGFitError if it is neither."""
    if isinstance(value, str):
        try:
            return float(value.strip())
        except ValueError:
            raise GGFitError(f"expected a number, got {shown(value)}") from None
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)):
        return float(value)
    raise GGFitError(f"expected a number, got {shown(value)}")


def positive_int(value) -> int:
    return whole(value, 1)


def positive_float(value) -> float:
    number = _float(value)
    if not (math.isfinite(number) and number > 0.0):
        raise GGFitError(f"must be a positive number, got {number:g}")
    return number


def float_in(low: float, high: float, unit: str):
    """A check: a finite number in (low, high] when low is 0, else in low..high."""

    def check(value) -> float:
        number = _float(value)
        if low == 0.0 and not 0.0 < number <= high:
            raise GGFitError(f"must be a positive number at most {high:g} {unit}, got {number:g}")
        if low != 0.0 and not low <= number <= high:
            raise GGFitError(f"must be a finite number in {low:g}..{high:g} {unit}, got {number:g}")
        return number

    return check


def int_up_to(high: int, what: str):
    """A check: a whole number in 1..high."""
    return lambda value: whole(value, 1, high, what)


count = int_up_to(MAX_COUNT, "observation times")  # of a simulated record; the record limits then bound its span


def observed_count(value) -> int:
    """The observation times of a record observe writes (`count`), their schedule (one every OBSERVATION_ARC_RAD of
    arc) spanning at most MAX_ORBITS, the span simulate --orbits may have."""
    number = count(value)
    span_orbits = (number - 1) * OBSERVATION_ARC_RAD / (2.0 * math.pi)
    if span_orbits > MAX_ORBITS:
        most = math.floor(MAX_ORBITS * 2.0 * math.pi / OBSERVATION_ARC_RAD) + 1
        raise GGFitError(f"{number} observation times span {span_orbits:.1f} orbits, more than the {MAX_ORBITS:g} "
                         f"orbits a simulation may (as simulate --orbits); give at most {most}")
    return number
hours = float_in(0.0, MAX_HOURS, "h")  # the length of a prediction
points_per_orbit = int_up_to(MAX_POINTS_PER_ORBIT, "points per orbit")  # output samples
workers = int_up_to(MAX_WORKERS, "worker processes")  # of a local Dask cluster


def seed(value) -> int:
    """A seed of numpy's default_rng: 0..MAX_SEED."""
    return whole(value, 0, MAX_SEED, "(a seed of numpy's default_rng)")


def edit_sigma(value) -> float | None:
    """Sigma editing's k: a positive finite number, or None / 'off' for no editing."""
    if value is None or (isinstance(value, str) and value.strip().lower() == "off"):
        return None
    try:
        k = _float(value)
    except GGFitError:
        raise GGFitError(f"must be a positive number or 'off', got {shown(value)}") from None
    if not (math.isfinite(k) and k > 0.0):
        raise GGFitError(f"must be a positive number or 'off', got {k:g}")
    return k


def epoch(value):
    """An ISO 8601 UTC date (datetime); an empty text is refused, not taken as no date."""
    from ggfit.io.ephemeris import parse_epoch_utc

    if not isinstance(value, str) or not value.strip():
        raise GGFitError(f"expected an ISO 8601 UTC time such as 1970-03-21T00:00:00, got {shown(value)}")
    return parse_epoch_utc(value)


def seeds(value) -> tuple:
    """Seeds '1-20', '1,3,5', '1-3,7' or a list of whole numbers: each once, at most MAX_SEEDS (a range measured
    before it is expanded)."""
    if isinstance(value, str):
        parts = [p.strip() for p in value.split(",") if p.strip()]
    elif isinstance(value, (list, tuple)):
        parts = list(value)
    else:
        raise GGFitError(f"expected a text like '1-20' or '1,3,5' or a list of whole numbers, got {shown(value)}")
    out: list[int] = []
    for part in parts:
        lo, dash, hi = part.partition("-") if isinstance(part, str) and not part.startswith("-") else (part, "", "")
        try:
            first = seed(lo)
            last = seed(hi) if dash else first
        except GGFitError:
            raise GGFitError(f"expected whole numbers >= 0 or ranges like 1-20, got {shown(value)}") from None
        if last < first:
            raise GGFitError(f"range {part!r} runs backwards; give it as {last}-{first}")
        if len(out) + (last - first + 1) > MAX_SEEDS:
            raise GGFitError(f"more than {MAX_SEEDS} seeds in {shown(value)}; split the campaign")
        out += range(first, last + 1)
    if not out:
        raise GGFitError(f"give at least one seed, got {shown(value)}")
    if len(set(out)) != len(out):
        raise GGFitError(f"give each seed once, got {shown(value)}")
    return tuple(out)


def name_list(value, what: str) -> tuple:
    """A comma-separated text (or a list of texts) -> its non-empty items, each once; none at all is refused (a
    campaign would fit a repeated item twice and count both)."""
    if isinstance(value, str):
        items = [p.strip() for p in value.split(",")]
    elif isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        items = [str(v).strip() for v in value]
    else:
        raise GGFitError(f"expected {what} as a comma-separated text or a list of texts, got {shown(value)}")
    items = [item for item in items if item]
    if not items:
        raise GGFitError(f"give at least one {what}, got {shown(value)}")
    if len(set(items)) != len(items):
        raise GGFitError(f"give each {what} once, got {shown(value)}")
    return tuple(items)


def flag(value) -> bool:
    """true or false (a TOML boolean or a Python bool)."""
    if not isinstance(value, (bool, np.bool_)):
        raise GGFitError(f"must be true or false, got {shown(value)}")
    return bool(value)


def instruments(value) -> tuple:
    """Instruments: a comma-separated text ('sun,horizon') or a list of names, each once, from the registry."""
    from ggfit.model.instruments import parse_instruments

    if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        value = ",".join(value)
    if not isinstance(value, str):
        raise GGFitError(f"expected a text like 'sun,horizon' or a list of names, got {shown(value)}")
    try:
        return parse_instruments(value, "instruments")
    except GGFitError as exc:  # its reason without the option's name, which the caller puts
        raise GGFitError(str(exc).partition(": ")[2]) from None


def unknowns(value) -> tuple:
    """Unknowns: a text as --unknowns takes it ('alpha,d,m') or a list of names or of indices of the table."""
    from ggfit.model.unknowns import NAMES, parse_unknowns

    if isinstance(value, (list, tuple)) and value and all(isinstance(v, str) for v in value):
        value = ",".join(value)
    if isinstance(value, str):
        return parse_unknowns(value)
    if isinstance(value, (list, tuple)) and value and all(
            isinstance(v, numbers.Integral) and not isinstance(v, bool) and 0 <= v < len(NAMES) for v in value):
        return tuple(sorted({int(v) for v in value}))
    raise GGFitError(f"expected a text like 'alpha,d,m' or a list of unknowns, got {shown(value)}")


def satellite(value):
    """A Satellite: one given, or a Table 1 preset's name or a satellite TOML file (config.resolve_satellite, the
    loader of `ggfit fit --satellite`)."""
    from ggfit.io.config import resolve_satellite
    from ggfit.model.satellite import Satellite

    if isinstance(value, Satellite):
        return value
    if isinstance(value, (str, os.PathLike)) and str(value).strip():
        return resolve_satellite(value)
    raise GGFitError(f"expected a Table 1 preset's name, a satellite TOML file or a Satellite, got {shown(value)}")


def prior_fitted(prior, selection) -> None:
    """Refuse a prior (model.unknowns.Prior) on an unknown that is not among those fitted (selection: indices), which
    the fit would ignore."""
    from ggfit.model.unknowns import NAMES

    unfitted = [NAMES[i] for i in prior.index if i not in selection]
    if unfitted:
        fitted = ", ".join(NAMES[i] for i in selection)
        raise GGFitError(f"{', '.join(unfitted)}: not among the unknowns fitted ({fitted}); "
                         "add it to the unknowns or drop its prior")


def guess(values, source: str = "guess") -> np.ndarray:
    """A guess of the unknowns (SI): each within GUESS_PLAUSIBLE_FACTOR x what the satellite could have (a start
    such as d_1 = -1e6 m sends the solver where the model's matrices are not finite)."""
    values = np.asarray(values, dtype=float)
    for u in UNKNOWNS[: len(values)]:
        bound = GUESS_PLAUSIBLE_FACTOR * u.plausible
        if not abs(values[u.index]) <= bound:
            shown = values[u.index] * u.factor
            raise GGFitError(f"{source} {u.name}={shown:g} {u.unit} is far beyond what the satellite could have "
                             f"(|{u.name}| <= {u.plausible * u.factor:g} {u.unit}); start within "
                             f"{bound * u.factor:g} {u.unit}")
    return values


__all__ = ["MAX_COUNT", "MAX_HOURS", "MAX_ORBITS", "MAX_POINTS_PER_ORBIT", "MAX_SEED", "MAX_SEEDS", "MAX_START_HOURS",
           "MAX_WORKERS", "count", "edit_sigma", "epoch", "flag", "float_in", "guess", "hours", "instruments",
           "int_up_to", "labelled", "name_list", "observed_count", "points_per_orbit", "positive_float", "positive_int",
           "prior_fitted", "seed", "seeds", "shown", "unknowns", "whole", "workers"]
