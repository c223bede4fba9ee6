"""The command line, run in-process through ggfit.cli.main."""

from __future__ import annotations

import json

import pytest

from ggfit.cli import main
from ggfit.io import config
from ggfit.model.cases import CASES

CSV_COLUMNS = (
    "time_s,orbit,roll_deg,pitch_deg,yaw_deg,rate_1_rad_s,rate_2_rad_s,rate_3_rad_s,damper_deg,damper_rate_rad_s,sunlit"
)


def test_simulate_writes_csv_and_png(tmp_path, capsys):
    out = tmp_path / "case1"
    assert main(["simulate", "--case", "I", "--orbits", "1", "--points-per-orbit", "50", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["trajectory.csv", "trajectory.png"]
    lines = (out / "trajectory.csv").read_text().splitlines()
    comments = [line for line in lines if line.startswith("#")]
    assert any(line.startswith("# case: I") for line in comments)
    assert "# satellite: actual" in comments
    assert any(line.startswith("# settle_orbits: 25") for line in comments)
    header = lines[len(comments)]
    assert header == CSV_COLUMNS
    rows = [line.split(",") for line in lines[len(comments) + 1 :]]
    assert len(rows) == 51 and all(len(row) == 11 for row in rows)
    assert float(rows[-1][1]) == pytest.approx(1.0)
    assert {row[-1] for row in rows} == {"0", "1"}  # case I passes through the shadow
    assert (out / "trajectory.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = capsys.readouterr().out
    for name in ("roll", "pitch", "yaw", "damper"):
        assert f"\n{name} " in printed


def test_modes_json(capsys):
    assert main(["modes", "--satellite", "assumed", "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)["modes"]
    assert len(modes) == 4
    frequencies = [m["frequency_per_orbit"] for m in modes]
    assert frequencies == sorted(frequencies)
    assert all(0.0 < m["damping_ratio"] < 1.0 and m["time_constant_orbits"] > 0.0 for m in modes)


def test_modes_table_accepts_a_toml_satellite(tmp_path, capsys):
    path = tmp_path / "mine.toml"
    assert main(["template", "satellite", "--preset", "assumed"]) == 0
    path.write_text(capsys.readouterr().out)
    assert main(["modes", "--satellite", str(path)]) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == 5


@pytest.mark.parametrize("kind, preset", [("satellite", "actual"), ("case", "I")])
def test_template_prints_loadable_toml(kind, preset, capsys):
    assert main(["template", kind]) == 0
    text = capsys.readouterr().out
    obj = config.parse_satellite(text) if kind == "satellite" else config.parse_case(text)
    expected = config.resolve_satellite(preset) if kind == "satellite" else CASES[preset]
    assert obj == expected


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["simulate", "--case", "V", "--orbits", "1"], "unknown case 'V'"),
        (["simulate", "--case", "I", "--orbits", "0"], "argument --orbits: must be a positive number"),
        (["simulate", "--case", "I", "--orbits", "-2"], "argument --orbits: must be a positive number"),
        (["simulate", "--case", "I", "--orbits", "1", "--satellite", "nowhere.toml"], "nowhere.toml: cannot read"),
        (["simulate", "--orbits", "1"], "the following arguments are required: --case"),
        (["modes", "--case", "IX"], "unknown case 'IX'"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
        ([], "the following arguments are required: COMMAND"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_leaves_nothing(argv, fragment, tmp_path, capsys):
    out = tmp_path / "out"
    if argv and argv[0] == "simulate":
        argv = argv + ["--out", str(out)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("ggfit: error: ") and fragment in lines[0], captured.err
    assert not out.exists()


def test_bad_toml_case_reports_the_field(tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text(config.dumps(CASES["I"]).replace("altitude_m = 1400000.0", "altitude_m = -5.0"))
    assert main(["modes", "--case", str(path)]) == 2
    assert capsys.readouterr().err == f"ggfit: error: {path}: orbit.altitude_m: must be a positive number, got -5.0\n"


def test_every_command_has_help_with_units(capsys):
    for command, unit in (("simulate", "orbits"), ("modes", "cycles"), ("template", "degrees")):
        with pytest.raises(SystemExit) as info:
            main([command, "--help"])
        assert info.value.code == 0
        assert unit in capsys.readouterr().out


def test_observe_variance_choice_changes_only_the_variances(tmp_path, capsys):
    # Same seed: the same counts and angles; --variance exact writes p^2/12 + sigma^2 for the horizon
    # scanner's 1 deg bins (0.0933 deg^2), b4 a larger one; an unknown choice is refused with exit 2.
    from ggfit.io.record import read_record

    paths = {v: tmp_path / f"{v}.csv" for v in ("b4", "exact")}
    for v, path in paths.items():
        assert (
            main(
                [
                    "observe", "--case", "I", "--instruments", "horizon", "--count", "5", "--variance", v, "--out",
                    str(path),
                ]
            )
            == 0
        )
    b4, exact = (read_record(paths[v]) for v in ("b4", "exact"))
    assert (b4.angle_1_deg == exact.angle_1_deg).all()
    assert exact.variance_1_deg2 == pytest.approx(1.0 / 12 + 0.1**2, rel=1e-9)
    assert (b4.variance_1_deg2 > 1.2 * exact.variance_1_deg2).all()
    assert exact.metadata["variance"] == "exact"
    assert main(["observe", "--case", "I", "--variance", "other", "--out", str(tmp_path / "x.csv")]) == 2
    assert not (tmp_path / "x.csv").exists()


def test_observe_refuses_a_schedule_longer_than_simulate_may_at_both_doors(tmp_path, capsys):
    """observe --count 100000 would span 4774.6 orbits: refused in one line, before any simulation, as simulate refuses
    more than 1000 orbits; the bound is the count whose schedule (0.3 rad apart) spans 1000 orbits."""
    import ggfit
    from ggfit.io import checks
    from ggfit.support.errors import GGFitError

    capsys.readouterr()
    out = tmp_path / "long.csv"
    assert main(["observe", "--case", "I", "--count", "100000", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--count: 100000 observation times span 4774.6 orbits, more than the 1000" in err[0]
    assert "give at most 20944" in err[0] and not out.exists()
    with pytest.raises(GGFitError, match="count: 100000 observation times span 4774.6 orbits"):
        ggfit.observe("I", count=100000)
    assert checks.observed_count(20944) == 20944  # (20944 - 1) x 0.3 rad / 2 pi = 999.997 orbits
    with pytest.raises(GGFitError, match="span 1000.0 orbits"):
        checks.observed_count(20945)  # 1000.04 orbits
    assert main(["simulate", "--case", "I", "--orbits", "1000.1", "--out", str(tmp_path / "s")]) == 2
    assert "at most 1000 orbits" in capsys.readouterr().err  # the same bound


def test_the_fit_report_counts_readings_as_observe_does(tmp_path, capsys):
    """observe's "N readings" per instrument and the fit report's "readings = N (M values)" count alike: one per time,
    instrument and head, a sun or horizon reading being two values (the chi-square's), a damper reading one."""
    import re

    record = tmp_path / "obs.csv"
    capsys.readouterr()
    assert main(["observe", "--case", "I", "--count", "30", "--instruments", "sun,damper", "--out", str(record)]) == 0
    found = re.finditer(r"^(\w+) +(\d+) readings$", capsys.readouterr().out, re.MULTILINE)
    observed = {m.group(1): int(m.group(2)) for m in found}
    assert observed["damper"] == 30 and 0 < observed["sun"] < 30  # some sun readings lost to shadow
    assert main(["fit", "--observations", str(record), "--case", "I", "--no-consider"]) in (0, 1)
    line = next(x for x in capsys.readouterr().out.splitlines() if x.strip().startswith("readings "))
    assert line.split("=")[1].strip() == f"{observed['sun'] + 30} ({2 * observed['sun'] + 30} values)"


def test_predict_of_a_fit_without_consider_takes_noise_bands_as_the_api_does(tmp_path, capsys):
    # ggfit.predict's default bands are consider when the fit has them, else noise; the command refused such a fit
    import ggfit

    fit = tmp_path / "fit.json"
    assert main(["fit", "--case", "I", "--count", "30", "--no-consider", "--json", str(fit)]) == 0
    capsys.readouterr()
    assert main(["predict", "--fit", str(fit), "--hours", "0.5", "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["bands"] == "noise"
    api = ggfit.predict(str(fit), hours=0.5).prediction.to_json()
    assert api["bands"] == "noise" and api["max_pointing_sigma_deg"] == data["max_pointing_sigma_deg"]
