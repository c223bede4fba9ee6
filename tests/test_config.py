"""TOML satellites and cases: presets round-trip, bad files are refused in one line naming the field."""

from __future__ import annotations

import dataclasses

import pytest

from ggfit.io import config
from ggfit.model.cases import CASES
from ggfit.model.satellite import ACTUAL, ASSUMED, SATELLITES
from ggfit.support.errors import GGFitError


@pytest.mark.parametrize("name", list(SATELLITES))
def test_satellite_presets_round_trip(name, tmp_path):
    path = tmp_path / "satellite.toml"
    config.dump(SATELLITES[name], path)
    assert config.load_satellite(path) == SATELLITES[name]
    assert config.resolve_satellite(str(path)) == SATELLITES[name]


@pytest.mark.parametrize("name", list(CASES))
def test_case_presets_round_trip(name, tmp_path):
    path = tmp_path / "case.toml"
    config.dump(CASES[name], path)
    assert config.load_case(path) == CASES[name]


def test_case_field_table_is_optional():
    text = config.dumps(CASES["II"])
    text = text[: text.index("[field]")]
    assert config.parse_case(text) == CASES["II"]


def test_resolve_presets_by_name():
    assert config.resolve_case("iii") is CASES["III"]
    assert config.resolve_case("IV") is CASES["IV"]
    assert config.resolve_satellite("Assumed") is ASSUMED
    assert config.resolve_satellite("actual") is ACTUAL
    with pytest.raises(GGFitError, match=r"unknown case 'V': give a preset \(I, II, III, IV\)"):
        config.resolve_case("V")
    with pytest.raises(GGFitError, match="unknown satellite 'nominal'"):
        config.resolve_satellite("nominal")
    with pytest.raises(GGFitError, match=r"^missing\.toml: cannot read"):
        config.resolve_satellite("missing.toml")


ACTUAL_TOML = config.dumps(ACTUAL)
CASE_TOML = config.dumps(CASES["I"])

SATELLITE_ERRORS = [
    ("angle_deg = 28.2", "angle_deg = 95", "satellite.toml: booms[2].angle_deg: must lie in 0..90 deg, got 95.0"),
    (
        "length_m = 30.1",
        'length_m = "30 cm"',
        "satellite.toml: booms[1].length_m: expected a number in m, got the string '30 cm'",
    ),
    ("mass_kg = 223.0", "mass_kgs = 223.0", "satellite.toml: mass_kgs: unknown key (expected one of mass_kg,"),
    ("bias_deg = 0.5", "", "satellite.toml: damper.bias_deg: missing (a number in deg)"),
    (
        "spring_n_m_per_rad = -0.000536",
        "spring_n_m_per_rad = 0.000536",
        "satellite.toml: damper.spring_n_m_per_rad: must be <= 0",
    ),
    (
        "reflectivity = 0.9",
        "reflectivity = true",
        "satellite.toml: booms[2].reflectivity: expected a dimensionless number, got the boolean true",
    ),
    (
        "com_offset_m = [0.16, 0.0, -0.04]",
        "com_offset_m = [0.16, 0.0]",
        "satellite.toml: com_offset_m: expected an array of 3 numbers in m, got an array of 2",
    ),
    (
        "dipole_wb_m = [-1.31e-06,",
        'dipole_wb_m = ["x",',
        "satellite.toml: dipole_wb_m[0]: expected a number in Wb m, got the string 'x'",
    ),
    ("mass_kg = 223.0", "mass_kg = -223.0", "satellite.toml: mass_kg: must be a positive number, got -223.0"),
    ("mass_kg = 223.0", "mass_kg = nan", "satellite.toml: mass_kg: must be finite, got nan"),
    ("[3005.0,", "[-3005.0,", "satellite.toml: inertia_kg_m2: inertia tensor is not positive definite"),
    (
        "azimuth_deg = ",
        "azimuth_deg = 120.0 # ",
        "satellite.toml: damper.azimuth_deg: must lie in -90..90 deg, got 120.0",
    ),
    ("[damper]", "[dampers]", "satellite.toml: dampers: unknown key"),
    (
        "inertia_kg_m2 = 122.3",
        "inertia = 122.3",
        "satellite.toml: damper.inertia: unknown key (expected one of inertia_kg_m2,",
    ),
    ("mass_kg = 223.0", "mass_kg = = 223.0", "satellite.toml: not valid TOML:"),
    ("mass_kg = 223.0", "mass_kg = 3.0", "satellite.toml: mass_kg: 3 kg, but the four booms alone weigh"),
    ("dipole_wb_m = [-1.31e-06,", "dipole_wb_m = [1e3,",  # before: CVODES chatter, then exit 70
     "satellite.toml: dipole_wb_m: magnitude 1000 Wb m is beyond 0.001 Wb m (800 A m^2"),
    ("length_m = 30.7", "length_m = 1e12", "satellite.toml: booms[0].length_m: |value| 1e+12 m is beyond 500 m"),
    ("com_offset_m = [0.16,", "com_offset_m = [1e12,", "satellite.toml: com_offset_m: magnitude 1e+12 m is beyond 10 m"),
    ("sphere_radius_m = 0.4", "sphere_radius_m = 1e12", "satellite.toml: sphere_radius_m: |value| 1e+12 m is beyond"),
    ("boom_length_m = 15.0", "boom_length_m = 600.0", "satellite.toml: damper.boom_length_m: |value| 600 m is beyond"),
]


@pytest.mark.parametrize("old, new, message", SATELLITE_ERRORS, ids=[m.split(": ")[1] for _, _, m in SATELLITE_ERRORS])
def test_bad_satellite_file_names_the_field(old, new, message, tmp_path):
    assert old in ACTUAL_TOML
    path = tmp_path / "satellite.toml"
    path.write_text(ACTUAL_TOML.replace(old, new, 1))
    with pytest.raises(GGFitError) as info:
        config.load_satellite(path)
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith(str(path)) and text[len(str(path)) - len("satellite.toml") :].startswith(message), text


def test_a_byte_order_mark_and_crlf_line_ends_are_no_error(tmp_path):
    """A TOML file saved by a Windows editor (UTF-8 byte-order mark, CRLF) loads as the plain file."""
    path = tmp_path / "satellite.toml"
    path.write_bytes(b"\xef\xbb\xbf" + ACTUAL_TOML.replace("\n", "\r\n").encode())
    assert config.load_satellite(path) == ACTUAL
    path.write_bytes(b"\xef\xbb\xbf" + CASE_TOML.encode())
    assert config.load_case(path) == CASES["I"]


def test_wrong_number_of_booms():
    head, _, _ = ACTUAL_TOML.rpartition("[[booms]]")
    with pytest.raises(GGFitError, match=r"^sat\.toml: booms: expected 4 \[\[booms\]\] tables .*got 3$"):
        config.parse_satellite(head, "sat.toml")


CASE_ERRORS = [
    ('name = "I"', "name = 1", "case.toml: name: expected a string, got 1"),
    ("[orbit]", "[orbits]", "case.toml: orbits: unknown key (expected one of name, orbit, sun, field, epoch_utc)"),
    (
        "altitude_m = 1400000.0",
        'altitude_m = "1400 km"',
        "case.toml: orbit.altitude_m: expected a number in m, got the string '1400 km'",
    ),
    ("altitude_m = 1400000.0", "altitude_m = 1400.0",  # not "eccentricity puts the perigee below the surface"
     "case.toml: orbit.altitude_m: 1400 m is below 100 km, where nothing orbits; altitude_m is in metres"),
    (
        "inclination_deg = 90.0",
        "inclination_deg = 190.0",
        "case.toml: orbit.inclination_deg: must lie in 0..180 deg, got 190.0",
    ),
    ("ecliptic_longitude_deg = 0.0", "", "case.toml: sun.ecliptic_longitude_deg: missing (a number in deg)"),
    (
        "pole_latitude_deg = 78.6",
        "pole_latitude_deg = 95.0",
        "case.toml: field.pole_latitude_deg: must lie in -90..90 deg, got 95.0",
    ),
    ("altitude_m = 1400000.0", "altitude_m = 1e9",  # before: LinAlgError, exit 70
     "case.toml: orbit.altitude_m: |value| 1e+09 m is beyond 5.74032e+07 m (the dayside magnetopause"),
    ("node_rate_deg_per_day = 0.0", "node_rate_deg_per_day = -1e12", "case.toml: orbit.node_rate_deg_per_day: |value|"),
    ("longitude_rate_deg_per_day = 0.0", "longitude_rate_deg_per_day = 1e12", "case.toml: sun.longitude_rate_deg_"),
    ("equatorial_field_t = 3.0829e-05", "equatorial_field_t = 1e12", "case.toml: field.equatorial_field_t: |value|"),
]


@pytest.mark.parametrize("old, new, message", CASE_ERRORS, ids=[m.split(": ")[1] for _, _, m in CASE_ERRORS])
def test_bad_case_file_names_the_field(old, new, message):
    assert old in CASE_TOML
    with pytest.raises(GGFitError) as info:
        config.parse_case(CASE_TOML.replace(old, new, 1), "case.toml")
    assert "\n" not in str(info.value)
    assert str(info.value).startswith(message), str(info.value)


def test_template_is_commented_with_units():
    text = config.dumps(ACTUAL, "Table 1, actual")
    assert text.startswith("# ggfit satellite: Table 1, actual\n")
    assert "bias_deg = 0.5  # deg:" in text and "[[booms]]  # booms[3], boom d" in text


def test_other_values_survive_the_round_trip():
    odd = dataclasses.replace(ACTUAL, dipole_wb_m=(1e-300, -0.0, 1.2345678901234567e-5))
    assert config.parse_satellite(config.dumps(odd)) == odd


@pytest.mark.parametrize("kind, obj", [("satellite", ACTUAL), ("case", CASES["I"])])
def test_a_file_of_an_older_format_is_refused_saying_how_to_convert(kind, obj):
    text = config.dumps(obj)
    assert f"format_version = {config.FORMAT_VERSION}" in text
    parse = config.parse_satellite if kind == "satellite" else config.parse_case
    old = "\n".join(line for line in text.splitlines() if not line.startswith("format_version"))
    for bad in (old, text.replace("format_version = 2", "format_version = 1"),
                text.replace("format_version = 2", "format_version = 3"),
                text.replace("format_version = 2", 'format_version = "2"')):
        with pytest.raises(GGFitError) as info:
            parse(bad, f"{kind}.toml")
        assert "\n" not in str(info.value) and str(info.value).startswith(f"{kind}.toml: ")
    with pytest.raises(GGFitError) as info:
        parse(old, f"{kind}.toml")
    if kind == "satellite":
        assert "negate I12, I13, I23 of a file written with tensor elements" in str(info.value)
    assert "add format_version = 2" in str(info.value)


def test_the_tensor_element_satellite_of_format_1_never_loads(tmp_path, capsys):
    """A satellite written before the product-integral reading (no format_version, products negated) is refused
    by the commands in one line, not fitted as a satellite whose principal axes are 9 deg off."""
    from ggfit.cli import main

    text = config.dumps(ACTUAL)
    old = "\n".join(line for line in text.splitlines() if not line.startswith("format_version"))
    path = tmp_path / "old.toml"
    path.write_text(old)
    assert main(["modes", "--satellite", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ggfit: error: {path}: no format_version") and err.count("\n") == 1
    assert "product integrals since format 2" in err


def test_a_dated_case_fitted_at_another_epoch_flies_that_epochs_igrf():
    """A case file with epoch_utc 2020 given a record of 2029: the sun is 2029's, and so is the field (its IGRF
    dipole and coefficients), not the 2020 IGRF the file was read with."""
    from ggfit.io.dates import case_at_epoch
    from ggfit.io.ephemeris import parse_epoch_utc
    from ggfit.io.geomagnetic import igrf_coefficients, igrf_dipole

    text = CASE_TOML.replace('name = "I"', 'name = "I"\nepoch_utc = "2020-01-01T00:00:00Z"', 1)
    text = text[:text.index("[sun]")] + text[text.index("[field]"):]
    dated = config.parse_case(text, "case.toml")
    later = parse_epoch_utc("2029-06-01T00:00:00Z")
    moved = case_at_epoch(dated, later)
    assert moved.field.pole_latitude_deg == pytest.approx(igrf_dipole(later)["pole_latitude_deg"], abs=1e-12)
    assert moved.field.coefficients == igrf_coefficients(later) != dated.field.coefficients
    own = text.replace("pole_latitude_deg = 78.6", "pole_latitude_deg = 80.0")  # a dipole of one's own stays
    assert case_at_epoch(config.parse_case(own, "case.toml"), later).field.pole_latitude_deg == 80.0
