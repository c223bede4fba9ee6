"""Successive estimates: records every N days as the sun moves, the unknowns against the geometry, interpolated.

Question: the paper's first remedy, to reduce "the estimation frequency ... through interpolation or
extrapolation" of successive estimates. The orbit is case I's (polar, node 0); a record of 100 sun
readings is taken every N = 15 days with the sun where it then is (lambda = 0.9856 deg/day times the
day; gamma 90 deg at day 0 to 157 at day 90), each fitted alone for the nine unknowns (the estimate
absorbs the model error of its own geometry, so it drifts with the geometry). Each record's geometry
is then predicted for 24 h by: its own estimate (the floor), the latest estimate before it (N and
2N days old), the linear extrapolation in lambda of the two latest, and the linear interpolation of
the estimates N days either side (what fitting every 2N days and interpolating gives).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ggfit import CASES, FitOptions, FittedSatellite, twin_fit
from ggfit.experiment.horizon import MEAN_SUN_RATE_DEG_PER_DAY
from ggfit.experiment.predict import propagate_fitted
from ggfit.model.cases import Sun
from ggfit.model.unknowns import PAPER, PAPER_FACTORS, PAPER_NAMES, PAPER_UNITS
from ggfit.studies import script_main
from ggfit.studies._common import FULL_COUNT, REDUCED_COUNT, figure, markdown_table, publish
from ggfit.studies._protocol import median_seed, spread_text, study_times

NAME = "successive"
EVERY_DAYS = 15.0
RECORDS = 7  # days 0, 15, ..., 90
SEEDS = (1, 2, 3, 4)
WAYS = ("own", "latest", "latest 2N", "extrapolated", "interpolated")


def record_case(day: float):
    """Case I's orbit with the sun fixed where the mean sun is `day` days after case I's (lambda = 0)."""
    return replace(CASES["I"], name=f"day {day:g}", sun=Sun(_sun_longitude(day)))


def _sun_longitude(day: float) -> float:
    return MEAN_SUN_RATE_DEG_PER_DAY * day


def _linear(days, params, day):
    """The estimates' straight line through two (day, params) at `day` (inter- or extrapolation in lambda)."""
    (d0, d1), (p0, p1) = days, params
    w = (_sun_longitude(day) - _sun_longitude(d0)) / (_sun_longitude(d1) - _sun_longitude(d0))
    return p0 + w * (p1 - p0)


def run(reduced: bool) -> dict:
    """{seed: {"days", "params" (J, 9), "status", "errors": {way: {day: (pointing, yaw)}}}}."""
    count = REDUCED_COUNT if reduced else FULL_COUNT
    records = 3 if reduced else RECORDS
    hours = 3.0 if reduced else 24.0
    seeds = SEEDS[:1] if reduced else SEEDS
    days = [k * EVERY_DAYS for k in range(records)]
    out = {}
    for seed in seeds:
        results = [twin_fit(record_case(d), options=FitOptions(), count=count, seed=seed + 10 * k).result
                   for k, d in enumerate(days)]
        params = np.array([r.params[: len(PAPER)] for r in results])
        ok = [r.converged for r in results]
        errors = {w: {} for w in WAYS}

        def error_of(p, target):
            case = record_case(target)
            fitted = FittedSatellite(np.asarray(p, float), PAPER, np.full((len(PAPER),) * 2, np.nan))
            s = propagate_fitted(fitted, case, study_times(case, hours), bands=False).summary()
            return s["max_pointing_deg"], s["max_deg"]["yaw"]

        for j, d in enumerate(days):
            if ok[j]:
                errors["own"][d] = error_of(params[j], d)
            if j >= 1 and ok[j - 1]:
                errors["latest"][d] = error_of(params[j - 1], d)
            if j >= 2 and ok[j - 2]:
                errors["latest 2N"][d] = error_of(params[j - 2], d)
            if j >= 2 and ok[j - 1] and ok[j - 2]:
                errors["extrapolated"][d] = error_of(_linear(days[j - 2:j], params[j - 2:j], d), d)
            if 1 <= j < len(days) - 1 and ok[j - 1] and ok[j + 1]:
                errors["interpolated"][d] = error_of(_linear((days[j - 1], days[j + 1]),
                                                             (params[j - 1], params[j + 1]), d), d)
        out[seed] = {"days": days, "params": params, "status": [r.status for r in results], "errors": errors}
    return out


def main(out_dir, reduced: bool = False) -> str:
    runs = run(reduced)
    hours = 3.0 if reduced else 24.0
    first = runs[min(runs)]
    days = first["days"]
    lam = [_sun_longitude(d) for d in days]
    gammas = [record_case(d).sun_orbit_angle_deg() for d in days]

    fig = figure((10, 8))
    axes = fig.subplots(4, 1, sharex=True)
    for g, (ax, group) in enumerate(zip(axes[:3], ("alpha", "d", "m"))):
        for c in range(3):
            i = 3 * g + c
            for s, r in runs.items():
                ax.plot(lam, r["params"][:, i] * PAPER_FACTORS[i], ".-", color=f"C{c}", lw=0.8,
                        alpha=1.0 if s == min(runs) else 0.4, label=PAPER_NAMES[i] if s == min(runs) else None)
        ax.set_ylabel(f"{group}, {PAPER_UNITS[3 * g]}")
        ax.legend(fontsize="small", ncol=3, loc="upper left")
        ax.grid(alpha=0.3)
    ax = axes[3]
    for k, way in enumerate(WAYS):
        xs = [d for d in days if all(d in r["errors"][way] for r in runs.values())]
        if xs:
            ax.plot([_sun_longitude(d) for d in xs],
                    [median_seed([r["errors"][way][d][0] for r in runs.values()]) for d in xs], "o-", ms=4,
                    color=f"C{k}", label=way)
    ax.axhline(0.1, color="0.5", lw=0.7, ls=":")
    ax.set_ylabel(f"{hours:g}-h max pointing, deg")
    ax.set_xlabel(f"sun longitude of the record and of the predicted geometry, deg (records every {EVERY_DAYS:g} days)")
    ax.legend(fontsize="small", ncol=3)
    ax.grid(alpha=0.3)
    top = fig.axes[0].secondary_xaxis("top", functions=(lambda x: x / MEAN_SUN_RATE_DEG_PER_DAY,
                                                        lambda d: d * MEAN_SUN_RATE_DEG_PER_DAY))
    top.set_xlabel("days")
    fig.suptitle(f"Successive estimates (nine unknowns, seeds {min(runs)}-{max(runs)}): the unknowns and the "
                 "predictions from them")

    est_rows = [[f"{d:g}", f"{lam[j]:.1f}", f"{gammas[j]:.1f}", first["status"][j],
                 *(f"{first['params'][j, i] * PAPER_FACTORS[i]:.4g}" for i in range(len(PAPER)))]
                for j, d in enumerate(days)]
    table = (f"Estimates, seed {min(runs)} ({REDUCED_COUNT if reduced else FULL_COUNT} sun readings a record; alpha "
             "deg, d m, m Wb m):\n\n"
             + markdown_table(["day", "lambda", "gamma", "status", *PAPER_NAMES], est_rows))
    pointing = f"{hours:g}-h max pointing error in each record's geometry, deg, median (range) over seeds"
    for col, title in ((0, f"{pointing} {min(runs)}-{max(runs)}"), (1, "Max |yaw| error, deg")):
        rows = [[way, *(spread_text([r["errors"][way][d][col] for r in runs.values() if d in r["errors"][way]])
                        if any(d in r["errors"][way] for r in runs.values()) else "-" for d in days)] for way in WAYS]
        table += f"\n\n{title}:\n\n" + markdown_table(["prediction from", *(f"day {d:g}" for d in days)], rows)
    statuses = sorted({s for r in runs.values() for s in r["status"]})
    table += "\n\nFit status over all records and seeds: " + ", ".join(statuses) + "."

    def typical(way):
        values = [v[0] for r in runs.values() for v in r["errors"][way].values()]
        return median_seed(values) if values else float("nan")

    verdict = (f"Median over targets and seeds of the {hours:g}-h max pointing: "
               + ", ".join(f"{w} {typical(w):.3f} deg" for w in WAYS)
               + f". Records every {EVERY_DAYS:g} days; 'interpolated' is what fitting every {2 * EVERY_DAYS:g} days "
               "and interpolating in the sun's longitude gives, to be read against 'latest' (fitting every "
               f"{EVERY_DAYS:g} days, each estimate used until the next) and 'latest 2N'.")
    return publish(out_dir, NAME, "Successive estimates: how often to fit, and interpolating between fits", __doc__,
                   fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
