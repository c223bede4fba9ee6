"""Tests of the observation record file: round trip, every refusal, and a fuzzed reader."""

import dataclasses
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ggfit.io.record import COLUMNS, ObservationRecord, format_record, read_record, write_record
from ggfit.model import instruments as ins
from ggfit.support.errors import GGFitError

HEADER = """# ggfit observation record
# format_version: 1
# case: I
# instruments: sun,horizon,damper
# units: time_s s; counts dimensionless; angles deg; variances deg^2
time_s,instrument,head,count_1,count_2,angle_1_deg,angle_2_deg,variance_1_deg2,variance_2_deg2
"""
ROWS = """0.0,sun,1,12,-3,83.5,95.1,0.06,0.07
0.0,horizon,0,1,-2,1.0,-2.0,0.13,0.13
30.5,damper,0,4,,8.0,,0.43,
"""
VALID = HEADER + ROWS  # the first reading is on line 7


def _record():
    rng = np.random.default_rng(2)
    n = 40
    sun = rng.normal(size=(n, 3))
    sun /= np.linalg.norm(sun, axis=1, keepdims=True)
    readings = ins.simulate_readings(
        np.arange(n) * 61.3, sun, np.arange(n) % 3 > 0, *rng.normal(0, 0.1, (3, n)), ins.PAPER_INSTRUMENTS, rng
    )
    return ObservationRecord.from_readings(
        readings, {"case": "I", "instruments": "sun,horizon,damper", "seed": "2", "note": "twin run"}
    )


def _write(tmp_path, text):
    path = tmp_path / "record.csv"
    path.write_text(text, encoding="utf-8")
    return path


def test_round_trip(tmp_path):
    record = _record()
    path = tmp_path / "run.csv"
    write_record(record, path)
    back = read_record(path)
    for name in COLUMNS:
        np.testing.assert_array_equal(getattr(back, name), getattr(record, name))
    assert back.metadata["seed"] == "2" and back.metadata["note"] == "twin run"
    assert back.metadata["format_version"] == "2"  # written in the current format, whichever it was read from
    assert back.instruments == ("sun", "horizon", "damper")
    assert os.listdir(tmp_path) == ["run.csv"]
    assert format_record(back) == path.read_text(encoding="utf-8")


def test_select_and_units():
    record = _record()
    horizon = record.select("horizon")
    assert set(horizon.instrument) == {"horizon"} and len(horizon) == 40
    # rad -> deg at the record edge costs a few ulps of the angle.
    np.testing.assert_allclose(horizon.angle_1_deg, horizon.count_1 * ins.HORIZON_QUANTUM_DEG, rtol=0, atol=1e-12)
    assert horizon.variance_1_deg2[0] == pytest.approx(ins.boundary_error_variance(1.0, 0.1))  # (B4) in deg^2
    with pytest.raises(GGFitError, match="unknown instrument"):
        record.select("star")


def test_valid_text_reads(tmp_path):
    record = read_record(_write(tmp_path, VALID))
    assert len(record) == 3
    assert np.isnan(record.count_2[2]) and record.angle_1_deg[2] == 8.0
    assert record.head.tolist() == [1, 0, 0]


def _replace_row(row, text):
    lines = VALID.splitlines()
    lines[6 + row] = text
    return "\n".join(lines) + "\n"


BAD_FILES = [
    ("", 1, "empty file"),
    ("# format_version: 1\n# case: I\n", 2, "no column line"),
    (HEADER, 6, "no readings"),
    (VALID.replace("# format_version: 1\n", ""), 5, "no 'format_version:' line"),
    (VALID.replace("# instruments: sun,horizon,damper\n", ""), 5, "no 'instruments:' line"),
    (VALID.replace("# case: I\n", ""), 5, "neither a 'case:' nor an 'orbit:' line"),
    (VALID.replace("format_version: 1", "format_version: 3"), 2, "format_version must be 1 or 2"),
    (VALID.replace("format_version: 1", "format_version: 2"), 5, "units must be"),
    (VALID.replace("format_version: 1", "format_version: 2").replace("# units: time_s s; counts dimensionless; "
                                                                    "angles deg; variances deg^2\n", ""),
     5, "variance_2_deg2,field_nt,variance_nt2 in format 2"),
    (VALID.replace("sun,horizon,damper\n", "sun,moon\n", 1), 4, "instruments must list"),
    (VALID.replace("# case: I\n", "# case: I\n# case: II\n"), 4, "header key 'case' given twice (also line 3)"),
    (VALID.replace(",variance_2_deg2", ""), 6, "columns must be"),
    (_replace_row(0, "0.0,sun,1,12,-3,83.5,95.1,0.06"), 7, "expected 9 values, found 8"),
    (_replace_row(0, "0.0,sun,1,12,-3,83.5,95.1,0.06,0.07,1"), 7, "expected 9 values, found 10"),
    (_replace_row(1, "0.0,horizon,0,1,-2,one,-2.0,0.13,0.13"), 8, "angle_1_deg is not a number"),
    (_replace_row(1, "0.0,horizon,0,1,-2,nan,-2.0,0.13,0.13"), 8, "angle_1_deg is not finite"),
    (_replace_row(1, "0.0,horizon,0,1,-2,1.0,-inf,0.13,0.13"), 8, "angle_2_deg is not finite"),
    (_replace_row(1, "0.0,horizon,0,1,-2,1.0,1e999,0.13,0.13"), 8, "angle_2_deg is not finite"),
    (_replace_row(0, "0.0,sun,1,129,-3,83.5,95.1,0.06,0.07"), 7, "count_1 '129' is outside -128..128"),
    (_replace_row(0, "0.0,sun,1,12,-3.5,83.5,95.1,0.06,0.07"), 7, "count_2 is not an integer"),
    (_replace_row(2, "-1.0,damper,0,4,,8.0,,0.43,"), 9, "time_s goes backwards"),
    (_replace_row(0, "0.0,star,1,12,-3,83.5,95.1,0.06,0.07"), 7, "unknown instrument 'star'"),
    (_replace_row(0, "0.0,sun,6,12,-3,83.5,95.1,0.06,0.07"), 7, "head of a sun row must be 1..5"),
    (_replace_row(0, "0.0,sun,0,12,-3,83.5,95.1,0.06,0.07"), 7, "head of a sun row must be 1..5"),
    (_replace_row(1, "0.0,horizon,2,1,-2,1.0,-2.0,0.13,0.13"), 8, "head of a horizon row must be 0"),
    (_replace_row(1, "0.0,horizon,0,1,-2,1.0,-2.0,0.0,0.13"), 8, "variance_1_deg2 must be positive"),
    (_replace_row(0, "0.0,sun,1,12,-3,83.5,95.1,0.06,-0.07"), 7, "variance_2_deg2 must be positive"),
    (_replace_row(0, "0.0,sun,1,12,,83.5,95.1,0.06,0.07"), 7, "count_2 is missing on a sun row"),
    (_replace_row(1, "0.0,horizon,0,1,-2,1.0,,0.13,0.13"), 8, "angle_2_deg is missing on a horizon row"),
    (_replace_row(2, "30.5,damper,0,4,1,8.0,,0.43,"), 9, "count_2 must be empty on a damper row"),
    (VALID.replace("sun,horizon,damper\n", "sun,horizon\n", 1), 9, "damper is not listed"),
]


@pytest.mark.parametrize(("text", "line", "reason"), BAD_FILES)
def test_bad_file_is_refused_with_line_and_reason(tmp_path, text, line, reason):
    path = _write(tmp_path, text)
    with pytest.raises(GGFitError) as caught:
        read_record(path)
    message = str(caught.value)
    assert message.startswith(f"{path}:{line}: "), message
    assert reason in message
    assert "\n" not in message


def test_missing_and_undecodable_files(tmp_path):
    with pytest.raises(GGFitError, match="cannot read"):
        read_record(tmp_path / "absent.csv")
    path = tmp_path / "latin.csv"
    path.write_bytes(b"# caf\xe9\n")
    with pytest.raises(GGFitError, match="cannot read"):
        read_record(path)


def test_failed_write_leaves_no_stray_file(tmp_path):
    target = tmp_path / "taken"
    target.mkdir()
    with pytest.raises(GGFitError, match="cannot write"):
        write_record(_record(), target)
    assert os.listdir(tmp_path) == ["taken"] and os.listdir(target) == []


def test_unwritable_record_is_refused_before_writing(tmp_path):
    record = _record()
    bad = ObservationRecord(
        metadata={"instruments": "sun"}, **{name: getattr(record, name)[:1] for name in COLUMNS}
    )
    with pytest.raises(GGFitError, match="neither a 'case:' nor an 'orbit:'"):
        write_record(bad, tmp_path / "out.csv")
    with pytest.raises(GGFitError, match="one line"):
        two_lines = dataclasses.replace(record, metadata={**record.metadata, "note": "a\nb"})
        write_record(two_lines, tmp_path / "out.csv")
    assert os.listdir(tmp_path) == []


def _mutate(text, data):
    """One random edit of a valid file: delete, insert or replace characters, or drop or swap lines."""
    lines = text.splitlines(keepends=True)
    kind = data.draw(st.sampled_from(["delete", "insert", "replace_line", "drop_line", "swap_lines", "field"]))
    if kind in ("delete", "insert"):
        at = data.draw(st.integers(0, len(text)))
        piece = data.draw(st.text(st.sampled_from(",.-+e0123456789#: \nnaif"), max_size=4))
        return text[:at] + piece + text[at + 1 :] if kind == "delete" else text[:at] + piece + text[at:]
    index = data.draw(st.integers(0, len(lines) - 1))
    if kind == "replace_line":
        lines[index] = data.draw(st.text(max_size=60)) + "\n"
    elif kind == "drop_line":
        del lines[index]
    elif kind == "swap_lines":
        other = data.draw(st.integers(0, len(lines) - 1))
        lines[index], lines[other] = lines[other], lines[index]
    else:
        fields = lines[index].rstrip("\n").split(",")
        fields[data.draw(st.integers(0, len(fields) - 1))] = data.draw(
            st.sampled_from(["", "nan", "-inf", "1e999", "129", "-0", "5.5", "x", "9" * 5000, "sun", "damper", "٣"])
        )
        lines[index] = ",".join(fields) + "\n"
    return "".join(lines)


def _read_or_refuse(path, content):
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8", errors="surrogatepass")
    try:
        record = read_record(path)
    except GGFitError as exc:
        assert "\n" not in str(exc)
    else:
        assert len(record) > 0


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_reader_on_mutated_files_succeeds_or_refuses(tmp_path, data):
    text = VALID
    for _ in range(data.draw(st.integers(1, 3))):
        text = _mutate(text, data)
    _read_or_refuse(tmp_path / "fuzz.csv", text)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(st.binary(max_size=300), st.text(max_size=300), st.lists(st.text(max_size=40)).map("\n".join)))
def test_reader_on_random_input_succeeds_or_refuses(tmp_path, content):
    _read_or_refuse(tmp_path / "fuzz.csv", HEADER + content if isinstance(content, str) else content)


# --- format 2: the magnetometer's nT in columns that say so; format 1 read unchanged ----------------------------

V1_FIELD = """# ggfit observation record
# format_version: 1
# case: I
# instruments: sun,magnetometer
time_s,instrument,head,count_1,count_2,angle_1_deg,angle_2_deg,variance_1_deg2,variance_2_deg2
0.0,sun,1,12,-3,83.5,95.1,0.06,0.07
0.0,magnetometer,1,21034,,21034.2,,10000.08,
0.0,magnetometer,2,-310,,-309.6,,10000.08,
0.0,magnetometer,3,-40211,,-40211.4,,10000.08,
"""
V2_COLUMNS = "time_s,instrument,head,count_1,count_2,angle_1_deg,angle_2_deg,variance_1_deg2,variance_2_deg2,field_nt," \
             "variance_nt2"


def test_a_format_1_record_with_a_magnetometer_is_read_unchanged_and_written_in_format_2(tmp_path, monkeypatch):
    """Format 1's magnetometer rows (nT in the angle columns) read to the record format 2 writes, where the nT are in
    field_nt and variance_nt2 and the angle cells of those rows are empty; the row parser reads format 2 alike."""
    from ggfit.io import record as record_module

    old = read_record(_write(tmp_path, V1_FIELD))
    assert list(old.field_nt[1:]) == [21034.2, -309.6, -40211.4] and np.isnan(old.field_nt[0])
    assert list(old.variance_nt2[1:]) == [10000.08] * 3
    text = format_record(old)
    lines = text.splitlines()
    assert "# format_version: 2" in lines and V2_COLUMNS in lines
    assert "0.0,magnetometer,1,21034,,,,,,21034.2,10000.08" in lines and "0.0,sun,1,12,-3,83.5,95.1,0.06,0.07,," in lines
    path = tmp_path / "v2.csv"
    path.write_text(text)
    monkeypatch.setattr(record_module, "_fast_columns", lambda *args: None)  # the row-by-row parser
    for new in (read_record(path), record_module._parse(path, text)):
        for name in COLUMNS:
            np.testing.assert_array_equal(getattr(new, name), getattr(old, name))


def _v2(rows: str) -> str:
    return V1_FIELD.split("time_s,")[0].replace("format_version: 1", "format_version: 2") + V2_COLUMNS + "\n" + rows


@pytest.mark.parametrize(("rows", "reason"), [
    ("0.0,sun,1,12,-3,83.5,95.1,0.06,0.07,1.0,\n", "field_nt must be empty on a 'sun' row"),
    ("0.0,magnetometer,1,21034,,21034.2,,,,21034.2,10000.08\n", "angle_1_deg must be empty on a magnetometer row"),
    ("0.0,magnetometer,1,21034,,,,10000.08,,21034.2,\n", "variance_1_deg2 must be empty on a magnetometer row"),
    ("0.0,magnetometer,1,21034,,,,,,21034.2,\n", "variance_nt2 is missing on a magnetometer row"),
    ("0.0,magnetometer,1,21034,,,,,,x,10000.08\n", "field_nt is not a number"),
    ("0.0,magnetometer,1,21034,,,,,,21034.2,-1.0\n", "variance_nt2 must be positive"),
    ("0.0,sun,1,12,-3,83.5,95.1,0.06,0.07\n", "expected 11 values, found 9"),
    ("# a note among the rows\n", "a comment line after the column line"),
    ("0.0,magnetometer,1,21034,,,nan,,,21034.2,10000.08\n", "angle_2_deg must be empty on a magnetometer row"),
    ("0.0,magnetometer,1,21034,,,,,NaN,21034.2,10000.08\n", "variance_2_deg2 must be empty on a magnetometer row"),
])
def test_a_bad_format_2_row_is_refused_with_its_line(tmp_path, rows, reason):
    path = _write(tmp_path, _v2(rows))
    with pytest.raises(GGFitError) as caught:
        read_record(path)
    assert str(caught.value).startswith(f"{path}:6: ") and reason in str(caught.value), str(caught.value)


def test_a_record_of_a_preset_case_is_refused_for_a_case_file_of_another_name():
    """docs/record-format.md: a header 'case:' naming a preset must be the fitted case, a preset or a case file;
    a label of one's own ('orbit:' or another name) is not checked."""
    from ggfit.io.record_checks import RecordLimits, check_record_for_fit
    from ggfit.model.cases import CASES

    record = _record()
    own = dataclasses.replace(CASES["I"], name="KESTREL-800")
    with pytest.raises(GGFitError, match="record is of case I, not --case KESTREL-800.*label it 'orbit:'"):
        check_record_for_fit(record, "rec.csv", own, 9, ("horizon",), RecordLimits())
    with pytest.raises(GGFitError, match="record is of case I, not --case II"):
        check_record_for_fit(record, "rec.csv", CASES["II"], 9, ("horizon",), RecordLimits())
    for case, label in ((CASES["I"], {"case": "i"}), (own, {"orbit": "KESTREL-800"}), (own, {"case": "my orbit"})):
        metadata = {**{k: v for k, v in record.metadata.items() if k != "case"}, **label}
        check_record_for_fit(dataclasses.replace(record, metadata=metadata), "rec.csv", case, 9, ("horizon",),
                             RecordLimits())


def test_sun_readings_in_the_shadow_of_an_undated_record_point_at_its_missing_epoch():
    """Case I's fixed sunline puts u = 162 deg (0.45 orbit) in the shadow: an undated record is told that it has no
    epoch_utc (a date's sun may light it); a dated one is not."""
    from ggfit.io.record_checks import RecordLimits, check_record_for_fit
    from ggfit.model.cases import CASES

    case = CASES["I"]
    a, b = np.degrees(ins.centred_indicated_angles(10, -20))
    t = 0.45 * case.orbit.period_s
    record = ObservationRecord(time_s=[t] * 4, instrument=["sun"] * 4, head=[1, 2, 3, 5], count_1=[10] * 4,
                               count_2=[-20] * 4, angle_1_deg=[a] * 4, angle_2_deg=[b] * 4,
                               variance_1_deg2=[0.06] * 4, variance_2_deg2=[0.06] * 4,
                               metadata={"case": "I", "instruments": "sun"})
    with pytest.raises(GGFitError, match="shadow .*the record has no epoch_utc"):
        check_record_for_fit(record, "rec.csv", case, 8, ("sun",), RecordLimits())
    dated = dataclasses.replace(record, metadata={**record.metadata, "epoch_utc": "1970-03-21T00:00:00Z"})
    with pytest.raises(GGFitError, match=r"shadow .*record's times$"):
        check_record_for_fit(dated, "rec.csv", case, 8, ("sun",), RecordLimits())


def test_a_reading_beyond_an_eccentric_orbits_table_is_refused_naming_the_record():
    """The environment of a non-circular orbit is tabulated 3 days either side of t = 0: a reading at 83 h is refused
    by the record checks with the file's name and the table, a circular orbit's is not."""
    from ggfit.io.record_checks import RecordLimits, check_record_for_fit
    from ggfit.model.cases import CASES

    circular = CASES["I"]
    eccentric = dataclasses.replace(circular, orbit=dataclasses.replace(circular.orbit, eccentricity=0.001))
    t = np.array([0.0, 600.0, 300000.0])
    record = ObservationRecord(time_s=t, instrument=["horizon"] * 3, head=[0] * 3, count_1=[1] * 3, count_2=[-1] * 3,
                               angle_1_deg=[1.0] * 3, angle_2_deg=[-1.0] * 3, variance_1_deg2=[0.13] * 3,
                               variance_2_deg2=[0.13] * 3, metadata={"orbit": "mine", "instruments": "horizon"})
    limits = RecordLimits(max_span_orbits=1000.0)
    with pytest.raises(GGFitError, match=r"^rec.csv: 1 reading\(s\) outside the orbit's environment table "
                                         r"-259200..259200 s .*time_s 300000.0, 83.3 h"):
        check_record_for_fit(record, "rec.csv", eccentric, 6, ("horizon",), limits)
    check_record_for_fit(record, "rec.csv", circular, 6, ("horizon",), limits)


def test_the_row_parser_and_the_fast_reader_agree_on_the_largest_magnetometer_count(tmp_path):
    """-100000 nT is within the magnetometer's counts: the vectorized reader and the row parser (which it falls back
    on) both read it, and both refuse -100001."""
    from ggfit.io.record import _parse_row

    row = "0.0,magnetometer,1,-100000,,,,,,-100000.0,10000.0"
    assert _parse_row("r.csv", 6, row, ["magnetometer"], "2")[3] == -100000.0
    assert read_record(_write(tmp_path, _v2(row + "\n"))).count_1[0] == -100000.0
    with pytest.raises(GGFitError, match="count_1 '-100001' is outside -100000..100000"):
        _parse_row("r.csv", 6, row.replace("100000", "100001"), ["magnetometer"], "2")


def test_a_record_epoch_in_rfc_3339_lower_case_is_read(tmp_path):
    """'2026-06-15t03:00:00z' (RFC 3339 allows lower case) is the same epoch as '2026-06-15T03:00:00Z'."""
    from ggfit.io.dates import record_epoch

    text = VALID.replace("# case: I\n", "# case: I\n# epoch_utc: {}\n")
    upper = record_epoch(read_record(_write(tmp_path, text.format("2026-06-15T03:00:00Z"))))
    assert record_epoch(read_record(_write(tmp_path, text.format("2026-06-15t03:00:00z")))) == upper
