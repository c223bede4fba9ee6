"""Rendering of fit results: a text report in the manner of lmfit's fit_report."""

from __future__ import annotations

import math

from .dynamics import ALL_UNKNOWN_NAMES
from .fit import FitResult
from .unknowns import ALL_DISPLAY_FACTOR, ALL_DISPLAY_UNIT

CORRELATION_SHOWN = 0.9


def fit_report(result: FitResult, truth=None) -> str:
    """Estimate +- stderr per unknown of the model (deg, m, Wb m; theta_ds deg), correlations above 0.9, chi-square, iterations, time."""
    lines = [
        "[[Fit]]",
        f"    method            = {result.method} (initial state: {result.initial_state})",
        f"    status            = {result.status}",
        f"    message           = {result.message}",
        f"    iterations        = {result.iterations}",
        f"    wall time         = {result.wall_s:.3f} s",
        f"    readings          = {result.n_readings}",
        f"    chi-square        = {2 * result.cost:.4f}",
        f"    reduced chi-square= {result.reduced_chi2:.4f}",
        "[[Unknowns]]",
    ]
    for i, name in enumerate(ALL_UNKNOWN_NAMES[: len(result.params)]):
        value = result.params[i] * ALL_DISPLAY_FACTOR[i]
        unit = ALL_DISPLAY_UNIT[i]
        if i in result.selection:
            se = result.stderr[i] * ALL_DISPLAY_FACTOR[i]
            text = f"    {name:<8} = {value: .5g} +/- {se:.3g} {unit}"
        else:
            text = f"    {name:<8} = {value: .5g} {unit} (fixed)"
        if truth is not None:
            text += f"  (truth {truth[i] * ALL_DISPLAY_FACTOR[i]: .5g})"
        lines.append(text)
    pairs = []
    k = len(result.selection)
    for a in range(k):
        for b in range(a + 1, k):
            c = result.correlation[a, b]
            if math.isfinite(c) and abs(c) > CORRELATION_SHOWN:
                pairs.append((abs(c), ALL_UNKNOWN_NAMES[result.selection[a]], ALL_UNKNOWN_NAMES[result.selection[b]], c))
    lines.append(f"[[Correlations]] (|C| > {CORRELATION_SHOWN})")
    for _, na, nb, c in sorted(pairs, reverse=True):
        lines.append(f"    C({na}, {nb}) = {c:+.4f}")
    if not pairs:
        lines.append("    none")
    for warning in result.extra.get("warnings", ()):
        lines.append(f"[[Warning]] {warning}")
    if result.attitude_error_deg:
        e = result.attitude_error_deg
        lines.append("[[Attitude error against the truth over the data span]] (deg)")
        lines.append("              roll     pitch    yaw")
        for key in ("rms", "max"):
            lines.append(f"    {key:<6}  " + "  ".join(f"{e[key][n]:.4f}" for n in ("roll", "pitch", "yaw")))
    return "\n".join(lines)

