"""The nine unknowns of TN D-5592 and the eight initial states: names, units and scales."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .dynamics import N_UNKNOWNS, STATE_NAMES, UNKNOWN_NAMES
from .errors import GGFitError

GROUPS = {"alpha": (0, 1, 2), "d": (3, 4, 5), "m": (6, 7, 8)}
PAPER_SIX = ("alpha", "m")
# The paper's increments ("the expected deviation") and ggfit's nominal scales: 0.06 deg, 0.1 m, 1e-6 Wb m.
UNKNOWN_SCALES = np.array([1e-3] * 3 + [0.1] * 3 + [1e-6] * 3)
STATE_SCALES = np.array([1e-2, 1e-2, 1e-2, 1e-5, 1e-5, 1e-5, 1e-2, 1e-5])  # rad, rad/s
DISPLAY_FACTOR = np.array([math.degrees(1.0)] * 3 + [1.0] * 6)  # to deg, m, Wb m
DISPLAY_UNIT = ("deg",) * 3 + ("m",) * 3 + ("Wb m",) * 3


def parse_unknowns(text: str) -> tuple[int, ...]:
    """'alpha,d,m' or 'alpha_1,m' etc. -> sorted indices into the nine unknowns."""
    chosen: set[int] = set()
    for item in (s.strip() for s in text.split(",")):
        if item in GROUPS:
            chosen.update(GROUPS[item])
        elif item in UNKNOWN_NAMES:
            chosen.add(UNKNOWN_NAMES.index(item))
        else:
            raise GGFitError(f"unknown unknown {item!r}: use alpha, d, m or one of {', '.join(UNKNOWN_NAMES)}")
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
                raise GGFitError(f"prior on {UNKNOWN_NAMES[i]}: standard deviation must be positive, got {s}")


def parse_prior(text: str) -> Prior:
    """'alpha_1=0:0.1,m_3=0:2e-6' with alpha in deg, d in m, m in Wb m -> Prior in SI."""
    index, mean, sigma = [], [], []
    for item in filter(None, (s.strip() for s in text.split(","))):
        name, eq, rest = item.partition("=")
        mu, colon, sd = rest.partition(":")
        if not eq or not colon or name.strip() not in UNKNOWN_NAMES:
            raise GGFitError(f"prior {item!r}: expected NAME=MEAN:SIGMA with NAME one of {', '.join(UNKNOWN_NAMES)}")
        i = UNKNOWN_NAMES.index(name.strip())
        try:
            mu_v, sd_v = float(mu), float(sd)
        except ValueError:
            raise GGFitError(f"prior {item!r}: MEAN and SIGMA must be numbers ({DISPLAY_UNIT[i]})") from None
        if not (math.isfinite(sd_v) and sd_v > 0.0):
            raise GGFitError(f"prior on {name.strip()}: variance must be positive, got sigma {sd}")
        index.append(i)
        mean.append(mu_v / DISPLAY_FACTOR[i])
        sigma.append(sd_v / DISPLAY_FACTOR[i])
    return Prior(tuple(index), tuple(mean), tuple(sigma))


def names(selection) -> list[str]:
    return [UNKNOWN_NAMES[i] for i in selection]


__all__ = ["GROUPS", "N_UNKNOWNS", "STATE_NAMES", "STATE_SCALES", "UNKNOWN_SCALES", "Prior", "parse_prior", "parse_unknowns"]
