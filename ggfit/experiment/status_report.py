"""The report's blocks on what the fit cannot tell: the directions the readings do not fix (an undetermined
fit), the distinct minima of nearly the best cost (multistart.py) and the residual tests (residual_tests.py)."""

from __future__ import annotations

from ggfit.estimation.fit import FitResult
from ggfit.estimation.residual_tests import FLAG_P


def status_lines(result: FitResult) -> list[str]:
    """[[Undetermined]], [[Minima]] and [[Residual tests]], each only when it has something to say."""
    lines = []
    if result.undetermined:
        lines.append("[[Undetermined]] the readings do not fix: " + result.status.partition(": ")[2])
        lines += [f"    {w}" for w in result.warnings if w.startswith("weak geometry")]
    minima = result.minima
    if minima and result.multistart is not None:
        info = result.multistart
        lines.append(f"[[Minima]] {info.get('starts', '?')} seeded starts, {info.get('converged', '?')} converged; "
                     "distinct minima within the chi-square threshold of the best")
        for k, m in enumerate(minima, start=1):
            values = ", ".join(f"{n} {v:.4g} {m['units'][n]}" for n, v in m["parameters"].items())
            lines.append(f"    {k}: chi-square {m['chi_square']:.4f} ({m['starts']} start(s), {m['distance_se']:.3g} "
                         f"se from the best): {values}")
    tests = result.residual_tests
    if tests:
        lines.append(f"[[Residual tests]] (kept readings; flagged when p < {FLAG_P:g})")
        lines.append("    record instrument    head  count  red. chi2  p(chi2)   lag-1  p(lag-1)  p(runs)  flagged")
        for t in tests:
            lines.append(f"    {t.record:<6} {t.instrument:<12} {t.head:>4}  {t.count:>5}  {t.reduced_chi2:>9.3f}  "
                         f"{t.chi2_p:>7.2g}  {t.lag1:>+6.2f}  {t.lag1_p:>8.2g}  {t.runs_p:>7.2g}  "
                         f"{'yes' if t.flagged else 'no'}")
    return lines


__all__ = ["status_lines"]
