"""The consider covariance: the considered rows' physics, the sensitivity S against
refits of perturbed truths, the reading biases, the JSON round trip, the bands and the z-scores on a
hidden satellite drawn from the tolerances."""

import dataclasses
import json
import math

import numpy as np
import pytest

from ggfit.estimation.consider import consider_analysis
from ggfit.estimation.fit import FitOptions, gauss_newton_covariance
from ggfit.estimation.measurements import readings_from_record
from ggfit.experiment.predict import FittedSatellite, attitude_sigma, load_fit
from ggfit.experiment.twin import exact_readings, twin_fit
from ggfit.io.config import dumps, parse_satellite
from ggfit.model.cases import CASES
from ggfit.model.dynamics import build_model
from ggfit.model.perturbed import corrected, draw, row_sigma, true_unknowns
from ggfit.model.satellite import ACTUAL, ASSUMED, Tolerances
from ggfit.model.unknowns import CONSIDERED, NAMES, UNKNOWNS
from ggfit.support.errors import GGFitError

CASE_I = CASES["I"]
# Table 1 assumed with Table 1 actual's offset and dipole: a truth with real disturbances, exact in every
# considered row, so a refit of its exact readings lands on true_unknowns to round-off.
REALISTIC = dataclasses.replace(ASSUMED, com_offset_m=ACTUAL.com_offset_m, dipole_wb_m=ACTUAL.dipole_wb_m)


def test_each_considered_row_acts_as_the_satellite_value_it_names():
    """A model carrying the rows with row = v equals the nine-unknown model of corrected(satellite, {row: v}), to
    round-off (1e-15), and differs from the uncorrected one (the row acts: the smallest, a bending radius 15% off,
    moves the angular accelerations by 2e-7 of their size here, where gravity gradient dominates). This pins every
    row's physics."""
    x = np.array([0.01, 0.02, -0.03, 1e-5, -1e-3, 2e-5, 0.05, 1e-4])
    p9 = np.r_[np.radians([0.1, 0.2, 0.3]), 0.1, -0.05, 0.02, 1e-6, -2e-6, 3e-6]
    n_ext = max(CONSIDERED) + 1
    carrying = build_model(ASSUMED, CASE_I, n_params=n_ext)
    nominal = np.array(build_model(ASSUMED, CASE_I, n_params=9).f(1234.0, x, p9)).ravel()
    for i in CONSIDERED:
        value = 0.5 * row_sigma(ASSUMED, NAMES[i])
        p = np.r_[p9, np.zeros(n_ext - 9)]
        p[i] = value
        ours = np.array(carrying.f(1234.0, x, p)).ravel()
        rebuilt = np.array(build_model(corrected(ASSUMED, {NAMES[i]: value}), CASE_I, n_params=9).f(1234.0, x, p9))
        assert np.max(np.abs(ours - rebuilt.ravel())) <= 1e-15 * np.max(np.abs(nominal)), NAMES[i]
        accelerations = [3, 4, 5, 7]  # the body's and the rod's: where every row acts
        size = np.max(np.abs(nominal[accelerations]))
        assert np.max(np.abs(ours - nominal)[accelerations]) > 1e-8 * size, NAMES[i]


@pytest.fixture(scope="module")
def realistic_fit():
    """The noise-free fit of REALISTIC (case I, 100 sun readings) and its consider analysis there."""
    twin = twin_fit(CASE_I, options=FitOptions(consider=True), truth=REALISTIC)
    readings = readings_from_record(twin.observations[0], ("sun",))
    values = exact_readings(readings, CASE_I, REALISTIC)
    result = twin.fitter.run(values=values)
    h = twin.fitter.information([result.x_nodes], result.params)
    cov, _, _ = gauss_newton_covariance(h, twin.fitter.selection, twin.fitter.n_params)
    analysis = consider_analysis(twin.fitter, [result.x_nodes], result.params, h, cov)
    return twin, readings, result, analysis


def test_noise_free_fit_of_an_exact_truth_lands_on_its_true_unknowns(realistic_fit):
    """The baseline the shifts below are measured from: within 0.05 standard errors of true_unknowns."""
    _, _, result, _ = realistic_fit
    assert result.converged
    assert np.all(np.abs(result.params[:9] - true_unknowns(REALISTIC)) < 0.05 * result.stderr[:9])


@pytest.mark.parametrize("name", ["dI33", "product_12", "theta_ds", "damper_inertia", "beta_a"])
def test_sensitivity_predicts_the_refit_of_a_truth_off_by_one_sigma(realistic_fit, name):
    """A truth whose value is off by its 1-sigma moves the estimate by -S sigma (S = -(H'H)^-1 H'G): measured
    on refits of exact readings. Tolerance: 0.1 standard error plus 15% of the predicted shift (the rows are
    nonlinear at 1-sigma by up to 12% on the damper's inertia, 3% on the product of inertia, measured)."""
    twin, readings, result, analysis = realistic_fit
    j = [q.name for q in analysis.quantities].index(name)
    sigma = analysis.quantities[j].sigma
    values = exact_readings(readings, CASE_I, corrected(REALISTIC, {name: sigma}))
    shift = twin.fitter.run(values=values).params[:9] - result.params[:9]
    predicted = -analysis.sensitivity[:9, j] * sigma
    assert np.all(np.abs(shift - predicted) <= 0.1 * result.stderr[:9] + 0.15 * np.abs(predicted)), (shift, predicted)


def test_a_reading_bias_moves_the_estimate_as_its_column_says(realistic_fit):
    """A bias added to head 1's angle A moves the estimate by -S sigma (readings only: linear to round-off of
    the refit, 0.02 standard error)."""
    twin, readings, result, analysis = realistic_fit
    j = [q.name for q in analysis.quantities].index("bias_sun_1_A")
    sigma = analysis.quantities[j].sigma
    values = exact_readings(readings, CASE_I, REALISTIC)
    start = 0
    for group in readings.groups:
        n = group.value_rad.size
        if group.key == ("sun", 1):
            values[start:start + n:2] += sigma
        start += n
    shift = twin.fitter.run(values=values).params[:9] - result.params[:9]
    predicted = -analysis.sensitivity[:9, j] * sigma
    assert np.all(np.abs(shift - predicted) <= 0.02 * result.stderr[:9] + 0.02 * np.abs(predicted))


def test_consider_covariance_contains_the_noise_one_and_the_attitude_band_grows(realistic_fit):
    _, _, _, analysis = realistic_fit
    extra = analysis.covariance - analysis.noise_covariance
    assert np.min(np.linalg.eigvalsh(extra)) > -1e-12 * np.max(np.abs(extra))
    bands = analysis.attitude_sigma_deg[0]
    assert np.all(bands["consider"] >= bands["noise"] - 1e-12)


def test_tolerances_round_trip_and_refuse_bad_values():
    text = dumps(dataclasses.replace(ASSUMED, tolerances=Tolerances(boom_angle_deg=0.5, sun_bias_deg=0.0)))
    assert parse_satellite(text).tolerances == Tolerances(boom_angle_deg=0.5, sun_bias_deg=0.0)
    bad = text.replace("boom_angle_deg = 0.5", "boom_angle_deg = -1.0")
    with pytest.raises(GGFitError, match=r"tolerances\.boom_angle_deg"):
        parse_satellite(bad, "sat.toml")
    assert row_sigma(ASSUMED, "beta_a") == pytest.approx(math.radians(1.0))
    assert row_sigma(ASSUMED, "dI33") == pytest.approx(0.03 * 705.5)
    assert row_sigma(ASSUMED, "tilt_b") == pytest.approx(math.radians(0.5))
    assert row_sigma(ASSUMED, "tip_mass_c") == pytest.approx(0.02 * 0.727)


def test_a_zero_tolerance_drops_the_quantity():
    quiet = dataclasses.replace(ASSUMED, tolerances=Tolerances(sun_bias_deg=0.0, bending_radius_fraction=0.0))
    twin = twin_fit(CASE_I, options=FitOptions(consider=True), count=40, truth=ACTUAL)
    names = {q.name for q in twin.result.consider.quantities}
    assert "bias_sun_1_A" in names and "bending_a" in names
    from ggfit.estimation.consider import considered_quantities

    readings = [r.readings for r in twin.fitter.records]
    names = {q.name for q in considered_quantities(quiet, twin.fitter.selection, readings)}
    assert not any(n.startswith(("bias_sun", "bending_")) for n in names) and "beta_a" in names


def test_fit_json_consider_block_reaches_predict_and_widens_the_band(tmp_path):
    """The JSON's consider block reads back to the same sensitivity; consider bands are wider than the noise bands."""
    from ggfit.experiment.fit_file import fit_json

    twin = twin_fit(CASE_I, options=FitOptions(consider=True))
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(fit_json(twin.result, twin.fitter.z_names(), {})))
    loaded, direct = load_fit(path), FittedSatellite.from_result(twin.result)
    np.testing.assert_allclose(loaded.consider.sensitivity, direct.consider.sensitivity, rtol=1e-12, atol=0)
    assert loaded.consider.rows == direct.consider.rows
    t = np.linspace(0.0, 3600.0, 9)
    noise = attitude_sigma(CASES["II"], loaded, t, bands="noise")
    consider = attitude_sigma(CASES["II"], loaded, t, bands="consider")
    # case I's d_1 (sd 3.5 m) dominates the I -> II yaw band (3 deg); the considered values add 8-25% (measured)
    assert np.all(consider >= noise) and np.all(np.mean(consider, axis=0) > 1.05 * np.mean(noise, axis=0))
    data = json.loads(path.read_text())
    assert set(data["consider"]["stderr"]) == {"alpha_deg", "d_m", "m_Wbm"}
    bands = data["attitude_sigma_deg"][0]
    assert bands["consider"]["mean"]["yaw"] > bands["noise"]["mean"]["yaw"]


@pytest.mark.slow
def test_consider_z_scores_and_attitude_band_fit_a_hidden_satellite():
    """Seeded Monte Carlo on a satellite unlike Table 1's (its considered values drawn from its tolerances, its
    offset and dipole random; case I): the consider z-scores of the nine stay within +-3 over four seeds (largest
    1.48 measured), where the noise-only ones do not (6.1-7.0). Its booms' rows tilt its principal axes by
    (0.16, 0.74, 0.22) deg (I13 -29 kg m^2), the truth of alpha: the fit finds that tilt (measured within
    0.17 deg), which alpha = 0 would call 17-19 noise sigma wrong in alpha_2. The attitude error at the fit's
    nodes is neither twice its consider 1-sigma nor half of it (the RMS of error / 1-sigma over the seeds, per
    axis; 1 when calibrated: measured 0.56, 0.62, 0.69, wider than the error by the reading biases the simulation
    does not draw and eq. (B4)'s variance)."""
    truth, _ = draw(ASSUMED, 101)
    true = true_unknowns(truth)
    assert np.degrees(true[1]) > 0.5
    z_consider, z_noise, alpha_error, ratio = [], [], [], []
    for seed in (1, 2, 3, 4):
        twin = twin_fit(CASE_I, options=FitOptions(consider=True), seed=seed, truth=truth)
        r = twin.result
        assert r.converged
        z_consider.append((r.params[:9] - true) / r.consider_stderr[:9])
        z_noise.append((r.params[:9] - true) / r.stderr[:9])
        alpha_error.append(np.degrees(r.params[:3] - true[:3]))
        assert r.params[1] / r.stderr[1] > 5.0  # the tilt is there, far beyond the noise
        ratio.append(twin.error_deg() / r.consider.attitude_sigma_deg[0]["consider"])
    assert np.max(np.abs(z_consider)) < 3.0
    assert np.max(np.abs(z_noise)) > 3.0  # the case is one the noise covariance does not cover
    assert np.max(np.abs(alpha_error)) < 0.25
    rms = np.sqrt(np.mean(np.vstack(ratio) ** 2, axis=0))
    assert np.all((0.5 < rms) & (rms < 2.0)), rms


def test_consider_rows_have_units_and_keys():
    for i in CONSIDERED:
        u = UNKNOWNS[i]
        assert u.optional and u.unit and u.json_key and u.scale > 0


def test_consider_bands_of_a_fit_without_consider_is_one_clear_line(tmp_path, capsys):
    from ggfit.cli import main

    fit = tmp_path / "fit.json"
    assert main(["fit", "--case", "I", "--count", "30", "--no-consider", "--json", str(fit)]) == 0
    assert json.loads(fit.read_text())["consider"] is None
    capsys.readouterr()
    code = main(["predict", "--fit", str(fit), "--case", "II", "--hours", "0.5", "--bands", "consider"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1 and "--bands noise" in err[0]
