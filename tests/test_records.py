"""Residuals, outlier editing and the fit JSON, through the command line in-process."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from ggfit.cli import main
from ggfit.model.instruments import centred_indicated_angles
from ggfit.model.unknowns import from_json

OUTLIER_DEG = 20.0  # one sun angle moved by 20 deg
OUTLIER_ROW = 40  # the 41st sun reading of the case I record (seed 1), at t = 18905.7 s
WITHIN_STDERR = 0.2  # target: the edited fit within 0.2 standard errors of the clean fit


def _record_with_outlier(clean, bad):
    """Move one sun reading by about OUTLIER_DEG: its count and its angle together, so the record stays
    self-consistent (a count that disagrees with its angle is refused as a corrupt record, issue 12)."""
    lines = clean.read_text().splitlines()
    header = next(line for line in lines if line.startswith("time_s")).split(",")
    rows = [i for i, line in enumerate(lines) if line[:1].isdigit()]
    fields = lines[rows[OUTLIER_ROW]].split(",")
    c1, c2, a1 = (header.index(k) for k in ("count_1", "count_2", "angle_1_deg"))
    n1, n2, angle = int(fields[c1]), int(fields[c2]), float(fields[a1])
    shifted = {k: math.degrees(centred_indicated_angles(n1 + k, n2)[0]) for k in range(-80, 81) if abs(n1 + k) <= 128}
    k = min(shifted, key=lambda k: abs(abs(shifted[k] - angle) - OUTLIER_DEG))
    fields[c1], fields[a1] = str(n1 + k), repr(float(shifted[k]))
    lines[rows[OUTLIER_ROW]] = ",".join(fields)
    bad.write_text("\n".join(lines) + "\n")
    return float(fields[0])


@pytest.fixture(scope="module")
def fits(tmp_path_factory):
    """Clean, outlier (edited) and outlier (editing off) fits of a case I sun record."""
    d = tmp_path_factory.mktemp("records")
    clean, bad = d / "obs.csv", d / "bad.csv"
    assert main(["observe", "--case", "I", "--instruments", "sun", "--out", str(clean)]) == 0
    t_outlier = _record_with_outlier(clean, bad)
    out = {}
    for name, record, extra in (("clean", clean, []), ("edited", bad, ["--residuals", str(d / "res.csv")]),
                                ("off", bad, ["--edit-sigma", "off"])):
        path = d / f"{name}.json"
        main(["fit", "--case", "I", "--observations", str(record), "--json", str(path), *extra])
        out[name] = json.loads(path.read_text())
    return out, t_outlier, d


def test_outlier_is_edited_exactly_and_the_fit_returns_to_the_clean_one(fits):
    out, t_outlier, _ = fits
    clean, edited, off = out["clean"], out["edited"], out["off"]
    p_clean, se = from_json(clean["parameters"]), from_json(clean["stderr"])
    shift = np.nanmax(np.abs(from_json(edited["parameters"]) - p_clean) / se)
    assert shift < WITHIN_STDERR
    assert np.nanmax(np.abs(from_json(off["parameters"]) - p_clean) / se) > 1.0  # unedited, it is pulled away
    flags = np.array(edited["residuals"][0]["columns"]["edited"])
    times = np.array(edited["residuals"][0]["columns"]["time_s"])
    assert flags.sum() == 1 and times[flags][0] == pytest.approx(t_outlier)
    assert any("edited out as outliers" in w for w in edited["warnings"])
    assert not clean["editing"]["edited"] and not any("outlier" in w for w in clean["warnings"])


def test_residual_csv_and_statistics(fits):
    out, _, d = fits
    rows = list(csv.DictReader((d / "res.csv").read_text().splitlines()))
    assert len(rows) == out["edited"]["n_readings"]
    assert sum(int(r["edited"]) for r in rows) == 1
    stats = out["edited"]["residuals"][0]["statistics"]
    assert sum(s["count"] for s in stats) == len(rows) and sum(s["edited"] for s in stats) == 1
    # the reading's own sigma relates the two residuals: O-C (deg) = normalized x sigma
    kept = [r for r in rows if r["edited"] == "0" and r["instrument"] == "sun" and r["head"] == "1"]
    rms = np.sqrt(np.mean([float(r["o_minus_c_deg"]) ** 2 for r in kept]))
    assert rms == pytest.approx(next(s for s in stats if s["head"] == 1)["rms_deg"], rel=1e-5)


def test_residual_csv_is_sorted_by_time_with_observed_computed_and_sigma(fits):
    out, t_outlier, d = fits
    lines = (d / "res.csv").read_text().splitlines()
    assert lines[0].split(",") == ["time_s", "instrument", "head", "component", "observed_deg", "computed_deg",
                                   "o_minus_c_deg", "sigma_deg", "normalized", "edited", "reason", "unit"]
    rows = list(csv.DictReader(lines))
    times = np.array([float(r["time_s"]) for r in rows])
    assert np.all(np.diff(times) >= 0.0) and len({r["head"] for r in rows}) > 1
    for r in rows:
        oc = float(r["o_minus_c_deg"])
        assert float(r["observed_deg"]) - float(r["computed_deg"]) == pytest.approx(oc, abs=2e-6)  # deg, 6 decimals
        assert float(r["normalized"]) * float(r["sigma_deg"]) == pytest.approx(oc, abs=1e-5, rel=1e-5)
    edited = [r for r in rows if r["edited"] == "1"]
    assert len(edited) == 1 and float(edited[0]["time_s"]) == pytest.approx(t_outlier)
    assert edited[0]["reason"].startswith("|normalized| > 3 x RMS = ") and all(not r["reason"] for r in rows
                                                                              if r["edited"] == "0")
    stats = out["edited"]["residuals"][0]["statistics"]
    for s in stats:
        kept = [float(r["o_minus_c_deg"]) for r in rows
                if r["instrument"] == s["instrument"] and r["head"] == str(s["head"]) and r["edited"] == "0"]
        assert s["mean_deg"] == pytest.approx(np.mean(kept), abs=1e-6)
        assert s["sigma_deg"] == pytest.approx(np.std(kept, ddof=1), rel=1e-4)
        assert s["rms_deg"] ** 2 == pytest.approx(s["mean_deg"] ** 2 + s["sigma_deg"] ** 2 * (len(kept) - 1)
                                                  / len(kept), rel=1e-6)


def test_magnetometer_residuals_are_labelled_nt_not_deg(tmp_path):
    """A magnetometer axis's O-C is in nT: the CSV's unit column, the statistics and the report say so, the sun's
    rows stay deg (the columns keep their names for the angles)."""
    from ggfit.io.residuals import ResidualTable, statistics_report, write_residuals_csv

    names = np.array(["sun", "sun", "magnetometer"])
    table = ResidualTable(np.array([0.0, 0.0, 0.0]), names, np.array([1, 1, 2]), np.array([1, 2, 1]),
                          np.array([0.1, -0.1, 820.0]), np.array([0.5, -0.5, 8.2]), np.array([False, False, True]),
                          np.array([80.0, 100.0, 21000.0]), np.array([0.2, 0.2, 100.0]),
                          np.array(["", "", "|normalized| > 3 x RMS = 3"]))
    path = tmp_path / "res.csv"
    write_residuals_csv(path, [table])
    rows = list(csv.DictReader(path.read_text().splitlines()))
    assert [r["unit"] for r in rows] == ["deg", "deg", "nT"]
    assert {s["instrument"]: s["unit"] for s in table.statistics()} == {"sun": "deg", "magnetometer": "nT"}
    assert table.to_json()["columns"]["unit"] == ["deg", "deg", "nT"]
    report = statistics_report([table])
    edited = report.split("[[Edited readings]]")[1]
    assert "O-C +820.000 nT" in edited and " deg" not in edited
    magnetometer_row = next(line for line in report.splitlines() if line.split()[1:2] == ["magnetometer"])
    assert " nT " in magnetometer_row


def test_fit_json_provenance_covariance_and_schema(fits, tmp_path, capsys):
    out, _, _ = fits
    data = out["clean"]
    assert data["schema_version"] == 3 and data["ggfit_version"]
    prov = data["provenance"]
    assert prov["cases"] == ["I"] and prov["instruments"] == ["sun"] and prov["method"] == "multiple-shooting"
    assert len(prov["record_sha256"][0]) == 64
    cov = data["covariance"]
    assert cov["names"] == data["unknowns"] and cov["units"][:3] == ["rad"] * 3
    sd = np.sqrt(np.diag(cov["matrix"]))
    assert sd == pytest.approx(from_json(data["stderr"]), rel=1e-9)
    future = tmp_path / "future.json"
    future.write_text(json.dumps({**data, "schema_version": 99}))
    capsys.readouterr()
    assert main(["predict", "--fit", str(future), "--case", "I", "--hours", "1", "--no-bands"]) == 2
    err = capsys.readouterr().err
    assert "schema_version 99" in err and len(err.strip().splitlines()) == 1


def test_json_to_stdout_is_pure_and_plot_works_on_a_record(fits, capsys):
    _, _, d = fits
    capsys.readouterr()
    plot = d / "fit.png"
    assert main(["fit", "--case", "I", "--observations", str(d / "bad.csv"), "--json", "-", "--plot", str(plot)]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["editing"]["edited"] == 1
    assert "[[Residuals]]" in captured.err and "[[Edited readings]]" in captured.err
    assert plot.stat().st_size > 0


@pytest.mark.parametrize("argv", [["--edit-sigma", "-1"], ["--edit-sigma", "x"], ["--residuals", "/no/such/dir/r.csv"]])
def test_bad_record_options_are_refused_before_any_work(argv, capsys):
    assert main(["fit", "--case", "I", "--count", "20", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.startswith("ggfit ")


def test_report_gives_degrees_of_freedom_and_correlations_above_the_users_threshold(fits, capsys):
    out, _, d = fits
    capsys.readouterr()
    shown = {}
    for threshold in ("0.05", "0.5", "0.999"):
        assert main(["fit", "--case", "I", "--observations", str(d / "bad.csv"), "--min-correlation", threshold]) == 0
        report = capsys.readouterr().out
        dof = out["edited"]["n_readings"] - out["edited"]["editing"]["edited"] - len(out["edited"]["unknowns"])
        assert f"degrees of freedom= {dof} " in report
        section = report.split("[[Correlations]]")[1].split("[[")[0]
        assert f"(|C| >= {float(threshold):g})" in section
        values = [abs(float(line.split("=")[1])) for line in section.splitlines() if "C(" in line]
        assert all(v >= float(threshold) for v in values)
        shown[threshold] = len(values)
    assert shown["0.05"] > shown["0.5"] > shown["0.999"]
    assert main(["fit", "--case", "I", "--min-correlation", "1.5"]) == 2
    assert "--min-correlation" in capsys.readouterr().err


def test_fit_figure_scales_residuals_to_the_kept_readings_with_a_colour_per_channel(fits):
    """The 20 deg outlier is clipped to the frame edge and marked; each head and angle has its own colour and legend
    entry; the fitted attitude carries its 1-sigma band."""
    from ggfit.estimation.editing import fit_with_editing
    from ggfit.experiment.plots import fit_figure
    from ggfit.experiment.twin import fit_observations
    from ggfit.io.record import read_record
    from ggfit.model.cases import CASES

    _, _, d = fits
    result = fit_with_editing(fit_observations([CASES["I"]], [read_record(d / "bad.csv")], ("sun",)))
    tables = result.residual_tables
    fig = fit_figure(result, tables, [CASES["I"].orbit.period_s])
    sun_ax, attitude_ax = fig.axes[0], fig.axes[1]
    kept = tables[0].o_minus_c_deg[~tables[0].edited]
    low, high = sun_ax.get_ylim()
    assert low <= kept.min() and kept.max() <= high and high - low < 3.0 * np.ptp(kept)  # not the 20 deg outlier
    labels = [line.get_label() for line in sun_ax.get_lines()]
    channels = {(h, c) for h, c in zip(tables[0].head.tolist(), tables[0].component.tolist())}
    assert sum(label.startswith("head ") for label in labels) == len(channels) > 2
    colours = {line.get_color() for line in sun_ax.get_lines() if line.get_label().startswith("head ")}
    assert len(colours) == len(channels)
    clipped = next(line for line in sun_ax.get_lines() if line.get_label().startswith("edited, beyond the frame"))
    assert np.all(np.isin(clipped.get_ydata(), (low, high)))
    assert sum(c.get_label() == "1-sigma" for c in attitude_ax.collections) == 1


def test_a_magnetometer_panel_names_its_band_and_axis_in_nt():
    """A magnetometer's O-C stand in the deg columns in nT: its panel's axis and +-1 sigma band say nT."""
    from ggfit.experiment.plots import _residual_panel, new_figure
    from ggfit.io.residuals import ResidualTable

    n = 6
    table = ResidualTable(np.arange(n, dtype=float), np.array(["magnetometer"] * n), np.ones(n, int), np.ones(n, int),
                          np.linspace(-150.0, 150.0, n), np.zeros(n), np.zeros(n, bool), sigma_deg=np.full(n, 100.0))
    ax = new_figure((4, 3)).subplots()
    _residual_panel(ax, [table], [6000.0], "magnetometer")
    assert ax.get_ylabel() == "magnetometer O-C (nT)"
    assert [c.get_label() for c in ax.patches] == ["+-1 sigma of a reading (median, 100 nT)"]
