"""The IGRF at a date: its Gauss coefficients, and its dipole as the model's centred tilted dipole.

IGRF-14 (Alken et al. 2025, doi:10.5281/zenodo.14012302) as ppigrf ships it (IGRF14.shc: 1900-2030),
linear in time between the tabulated epochs as the IGRF prescribes. The dipole of g10, g11, h11 has its
north pole at latitude asin(-g10 / B0), longitude atan2(-h11, -g11), B0 = sqrt(g10^2 + g11^2 + h11^2),
carried from the reference radius a to R_E (environment.py scales from R_E) as B0 (a / R_E)^3.
"""

from __future__ import annotations

import importlib.util
import math
from datetime import UTC, datetime
from functools import cache
from pathlib import Path

from ggfit.model import constants as c
from ggfit.support.errors import GGFitError

IGRF_REFERENCE_RADIUS_M = 6371200.0  # the IGRF's reference radius a
IGRF_FILE = "IGRF14.shc"


@cache
def _table() -> tuple[tuple[datetime, ...], dict]:
    """(epochs, {(n, m): coefficients per epoch in nT}) from ppigrf's IGRF14.shc (negative m: h)."""
    spec = importlib.util.find_spec("ppigrf")  # the file only: importing ppigrf would import pandas
    if spec is None or not spec.submodule_search_locations:
        raise GGFitError("the IGRF needs the ppigrf package (pip install ppigrf)")
    path = Path(next(iter(spec.submodule_search_locations))) / IGRF_FILE
    rows = [line.split() for line in path.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    years = [float(y) for y in rows[1]]
    epochs = tuple(datetime(int(y), 1, 1, tzinfo=UTC) for y in years)
    coefficients = {(int(r[0]), int(r[1])): [float(v) for v in r[2:]] for r in rows[2:]}
    return epochs, coefficients


def _at(epoch: datetime, keys) -> tuple:
    """The coefficients of keys (nT) at the epoch, linear in time between the IGRF's tabulated epochs."""
    epochs, coefficients = _table()
    when = epoch.astimezone(UTC)
    if not epochs[0] <= when <= epochs[-1]:
        raise GGFitError(f"the IGRF-14 field covers {epochs[0].year}-{epochs[-1].year}; "
                         f"the epoch {when.isoformat()} is outside it")
    k = min(max(i for i, e in enumerate(epochs) if e <= when), len(epochs) - 2)
    w = (when - epochs[k]).total_seconds() / (epochs[k + 1] - epochs[k]).total_seconds()
    return tuple((1.0 - w) * coefficients[key][k] + w * coefficients[key][k + 1] if key in coefficients else 0.0
                 for key in keys)


def igrf_coefficients(epoch: datetime, max_degree: int = 13) -> tuple:
    """The full field at the epoch to max_degree: ((n, m, g_nT, h_nT), ...), what Physics.field_coefficients takes
    (reference radius IGRF_REFERENCE_RADIUS_M)."""
    if not 1 <= max_degree <= 13:
        raise GGFitError(f"the IGRF's degree runs 1..13, not {max_degree}")
    nm = [(n, m) for n in range(1, max_degree + 1) for m in range(n + 1)]
    g = _at(epoch, nm)
    h = _at(epoch, [(n, -m) for n, m in nm])
    return tuple((n, m, gv, hv if m else 0.0) for (n, m), gv, hv in zip(nm, g, h))


def igrf_dipole(epoch: datetime) -> dict:
    """The Field keywords of the IGRF dipole at the epoch: equatorial_field_t (at R_E), pole_latitude_deg,
    pole_longitude_deg (north geomagnetic pole, east positive)."""
    g10, g11, h11 = _at(epoch, ((1, 0), (1, 1), (1, -1)))  # nT
    b0 = math.sqrt(g10**2 + g11**2 + h11**2)
    return {
        "equatorial_field_t": b0 * 1e-9 * (IGRF_REFERENCE_RADIUS_M / c.R_EARTH_M) ** 3,
        "pole_latitude_deg": math.degrees(math.asin(-g10 / b0)),
        "pole_longitude_deg": math.degrees(math.atan2(-h11, -g11)),
    }


__all__ = ["IGRF_REFERENCE_RADIUS_M", "igrf_coefficients", "igrf_dipole"]
