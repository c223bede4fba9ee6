"""The optional moment corrections dI11, dI33 (beyond the paper: its caveat on alpha).

Question: alpha "does not allow for changes in the magnitude of the principal moments" (TN D-5592).
Does fitting two moment corrections (dI11, dI33 in kg m^2, dI22 = dI11 + dI33 as for a planar boom
set; Table 1 actual minus assumed is (-59.8, +74.5)) help, and when is it worth turning on? Three
measures: the cost profile over (dI11, dI33) with the nine fitted at each point (noise-free and
seed 1), the fit from zero without a prior, and seeds 1-8 with a prior of +-100 kg m^2 (about 3%
of the moments, a pre-flight tolerance) against the nine alone, fitted on case I and predicted
24 h into case II.
"""

from __future__ import annotations

import numpy as np

import ggfit
from ggfit import ACTUAL, ASSUMED, CASES, FitOptions, FittedSatellite, parse_prior, parse_unknowns, twin_fit
from ggfit.experiment.predict import propagate_fitted
from ggfit.experiment.twin import exact_readings
from ggfit.studies import script_main
from ggfit.studies._common import FULL_COUNT, figure, markdown_table, publish
from ggfit.studies._protocol import study_times

NAME = "inertia_unknown"
INERTIA = parse_unknowns("alpha,d,m,inertia")
I11, I33 = parse_unknowns("dI11,dI33")
TRUE_PAIR = (ACTUAL.inertia_kg_m2[0] - ASSUMED.inertia_kg_m2[0], ACTUAL.inertia_kg_m2[2] - ASSUMED.inertia_kg_m2[2])
PRIOR = "dI11=0:100,dI33=0:100"  # kg m^2: about 3% of the moments
SEEDS = tuple(range(1, 9))


def profile(values, fitter, offsets_kg_m2) -> np.ndarray:
    """Cost of the nine fitted with (dI11, dI33) held at the actual pair plus each offset (rows dI11, columns dI33)."""
    costs = np.zeros((len(offsets_kg_m2), len(offsets_kg_m2)))
    for i, a in enumerate(offsets_kg_m2):
        for j, b in enumerate(offsets_kg_m2):
            guess = np.zeros(fitter.n_params)
            guess[I11], guess[I33] = TRUE_PAIR[0] + a, TRUE_PAIR[1] + b
            result = fitter.run(values=values, guess=guess, check=False)
            costs[i, j] = result.cost if result.converged else np.nan
    return costs


def inertia_rows(seeds, hours: float) -> list:
    """Per seed: the nine alone and the nine with the pair under PRIOR: fit max pitch, I -> II pointing and yaw."""
    rows = []
    for seed in seeds:
        row = [str(seed)]
        for unknowns, prior in (("alpha,d,m", ""), ("alpha,d,m,inertia", PRIOR)):
            options = FitOptions(unknowns=parse_unknowns(unknowns), prior=parse_prior(prior))
            result = twin_fit(CASES["I"], ("sun",), options, FULL_COUNT, seed).result
            p = propagate_fitted(FittedSatellite.from_result(result), CASES["II"], study_times(CASES["II"], hours),
                                 bands=False).summary()
            row += [result.attitude_error_deg["max"]["pitch"], p["max_pointing_deg"], p["max_deg"]["yaw"]]
        row += [result.params[I11], result.stderr[I11], result.params[I33], result.stderr[I33]]
        rows.append(row)
    return rows


def main(out_dir, reduced: bool = False) -> str:
    case = CASES["I"]
    record = ggfit.observe(case, ("sun",), 1, FULL_COUNT)
    readings = ggfit.readings_from_record(record, ("sun",))
    fitter = ggfit.Fitter(ggfit.fitting_model(case, unknowns=INERTIA), readings, FitOptions())  # fits the nine
    offsets = np.array([-40.0, 0.0, 40.0]) if reduced else np.array([-80.0, -40.0, 0.0, 40.0, 80.0])
    exact, noisy = profile(exact_readings(readings, case), fitter, offsets), profile(None, fitter, offsets)
    free = twin_fit(case, ("sun",), FitOptions(unknowns=INERTIA), FULL_COUNT, 1).result
    seeds, hours = (SEEDS[:1], 3.0) if reduced else (SEEDS, 24.0)
    rows = inertia_rows(seeds, hours)
    a = np.array([r[1:] for r in rows], dtype=float)

    fig = figure((9, 4))
    for ax, (title, costs) in zip(fig.subplots(1, 2), (("noise-free", exact), ("seed 1", noisy))):
        grid = TRUE_PAIR[0] + offsets, TRUE_PAIR[1] + offsets
        mesh = ax.pcolormesh(grid[1], grid[0], costs - np.nanmin(costs), shading="nearest")
        fig.colorbar(mesh, ax=ax, label="cost - min")
        ax.plot(TRUE_PAIR[1], TRUE_PAIR[0], "r+", ms=12)
        ax.set_xlabel("dI33, kg m^2")
        ax.set_ylabel("dI11, kg m^2")
        ax.set_title(f"case I, sun, {title}: nine fitted at each point", fontsize="medium")

    centre = len(offsets) // 2
    table = ("Cost profile, minus its minimum, dI11 down (actual + offset) and dI33 across (kg m^2 offsets "
             f"{', '.join(f'{o:+g}' for o in offsets)}):\n\n")
    for title, costs in (("noise-free", exact), ("seed 1", noisy)):
        shifted = costs - np.nanmin(costs)
        table += f"{title}:\n\n" + markdown_table(["dI11 \\ dI33", *(f"{o:+g}" for o in offsets)],
                                                  [[f"{o:+g}", *(f"{v:.3g}" for v in shifted[i])]
                                                   for i, o in enumerate(offsets)]) + "\n\n"
    warnings = "; ".join(free.warnings) or "none"
    table += (f"Free fit of the eleven from zero, seed 1, no prior: {free.status}, dI11 {free.params[I11]:.3g}, "
              f"dI33 {free.params[I33]:.3g} kg m^2, max pitch error {free.attitude_error_deg['max']['pitch']:.3f} "
              f"deg; warnings: {warnings}.\n\n")
    header = ["seed", "nine: fit max pitch", "nine: I->II pointing", "nine: I->II max yaw", "pair: fit max pitch",
              "pair: I->II pointing", "pair: I->II max yaw", "dI11", "dI33"]
    table += (f"Seeds, the nine against the nine with the pair under the prior {PRIOR} kg m^2, {hours:g} h "
              "predictions (deg):\n\n"
              + markdown_table(header, [[r[0], *(f"{v:.3f}" for v in r[1:7]), f"{r[7]:+.1f} +/- {r[8]:.1f}",
                                        f"{r[9]:+.1f} +/- {r[10]:.1f}"] for r in rows]))
    medians = np.median(a, axis=0)
    lowest = np.unravel_index(np.nanargmin(exact), exact.shape)
    verdict = (f"Noise-free, the lowest cost of the grid is at offset ({offsets[lowest[0]]:+g}, "
               f"{offsets[lowest[1]]:+g}) from the actual pair; from seed 1's noisy readings the cost changes by "
               f"{np.nanmax(noisy) - noisy[centre, centre]:.2g} at most across the grid, so one geometry hardly "
               f"determines the pair. Free from zero without a prior the fit ends '{free.status}' at non-physical "
               f"moments (warnings: {warnings}). With the prior {PRIOR} kg m^2, median over seeds "
               f"{seeds[0]}-{seeds[-1]}: fit max pitch {medians[0]:.3f} -> {medians[3]:.3f} deg, I -> II pointing "
               f"{medians[1]:.3f} -> {medians[4]:.3f} deg, max yaw {medians[2]:.3f} -> {medians[5]:.3f} deg (actual "
               f"pair ({TRUE_PAIR[0]:+.1f}, {TRUE_PAIR[1]:+.1f})). Worth turning on with a prior of the pre-flight "
               "tolerance, never without one.")
    return publish(out_dir, NAME, "The optional moment corrections (beyond the paper)", __doc__, fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
