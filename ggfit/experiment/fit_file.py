"""The fit JSON as ggfit writes it (schema, version, provenance, covariance, residuals) and what `predict` reads
back of it, refusing a schema it does not know."""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from ggfit.estimation.fit import FitResult
from ggfit.io.ephemeris import parse_epoch_utc
from ggfit.model.satellite import ASSUMED, SATELLITES, Satellite
from ggfit.model.unknowns import NAMES, UNKNOWNS
from ggfit.support.errors import GGFitError

SCHEMA_VERSION = 3  # 1: before schema_version (read as 1 when absent); 3: records the fitting satellite
KNOWN_SCHEMAS = (1, 2, 3)  # 1 and 2 record no fitting satellite: Table 1 assumed
STATE_UNITS = ("rad", "rad", "rad", "rad/s", "rad/s", "rad/s", "rad", "rad/s")


def ggfit_version() -> str:
    """The installed distribution's version, or "unknown": from the first ggfit-*.dist-info/METADATA on sys.path
    (what importlib.metadata finds first), importlib.metadata itself (slow to import) only if there is none."""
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


def satellite_name(satellite: Satellite) -> str:
    """The Table 1 preset's name of a satellite equal to one, else "given"."""
    return next((name for name, preset in SATELLITES.items() if preset == satellite), "given")


def satellite_label(name: str) -> str:
    """A satellite as the outputs name it: a Table 1 preset in lower case, a file as given."""
    return name.lower() if name.lower() in SATELLITES else name


def satellite_record(satellite: Satellite, name: str | None = None) -> tuple[dict, str]:
    """(provenance entries, TOML text) of the fitting satellite: its name (default the preset's, or "given") and
    the SHA-256 of its TOML text (which parse_satellite reads back equal)."""
    from ggfit.io.config import dumps

    text = dumps(satellite, "the fitting satellite")
    return {"satellite": name or satellite_name(satellite), "satellite_sha256": sha256_text(text)}, text


def fit_satellite(data: dict) -> Satellite:
    """The satellite a fit JSON was fitted on: its satellite_toml, checked against the provenance's SHA-256;
    Table 1 assumed for a fit JSON that records none."""
    text = data.get("satellite_toml")
    if text is None:
        return ASSUMED
    if not isinstance(text, str):
        raise GGFitError("satellite_toml: expected the fitting satellite's TOML text")
    expected = (data.get("provenance") or {}).get("satellite_sha256")
    if expected is not None and expected != sha256_text(text):
        raise GGFitError("satellite_toml: its SHA-256 differs from the provenance's satellite_sha256 (edited?)")
    from ggfit.io.config import parse_satellite

    return parse_satellite(text, "satellite_toml")


def fit_json(result: FitResult, z_names, provenance: dict, satellite_toml: str | None = None,
             case_tomls=None) -> dict:
    """FitResult.to_json with schema_version, ggfit version, provenance, the fitting satellite's TOML text, each
    record's case as TOML (at its record's epoch), the covariance over z (chosen unknowns[, initial states]) and
    residuals."""
    tables = result.residual_tables
    return {
        "schema_version": SCHEMA_VERSION,
        "ggfit_version": ggfit_version(),
        "provenance": provenance,
        **({} if satellite_toml is None else {"satellite_toml": satellite_toml}),
        **({} if case_tomls is None else {"case_toml": list(case_tomls)}),
        **result.to_json(),
        "covariance": {"names": list(z_names), "units": [_unit(n) for n in z_names],  # over z, SI
                       "matrix": np.asarray(result.covariance).tolist()},
        "editing": None if result.editing is None else result.editing.to_json(),
        "multistart": result.multistart,
        "minima": list(result.minima),
        "residual_tests": [t.to_json() for t in result.residual_tests],
        "residuals": [t.to_json() for t in tables],
    }


def fit_case(path):
    """The case a one-record fit JSON was fitted in, from its case_toml (the user's own, not a preset of its name);
    None for a joint fit or a fit JSON that records none."""
    texts = json.loads(Path(path).read_text(encoding="utf-8")).get("case_toml")
    if not isinstance(texts, list) or len(texts) != 1 or not isinstance(texts[0], str):
        return None
    from ggfit.io.config import parse_case

    return parse_case(texts[0], f"{path}: case_toml")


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
    """The truth satellite of a fit JSON whose record ggfit simulated ('actual' when the file names none), or None:
    a record read from a file, or a truth given as a Satellite ("given", which the file cannot rebuild)."""
    provenance = json.loads(Path(path).read_text(encoding="utf-8")).get("provenance") or {}
    if provenance and not provenance.get("observations"):
        truth = provenance.get("truth_satellite") or "actual"
        return None if truth == "given" else truth
    return None


def check_schema(data: dict) -> None:
    """Refuse a fit JSON of a schema this ggfit does not know."""
    schema = data.get("schema_version", 1) if isinstance(data, dict) else None
    if schema not in KNOWN_SCHEMAS:
        raise GGFitError(f"fit JSON schema_version {schema!r} is not one this ggfit {ggfit_version()} reads "
                         f"({', '.join(map(str, KNOWN_SCHEMAS))})")


__all__ = ["SCHEMA_VERSION", "check_schema", "fit_case", "fit_epoch", "fit_json", "fit_satellite", "fit_truth",
           "ggfit_version", "satellite_label", "satellite_name", "satellite_record", "sha256_text"]
