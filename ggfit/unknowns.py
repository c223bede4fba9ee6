"""The nine unknowns of TN D-5592, the optional tenth, and the eight initial states: names, units and scales.

The nine (alpha, d, m; indices 0-8) are the paper's list and every default. The tenth, theta_ds
(index 9, rad, shown in deg), is the damper spring bias; the paper adds it to the list when the
damper angle is measured. Constants named without ALL_ keep their nine entries (so nine-vectors
still combine with them); the ALL_ ones have ten and are indexed by unknown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .dynamics import ALL_UNKNOWN_NAMES, N_UNKNOWNS, STATE_NAMES, THETA_DS
from .errors import GGFitError

GROUPS = {"alpha": (0, 1, 2), "d": (3, 4, 5), "m": (6, 7, 8)}
PAPER_SIX = ("alpha", "m")
# The paper's increments ("the expected deviation") and ggfit's nominal scales: 0.06 deg, 0.1 m, 1e-6 Wb m.
UNKNOWN_SCALES = np.array([1e-3] * 3 + [0.1] * 3 + [1e-6] * 3)
THETA_DS_SCALE = math.radians(0.1)  # rad; Table 1's 0.5 deg bias is five of these
ALL_UNKNOWN_SCALES = np.r_[UNKNOWN_SCALES, THETA_DS_SCALE]
STATE_SCALES = np.array([1e-2, 1e-2, 1e-2, 1e-5, 1e-5, 1e-5, 1e-2, 1e-5])  # rad, rad/s
DISPLAY_FACTOR = np.array([math.degrees(1.0)] * 3 + [1.0] * 6)  # to deg, m, Wb m
DISPLAY_UNIT = ("deg",) * 3 + ("m",) * 3 + ("Wb m",) * 3
ALL_DISPLAY_FACTOR = np.r_[DISPLAY_FACTOR, math.degrees(1.0)]  # theta_ds in deg
ALL_DISPLAY_UNIT = (*DISPLAY_UNIT, "deg")


def parse_unknowns(text: str) -> tuple[int, ...]:
    """'alpha,d,m' or 'alpha_1,m' or 'alpha,d,m,theta_ds' etc. -> sorted indices (theta_ds is 9)."""
    chosen: set[int] = set()
    for item in (s.strip() for s in text.split(",")):
        if item in GROUPS:
            chosen.update(GROUPS[item])
        elif item in ALL_UNKNOWN_NAMES:
            chosen.add(ALL_UNKNOWN_NAMES.index(item))
        else:
            raise GGFitError(f"unknown unknown {item!r}: use alpha, d, m or one of {', '.join(ALL_UNKNOWN_NAMES)}")
    if not chosen:
        raise GGFitError("no unknowns chosen")
    return tuple(sorted(chosen))


@dataclass(frozen=True)
class Prior:
    """A Gaussian prior on some unknowns, in SI (rad, m, Wb m)."""

    index: tuple = ()
    mean: tuple = ()
    sigma: tuple = ()

    def __post_init__(self):
        for i, s in zip(self.index, self.sigma):
            if not (math.isfinite(s) and s > 0.0):
                raise GGFitError(f"prior on {ALL_UNKNOWN_NAMES[i]}: standard deviation must be positive, got {s}")


def parse_prior(text: str) -> Prior:
    """'alpha_1=0:0.1,m_3=0:2e-6' with alpha in deg, d in m, m in Wb m (theta_ds in deg) -> Prior in SI."""
    index, mean, sigma = [], [], []
    for item in filter(None, (s.strip() for s in text.split(","))):
        name, eq, rest = item.partition("=")
        mu, colon, sd = rest.partition(":")
        if not eq or not colon or name.strip() not in ALL_UNKNOWN_NAMES:
            raise GGFitError(f"prior {item!r}: expected NAME=MEAN:SIGMA with NAME one of {', '.join(ALL_UNKNOWN_NAMES)}")
        i = ALL_UNKNOWN_NAMES.index(name.strip())
        try:
            mu_v, sd_v = float(mu), float(sd)
        except ValueError:
            raise GGFitError(f"prior {item!r}: MEAN and SIGMA must be numbers ({ALL_DISPLAY_UNIT[i]})") from None
        if not (math.isfinite(sd_v) and sd_v > 0.0):
            raise GGFitError(f"prior on {name.strip()}: variance must be positive, got sigma {sd}")
        index.append(i)
        mean.append(mu_v / ALL_DISPLAY_FACTOR[i])
        sigma.append(sd_v / ALL_DISPLAY_FACTOR[i])
    return Prior(tuple(index), tuple(mean), tuple(sigma))


def names(selection) -> list[str]:
    return [ALL_UNKNOWN_NAMES[i] for i in selection]


def needs_damper_bias(selection) -> bool:
    """True when theta_ds is among the chosen unknowns (the model must then carry it)."""
    return THETA_DS in tuple(selection)


__all__ = [
    "ALL_DISPLAY_FACTOR", "ALL_DISPLAY_UNIT", "ALL_UNKNOWN_NAMES", "ALL_UNKNOWN_SCALES", "GROUPS", "N_UNKNOWNS", "STATE_NAMES", "STATE_SCALES",
    "THETA_DS", "THETA_DS_SCALE", "UNKNOWN_SCALES", "Prior", "needs_damper_bias", "parse_prior", "parse_unknowns",
]
