"""The few distribution functions the fit's tests need, without scipy: the chi-square tail and quantile
(the regularized incomplete gamma function by its series and continued fraction, Numerical Recipes 6.2)
and the standard normal tail.
"""

from __future__ import annotations

import math

_EPS = 1e-14
_MAX_TERMS = 1000


def _lower_series(a: float, x: float) -> float:
    """P(a, x) by its series (converges fast for x < a + 1)."""
    term = total = 1.0 / a
    ap = a
    for _ in range(_MAX_TERMS):
        ap += 1.0
        term *= x / ap
        total += term
        if abs(term) < abs(total) * _EPS:
            break
    return total * math.exp(-x + a * math.log(x) - math.lgamma(a))


def _upper_fraction(a: float, x: float) -> float:
    """Q(a, x) by its continued fraction (modified Lentz; for x >= a + 1)."""
    tiny = 1e-300
    b = x + 1.0 - a
    c = 1.0 / tiny
    d = 1.0 / b
    h = d
    for i in range(1, _MAX_TERMS):
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = tiny if abs(d) < tiny else d
        c = b + an / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < _EPS:
            break
    return math.exp(-x + a * math.log(x) - math.lgamma(a)) * h


def chi2_sf(x: float, dof: float) -> float:
    """P(chi-square with dof degrees of freedom > x)."""
    if x <= 0.0:
        return 1.0
    a, half = 0.5 * dof, 0.5 * x
    if half < a + 1.0:
        return max(0.0, 1.0 - _lower_series(a, half))
    return _upper_fraction(a, half)


def chi2_quantile(p: float, dof: float) -> float:
    """x with P(chi-square_dof <= x) = p (bisection on chi2_sf, to 1e-10 relative)."""
    lo, hi = 0.0, max(1.0, dof)
    while chi2_sf(hi, dof) > 1.0 - p:
        hi *= 2.0
    while hi - lo > 1e-10 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if chi2_sf(mid, dof) > 1.0 - p else (lo, mid)
    return 0.5 * (lo + hi)


def normal_sf(z: float) -> float:
    """P(N(0, 1) > z)."""
    return 0.5 * math.erfc(z / math.sqrt(2.0))


__all__ = ["chi2_quantile", "chi2_sf", "normal_sf"]
