"""Satellites and cases as TOML files: load, validate, resolve a preset name, write a template.

The file mirrors the dataclasses field for field (same names, SI units in the names): a satellite's
top-level numbers, one ``[damper]`` and four ``[[booms]]`` (a, b, c, d); a case's ``name``, ``[orbit]``,
``[sun]`` and optional ``[field]``. Both begin with ``format_version``; a file of another version is
refused with what changed (FORMAT_CHANGES). Every refusal is one line naming the file and the field,
e.g. ``satellite.toml: booms[2].angle_deg: must lie in 0..90 deg, got 95.0``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections import namedtuple
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser under its old name, if installed
    import tomli as tomllib  # type: ignore[no-redef]

from ggfit.model import parts
from ggfit.model.cases import CASES, Case, Field, Orbit, Sun
from ggfit.model.constants import R_EARTH_M
from ggfit.model.satellite import SATELLITES, Boom, Damper, Satellite, Tolerances
from ggfit.support.errors import GGFitError
from ggfit.support.files import write_text

__all__ = [
    "FORMAT_VERSION", "dump", "dumps", "load_case", "load_satellite", "parse_case", "parse_satellite", "resolve_case",
    "resolve_satellite",
]


FORMAT_VERSION = 2
FORMAT_KEY = "format_version"
MIN_ALTITUDE_M = 100e3  # the Karman line: a case file's altitude below it is one in km, not in m
# The largest |value| (a vector's magnitude) of a field the model's premises hold for, in SI, with why: beyond it
# a file is refused at the door rather than left to fail in the integrator.
_LIMITS = {
    (Orbit, "altitude_m"): (9.0 * R_EARTH_M, ("the dayside magnetopause stands about 10 Earth radii from the centre "
                                              "(57400 km up): beyond it the field is not the Earth's dipole or IGRF")),
    (Orbit, "node_rate_deg_per_day"): (10.0, "J2 turns the node of the lowest orbit (100 km, equatorial) 9.4 deg/day"),
    (Sun, "longitude_rate_deg_per_day"): (2.0, "the Earth's orbit turns the sun's longitude 0.986 deg/day"),
    (Field, "equatorial_field_t"): (1e-4, ("three times the Earth's 3.1e-5 T, within 10% of which it has stayed "
                                           "since 1900")),
    (Satellite, "dipole_wb_m"): (1e-3, ("800 A m^2, a large magnetorquer's full output: in a 3e-5 T field its 2e-2 N m "
                                        "outweighs the gravity gradient's 6e-3 N m/rad on Table 1 at 1400 km")),
    (Satellite, "com_offset_m"): (10.0, "five times the 2 m offset d the fit finds plausible (Table 1: 0.17 m)"),
    (Satellite, "sphere_radius_m"): (2.5, "the widest launcher fairings are 5 m across (Table 1: 0.4 m)"),
    (Boom, "length_m"): (500.0, "twice the longest gravity-gradient booms flown (RAE-1's 229 m)"),
    (Damper, "boom_length_m"): (500.0, "twice the longest gravity-gradient booms flown (RAE-1's 229 m)"),
}
# What changed since each older format, per kind of file: the one line a refused file is told.
FORMAT_CHANGES = {
    "satellite": "products of inertia are product integrals since format 2; negate I12, I13, I23 of a file "
                 "written with tensor elements, then add format_version = 2 as the first key",
    "case": "case files carry format_version since format 2 and nothing else changed: add format_version = 2 "
            "as the first key",
}


# --- the schema: one entry per dataclass field, with its unit and a short description ---------


_Number = namedtuple("_Number", "unit doc")  # unit as messages and templates name it; "" if dimensionless
_Vector = namedtuple("_Vector", "size unit doc")
_Text = namedtuple("_Text", "doc")
_Flag = namedtuple("_Flag", "doc")
_Derived = namedtuple("_Derived", "doc")  # built from other keys, never named by a file
_Table = namedtuple("_Table", "cls doc")
_Tables = namedtuple("_Tables", "cls count doc")


_SCHEMA: dict[type, dict[str, object]] = {
    Boom: {
        "length_m": _Number("m", "boom length"),
        "diameter_m": _Number("m", "boom diameter"),
        "tip_mass_kg": _Number("kg", "tip mass"),
        "reflectivity": _Number("", "specular fraction 0..1, the rest absorbed"),
        "bending_radius_m": _Number("m", "minimum radius of curvature due to solar heating"),
        "angle_deg": _Number("deg", "beta, acute angle from the vertical b3, 0..90"),
        "line_density_kg_per_m": _Number("kg/m", "the tube's own mass per length; the hub's share of the inertia is "
                                         "what remains after the booms"),
        "tilt_deg": _Number("deg", "out of the b1-b3 plane, toward +b2, -90..90"),
    },
    Damper: {
        "inertia_kg_m2": _Number("kg m^2", "rod inertia about the hinge axis"),
        "boom_length_m": _Number("m", "each of the two collinear rod booms"),
        "tip_mass_kg": _Number("kg", "each rod tip mass"),
        "spring_n_m_per_rad": _Number("N m/rad", "hinge spring, Table 1 sign: negative restores"),
        "damping_n_m_s_per_rad": _Number("N m s/rad", "hinge damping, Table 1 sign: negative dissipates"),
        "bias_deg": _Number("deg", "spring zero relative to the rod's horizontal position"),
        "azimuth_deg": _Number("deg", "eta, rod direction from v1 toward v2, -90..90"),
    },
    Tolerances: {
        "moments_fraction": _Vector(2, "", "1-sigma of I11 and I33 beyond what the booms' rows carry, as fractions "
                                    "of each; I22 follows (planar)"),
        "hub_moment_kg_m2": _Number("kg m^2", "1-sigma of the hub's own share of I22 beyond I11 + I33"),
        "products_kg_m2": _Number("kg m^2", "1-sigma of each of the hub's own product integrals I12, I13, I23"),
        "boom_length_m": _Number("m", "1-sigma of each main boom's length"),
        "boom_angle_deg": _Number("deg", "1-sigma of each main boom's angle beta"),
        "reflectivity": _Number("", "1-sigma of each main boom's reflectivity"),
        "bending_radius_fraction": _Number("", "1-sigma of each bending radius, as a fraction of it"),
        "damper_inertia_fraction": _Number("", "1-sigma of the rod's inertia, as a fraction of it"),
        "damper_spring_fraction": _Number("", "1-sigma of the hinge spring, as a fraction of it"),
        "damper_damping_fraction": _Number("", "1-sigma of the hinge damping, as a fraction of it"),
        "damper_bias_deg": _Number("deg", "1-sigma of the spring zero (when theta_ds is not fitted)"),
        "sun_bias_deg": _Number("deg", "1-sigma of a bias of each sun sensor head's angles A and B"),
        "horizon_bias_deg": _Number("deg", "1-sigma of a bias of the horizon scanner's roll and pitch"),
        "damper_reading_bias_deg": _Number("deg", "1-sigma of a bias of the damper angle indicator"),
        "magnetometer_bias_nt": _Number("nT", "1-sigma of a bias of each magnetometer axis"),
        "boom_tilt_deg": _Number("deg", "1-sigma of each main boom's tilt out of the b1-b3 plane"),
        "boom_tip_mass_fraction": _Number("", "1-sigma of each main boom's tip mass, as a fraction of it"),
    },
    Satellite: {
        "mass_kg": _Number("kg", "total mass"),
        "inertia_kg_m2": _Vector(6, "kg m^2", "main body (I11, I22, I33, I12, I13, I23) in v; I12.. product "
                                 "integrals (J12 = -I12)"),
        "com_offset_m": _Vector(3, "m", "centre of mass relative to the sphere's centre, in b"),
        "dipole_wb_m": _Vector(3, "Wb m", "residual magnetic dipole (Coulombian, m/mu0 is A m^2), in b"),
        "sphere_radius_m": _Number("m", "main-body sphere radius (not in the paper)"),
        "damper": _Table(Damper, "the damper rod and its hinge"),
        "booms": _Tables(Boom, 4, "the four main booms in the order a, b, c, d"),
        "tolerances": _Table(Tolerances, "a priori 1-sigma of what the fit holds fixed (consider covariance)"),
    },
    Orbit: {
        "altitude_m": _Number("m", "circular orbit altitude above R_E"),
        "inclination_deg": _Number("deg", "inclination, 0..180"),
        "node_deg": _Number("deg", "right ascension of the ascending node, Omega"),
        "phase_deg": _Number("deg", "argument of latitude at t = 0 (mean, perigee + mean anomaly, when eccentric)"),
        "eccentricity": _Number("", "eccentricity, 0 for the circular orbit"),
        "perigee_deg": _Number("deg", "argument of perigee at t = 0"),
        "j2": _Flag("the J2 secular drift of node, perigee and mean anomaly"),
        "node_rate_deg_per_day": _Number("deg/day", "rate of a circular orbit's node; 0 holds the plane fixed as "
                                         "the paper does"),
    },
    Sun: {
        "ecliptic_longitude_deg": _Number("deg", "lambda, the sun's ecliptic longitude (fixed)"),
        "obliquity_deg": _Number("deg", "obliquity of the ecliptic"),
        "longitude_rate_deg_per_day": _Number("deg/day", "rate of the sun's longitude; 0 holds it fixed as the paper does"),
    },
    Field: {
        "equatorial_field_t": _Number("T", "dipole field at the surface on the magnetic equator"),
        "pole_latitude_deg": _Number("deg", "north geomagnetic pole latitude"),
        "pole_longitude_deg": _Number("deg", "north geomagnetic pole longitude, east positive"),
        "greenwich_angle_deg": _Number("deg", "sidereal angle of Greenwich at t = 0"),
        "coefficients": _Derived("the full IGRF of a dated case's epoch (epoch_utc), in place of the dipole"),
    },
    Case: {
        "name": _Text("label used in outputs"),
        "orbit": _Table(Orbit, "circular orbit"),
        "sun": _Table(Sun, "the sun, fixed during the data span; a dated record takes the sun of its dates"),
        "field": _Table(Field, "centred tilted dipole, DGRF 1970 (optional table); a dated record takes the IGRF "
                        "of its epoch (its full field to degree 13 at the actual position) and its Greenwich angle "
                        "unless the dipole here is changed"),
        "trajectory": _Derived("[orbit] tle = [line 1, line 2] or ephemeris = FILE instead of the elements"),
        "epoch_utc": _Text("t = 0 as ISO 8601 UTC; the sun and the Greenwich angle follow it"),
        "table_span_s": _Derived("the span a propagation asks of the environment along a non-circular orbit"),
    },
}

_BOOM_LABELS = (
    "boom a: up and forward (+b1, -b3)", "boom b: up and back (-b1, -b3)", "boom c: down and back (-b1, +b3)",
    "boom d: down and forward (+b1, +b3)",
)

for _cls, _entries in _SCHEMA.items():  # the schema must cover each dataclass exactly
    assert set(_entries) == {f.name for f in dataclasses.fields(_cls)}, _cls


class _FieldError(GGFitError):
    """A refusal already carrying its field path (no file name yet)."""


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def _unit_phrase(unit: str) -> str:
    return f"a number in {unit}" if unit else "a dimensionless number"


def _describe(value) -> str:
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    return repr(value)


def _number(value, unit: str, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _FieldError(f"{path}: expected {_unit_phrase(unit)}, got {_describe(value)}")
    if not math.isfinite(value):
        raise _FieldError(f"{path}: must be finite, got {value!r}")
    return float(value)


def _kind(spec) -> str:
    if isinstance(spec, _Number):
        return _unit_phrase(spec.unit)
    if isinstance(spec, _Vector):
        return f"an array of {spec.size} numbers" + (f" in {spec.unit}" if spec.unit else "")
    if isinstance(spec, _Text):
        return "a string"
    if isinstance(spec, _Flag):
        return "true or false"
    if isinstance(spec, _Table):
        return "a table"
    return f"{spec.count} tables"


def _value(spec, value, path: str):
    if isinstance(spec, _Number):
        return _number(value, spec.unit, path)
    if isinstance(spec, _Derived):
        raise _FieldError(f"{path}: unknown key ({spec.doc})")
    if isinstance(spec, _Table):
        if not isinstance(value, dict):
            raise _FieldError(f"{path}: expected a table [{path}], got {_describe(value)}")
        return _build(spec.cls, value, path)
    if isinstance(spec, _Tables):
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise _FieldError(f"{path}: expected {spec.count} [[{path}]] tables, got {_describe(value)}")
        if len(value) != spec.count:
            raise _FieldError(f"{path}: expected {spec.count} [[{path}]] tables ({spec.doc}), got {len(value)}")
        return tuple(_build(spec.cls, v, f"{path}[{k}]") for k, v in enumerate(value))
    if isinstance(spec, _Vector) and isinstance(value, list) and len(value) == spec.size:
        return tuple(_number(v, spec.unit, f"{path}[{k}]") for k, v in enumerate(value))
    if isinstance(spec, _Text) and isinstance(value, str) or isinstance(spec, _Flag) and isinstance(value, bool):
        return value
    raise _FieldError(f"{path}: expected {_kind(spec)}, got {_describe(value)}")  # a vector, text or flag


def _build(cls: type, table: dict, path: str):
    """One dataclass from one TOML table, refusing unknown, missing and ill-typed keys."""
    schema = _SCHEMA[cls]
    for key in table:
        if key not in schema:
            names = (name for name, spec in schema.items() if not isinstance(spec, _Derived))
            raise _FieldError(f"{_join(path, key)}: unknown key (expected one of {', '.join(names)})")
    kwargs = {}
    for f in dataclasses.fields(cls):
        spec = schema[f.name]
        if f.name not in table:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise _FieldError(f"{_join(path, f.name)}: missing ({_kind(spec)})")
            continue
        kwargs[f.name] = _value(spec, table[f.name], _join(path, f.name))
    if cls is Orbit and 0.0 < kwargs.get("altitude_m", MIN_ALTITUDE_M) < MIN_ALTITUDE_M:
        raise _FieldError(f"{_join(path, 'altitude_m')}: {kwargs['altitude_m']:g} m is below "
                          f"{MIN_ALTITUDE_M / 1e3:g} km, where nothing orbits; altitude_m is in metres "
                          "(800 km is 800000.0)")
    _check_limits(cls, kwargs, path)
    try:
        return cls(**kwargs)
    except GGFitError as exc:
        raise _FieldError(_locate(str(exc), schema, path)) from None


def _check_limits(cls: type, kwargs: dict, path: str) -> None:
    """Refuse a field beyond `_LIMITS`, saying the bound in its unit and why."""
    for (owner, name), (largest, why) in _LIMITS.items():
        if owner is not cls or name not in kwargs:
            continue
        value = kwargs[name]
        size = math.hypot(*value) if isinstance(value, tuple) else abs(value)
        if size > largest:
            unit = _SCHEMA[cls][name].unit
            what = "magnitude " if isinstance(value, tuple) else "|value| "
            raise _FieldError(f"{_join(path, name)}: {what}{size:g} {unit} is beyond {largest:g} {unit} ({why})")


def _locate(message: str, schema: dict, path: str) -> str:
    """Turn a dataclass message 'angle_deg must lie in ...' into 'booms[2].angle_deg: must lie in ...'."""
    for name in sorted(schema, key=len, reverse=True):
        for sep in (": ", " "):
            if message.startswith(name + sep):
                return f"{_join(path, name)}: {message[len(name) + len(sep):]}"
    return f"{path}: {message}" if path else message


def _check_version(table: dict, kind: str, source: str) -> None:
    """Refuse a file without format_version or of another version, saying what changed and how to convert."""
    version = table.pop(FORMAT_KEY, None)
    if version is None:
        raise GGFitError(f"{source}: no {FORMAT_KEY} (a {kind} file of format 1): {FORMAT_CHANGES[kind]}")
    if isinstance(version, bool) or not isinstance(version, int):
        raise GGFitError(f"{source}: {FORMAT_KEY}: expected the integer {FORMAT_VERSION}, got {_describe(version)}")
    if version < FORMAT_VERSION:
        raise GGFitError(f"{source}: {FORMAT_KEY} = {version} is older than {FORMAT_VERSION}: {FORMAT_CHANGES[kind]}")
    if version > FORMAT_VERSION:
        raise GGFitError(f"{source}: {FORMAT_KEY} = {version} is newer than this ggfit reads ({FORMAT_VERSION}); "
                         "upgrade ggfit")


def _parse(text: str, kind: str, source: str, build):
    """build(table) of a TOML text of that kind, its version checked, its refusals naming source."""
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise GGFitError(f"{source}: not valid TOML: {exc}") from None
    _check_version(table, kind, source)
    try:
        return build(table)
    except _FieldError as exc:
        raise GGFitError(f"{source}: {exc}") from None


def _read(path) -> str:
    try:
        return Path(path).read_text(encoding="utf-8-sig")  # a Windows editor's byte-order mark is no error
    except UnicodeDecodeError:
        raise GGFitError(f"{path}: not a UTF-8 text file") from None
    except OSError as exc:
        raise GGFitError(f"{path}: cannot read ({exc.strerror or exc})") from None


def parse_satellite(text: str, source: str = "<string>") -> Satellite:
    """A Satellite from TOML text; `source` names it in error messages."""
    return _parse(text, "satellite", source, lambda table: _with_a_hub(_build(Satellite, table, "")))


def _with_a_hub(satellite: Satellite) -> Satellite:
    """Refuse booms heavier than the whole satellite: mass_kg includes the booms (their tip masses and tubes)."""
    booms_kg, _, _ = parts.booms_about_centre(satellite.sphere_radius_m, satellite.boom_parts())
    if booms_kg >= satellite.mass_kg:
        raise _FieldError(f"mass_kg: {satellite.mass_kg:g} kg, but the four booms alone weigh {booms_kg:.4g} kg; "
                          "mass_kg is the whole satellite's, booms included")
    return satellite


def parse_case(text: str, source: str = "<string>", folder: str | Path = ".") -> Case:
    """A Case from TOML text; `source` names it in error messages, `folder` holds an ephemeris file it names."""
    return _parse(text, "case", source, lambda table: _dated_case(table, Path(folder)))


def _dated_case(table: dict, folder: Path) -> Case:
    """A case whose [orbit] may fly a TLE or an ephemeris, at a top-level epoch_utc (sun and Greenwich angle)."""
    from ggfit.io.dates import case_at_epoch
    from ggfit.io.ephemeris import julian_date, parse_epoch_utc

    table = dict(table)
    epoch_text, epoch = table.get("epoch_utc"), None
    if epoch_text is not None:
        try:
            epoch = parse_epoch_utc(_value(_SCHEMA[Case]["epoch_utc"], epoch_text, "epoch_utc"))
        except GGFitError as exc:
            raise _FieldError(f"epoch_utc: {exc}") from None
        if "sun" in table:
            raise _FieldError("sun: not with epoch_utc (the sun follows the epoch)")
        table["sun"] = {"ecliptic_longitude_deg": 0.0}
    orbit, trajectory = table.get("orbit"), None
    if isinstance(orbit, dict) and ("tle" in orbit or "ephemeris" in orbit):
        if len(orbit) != 1:
            raise _FieldError("orbit: tle or ephemeris alone (the elements follow from it)")
        if epoch is None:
            raise _FieldError("epoch_utc: missing (required with [orbit] tle or ephemeris)")
        trajectory = _trajectory(orbit, epoch, julian_date(epoch), folder)
        mean = trajectory.mean_orbit()
        table["orbit"] = {f.name: getattr(mean, f.name) for f in dataclasses.fields(Orbit)}
    case = _build(Case, table, "")
    if epoch is not None:
        dated = case_at_epoch(dataclasses.replace(case, epoch_utc=None), epoch)
        case = dataclasses.replace(dated, trajectory=trajectory, epoch_utc=case.epoch_utc)
    return case


def _trajectory(orbit: dict, epoch, jd: float, folder: Path):
    from ggfit.io.orbit_files import read_ephemeris
    from ggfit.model.orbit import Tle

    if "tle" in orbit:
        lines = orbit["tle"]
        if not (isinstance(lines, list) and len(lines) == 2 and all(isinstance(x, str) for x in lines)):
            raise _FieldError(f"orbit.tle: expected two strings (the element set's lines), got {_describe(lines)}")
        whole = float(math.floor(jd - 0.5) + 0.5)
        try:
            return Tle(lines[0], lines[1], (whole, jd - whole))
        except GGFitError as exc:
            raise _FieldError(f"orbit.{exc}") from None
    name = orbit["ephemeris"]
    if not isinstance(name, str):
        raise _FieldError(f"orbit.ephemeris: expected a file name, got {_describe(name)}")
    path = Path(name) if Path(name).is_absolute() else folder / name
    try:
        return read_ephemeris(path, epoch)
    except GGFitError as exc:
        raise _FieldError(f"orbit.ephemeris: {exc}") from None


def load_satellite(path) -> Satellite:
    """A Satellite from a TOML file."""
    return parse_satellite(_read(path), str(path))


def load_case(path) -> Case:
    """A Case from a TOML file."""
    return parse_case(_read(path), str(path), Path(path).parent)


def _looks_like_path(text: str) -> bool:
    return text.lower().endswith(".toml") or os.sep in text or "/" in text or Path(text).is_file()


def _resolve(name_or_path, presets: dict, letter_case, load, kind: str):
    text = str(name_or_path)
    if letter_case(text) in presets:
        return presets[letter_case(text)]
    if _looks_like_path(text):
        return load(text)
    raise GGFitError(f"unknown {kind} {text!r}: give a preset ({', '.join(presets)}) or a .toml file")


def resolve_satellite(name_or_path) -> Satellite:
    """A preset by name (actual, assumed; any letter case) or a satellite TOML file."""
    return _resolve(name_or_path, SATELLITES, str.lower, load_satellite, "satellite")


def resolve_case(name_or_path) -> Case:
    """A preset by name (I, II, III, IV; any letter case) or a case TOML file."""
    return _resolve(name_or_path, CASES, str.upper, load_case, "case")


# --- writing: a hand-written TOML serializer for these dataclasses ------------------------------


def _toml_scalar(spec, value) -> str:
    """A TOML value; a float's shortest round-tripping repr is always a TOML float (inf and nan too)."""
    if isinstance(spec, _Flag):
        return "true" if value else "false"
    if isinstance(spec, _Text):
        return json.dumps(value)  # a JSON string is a valid TOML basic string
    if isinstance(spec, _Vector):
        return "[" + ", ".join(repr(float(v)) for v in value) + "]"
    return repr(float(value))


def _comment(spec) -> str:
    unit = getattr(spec, "unit", "")
    return f"  # {unit}: {spec.doc}" if unit else f"  # {spec.doc}"


def _table_lines(obj) -> tuple[list[str], list[tuple[str, object, object]]]:
    """Key lines of one table, and its sub-tables (name, spec, value) in schema order."""
    schema = _SCHEMA[type(obj)]
    lines, tables = [], []
    for name, spec in schema.items():
        value = getattr(obj, name)
        if isinstance(spec, _Derived) or value is None:
            continue
        if isinstance(spec, (_Table, _Tables)):
            tables.append((name, spec, value))
        else:
            lines.append(f"{name} = {_toml_scalar(spec, value)}{_comment(spec)}")
    return lines, tables


def dumps(obj, title: str | None = None) -> str:
    """TOML text for a Satellite or a Case; load_satellite/load_case read it back equal."""
    if type(obj) not in (Satellite, Case):
        raise GGFitError(f"can write a Satellite or a Case, not {type(obj).__name__}")
    kind = "satellite" if isinstance(obj, Satellite) else "case"
    out = [
        f"# ggfit {kind}" + (f": {title}" if title else ""),
        "# SI units as named in each key; angles in degrees. Edit and pass as a file path.",
        f"{FORMAT_KEY} = {FORMAT_VERSION}  # the file's convention; ggfit refuses a file of another",
    ]
    if isinstance(obj, Satellite):
        out.append("# Frames: b body (b3 to nadir, b1 along the velocity), v principal axes of Table 1.")
    lines, tables = _table_lines(obj)
    out += lines
    for name, spec, value in tables:
        if isinstance(obj, Case) and name == "sun" and obj.epoch_utc is not None:
            continue  # the sun of the epoch
        items = [value] if isinstance(spec, _Table) else list(value)
        for k, item in enumerate(items):
            sub_lines, _ = _table_lines(item)
            if isinstance(obj, Case) and name == "orbit" and obj.trajectory is not None:
                sub_lines = _trajectory_lines(obj.trajectory)
            out.append("")
            if isinstance(spec, _Table):
                out.append(f"[{name}]  # {spec.doc}")
            else:
                out.append(f"[[{name}]]  # {name}[{k}], {_BOOM_LABELS[k]}")  # booms, the only array of tables
            out += sub_lines
    return "\n".join(out) + "\n"


def _trajectory_lines(trajectory) -> list[str]:
    if hasattr(trajectory, "line1"):
        return [f"tle = [{json.dumps(trajectory.line1)}, {json.dumps(trajectory.line2)}]  # SGP4, TEME taken as i"]
    return [f"ephemeris = {json.dumps(str(Path(trajectory.source).resolve()))}  # t_s from epoch_utc, r and v in i"]


def dump(obj, path, title: str | None = None) -> None:
    """Write dumps(obj) to path (files.write_text: temporary file, then rename)."""
    write_text(path, dumps(obj, title))
