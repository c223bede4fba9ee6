"""A season's fit: joint fits of k records spread over half a year of sun motion, each predicting every geometry.

Question: the paper's second remedy, "analyze data that encompass the entire range of
conditions", of which figures 8-9 (two geometries) are its "rudimentary" try. The cycle is half a
year of sun motion on the polar orbit whose node stays (Omega = 90 deg, its normal at the vernal
equinox): the sun's longitude lambda goes 0 -> 180 deg in 183 days, and gamma = lambda exactly
(the sunline along the orbit normal, through the plane at lambda = 90, to the anti-normal).
k records (50 sun readings each, the figure 8 size; record j of seed s has seed s + j), the sun
fixed during each as in the paper, at lambda = 180 (j + 1/2) / k, are fitted as one sample sharing
the nine unknowns, k = 2, 4, 6 and 8; k = 8 also with the inertia pair (dI11, dI33) under the prior
+-100 kg m^2. Each estimate predicts 24 h of every geometry of the cycle, lambda = 0, 15, ..., 180;
the single-geometry estimates of figure 7 (I with the nine, II with alpha and m, 100 readings) and
figure 8's pair (II and I, 50 readings each) stand beside them.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ggfit import CASES, FitOptions, FittedSatellite, parse_prior, parse_unknowns, twin_fit
from ggfit.experiment.predict import propagate_fitted
from ggfit.model.cases import with_geometry
from ggfit.studies import script_main
from ggfit.studies._common import FULL_COUNT, figure, markdown_table, publish
from ggfit.studies._protocol import median_seed, spread_text, study_times

NAME = "season"
NODE_DEG = 90.0  # the polar orbit's fixed node: its normal at the vernal equinox, so gamma = lambda
CYCLE_LONGITUDES_DEG = tuple(np.arange(0.0, 180.1, 15.0))  # the predicted geometries, half a year every 15.2 days
KS = (2, 4, 6, 8)
COUNT_EACH = 50
SEEDS = tuple(range(1, 9))
INERTIA_PRIOR = "dI11=0:100,dI33=0:100"  # kg m^2, about 3% of the moments (the inertia_unknown study)
K4_TARGET_DEG, K8_TARGET_DEG = 0.12, 0.10  # every geometry's 24-h max pointing, k = 4 and k = 8
FIGURE_8 = "figure 8's pair (II, I)"


def record_longitudes_deg(k: int) -> tuple:
    """lambda of k records spread evenly over the half-year: 180 (j + 1/2) / k."""
    return tuple(180.0 * (j + 0.5) / k for j in range(k))


def _named(longitude_deg: float):
    """The polar orbit at node 90 deg with the sun at lambda (gamma = lambda), named by lambda."""
    return replace(with_geometry(CASES["I"], node_deg=NODE_DEG, sun_longitude_deg=longitude_deg),
                   name=f"lambda={longitude_deg:g}")


def targets(reduced: bool) -> dict:
    """{label: case} of the predicted geometries: the half-year every 15 deg of lambda (reduced: 45 and 135)."""
    return {f"lambda={lam:g}": _named(lam) for lam in ((45.0, 135.0) if reduced else CYCLE_LONGITUDES_DEG)}


def _predictions(fitted: FittedSatellite, cases: dict, hours: float) -> dict:
    """{label: (max pointing deg, max |yaw| deg)} of `hours` of steady prediction into each geometry (no bands)."""
    out = {}
    for label, case in cases.items():
        s = propagate_fitted(fitted, case, study_times(case, hours), bands=False).summary()
        out[label] = (s["max_pointing_deg"], s["max_deg"]["yaw"])
    return out


def estimates(reduced: bool) -> dict:
    """{label: (cases, unknowns, readings per record, prior)} of the estimates compared."""
    count = 20 if reduced else COUNT_EACH
    ks = (2,) if reduced else KS
    out = {}
    if not reduced:
        out["I alone (nine, 100)"] = ((CASES["I"],), "alpha,d,m", FULL_COUNT, "")
        out["II alone (alpha, m, 100)"] = ((CASES["II"],), "alpha,m", FULL_COUNT, "")
        out[FIGURE_8] = ((CASES["II"], CASES["I"]), "alpha,d,m", COUNT_EACH, "")
    for k in ks:
        out[f"k = {k}"] = (tuple(_named(lam) for lam in record_longitudes_deg(k)), "alpha,d,m", count, "")
    if not reduced:
        k = max(KS)
        out[f"k = {k} + inertia"] = (tuple(_named(lam) for lam in record_longitudes_deg(k)), "alpha,d,m,inertia",
                                     count, INERTIA_PRIOR)
    return out


def run(reduced: bool, seeds=None) -> tuple[dict, dict]:
    """({estimate: {seed: {target: (pointing, yaw)}}}, {estimate: {seed: (fit CPU s, status)}})."""
    hours = 3.0 if reduced else 24.0
    seeds = (SEEDS[:1] if reduced else SEEDS) if seeds is None else seeds
    cases = targets(reduced)
    errors, costs = {}, {}
    for label, (records, unknowns, count, prior) in estimates(reduced).items():
        errors[label], costs[label] = {}, {}
        for seed in seeds:
            options = FitOptions(unknowns=parse_unknowns(unknowns), prior=parse_prior(prior))
            start = time.process_time()
            result = twin_fit(records, options=options, count=count, seed=seed).result
            costs[label][seed] = (time.process_time() - start, result.status)
            errors[label][seed] = _predictions(FittedSatellite.from_result(result), cases, hours)
    return errors, costs


def _figure(errors: dict, cases: dict, hours: float):
    """Median over seeds of each estimate's max pointing and max |yaw| against the predicted geometry's gamma; the
    k = 8 records' gammas marked."""
    fig = figure((9, 8))
    top, bottom = fig.subplots(2, 1, sharex=True)
    gammas = [cases[t].sun_orbit_angle_deg() for t in cases]
    for j, e in enumerate(errors):
        style = "--" if "alone" in e or "figure" in e else "-"
        for ax, col in ((top, 0), (bottom, 1)):
            values = [median_seed([errors[e][s][t][col] for s in errors[e]]) for t in cases]
            ax.plot(gammas, values, style, marker="o", ms=3.5, lw=1.1, color=f"C{j}", label=e)
    k8 = "k = 8"
    if k8 in errors:
        worst = [max(errors[k8][s][t][0] for s in errors[k8]) for t in cases]
        top.plot(gammas, worst, ":", color=f"C{list(errors).index(k8)}", lw=1.0, label="k = 8, worst seed")
        for lam in record_longitudes_deg(8):
            top.axvline(lam, color="0.8", lw=0.6, zorder=0)
    for ax, what in ((top, "max pointing"), (bottom, "max |yaw|")):
        ax.set_ylabel(f"{what} over {hours:g} h, deg")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    for target, label in ((K4_TARGET_DEG, "k = 4 target"), (K8_TARGET_DEG, "k = 8 target")):
        top.axhline(target, color="0.35", lw=0.8, ls="-." if target == K4_TARGET_DEG else "--", label=label)
    fig.legend(*top.get_legend_handles_labels(), loc="outside lower center", ncol=4, fontsize="small")
    bottom.set_xlabel("gamma of the predicted geometry (sunline to orbit normal) = the sun's longitude, deg")
    seeds = list(errors[next(iter(errors))])
    fig.suptitle(f"Season fits over half a year of sun motion: {hours:g}-h prediction into each geometry\n"
                 f"median over seeds {min(seeds)}-{max(seeds)}; grey lines: the k = 8 records' gamma", fontsize="medium")
    return fig


def _tables(errors: dict, costs: dict, cases: dict, hours: float) -> str:
    names = list(errors)
    out = []
    for col, what in ((0, "Largest pointing error (roll and pitch together)"), (1, "Largest |yaw| error")):
        rows = [[f"{t} (gamma {cases[t].sun_orbit_angle_deg():.0f})",
                 *(spread_text([errors[e][s][t][col] for s in errors[e]]) for e in names)] for t in cases]
        rows.append(["worst geometry", *(spread_text([max(errors[e][s][t][col] for t in cases) for s in errors[e]])
                                         for e in names)])
        out.append(f"{what} over {hours:g} h of each geometry, deg, median (range) over the seeds:\n\n"
                   + markdown_table(["predicted geometry", *names], rows))
    out.append("Fit CPU (s, observation included), median (range): "
               + "; ".join(f"{e} {spread_text([costs[e][s][0] for s in costs[e]], 2)}" for e in names) + ".")
    status = {e: sorted({costs[e][s][1] for s in costs[e]}) for e in costs}
    out.append("Fit status: " + "; ".join(f"{e}: {', '.join(v)}" for e, v in status.items()) + ".")
    return "\n\n".join(out)


def main(out_dir, reduced: bool = False) -> str:
    errors, costs = run(reduced)
    cases = targets(reduced)
    hours = 3.0 if reduced else 24.0
    fig = _figure(errors, cases, hours)
    table = _tables(errors, costs, cases, hours)

    def worst(e):
        return [max(errors[e][s][t][0] for t in cases) for s in errors[e]]

    parts = [f"{e}: {median_seed(worst(e)):.3f} (worst seed {max(worst(e)):.3f})" for e in errors]
    verdict = (f"Worst geometry's {hours:g}-h max pointing, median over seeds (worst seed): " + "; ".join(parts)
               + ".")
    if not reduced:
        single = costs["I alone (nine, 100)"]
        ratio = median_seed([costs["k = 8"][s][0] for s in costs["k = 8"]]) / median_seed([v[0] for v in single.values()])
        for k, target in ((4, K4_TARGET_DEG), (8, K8_TARGET_DEG)):
            values = worst(f"k = {k}")
            verdict += (f" Target k = {k} within {target:g} deg: median {median_seed(values):.3f} "
                        f"({'met' if median_seed(values) <= target else 'not met'}), "
                        f"{sum(v <= target for v in values)}/{len(values)} seeds.")
        verdict += (f" The k = 8 fit (observation included) costs {ratio:.1f}x one record's (case I alone, 100 "
                    "readings), CPU (benchmarks/season_fit_cost.py times the fits alone).")
    return publish(out_dir, NAME, "A season's fit: k geometries over half a year, predicting the whole cycle", __doc__,
                   fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
