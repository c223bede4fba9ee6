"""Consider covariance: does it cover the truth on satellites ggfit has not seen?

Question: the noise-only covariance holds no model error (d_3 4 standard errors off in case I, the
joint II,I -> III prediction 5 times its band). With the satellite's [tolerances] considered
(consider.py), are the parameter z-scores within +-3 on hidden satellites drawn from those tolerances
(and on Table 1's actual one), and does the 24-h joint II,I -> III prediction keep 90% of its points
inside the 2-sigma consider band without a band wider than 3 times its RMS error? And where does the
noise covariance's 20% conservatism come from?

Truth of a z-score: the satellite's own unknowns where the considered values are exact (perturbed.
true_unknowns: alpha the tilt of its principal axes from the body frame, d minus its centre-of-mass offset,
m its dipole). A hidden satellite's instruments read with its drawn reading biases (perturbed.reading_biases).

Calibration on satellites drawn from the tolerances (`calibration`): three satellites draw(ASSUMED, N),
N = CALIBRATION_SATELLITES, chosen before any was measured (101-108 serve the tests and the horizon), their
instruments read with reading_biases(ASSUMED, N), seeds 1-8, fitted in case I and jointly in II, I (consider on, sigma editing at the `ggfit fit` default).
Per axis: the fit's attitude error over its consider 1-sigma at its data nodes (the RMS of
error / 1-sigma, 1 when calibrated), the 24-h prediction (I -> I, II,I -> III) inside 1 and 2 consider
sigma (0.683 and 0.954 when calibrated), and the consider z-scores of the nine, alpha against the
principal tilt (the rest attitude of the undisturbed truth) and against true_unknowns' alpha.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ggfit import campaign
from ggfit.estimation.editing import DEFAULT_EDIT_SIGMA
from ggfit.estimation.fit import FitOptions
from ggfit.estimation.measurements import readings_from_record
from ggfit.experiment.bands import steady_bands
from ggfit.experiment.predict import FittedSatellite, propagate_fitted
from ggfit.experiment.twin import exact_readings, twin_fit
from ggfit.model.cases import CASES
from ggfit.model.dynamics import UNDISTURBED, build_model
from ggfit.model.equilibrium import rest_state
from ggfit.model.instruments import INSTRUMENTS
from ggfit.model.perturbed import draw, reading_biases, true_unknowns
from ggfit.model.satellite import ACTUAL, ASSUMED
from ggfit.model.unknowns import PAPER_NAMES
from ggfit.simulation.observe import simulate_record
from ggfit.studies._common import FULL_COUNT, REDUCED_COUNT, markdown_table, section, seed_rows, write_outputs
from ggfit.support.errors import GGFitError

NAME = "consider_coverage"
HIDDEN = ((101, "I"), (102, "II"), (103, "IV"))  # (seed of the drawn satellite, the geometry it is fitted in)
SEEDS = tuple(range(1, 9))
ANGLES = ("roll", "pitch", "yaw")
CALIBRATION_SATELLITES = (201, 202, 203)  # draw(ASSUMED, N): chosen before any was measured
CALIBRATION_FITS = (("I", ("I",), "I"), ("II,I -> III", ("II", "I"), "III"))  # (label, fitted cases, predicted case)


def z_scores(truth: str, case_name: str, seeds, count: int) -> tuple[np.ndarray, np.ndarray, list, list]:
    """(z noise, z consider) (converged seeds x 9) of `ggfit campaign`'s fits (consider on) of `truth` (a campaign
    truth name) observed in one case, the statuses and the first warning of each fit."""
    rows = seed_rows(case_name, "alpha,d,m", seeds, count, truth=truth, consider=True)
    true = true_unknowns(campaign.truth_satellite(truth))
    z_noise, z_consider = [], []
    for seed in seeds:
        row = rows[seed]
        if row["converged"] == "1":  # a failed fit has no standard errors to score against
            estimate, stderr = campaign.row_estimate(row)
            consider = campaign.row_values(row, "cse")
            z_noise.append((estimate - true) / stderr)
            z_consider.append((estimate - true) / consider)
    return (np.array(z_noise).reshape(-1, 9), np.array(z_consider).reshape(-1, 9),
            [rows[s]["status"] for s in seeds], [rows[s]["warning"] for s in seeds])


def joint_prediction(seed: int, count: int, hours: float, points_per_orbit: int) -> dict:
    """Joint II,I fit of Table 1 actual, predicted into case III: per band kind, inside 2-sigma and
    mean 2-sigma half-width over the RMS error, per angle."""
    twin = twin_fit((CASES["II"], CASES["I"]), options=FitOptions(consider=True), count=count, seed=seed)
    case = CASES["III"]
    t = np.linspace(0.0, hours * 3600.0, int(hours * 3600.0 / case.orbit.period_s * points_per_orbit) + 1)
    fitted = FittedSatellite.from_result(twin.result)
    out = {"status": twin.result.status}
    for bands in ("noise", "consider"):
        pred = propagate_fitted(fitted, case, t, bands=bands)
        s = pred.summary()
        out[bands] = {n: (s["inside_2sigma"][n], 2.0 * s["mean_sigma_deg"][n] / s["rms_deg"][n]) for n in ANGLES}
        out["rms"] = s["rms_deg"]
    return out


def rest_tilt(satellite) -> np.ndarray:
    """The rest attitude (rad) of the undisturbed satellite: the tilt of its principal axes from its body frame."""
    return rest_state(build_model(satellite, CASES["I"], UNDISTURBED))[0:3]


def variance_shares(fitted: FittedSatellite, case, t_s, drawn: dict | None = None) -> tuple:
    """({"noise" or a considered quantity: (3,) its share of the consider variance of roll, pitch, yaw over t_s},
    (N, 3) the attitude error (deg) the consider analysis predicts, linearly, from the drawn considered values
    {row or bias name: SI} (a reading bias not given: 0), or None)."""
    bands = steady_bands(case, fitted, t_s, "consider")
    a = bands.attitude_sensitivity
    chosen = a[:, :, list(fitted.selection)]
    considered = fitted.consider
    moved = np.einsum("naj,jc->nac", chosen, considered.sensitivity * considered.sigma[None, :])
    for j, row in enumerate(considered.rows):
        if row is not None:
            moved[:, :, j] += a[:, :, row] * considered.sigma[j]
    parts = {"noise": np.mean(np.einsum("naj,jk,nak->na", chosen, fitted.covariance, chosen), axis=0)}
    parts.update({name: np.mean(moved[:, :, j] ** 2, axis=0) for j, name in enumerate(considered.names)})
    total = sum(parts.values())
    linear = None
    if drawn is not None:
        scale = np.array([drawn.get(name, 0.0) / sigma for name, sigma in zip(considered.names, considered.sigma)])
        linear = -np.degrees(moved @ scale)  # S is minus d estimate / d c: a truth off by +sigma moves it by -S sigma
    return {name: v / total for name, v in parts.items()}, linear


def calibration_run(truth, fitted_cases, predicted_case: str, seed: int, count: int, hours: float,
                    points_per_orbit: int, shares: bool = False, drawn: dict | None = None, variance: str = "b4",
                    fitting=None, biases=None) -> dict:
    """One consider fit of `truth` observed in fitted_cases (record k with seed + k) and its prediction of
    predicted_case from t = 0: status, error / consider 1-sigma (N, 3) at the fit's data nodes and over the
    prediction, the nine z-scores (alpha against the principal tilt) and alpha's against true_unknowns.
    variance: the readings' variance model (observe.VARIANCES); fitting: the fitting satellite (default Table 1
    assumed), whose tolerances are the considered values'; biases: the truth's instruments' reading biases
    (perturbed.reading_biases; None: none)."""
    twin = twin_fit(tuple(CASES[c] for c in fitted_cases), options=FitOptions(consider=True), count=count, seed=seed,
                    truth=truth, edit_sigma=DEFAULT_EDIT_SIGMA, variance=variance, satellite=fitting, biases=biases)
    r = twin.result
    out = {"status": r.status}
    if not r.solved or r.consider is None:  # no covariance to score against
        return out
    error = np.vstack([twin.error_deg(k) for k in range(len(r.records))])
    sigma = np.vstack([bands["consider"] for bands in r.consider.attitude_sigma_deg])
    true = true_unknowns(truth)
    z = (r.params[:9] - true) / r.consider_stderr[:9]
    z_tilt = z.copy()
    z_tilt[0:3] = (r.params[0:3] - rest_tilt(truth)) / r.consider_stderr[0:3]
    moving = campaign.moving_truth_covariance(r.consider, r.selection, truth)
    z_moving = (r.params[:9] - true) / np.sqrt(np.diag(moving)[:9])
    case = CASES[predicted_case]
    t = np.linspace(0.0, hours * 3600.0, int(hours * 3600.0 / case.orbit.period_s * points_per_orbit) + 1)
    fitted = FittedSatellite.from_result(r)
    pred = propagate_fitted(fitted, case, t, bands="consider", truth_satellite=truth)
    split, linear = variance_shares(fitted, case, t, drawn) if shares else (None, None)
    return {**out, "fit": error / sigma, "prediction": pred.error_deg / pred.sigma_deg, "z": z_tilt,
            "z_alpha_own": z[0:3], "z_moving": z_moving, "shares": split, "linear": linear, "error": pred.error_deg,
            "sigma": pred.sigma_deg}


def calibration(satellites=CALIBRATION_SATELLITES, seeds=SEEDS, fits=CALIBRATION_FITS, count: int = FULL_COUNT,
                hours: float = 24.0, points_per_orbit: int = 20, shares: bool = False, variance: str = "b4",
                fitting=None, truth_biases: bool = True) -> dict:
    """{(fit label, satellite number): [calibration_run of each seed]} on draw(ASSUMED, N) for each N (a draw that
    is not physical: runs with status "refused: ..."), read with the reading biases reading_biases(ASSUMED, N)
    (truth_biases False: without)."""
    out = {}
    for number in satellites:
        try:
            truth, drawn = draw(ASSUMED, number)
        except GGFitError as exc:  # a draw that is not a physical satellite: its runs are refused, not replaced
            for label, _, _ in fits:
                out[label, number] = [{"status": f"refused: {exc}"} for _ in seeds]
            continue
        biases = reading_biases(ASSUMED, number) if truth_biases else None
        drawn = drawn | bias_values(biases or {})
        for label, fitted_cases, predicted in fits:
            out[label, number] = [calibration_run(truth, fitted_cases, predicted, seed, count, hours, points_per_orbit,
                                                  shares, drawn, variance, fitting, biases) for seed in seeds]
    return out


def bias_values(biases: dict) -> dict:
    """{consider name of a reading bias (consider.considered_quantities): value} of reading_biases' {key: value}."""
    out = {}
    for (name, head, c), value in biases.items():
        label = INSTRUMENTS[name].labels[c]
        out[f"bias_{name}_{head}_{label}" if len(INSTRUMENTS[name].heads) > 1 else f"bias_{name}_{label}"] = value
    return out


def calibration_figures(runs: list) -> dict:
    """The calibration figures of a group of runs: per axis the RMS of error / 1-sigma at the fit's nodes (all nodes
    pooled) and the median over the fits of each fit's own, the prediction's fractions inside 1 and 2 sigma
    (pooled), the largest |z| of the nine and of alpha against true_unknowns, and how many |z| pass 3."""
    scored = [r for r in runs if "z" in r]
    if not scored:
        return {"fits": 0, "runs": len(runs)}
    fit = np.vstack([r["fit"] for r in scored])
    pred = np.vstack([r["prediction"] for r in scored])
    z = np.array([r["z"] for r in scored])
    return {
        "fits": len(scored), "runs": len(runs),
        "statuses": [r["status"] for r in runs],
        "fit_rms": np.sqrt(np.mean(fit**2, axis=0)),
        "fit_median": np.median([np.sqrt(np.mean(r["fit"] ** 2, axis=0)) for r in scored], axis=0),
        "inside_1sigma": np.mean(np.abs(pred) <= 1.0, axis=0),
        "inside_2sigma": np.mean(np.abs(pred) <= 2.0, axis=0),
        "z_max": np.max(np.abs(z), axis=0),
        "z_over_3": int(np.sum(np.abs(z) > 3.0)), "z_count": z.size,
        "z_alpha_own_max": np.max(np.abs([r["z_alpha_own"] for r in scored]), axis=0),
        "z_rms": np.sqrt(np.mean(np.array([r["z_alpha_own"].tolist() + r["z"][3:].tolist() for r in scored]) ** 2,
                                 axis=0)),
        "z_moving_rms": np.sqrt(np.mean(np.array([r["z_moving"] for r in scored]) ** 2, axis=0)),
        "z_moving_max": np.max(np.abs([r["z_moving"] for r in scored]), axis=0),
    }


def calibration_table(results: dict) -> str:
    """The calibration figures per fit kind and satellite, and over the satellites of each fit kind."""
    rows = []
    for label in dict.fromkeys(k for k, _ in results):
        groups = [(f"draw {n}", runs) for (k, n), runs in results.items() if k == label]
        groups.append(("all", [r for _, runs in groups for r in runs]))
        for name, runs in groups:
            f = calibration_figures(runs)
            if not f["fits"]:
                rows.append([label, name, f"0/{f['runs']}"] + ["-"] * 7)
                continue
            worst = int(np.argmax(f["z_max"]))
            rows.append([
                label, name, f"{f['fits']}/{f['runs']}",
                " / ".join(f"{v:.2f}" for v in f["fit_rms"]), " / ".join(f"{v:.2f}" for v in f["fit_median"]),
                " / ".join(f"{v:.3f}" for v in f["inside_1sigma"]), " / ".join(f"{v:.3f}" for v in f["inside_2sigma"]),
                f"{f['z_max'][worst]:.2f} ({PAPER_NAMES[worst]})", f"{f['z_over_3']}/{f['z_count']}",
                " / ".join(f"{v:.2f}" for v in f["z_alpha_own_max"]),
            ])
    return markdown_table(
        ["fit -> prediction", "satellite", "fits scored", "fit error / 1-sigma, RMS r/p/y (target 0.8-1.2)",
         "per-fit RMS, median r/p/y", "24 h inside 1-sigma r/p/y (0.6-0.8)", "24 h inside 2-sigma r/p/y (>= 0.93)",
         "largest consider |z| (alpha vs principal tilt)", "|z| > 3", "largest |z| of alpha vs true_unknowns"],
        rows)


def calibration_verdict(results: dict) -> str:
    """One sentence per fit kind: its figures over all the drawn satellites against the targets."""
    parts = []
    for label in dict.fromkeys(k for k, _ in results):
        f = calibration_figures([r for (k, _), runs in results.items() if k == label for r in runs])
        if not f["fits"]:
            parts.append(f"{label}: no fit scored.")
            continue
        parts.append(
            f"{label} on the drawn satellites ({f['fits']} of {f['runs']} fits scored): attitude error / consider "
            f"1-sigma {', '.join(f'{n} {v:.2f}' for n, v in zip(ANGLES, f['fit_rms']))} (RMS; 0.8-1.2 when "
            f"calibrated); inside 1-sigma over 24 h {', '.join(f'{v:.2f}' for v in f['inside_1sigma'])}, inside "
            f"2-sigma {', '.join(f'{v:.2f}' for v in f['inside_2sigma'])}; {f['z_over_3']} of {f['z_count']} "
            f"consider |z| above 3 (largest {np.max(f['z_max']):.2f}).")
    return " ".join(parts)


def shares_table(results: dict, count: int = 4) -> str:
    """Per fit kind and axis, the median share of the prediction's consider variance of the noise and of the
    `count` largest considered quantities (medians over every scored run)."""
    rows = []
    for label in dict.fromkeys(k for k, _ in results):
        runs = [r for (k, _), group in results.items() if k == label for r in group if r.get("shares")]
        if not runs:
            continue
        names = list(runs[0]["shares"])
        median = {n: np.median([r["shares"][n] for r in runs], axis=0) for n in names}
        for i, axis in enumerate(ANGLES):
            top = sorted((n for n in names if n != "noise"), key=lambda n: -median[n][i])[:count]
            rows.append([label, axis, f"{median['noise'][i]:.2f}", ", ".join(f"{n} {median[n][i]:.2f}" for n in top)])
    return markdown_table(["fit -> prediction", "axis", "noise share", "largest considered shares (median)"], rows)


def explained_table(results: dict) -> str:
    """Per fit kind and satellite, over the prediction, per axis (RMS over time / RMS consider 1-sigma): the error
    common to the seeds (their mean), the part the consider analysis predicts linearly from the drawn values, what
    is left, and the reading biases' share of the band's variance."""
    rows = []
    for (label, number), runs in results.items():
        runs = [r for r in runs if r.get("linear") is not None]
        if not runs:
            continue
        sigma = np.sqrt(np.mean(np.mean([r["sigma"] ** 2 for r in runs], axis=0), axis=0))
        common = np.mean([r["error"] for r in runs], axis=0)
        linear = np.mean([r["linear"] for r in runs], axis=0)
        bias = np.median([sum(v for k, v in r["shares"].items() if k.startswith("bias_")) for r in runs], axis=0)

        def ratio(values, sigma=sigma):
            return " / ".join(f"{v:.2f}" for v in np.sqrt(np.mean(values**2, axis=0)) / sigma)

        rows.append([label, f"draw {number}", ratio(common), ratio(linear), ratio(common - linear),
                     " / ".join(f"{v:.2f}" for v in bias)])
    return markdown_table(["fit -> prediction", "satellite", "seeds' mean error / 1-sigma r/p/y",
                           "linear consider prediction / 1-sigma", "left / 1-sigma", "reading biases' variance share"],
                          rows)


def z_rms_table(results: dict) -> str:
    """Per fit kind over every satellite and seed, the RMS (1 when calibrated) and largest |z| of each of the nine
    against true_unknowns: over the consider covariance P + S C S', and over P + (S + T) C (S + T)' (the truth
    moving with the rows)."""
    rows = []
    for label in dict.fromkeys(k for k, _ in results):
        f = calibration_figures([r for (k, _), runs in results.items() if k == label for r in runs])
        if f["fits"]:
            rows.append([label, "RMS z, P + S C S'", *(f"{v:.2f}" for v in f["z_rms"])])
            rows.append([label, "RMS z, P + (S+T) C (S+T)'", *(f"{v:.2f}" for v in f["z_moving_rms"])])
            rows.append([label, "largest |z|, P + (S+T) C (S+T)'", *(f"{v:.2f}" for v in f["z_moving_max"])])
    return markdown_table(["fit", "statistic", *PAPER_NAMES], rows)


def calibration_zmax_table(results: dict) -> str:
    """Largest consider |z| per unknown (alpha against the principal tilt), per fit kind and satellite."""
    rows = []
    for (label, number), runs in results.items():
        f = calibration_figures(runs)
        if f["fits"]:
            rows.append([label, f"draw {number}", *(f"{v:.2f}" for v in f["z_max"])])
    return markdown_table(["fit", "satellite", *PAPER_NAMES], rows)


def reading_variance_ratio(seeds, cases=("I", "III")) -> dict:
    """Mean of (reading - exact)^2 / variance over the sun readings, per variance model (b4, exact)."""
    out = {}
    for variance in ("b4", "exact"):
        ratios = []
        for case_name in cases:
            for seed in seeds:
                record, _ = simulate_record(ACTUAL, CASES[case_name], ("sun",), seed, FULL_COUNT, variance=variance)
                readings = readings_from_record(record, ("sun",))
                values, sigmas = readings.stacked()
                ratios.append(float(np.mean(((values - exact_readings(readings, CASES[case_name])) / sigmas) ** 2)))
        out[variance] = ratios
    return out


def main(out_dir, reduced: bool = False) -> str:
    seeds = SEEDS[:2] if reduced else SEEDS
    count = REDUCED_COUNT if reduced else FULL_COUNT
    hidden = HIDDEN[:1] if reduced else HIDDEN
    truths = [(f"hidden {s} ({c})", f"{campaign.HIDDEN}{s}", c) for s, c in hidden]
    truths.append(("Table 1 actual (I)", "actual", "I"))
    rows, all_z, all_noise, fits = [], [], [], [0, 0]
    for label, truth, case_name in truths:
        zn, zc, statuses, warned = z_scores(truth, case_name, seeds, count)
        all_z.append(zc)
        all_noise.append(zn)
        fits = [fits[0] + sum(s == "converged" for s in statuses), fits[1] + len(statuses)]
        converged = sum(s == "converged" for s in statuses)
        rescued = sum("quasilinearization's estimate" in w for w in warned)
        cells = [f"{np.max(np.abs(zn[:, i])):.1f} / {np.max(np.abs(zc[:, i])):.2f}" if len(zc) else "-"
                 for i in range(9)]
        rows.append([label, f"{converged}/{len(seeds)} ({rescued} from the baseline's estimate)", *cells])
    z = np.vstack(all_z)
    zn = np.vstack(all_noise)
    z_table = markdown_table(["truth (case)", "converged", *PAPER_NAMES], rows)

    hours, ppo = (3.0, 10) if reduced else (24.0, 20)
    joint = [joint_prediction(seed, count // 2 if reduced else FULL_COUNT, hours, ppo) for seed in seeds]
    prows = []
    for kind in ("noise", "consider"):
        inside = {n: [j[kind][n][0] for j in joint] for n in ANGLES}
        width = {n: [j[kind][n][1] for j in joint] for n in ANGLES}
        prows.append([kind, *(f"{np.mean(inside[n]):.2f} ({np.min(inside[n]):.2f})" for n in ANGLES),
                      *(f"{np.median(width[n]):.2f} ({np.min(width[n]):.2f}-{np.max(width[n]):.2f})" for n in ANGLES)])
    p_table = markdown_table(["bands", *(f"{n} inside 2-sigma, mean (min)" for n in ANGLES),
                              *(f"{n} 2-sigma half-width / RMS, median (range)" for n in ANGLES)], prows)

    calibrated = calibration(CALIBRATION_SATELLITES[:1] if reduced else CALIBRATION_SATELLITES, seeds[:1] if reduced
                             else seeds, CALIBRATION_FITS[:1] if reduced else CALIBRATION_FITS, count=count, hours=hours,
                             points_per_orbit=ppo)
    c_table, zmax_table = calibration_table(calibrated), calibration_zmax_table(calibrated)
    ratio = reading_variance_ratio(seeds[:2] if reduced else seeds[:4])
    v_table = markdown_table(["variance model", "mean (reading - exact)^2 / variance", "range"],
                             [[k, f"{np.mean(v):.3f}", f"{min(v):.3f}..{max(v):.3f}"] for k, v in ratio.items()])

    fig = Figure(figsize=(7, 3.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    bins = np.linspace(-6, 6, 49)
    ax.hist(np.clip(zn.ravel(), -6, 6), bins=bins, alpha=0.5, label="noise covariance")
    ax.hist(z.ravel(), bins=bins, alpha=0.7, label="consider covariance")
    ax.axvline(-3, color="0.4", ls="--", lw=0.8)
    ax.axvline(3, color="0.4", ls="--", lw=0.8)
    ax.set_xlabel("z-score of the nine unknowns against the truth (clipped at +-6)")
    ax.set_ylabel("count")
    ax.legend(fontsize="small")
    table = "\n\n".join([
        "z-scores, largest |z| per unknown over the seeds, noise / consider:", z_table,
        f"Joint II,I -> III prediction, {hours:g} h, Table 1 actual, seeds {seeds[0]}-{seeds[-1]}:", p_table,
        "The noise covariance's conservatism, sun readings of Table 1 actual:", v_table,
        f"Calibration on drawn satellites, {hours:g}-h predictions, seeds {seeds[0]}-{seeds[0 if reduced else -1]}:",
        c_table, "Largest consider |z| per unknown, alpha against the principal tilt:", zmax_table,
        "The z against true_unknowns, over the seeds and satellites:", z_rms_table(calibrated),
    ])
    png, _ = write_outputs(out_dir, NAME, fig, table)
    inside = min(np.mean([j["consider"][n][0] for j in joint]) for n in ANGLES)
    width = max(np.median([j["consider"][n][1] for j in joint]) for n in ANGLES)
    verdict = (
        f"{fits[0]} of {fits[1]} fits converged. With the consider covariance {np.mean(np.abs(z) <= 3):.3f} of their "
        f"{z.size} z-scores lie within +-3 "
        f"(largest |z| {np.max(np.abs(z)):.2f}; with the noise covariance alone {np.mean(np.abs(zn) <= 3):.3f}, "
        f"largest {np.max(np.abs(zn)):.1f}). The joint prediction keeps at least {inside:.2f} of its points inside "
        f"the 2-sigma consider band (mean over seeds, worst angle), the band's half-width at most {width:.2f} times "
        f"the RMS error (median, worst angle). The readings' eq. (B4) variance is {1 / np.mean(ratio['b4']):.2f} "
        f"times the simulated readings' mean squared error (the 'exact' p^2/12 + s^2 model: "
        f"{1 / np.mean(ratio['exact']):.2f}): B4 models bin edges that jitter, the simulation jitters the signal "
        "before quantizing, and B4 exceeds the latter at first order in s/p. That, not the fit, is the noise "
        "covariance's conservatism; `--variance exact` removes it for simulated records. "
        + calibration_verdict(calibrated)
    )
    return section("Consider covariance on hidden satellites", __doc__.split("\n\n")[1], png, table, verdict)


if __name__ == "__main__":
    from ggfit.studies import script_main

    script_main(main)
