"""Campaigns (issue 10 §3): resumable tables of many fits, the same whoever ran them."""

from __future__ import annotations

import pytest

from ggfit import campaign
from ggfit.cli import main
from ggfit.simulation.simulate import TRUTHS
from ggfit.support.errors import GGFitError

TINY = campaign.CampaignSpec(cases=("I",), instruments=("sun",), seeds=(1, 2, 3), count=40)


def _comparable(rows):
    """Rows by key without the timing columns (which differ from run to run)."""
    return {r["key"]: {k: v for k, v in r.items() if k not in campaign.TIMING_COLUMNS} for r in rows}


def _fresh_process(monkeypatch):
    """Forget the built fits, truths and pilot estimates, as a new process would."""
    monkeypatch.setattr(campaign, "WORKSPACE", campaign.Workspace())
    TRUTHS.clear()


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "table.csv"
    rows = campaign.run_campaign(TINY, out, scheduler="serial", progress=False)
    return out, rows


def test_an_interrupted_and_resumed_campaign_gives_the_same_table(uninterrupted, tmp_path, monkeypatch):
    _, whole = uninterrupted
    out = tmp_path / "table.csv"
    _fresh_process(monkeypatch)
    first = campaign.run_campaign(TINY, out, scheduler="serial", limit=2, progress=False)
    assert len(first) == 2
    with out.open("ab") as handle:
        # a line killed half-way
        handle.write(b"case=I instruments=sun unknowns=alpha,d,m count=40 initial=steady truth=actual seed=3,I,su")
    _fresh_process(monkeypatch)
    resumed = campaign.run_campaign(TINY, out, scheduler="serial", progress=False)
    keys = [r["key"] for r in resumed]
    assert len(keys) == len(set(keys)) == 3  # nothing lost, nothing doubled
    assert _comparable(resumed) == _comparable(whole)
    assert all(r["converged"] == "1" for r in resumed)
    assert {r["start"] for r in resumed} == {"zero", "pilot estimate"}


def test_a_finished_campaign_run_again_fits_nothing(uninterrupted):
    out, whole = uninterrupted
    before = out.read_bytes()
    again = campaign.run_campaign(TINY, out, scheduler="serial", progress=False)
    assert out.read_bytes() == before and len(again) == len(whole)


def test_the_summary_gives_the_convergence_rate_and_the_attitude_errors(uninterrupted):
    text = campaign.summary(uninterrupted[1])
    # no truth vector for Table 1's actual satellite
    assert "3/3 converged" in text and "max attitude error" in text and "z =" not in text


def test_a_twin_campaign_reports_z_against_the_zero_truth(tmp_path):
    spec = campaign.CampaignSpec(seeds=(1, 2), count=40, truth="assumed", unknowns=("alpha",))
    rows = campaign.run_campaign(spec, tmp_path / "twin.csv", scheduler="serial", progress=False)
    assert all(r["converged"] == "1" for r in rows)
    z = [float(r[f"z_alpha_{i}"]) for r in rows for i in (1, 2, 3)]
    assert max(abs(v) for v in z) < 5.0  # consistent with the reported standard errors
    assert "z = (estimate - truth)/stderr" in campaign.summary(rows)


def test_a_table_with_other_columns_is_refused(tmp_path):
    out = tmp_path / "other.csv"
    out.write_text("key,something\n")
    with pytest.raises(GGFitError, match="columns"):
        campaign.run_campaign(TINY, out, scheduler="serial", progress=False)


def test_spec_from_toml_and_its_bad_keys(tmp_path):
    good = tmp_path / "c.toml"
    good.write_text('cases = ["I", "II"]\ninstruments = ["sun", ["sun", "horizon"]]\nseeds = "1-3,7"\ncount = 40\n')
    spec = campaign.load_spec(good)
    assert spec.cases == ("I", "II") and spec.instruments == ("sun", "sun,horizon") and spec.seeds == (1, 2, 3, 7)
    assert len(spec.fits()) == 2 * 2 * 1 * 4
    bad = tmp_path / "bad.toml"
    bad.write_text("sedes = [1]\n")
    with pytest.raises(GGFitError, match="unknown keys sedes"):
        campaign.load_spec(bad)
    with pytest.raises(GGFitError, match="seeds"):
        campaign.CampaignSpec(seeds="1-x")


@pytest.mark.parametrize("argv", [["--cases", "V"], ["--cases", "II+V"], ["--instruments", "moon"],
                                  ["--unknowns", "beta"], ["--seeds", "a"], ["--scheduler", "udp://x"],
                                  ["--truth", "hidden"], ["--truth", "hidden:x-3"], ["--truth", "table1"],
                                  ["--truth", "actual,actual"], ["--truth", "hidden:1-3,hidden:2"]])
def test_bad_campaign_input_is_one_line_and_exit_2(tmp_path, capsys, argv):
    assert main(["campaign", "--out", str(tmp_path / "t.csv"), "--seeds", "1", "--count", "5", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ggfit: error:")
    assert not (tmp_path / "t.csv").exists()  # refused before any fit
    if "," in argv[-1]:  # a truth repeated in one line, as a repeated case is (io.checks.name_list)
        assert "give each truth once" in err[0] and "repeated" in err[0]


def test_a_truth_repeated_in_a_spec_is_refused_in_one_line(tmp_path):
    for truth in ("actual, assumed,actual", ("hidden:3", "hidden:3"), ["assumed", "assumed"]):
        with pytest.raises(GGFitError, match="give each truth once") as raised:
            campaign.CampaignSpec(cases=("I",), seeds=(1,), truth=truth)
        assert "\n" not in str(raised.value)
    spec = tmp_path / "twice.toml"
    spec.write_text('truth = ["actual", "actual"]\n', encoding="utf-8")
    with pytest.raises(GGFitError, match="actual repeated"):
        campaign.load_spec(spec)
    assert campaign.CampaignSpec(truth=("assumed", "hidden:1-2")).truth == ("assumed", "hidden:1", "hidden:2")


def test_a_local_dask_cluster_gives_the_serial_table(uninterrupted, tmp_path):
    pytest.importorskip("dask.distributed")
    rows = campaign.run_campaign(TINY, tmp_path / "dask.csv", scheduler="local", workers=2, progress=False)
    assert _comparable(rows) == _comparable(uninterrupted[1])


def test_a_killed_worker_loses_no_fit_and_doubles_none(uninterrupted, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    import os
    import signal
    import threading
    import time

    out = tmp_path / "killed.csv"
    with (distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   dashboard_address=":0") as cluster,
          distributed.Client(cluster) as client):
        victim = next(iter(client.run(os.getpid).values()))
        killed = []

        def kill_after_first_row():
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                if out.exists() and len(out.read_text().splitlines()) >= 2:
                    os.kill(victim, signal.SIGKILL)  # a worker this test started
                    killed.append(len(out.read_text().splitlines()) - 1)
                    return
                time.sleep(0.05)

        killer = threading.Thread(target=kill_after_first_row)
        killer.start()
        rows = campaign.run_campaign(TINY, out, scheduler=cluster.scheduler_address, progress=False)
        killer.join()
    assert killed and killed[0] < len(TINY.fits())  # killed while fits were still to come
    keys = [r["key"] for r in rows]
    assert sorted(keys) == sorted(f.key for f in TINY.fits())  # each fit once
    assert _comparable(rows) == _comparable(uninterrupted[1])


def test_a_killed_worker_of_the_forked_local_cluster_loses_no_fit(tmp_path):
    """The local cluster's workers are forked from the campaign's process (Linux): one killed after the first
    worker row is restarted by its nanny, which forks again; Dask re-runs its fit, and the table is the serial one."""
    pytest.importorskip("dask.distributed")
    if campaign.WORKER_START_METHOD != "fork":
        pytest.skip("workers are forked on Linux only")
    import multiprocessing
    import os
    import signal
    import threading
    import time

    spec = campaign.CampaignSpec(cases=("I",), instruments=("sun",), seeds=tuple(range(1, 9)), count=40)
    serial = campaign.run_campaign(spec, tmp_path / "serial.csv", scheduler="serial", progress=False)
    out = tmp_path / "killed.csv"
    killed = []

    def kill_a_worker():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            workers = multiprocessing.active_children()  # the nannies' worker processes, children of this one
            if workers and out.exists() and len(out.read_text().splitlines()) >= 3:  # header, own row, a worker's
                os.kill(workers[0].pid, signal.SIGKILL)
                killed.append(len(out.read_text().splitlines()) - 1)
                return
            time.sleep(0.01)

    killer = threading.Thread(target=kill_a_worker)
    killer.start()
    rows = campaign.run_campaign(spec, out, scheduler="local", workers=2, progress=False)
    killer.join()
    assert killed and killed[0] < len(spec.fits())  # killed while fits were still to come
    assert sorted(r["key"] for r in rows) == sorted(f.key for f in spec.fits())  # each fit once
    assert _comparable(rows) == _comparable(serial)


def test_a_joint_fit_of_a_hidden_satellite_with_consider_equals_the_twin_fit(tmp_path):
    """Case "II+I", truth "hidden:101", consider: the row is `twin.twin_fit` of the same records (II with the seed,
    I with seed + 1) of perturbed.draw(ASSUMED, 101) read with reading_biases(ASSUMED, 101): estimate within 0.01 of a standard error (the campaign starts
    seed 2 from seed 1's estimate), the noise and consider standard errors to 1e-3, z against
    perturbed.true_unknowns, and each record's attitude errors beside the pooled ones."""
    import numpy as np

    from ggfit.estimation.fit import FitOptions
    from ggfit.experiment.twin import twin_fit
    from ggfit.model.cases import CASES
    from ggfit.model.perturbed import draw, reading_biases, true_unknowns
    from ggfit.model.satellite import ASSUMED

    spec = campaign.CampaignSpec(cases=("II+I",), seeds=(1, 2), count=40, truth="hidden:101", consider=True)
    rows = {int(r["seed"]): r for r in campaign.run_campaign(spec, tmp_path / "j.csv", scheduler="serial",
                                                             progress=False)}
    hidden = draw(ASSUMED, 101)[0]
    twin = twin_fit((CASES["II"], CASES["I"]), options=FitOptions(consider=True), count=40, seed=2, truth=hidden,
                    biases=reading_biases(ASSUMED, 101), edit_sigma=spec.edit_sigma)  # edited as the row is
    own = twin.result
    row = rows[2]
    assert row["converged"] == "1" and own.converged and row["start"] == "pilot estimate"
    assert int(row["edited"]) == own.editing.edited
    estimate, stderr = campaign.row_estimate(row)
    assert np.all(np.abs(estimate - own.params[:9]) / own.stderr[:9] < 0.01)
    np.testing.assert_allclose(stderr, own.stderr[:9], rtol=1e-3)
    consider = campaign.row_values(row, "cse")  # SI, from the columns in display units
    np.testing.assert_allclose(consider, own.consider_stderr[:9], rtol=1e-3)
    z = np.array([float(row[f"z_{n}"]) for n in campaign.NAMES[:9]])
    np.testing.assert_allclose(z, (own.params[:9] - true_unknowns(hidden)) / own.stderr[:9], atol=0.02)
    moving = campaign.moving_truth_covariance(own.consider, own.selection, hidden)
    zt = np.array([float(row[f"zt_{n}"]) for n in campaign.NAMES[:9]])
    np.testing.assert_allclose(zt, (own.params[:9] - true_unknowns(hidden)) / np.sqrt(np.diag(moving)), atol=0.02)
    for k, part in enumerate(own.records, start=1):
        for axis in campaign.AXES:
            assert abs(float(row[f"record{k}_max_{axis}_deg"]) - part.attitude_error_deg["max"][axis]) < 1e-4
    assert float(row["max_yaw_deg"]) == max(float(row[f"record{k}_max_yaw_deg"]) for k in (1, 2))


def test_the_error_against_a_moving_truth_adds_the_truths_own_spread():
    """One considered product_13 (3 kg m^2): an estimate that stays put (S = 0) errs against the principal tilt by
    d alpha_2 / d product_13 = -1/(I1 - I3) per kg m^2, so alpha_2's variance grows by (3 / (I1 - I3))^2 and nothing
    else moves; an estimate that follows the truth (S = -T, a truth off by dc moves it by -S dc) has the noise
    covariance alone. The campaign's zt columns are listed with consider and a drawn truth only."""
    import numpy as np

    from ggfit.estimation.consider import ConsiderAnalysis, Considered
    from ggfit.estimation.fit import ALL_NINE
    from ggfit.model.perturbed import truth_sensitivity
    from ggfit.model.satellite import ASSUMED

    row = campaign.NAMES.index("product_13")
    quantities = (Considered("product_13", 3.0, "kg m^2", 1.0, row=row),
                  Considered("bias_sun_1_A", 1e-3, "deg", 57.3, bias=("sun", 1, 0)))
    noise = np.diag(np.full(9, 1e-8))

    def analysis(sensitivity):
        return ConsiderAnalysis(quantities, sensitivity, noise, noise, ())

    still = campaign.moving_truth_covariance(analysis(np.zeros((9, 2))), ALL_NINE, ASSUMED)
    moments = np.diag(ASSUMED.total_inertia_v())
    grown = np.diag(still - noise)
    assert grown[1] == pytest.approx((3.0 / (moments[0] - moments[2])) ** 2, rel=1e-5)
    assert np.max(np.abs(np.delete(grown, 1))) < 1e-6 * grown[1]
    follows = np.zeros((9, 2))
    follows[:, 0] = -truth_sensitivity(ASSUMED, ["product_13"], ASSUMED)[:, 0]
    np.testing.assert_allclose(campaign.moving_truth_covariance(analysis(follows), ALL_NINE, ASSUMED), noise,
                               atol=1e-20)
    assert "zt_alpha_1" in campaign.columns(campaign.CampaignSpec(truth="hidden:3", consider=True))
    assert "zt_alpha_1" not in campaign.columns(campaign.CampaignSpec(truth="assumed", consider=True))
    assert "zt_alpha_1" not in campaign.columns(campaign.CampaignSpec(truth="hidden:3"))


def test_truths_are_a_dimension_of_the_campaign():
    spec = campaign.CampaignSpec(cases=("I",), seeds=(1,), truth="actual,hidden:3-4")
    assert spec.truth == ("actual", "hidden:3", "hidden:4")
    assert [f.truth for f in spec.fits()] == ["actual", "hidden:3", "hidden:4"]
    assert campaign.true_values("actual", (0, 1)) is None
    assert list(campaign.true_values("assumed", (0, 1))) == [0.0, 0.0]
    assert "zc_d_1" in campaign.columns(campaign.CampaignSpec(truth="hidden:3", consider=True))
    assert "z_d_1" not in campaign.columns(campaign.CampaignSpec(truth="actual", consider=True))


def test_a_row_does_not_depend_on_which_seed_built_the_groups_fit(uninterrupted, tmp_path, monkeypatch):
    """A worker whose first fit of a group is seed 3 builds the group's fit from seed 3's readings, fits the pilot
    (seed 1) inside, and later fits seed 1 itself: every row, its observability warning included (the Cramer-Rao sd
    of the data fitted, not of the readings the fit was built with), is the serial one."""
    _fresh_process(monkeypatch)
    fits = TINY.fits()
    table = campaign.Table(tmp_path / "order.csv", campaign.columns(TINY))
    for k in (2, 0, 1):
        table.append(campaign.fit_row(fits[k]))
    rows = table.rows()
    assert _comparable(rows) == _comparable(uninterrupted[1])
    assert rows[1]["warning"].startswith("weak geometry")


def test_a_hidden_draw_that_is_not_a_satellite_refuses_its_rows_and_the_campaign_goes_on(tmp_path):
    """hidden:12 draws moments 687, 3080, 3769 kg m^2 (a nearly planar satellite can cross the triangle inequality):
    its rows say so, the summary counts them, and the other truth's fits are made."""
    spec = campaign.CampaignSpec(seeds=(1,), count=20, truth="hidden:12,assumed", unknowns=("alpha",))
    rows = {r["truth"]: r for r in campaign.run_campaign(spec, tmp_path / "h.csv", scheduler="serial",
                                                         progress=False)}
    assert rows["hidden:12"]["converged"] == "0"
    assert rows["hidden:12"]["status"].startswith("refused: truth hidden:12: the drawn satellite is not physical")
    assert rows["assumed"]["converged"] == "1"
    assert "not converged (1): refused: truth hidden:12" in campaign.summary(list(rows.values()))


def test_estimate_columns_name_their_units_in_the_reports_degrees(uninterrupted):
    import csv
    import math

    import numpy as np

    out, rows = uninterrupted
    header = next(csv.reader(out.read_text().splitlines()))
    for name in ("est_alpha_1_deg", "se_alpha_3_deg", "est_d_2_m", "se_m_3_wb_m"):
        assert name in header
    assert not any(h in header for h in ("est_alpha_1", "se_alpha_1", "est_d_1"))
    row = next(r for r in rows if str(r["converged"]) == "1")
    alpha_deg = float(row["est_alpha_3_deg"])
    assert campaign.row_values(row, "est")[2] == pytest.approx(math.radians(alpha_deg), rel=1e-12)
    assert 0.0 < float(row["se_alpha_1_deg"]) < 1.0  # deg: a sun fit's stderr, radians would read 0.00x
    assert np.all(np.isfinite(campaign.row_estimate(row)[1]))


def test_a_process_that_fits_only_the_pilots_estimate_starts_where_the_pilots_row_did(monkeypatch):
    """A resumed campaign (or a spawned worker) fits the pilot seed's estimate without its row; that estimate goes
    through the same search of other minima as the row's, so the later seeds start from the same point. Here the
    search is replaced by a shift of the estimate, which the old pilot fit (no search) did not see."""
    import dataclasses

    def shifted(fitter, data, result):
        return dataclasses.replace(result, params=result.params + 1e-4)

    monkeypatch.setattr(campaign, "explore_minima", shifted)
    monkeypatch.setattr("ggfit.estimation.editing.explore_minima", shifted)  # a row's fit before sigma editing
    fits = TINY.fits()
    _fresh_process(monkeypatch)
    campaign.fit_row(fits[0])
    pilot_row = campaign.WORKSPACE.pilots[(fits[0].group, fits[0].seed)]
    _fresh_process(monkeypatch)
    assert campaign._pilot_estimate(fits[1]) == pytest.approx(pilot_row, abs=1e-12)


@pytest.mark.parametrize("edit_sigma", [3.0, "off"])
def test_a_row_is_edited_as_ggfit_fit_edits_and_says_how_many(edit_sigma, tmp_path):
    """Case I, sun,horizon, seed 1, 100 times: by default the row is `ggfit fit`'s (3 x RMS: 2 readings edited,
    alpha_3 -0.39943 deg), 'off' is `--edit-sigma off` (alpha_3 -0.42255 deg); the row says which and how many."""
    import numpy as np

    from ggfit.estimation.fit import FitOptions
    from ggfit.experiment.twin import twin_fit
    from ggfit.model.cases import CASES

    given = {} if edit_sigma == 3.0 else {"edit_sigma": edit_sigma}
    spec = campaign.CampaignSpec(instruments=("sun,horizon",), seeds=(1,), **given)
    (row,) = campaign.run_campaign(spec, tmp_path / "e.csv", scheduler="serial", progress=False)
    k = None if edit_sigma == "off" else edit_sigma
    own = twin_fit([CASES["I"]], ("sun", "horizon"), FitOptions(consider=False), count=100, seed=1,
                   edit_sigma=k).result
    assert row["edit_sigma"] == ("off" if k is None else "3.0")
    assert int(row["edited"]) == own.editing.edited == (2 if k else 0)
    estimate = campaign.row_estimate(row)[0]
    np.testing.assert_allclose(estimate, own.params[:9], atol=1e-3 * float(np.min(own.stderr[:9])))  # the same fit
    assert ("edit_sigma=3" in row["key"]) == (k is not None)
    assert ("sigma editing: 1 of 1 fits edited readings (at most 2)" in campaign.summary([row])) == (k is not None)


def test_edit_sigma_is_checked_as_fits_in_the_spec_and_the_flag(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('edit_sigma = "off"\n')
    assert campaign.load_spec(spec).edit_sigma is None
    assert campaign.spec_from(spec, edit_sigma="2.5").edit_sigma == 2.5
    assert campaign.spec_from(None).edit_sigma == 3.0
    with pytest.raises(GGFitError, match="campaign: --edit-sigma: must be a positive number or 'off'"):
        campaign.spec_from(None, edit_sigma="-1")
    spec.write_text('edit_sigma = "three"\n')
    with pytest.raises(GGFitError, match="edit_sigma: must be a positive number or 'off'"):
        campaign.load_spec(spec)


def test_the_command_takes_edit_sigma_as_fit_does(tmp_path, capsys):
    """`ggfit campaign --edit-sigma off` keeps every reading, over a spec's 3; a bad value is one line, exit 2."""
    spec = tmp_path / "s.toml"
    spec.write_text("edit_sigma = 3\nseeds = [1]\ncount = 40\n")
    out = tmp_path / "t.csv"
    assert main(["campaign", "--spec", str(spec), "--edit-sigma", "off", "--scheduler", "serial", "--out", str(out)]) == 0
    row = campaign.Table(out, campaign.columns(campaign.spec_from(spec, edit_sigma="off"))).rows()[0]
    assert (row["edit_sigma"], row["edited"], row["converged"]) == ("off", "0", "1")
    capsys.readouterr()
    assert main(["campaign", "--edit-sigma", "x", "--scheduler", "serial", "--out", str(tmp_path / "u.csv")]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "ggfit: error: campaign: --edit-sigma: must be a positive number or 'off', got 'x'"]
