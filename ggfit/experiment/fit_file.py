"""The fit JSON as ggfit writes it: the result record with its schema, version, provenance, physical
covariance and residuals (what `predict` reads back, refusing a schema it does not know).
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from ggfit.estimation.fit import FitResult
from ggfit.io.ephemeris import parse_epoch_utc
from ggfit.model.unknowns import NAMES, UNKNOWNS
from ggfit.support.errors import GGFitError

SCHEMA_VERSION = 2  # 1: the fit JSON before schema_version (read as 1 when absent)
KNOWN_SCHEMAS = (1, 2)
STATE_UNITS = ("rad", "rad", "rad", "rad/s", "rad/s", "rad/s", "rad", "rad/s")


def ggfit_version() -> str:
    """The installed distribution's version, or "unknown".

    Read from the first ggfit-*.dist-info/METADATA on sys.path, which is what importlib.metadata finds
    first; importlib.metadata itself (30-40 ms to import, every `ggfit` command asks) only if there is none.
    """
    for entry in sys.path:
        for metadata in sorted(Path(entry or ".").glob("ggfit-*.dist-info/METADATA")):
            try:
                lines = metadata.read_text(encoding="utf-8").splitlines()
            except (OSError, UnicodeDecodeError):
                continue
            for line in lines:
                if line.startswith("Version:"):
                    return line.partition(":")[2].strip()
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ggfit")
    except PackageNotFoundError:
        return "unknown"


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _unit(name: str) -> str:
    if name in NAMES:
        unit = UNKNOWNS[NAMES.index(name)].unit
        return "rad" if unit == "deg" else unit
    return STATE_UNITS[int(name.split("_")[1])]  # x0_i[_k]


def covariance_json(result: FitResult, z_names) -> dict:
    """The full covariance over z (chosen unknowns[, initial states]) in SI, with names and units."""
    return {"names": list(z_names), "units": [_unit(n) for n in z_names],
            "matrix": np.asarray(result.covariance).tolist()}


def fit_json(result: FitResult, z_names, provenance: dict) -> dict:
    """FitResult.to_json with schema_version, ggfit version, provenance, covariance and residuals."""
    tables = result.residual_tables
    return {
        "schema_version": SCHEMA_VERSION,
        "ggfit_version": ggfit_version(),
        "provenance": provenance,
        **result.to_json(),
        "covariance": covariance_json(result, z_names),
        "editing": None if result.editing is None else result.editing.to_json(),
        "multistart": result.multistart,
        "minima": list(result.minima),
        "residual_tests": [t.to_json() for t in result.residual_tests],
        "residuals": [t.to_json() for t in tables],
    }


def fit_epoch(path):
    """The epoch of a one-record fit JSON's record (provenance epoch_utc), or None."""
    data = json.loads(Path(path).read_text(encoding="utf-8"))
    epochs = (data.get("provenance") or {}).get("epoch_utc") or [None]
    if not isinstance(epochs, list) or len(epochs) != 1 or epochs[0] is None:
        return None
    try:
        return parse_epoch_utc(epochs[0])
    except GGFitError as exc:
        raise GGFitError(f"{path}: provenance epoch_utc: {exc}") from None


def fit_truth(path) -> str | None:
    """The truth satellite of a fit JSON whose record ggfit simulated (provenance without observations; 'actual'
    when the file does not name it), or None for a fit of a record read from a file: nothing to compare with."""
    provenance = json.loads(Path(path).read_text(encoding="utf-8")).get("provenance") or {}
    if provenance and not provenance.get("observations"):
        return provenance.get("truth_satellite") or "actual"
    return None


def check_schema(data: dict) -> None:
    """Refuse a fit JSON of a schema this ggfit does not know."""
    schema = data.get("schema_version", 1) if isinstance(data, dict) else None
    if schema not in KNOWN_SCHEMAS:
        raise GGFitError(f"fit JSON schema_version {schema!r} is not one this ggfit {ggfit_version()} reads "
                         f"({', '.join(map(str, KNOWN_SCHEMAS))})")


__all__ = ["SCHEMA_VERSION", "check_schema", "covariance_json", "fit_epoch", "fit_json", "fit_truth", "ggfit_version", "sha256_text"]
