"""Does the noise explain the residuals? Tests per record, instrument and head of the kept normalized residuals.

Size: the upper tail probability of their chi-square, the head's share of the fitted unknowns taken from its
degrees of freedom. Whiteness in time (a model error is smooth in time): the lag-1 autocorrelation of each
angle's residuals (r_1 sqrt(n) standard normal under white noise; the angles' z summed over sqrt of their
number) and the Wald-Wolfowitz runs test of their signs. A head is flagged when a test's one-sided probability
falls below FLAG_P.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ggfit.support.stats import chi2_sf, normal_sf

FLAG_P = 1e-3  # per test and head: about one false flag in 500 heads of white noise with two tests each
MIN_READINGS = 10  # fewer kept readings on a head: no test


@dataclass(frozen=True)
class HeadTest:
    """The tests of one record's instrument head."""

    record: int
    instrument: str
    head: int
    count: int
    reduced_chi2: float
    chi2_p: float  # P(chi-square > observed)
    lag1: float  # mean lag-1 autocorrelation of the angles' residuals in time
    lag1_p: float  # P(z > observed) of the combined lag-1 z
    runs_p: float  # P(as few runs of signs or fewer) under white noise, normal approximation

    @property
    def flagged(self) -> list[str]:
        """What the noise does not explain, in words (empty when nothing)."""
        out = []
        if self.chi2_p < FLAG_P:
            out.append(f"reduced chi-square {self.reduced_chi2:.3g} (p = {self.chi2_p:.2g})")
        if self.lag1_p < FLAG_P:
            out.append(f"lag-1 autocorrelation {self.lag1:+.2f} (p = {self.lag1_p:.2g})")
        if self.runs_p < FLAG_P:
            out.append(f"too few sign runs (p = {self.runs_p:.2g})")
        return out

    def to_json(self) -> dict:
        return {**asdict(self), "flagged": self.flagged}


def _lag1(x: np.ndarray) -> float:
    x = x - np.mean(x)
    denominator = float(x @ x)
    return float(x[1:] @ x[:-1]) / denominator if denominator > 0 else 0.0


def _runs_z(x: np.ndarray) -> tuple[float, float]:
    """(observed runs minus expected, its sd) of the signs of x (Wald-Wolfowitz)."""
    signs = x > 0
    n1, n2 = int(np.sum(signs)), int(np.sum(~signs))
    n = n1 + n2
    if n1 == 0 or n2 == 0:
        return 0.0, 0.0
    runs = 1 + int(np.sum(signs[1:] != signs[:-1]))
    mean = 1.0 + 2.0 * n1 * n2 / n
    var = 2.0 * n1 * n2 * (2.0 * n1 * n2 - n) / (n**2 * (n - 1))
    return runs - mean, var


def head_tests(tables, n_fitted: int) -> list[HeadTest]:
    """The tests per record, instrument and head of the residual tables (editing.py's), n_fitted: the number of
    fitted quantities (z), shared among the heads by their counts."""
    tables = list(tables)
    total = sum(int(np.sum(~t.edited)) for t in tables)
    out = []
    for k, table in enumerate(tables, start=1):
        for name, head in dict.fromkeys(zip(table.instrument.tolist(), table.head.tolist())):
            rows = (table.instrument == name) & (table.head == head) & ~table.edited
            n = int(np.sum(rows))
            if n < MIN_READINGS:
                continue
            r = table.normalized[rows]
            dof = max(n - n_fitted * n / max(total, 1), 1.0)
            chi2 = float(r @ r)
            lag_z, lags, deviation, variance = 0.0, [], 0.0, 0.0
            components = sorted(set(table.component[rows].tolist()))
            for c in components:
                sel = rows & (table.component == c)
                order = np.argsort(table.time_s[sel], kind="stable")
                x = table.normalized[sel][order]
                if len(x) < 3:
                    continue
                lags.append(_lag1(x))
                lag_z += lags[-1] * math.sqrt(len(x))
                d, v = _runs_z(x)
                deviation, variance = deviation + d, variance + v
            lag_z /= math.sqrt(max(len(lags), 1))
            runs_p = 1.0 - normal_sf(deviation / math.sqrt(variance)) if variance > 0 else 1.0
            out.append(HeadTest(k, str(name), int(head), n, chi2 / dof, chi2_sf(chi2, dof),
                                float(np.mean(lags)) if lags else 0.0, normal_sf(lag_z), runs_p))
    return out


__all__ = ["FLAG_P", "HeadTest", "head_tests"]
