"""A season's fit: joint fits of k records spread over the cycle of geometries, each predicting every geometry.

Question: the paper's second remedy, "analyze data that encompass the entire range of
conditions", of which figures 8-9 (two geometries) are its "rudimentary" try. The cycle is that of
the node on the polar orbit with the sun at the equinox (lambda = 0): Omega = 0, 15, ..., 90 deg,
gamma = 90 (case I) down to 0 (the sunline along the orbit normal), through case III (Omega = 30)
and case II (60). k records (50 sun readings each, the figure 8 size; record j of seed s has seed
s + j) at k geometries of the cycle are fitted as one sample sharing the nine unknowns: k = 2 is
figure 8's pair (II and I), k = 4 every other geometry, k = 7 all of them; the largest k is also
fitted with the inertia pair (dI11, dI33) under the prior +-100 kg m^2. Each estimate predicts 24 h
of every geometry of the cycle and case IV (the solstice, gamma -60); the single-geometry estimates
of figure 7 (I with the nine, II with alpha and m, 100 readings) stand beside them.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ggfit.estimation.fit import FitOptions
from ggfit.experiment.predict import FittedSatellite, propagate_fitted
from ggfit.experiment.twin import twin_fit
from ggfit.model.cases import CASES, with_geometry
from ggfit.model.unknowns import parse_prior, parse_unknowns
from ggfit.studies._common import FULL_COUNT, markdown_table, section, write_outputs
from ggfit.studies._protocol import median_seed, spread_text

NAME = "season"
CYCLE_NODES_DEG = (0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0)  # Omega at lambda = 0: gamma = 90 - Omega
RECORD_NODES_DEG = {2: (60.0, 0.0), 4: (0.0, 30.0, 60.0, 90.0), 7: CYCLE_NODES_DEG}  # figure 8's pair first
COUNT_EACH = 50
SEEDS = tuple(range(1, 9))
INERTIA_PRIOR = "dI11=0:100,dI33=0:100"  # kg m^2, about 3% of the moments (the inertia_unknown study)
K4_TARGET_DEG, K8_TARGET_DEG = 0.12, 0.10  # every geometry's 24-h max pointing, k = 4 and the largest k


def _named(node_deg: float):
    """The polar orbit at node Omega with the sun at lambda = 0 (case I's orbit turned), named by its node."""
    return replace(with_geometry(CASES["I"], node_deg=node_deg), name=f"Omega={node_deg:g}")


def targets(reduced: bool) -> dict:
    """{label: case} of the predicted geometries: the cycle and case IV (reduced: I and III)."""
    if reduced:
        return {"Omega=0": _named(0.0), "Omega=30": _named(30.0)}
    out = {f"Omega={n:g}": _named(n) for n in CYCLE_NODES_DEG}
    out["IV"] = CASES["IV"]
    return out


def _predictions(fitted: FittedSatellite, cases: dict, hours: float) -> dict:
    """{label: (max pointing deg, max |yaw| deg)} of `hours` of steady prediction into each geometry (no bands)."""
    out = {}
    for label, case in cases.items():
        t = np.linspace(0.0, hours * 3600.0, int(hours * 3600.0 / case.orbit.period_s * 30) + 1)
        s = propagate_fitted(fitted, case, t, bands=False).summary()
        out[label] = (s["max_pointing_deg"], s["max_deg"]["yaw"])
    return out


def estimates(reduced: bool) -> dict:
    """{label: (cases, unknowns, readings per record, prior)} of the estimates compared."""
    count = 20 if reduced else COUNT_EACH
    ks = (2,) if reduced else tuple(RECORD_NODES_DEG)
    out = {}
    if not reduced:
        out["I alone (nine, 100)"] = ((CASES["I"],), "alpha,d,m", FULL_COUNT, "")
        out["II alone (alpha, m, 100)"] = ((CASES["II"],), "alpha,m", FULL_COUNT, "")
    for k in ks:
        out[f"k = {k}"] = (tuple(_named(n) for n in RECORD_NODES_DEG[k]), "alpha,d,m", count, "")
    if not reduced:
        k = max(RECORD_NODES_DEG)
        out[f"k = {k} + inertia"] = (tuple(_named(n) for n in RECORD_NODES_DEG[k]), "alpha,d,m,inertia", count,
                                     INERTIA_PRIOR)
    return out


def run(reduced: bool) -> tuple[dict, dict]:
    """({estimate: {seed: {target: (pointing, yaw)}}}, {estimate: {seed: (fit CPU s, status)}})."""
    hours = 3.0 if reduced else 24.0
    seeds = SEEDS[:1] if reduced else SEEDS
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


def main(out_dir, reduced: bool = False) -> str:
    errors, costs = run(reduced)
    cases = targets(reduced)
    hours = 3.0 if reduced else 24.0
    gammas = {label: case.sun_orbit_angle_deg() for label, case in cases.items()}
    medians = {e: {t: (median_seed([errors[e][s][t][0] for s in errors[e]]),
                       median_seed([errors[e][s][t][1] for s in errors[e]])) for t in cases} for e in errors}

    fig = Figure(figsize=(9, 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True)
    order = sorted(cases, key=lambda t: gammas[t])
    x = [gammas[t] for t in order]
    for j, e in enumerate(errors):
        style = "--" if "alone" in e else "-"
        top.plot(x, [medians[e][t][0] for t in order], style, marker="o", ms=4, color=f"C{j}", label=e)
        bottom.plot(x, [medians[e][t][1] for t in order], style, marker="o", ms=4, color=f"C{j}", label=e)
    for ax, what in ((top, "max pointing"), (bottom, "max |yaw|")):
        ax.axhline(0.1, color="0.5", lw=0.7, ls=":")
        ax.set_ylabel(f"{what}, deg")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    top.legend(fontsize="small", ncol=2)
    bottom.set_xlabel("gamma of the predicted geometry (sunline to orbit normal), deg")
    fig.suptitle(f"Season fits: {hours:g}-h prediction into each geometry, median over seeds "
                 f"{min(errors[next(iter(errors))])}-{max(errors[next(iter(errors))])}")

    header = ["estimate", "fit CPU s (median)", *(f"{t} (gamma {gammas[t]:.0f})" for t in order), "worst"]
    rows = []
    for e in errors:
        seeds = list(errors[e])
        worst = [max(errors[e][s][t][0] for t in cases) for s in seeds]
        rows.append([e, f"{median_seed([costs[e][s][0] for s in seeds]):.1f}",
                     *(spread_text([errors[e][s][t][0] for s in seeds]) for t in order), spread_text(worst)])
    table = (f"Largest pointing error (roll and pitch together) over {hours:g} h of each geometry, deg, median "
             "(range) over the seeds:\n\n" + markdown_table(header, rows))
    yaw_rows = [[e, *(spread_text([errors[e][s][t][1] for s in errors[e]]) for t in order)] for e in errors]
    table += ("\n\nLargest |yaw| error, deg, median (range):\n\n"
              + markdown_table(["estimate", *(f"{t}" for t in order)], yaw_rows))
    status = {e: sorted({costs[e][s][1] for s in costs[e]}) for e in costs}
    table += "\n\nFit status: " + "; ".join(f"{e}: {', '.join(v)}" for e, v in status.items()) + "."
    png, _ = write_outputs(out_dir, NAME, fig, table)

    def worst_median(e):
        return median_seed([max(errors[e][s][t][0] for t in cases) for s in errors[e]])

    ks = [e for e in errors if e.startswith("k = ") and "inertia" not in e]
    parts = [f"{e}: every geometry within {worst_median(e):.3f} deg (median seed's worst)" for e in errors]
    verdict = f"Median over seeds of the worst geometry's {hours:g}-h max pointing: " + "; ".join(parts) + "."
    if not reduced:
        k4, kmax = "k = 4", ks[-1]
        single = costs["I alone (nine, 100)"]
        ratio = median_seed([costs[kmax][s][0] for s in costs[kmax]]) / median_seed([single[s][0] for s in single])
        verdict += (f" Targets: k = 4 within {K4_TARGET_DEG:g} deg: {worst_median(k4):.3f} "
                    f"({'met' if worst_median(k4) <= K4_TARGET_DEG else 'not met'}); {kmax} within "
                    f"{K8_TARGET_DEG:g}: {worst_median(kmax):.3f} "
                    f"({'met' if worst_median(kmax) <= K8_TARGET_DEG else 'not met'}). The {kmax} fit (observation "
                    f"included) costs {ratio:.1f}x one record's (case I alone, 100 readings), CPU.")
    print(verdict)
    return section("A season's fit: k geometries jointly, predicting the whole cycle", __doc__.strip().split("\n\n")[1],
                   png, table, verdict)


__all__ = ["CYCLE_NODES_DEG", "RECORD_NODES_DEG", "main", "run", "targets"]


if __name__ == "__main__":
    from ggfit.studies import script_main

    script_main(main)
