"""The table of unknowns (TN D-5592, "Unknowns"): one row per unknown, read by every layer.

The paper's nine (alpha, d, m) are every default; a row with `optional` set is carried only by a
model built for it (the damper spring bias theta_ds, the moment corrections dI11, dI33, the consider
rows). Adding an unknown is one row here plus its physics in `dynamics.build_model`. The eight
initial states (x0 of the free initial state) have their own names and scales.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ggfit.support.errors import GGFitError

DEG = math.degrees(1.0)  # display factor rad -> deg
BOOMS = ("a", "b", "c", "d")  # the main booms in Table 1's order (satellite.BOOM_SIGNS)


@dataclass(frozen=True)
class Unknown:
    """One unknown: SI in `params`, shown as value * factor in `unit`, written under `json_key`."""

    name: str
    index: int  # position in params
    group: str  # what --unknowns names together (alpha, d, m, theta_ds)
    scale: float  # nominal scale, SI: the paper's "expected deviation", the fit's scaling and difference step
    unit: str
    factor: float  # display value = SI value * factor
    json_key: str
    optional: bool = False  # carried only by a model built with it (dynamics.build_model)
    weak_sd: float = math.inf  # Cramer-Rao sd above which the geometry is weak for this unknown, SI
    plausible: float = math.inf  # largest |value| the satellite could have, SI


# Weak (a Cramer-Rao sd above it; the sun sensors reach alpha_3 2.0 deg, d_1 4.6 m, m_3 0.66e-6 Wb m on cases
# I-IV): alpha 3 deg (yaw known to a few degrees), d 5 m (twice the plausible offset), m 3e-6 Wb m (Table 1's
# actual |m| 2.7e-6). Plausible: alpha 10 deg (an assembly error seen on the ground), d 2 m (five radii of the
# main body), m 1e-4 Wb m (80 A m^2).
_ALPHA = {"weak_sd": math.radians(3.0), "plausible": math.radians(10.0)}
_D = {"weak_sd": 5.0, "plausible": 2.0}
_M = {"weak_sd": 3e-6, "plausible": 1e-4}
UNKNOWNS = (
    *(Unknown(f"alpha_{k}", k - 1, "alpha", 1e-3, "deg", DEG, "alpha_deg", **_ALPHA) for k in (1, 2, 3)),  # 0.06 deg
    *(Unknown(f"d_{k}", k + 2, "d", 0.1, "m", 1.0, "d_m", **_D) for k in (1, 2, 3)),
    *(Unknown(f"m_{k}", k + 5, "m", 1e-6, "Wb m", 1.0, "m_Wbm", **_M) for k in (1, 2, 3)),
    # Table 1's 0.5 deg spring bias is five nominal scales
    Unknown("theta_ds", 9, "theta_ds", math.radians(0.1), "deg", DEG, "damper_bias_deg", optional=True),
    # Corrections to the assumed main-body moments in v, dI22 = dI11 + dI33 (a planar boom set): the paper's
    # caveat that alpha "does not allow for changes in the magnitude of the principal moments".
    Unknown("dI11", 10, "inertia", 10.0, "kg m^2", 1.0, "inertia_kg_m2", optional=True),
    Unknown("dI33", 11, "inertia", 10.0, "kg m^2", 1.0, "inertia_kg_m2", optional=True),
    # What the paper holds fixed, as corrections to the satellite's values with a 1-sigma each in its
    # [tolerances] (satellite.Tolerances): zero for the consider covariance, fitted if chosen by --unknowns.
    Unknown("dI22_hub", 12, "hub", 1.0, "kg m^2", 1.0, "hub_inertia_kg_m2", optional=True),  # I22 alone: non-planar
    *(Unknown(f"product_{k}", 12 + j, "products", 1.0, "kg m^2", 1.0, "products_kg_m2", optional=True)
      for j, k in enumerate(("12", "13", "23"), start=1)),
    *(Unknown(f"length_{b}", 15 + j, "lengths", 0.1, "m", 1.0, "boom_lengths_m", optional=True)
      for j, b in enumerate(BOOMS, start=1)),
    *(Unknown(f"beta_{b}", 19 + j, "angles", math.radians(0.1), "deg", DEG, "boom_angles_deg", optional=True)
      for j, b in enumerate(BOOMS, start=1)),
    *(Unknown(f"reflectivity_{b}", 23 + j, "reflectivities", 0.01, "1", 1.0, "reflectivities", optional=True)
      for j, b in enumerate(BOOMS, start=1)),
    *(Unknown(f"bending_{b}", 27 + j, "bending", 10.0, "m", 1.0, "bending_radii_m", optional=True)
      for j, b in enumerate(BOOMS, start=1)),
    Unknown("damper_inertia", 32, "damper", 1.0, "kg m^2", 1.0, "damper_inertia_kg_m2", optional=True),
    Unknown("damper_spring", 33, "damper", 5e-5, "N m/rad", 1.0, "damper_spring_n_m_per_rad", optional=True),
    Unknown("damper_damping", 34, "damper", 0.01, "N m s/rad", 1.0, "damper_damping_n_m_s_per_rad", optional=True),
    # the booms' tip masses and out-of-plane tilts (toward +b2): they move inertia and centre of mass (parts.py)
    *(Unknown(f"tip_mass_{b}", 34 + j, "tip_masses", 0.01, "kg", 1.0, "tip_masses_kg", optional=True)
      for j, b in enumerate(BOOMS, start=1)),
    *(Unknown(f"tilt_{b}", 38 + j, "tilts", math.radians(0.1), "deg", DEG, "boom_tilts_deg", optional=True)
      for j, b in enumerate(BOOMS, start=1)),
)
assert all(u.index == k for k, u in enumerate(UNKNOWNS)), "rows must be in index order"

NAMES = tuple(u.name for u in UNKNOWNS)
SCALES = np.array([u.scale for u in UNKNOWNS])
FACTORS = np.array([u.factor for u in UNKNOWNS])
UNITS = tuple(u.unit for u in UNKNOWNS)
GROUPS = {g: tuple(u.index for u in UNKNOWNS if u.group == g) for g in dict.fromkeys(u.group for u in UNKNOWNS)}
N_PAPER = sum(not u.optional for u in UNKNOWNS)  # the paper's nine, the default everywhere
PAPER = tuple(range(N_PAPER))
PAPER_NAMES = NAMES[:N_PAPER]
PAPER_SCALES = SCALES[:N_PAPER]
PAPER_FACTORS = FACTORS[:N_PAPER]
PAPER_UNITS = UNITS[:N_PAPER]
PAPER_GROUPS = {g: idx for g, idx in GROUPS.items() if max(idx) < N_PAPER}
THETA_DS = NAMES.index("theta_ds")
CONSIDERED = tuple(i for i, u in enumerate(UNKNOWNS) if u.group not in ("alpha", "d", "m"))  # consider.py

STATE_NAMES = ("roll", "pitch", "yaw", "rate_1", "rate_2", "rate_3", "damper", "damper_rate")
STATE_SCALES = np.array([1e-2, 1e-2, 1e-2, 1e-5, 1e-5, 1e-5, 1e-2, 1e-5])  # rad, rad/s


def carried(selection) -> int:
    """Length of params of a model that can take the chosen unknowns (the nine at least)."""
    return max(N_PAPER, max(selection, default=-1) + 1)


def names(selection) -> list[str]:
    return [NAMES[i] for i in selection]


def parse_unknowns(text: str) -> tuple[int, ...]:
    """'alpha,d,m' or 'alpha_1,m' or 'alpha,d,m,theta_ds' etc. -> sorted indices."""
    chosen: set[int] = set()
    for item in (s.strip() for s in text.split(",")):
        if item in GROUPS:
            chosen.update(GROUPS[item])
        elif item in NAMES:
            chosen.add(NAMES.index(item))
        else:
            raise GGFitError(f"unknown unknown {item!r}: use {', '.join(GROUPS)} or one of {', '.join(NAMES)}")
    if not chosen:
        raise GGFitError("no unknowns chosen")
    return tuple(sorted(chosen))


def to_json(values, length: int) -> dict:
    """{json_key: [display values]} of the first `length` unknowns; None where not finite."""
    out: dict = {}
    for u in UNKNOWNS[:length]:
        v = float(values[u.index])
        out.setdefault(u.json_key, []).append(v * u.factor if math.isfinite(v) else None)
    return out


def _shown_key(key, limit: int = 40) -> str:
    """A key as a message shows it: repr (a newline stays on the line), cut to about limit characters."""
    text = repr(key)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _expected_keys() -> str:
    return ", ".join(dict.fromkeys(u.json_key for u in UNKNOWNS))


def from_json(block: dict) -> np.ndarray:
    """SI values (NaN for None) from a `to_json` block: the table's first keys, each list full but the last."""
    if not isinstance(block, dict):
        raise GGFitError(f"expected an object with the keys {_expected_keys()}, got {type(block).__name__}")
    block = _legacy_hub(block)
    keys = list(dict.fromkeys(u.json_key for u in UNKNOWNS))
    if set(block) != set(keys[: len(block)]) or len(block) < 3:
        raise GGFitError(
            f"expected the keys {_expected_keys()} in order, got "
            f"{', '.join(_shown_key(k) for k in list(block)[:20])}{' ...' if len(block) > 20 else ''}"
        )
    values: list[float] = []
    for n, key in enumerate(keys[: len(block)]):
        rows = [u for u in UNKNOWNS if u.json_key == key]
        shown = block[key]
        last = n == len(block) - 1
        if not isinstance(shown, list) or not (0 < len(shown) <= len(rows) if last else len(shown) == len(rows)):
            raise GGFitError(f"{key}: expected a list of {len(rows)} numbers ({', '.join(u.name for u in rows)})"
                             + (" or fewer" if last and len(rows) > 1 else ""))
        for u, v in zip(rows, shown):
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise GGFitError(f"{key}: {u.name} must be a number or null, got {_shown_key(v)}")
            values.append(math.nan if v is None else float(v) / u.factor)
    if len(values) < N_PAPER:
        raise GGFitError(f"expected at least the {N_PAPER} unknowns {', '.join(PAPER_NAMES)}, got {len(values)}")
    return np.array(values)


def _legacy_hub(block: dict) -> dict:
    """A block written when dI22_hub shared inertia_kg_m2 (dI11, dI33, dI22_hub in one list) in today's keys."""
    inertia = block.get("inertia_kg_m2")
    if not (isinstance(inertia, list) and len(inertia) == 3 and "hub_inertia_kg_m2" not in block):
        return block
    out: dict = {}
    for key, value in block.items():
        out[key] = value[:2] if key == "inertia_kg_m2" else value
        if key == "inertia_kg_m2":
            out["hub_inertia_kg_m2"] = value[2:]
    return out


def parse_guess(text: str, length: int) -> np.ndarray:
    """'alpha_3=-5,m_3=-3e-5' in display units (alpha deg, d m, m Wb m), or a fit JSON file's
    `parameters` -> SI guess of `length` unknowns, zero where not given."""
    guess = np.zeros(length)
    if text.strip().lower().endswith(".json"):
        import json
        from pathlib import Path

        try:
            fitted = from_json(json.loads(Path(text.strip()).read_text())["parameters"])
        except (OSError, ValueError, KeyError, TypeError, GGFitError) as exc:
            raise GGFitError(f"--guess {text}: not a readable fit JSON with 'parameters' ({exc})") from None
        n = min(length, len(fitted))
        guess[:n] = np.nan_to_num(fitted[:n])
        return guess
    for item in filter(None, (s.strip() for s in text.split(","))):
        name, eq, value = item.partition("=")
        if not eq or name.strip() not in NAMES[:length]:
            raise GGFitError(f"guess {item!r}: expected NAME=VALUE with NAME one of {', '.join(NAMES[:length])}")
        u = UNKNOWNS[NAMES.index(name.strip())]
        try:
            shown = float(value)
        except ValueError:
            raise GGFitError(f"guess {item!r}: VALUE must be a number ({u.unit})") from None
        if not math.isfinite(shown):
            raise GGFitError(f"guess {item!r}: VALUE must be finite")
        guess[u.index] = shown / u.factor
    return guess


@dataclass(frozen=True)
class Prior:
    """A Gaussian prior on some unknowns, in SI."""

    index: tuple = ()
    mean: tuple = ()
    sigma: tuple = ()

    def __post_init__(self):
        for i, s in zip(self.index, self.sigma):
            if not (math.isfinite(s) and s > 0.0):
                raise GGFitError(f"prior on {NAMES[i]}: standard deviation must be positive, got {s}")


def parse_prior(text: str) -> Prior:
    """'alpha_1=0:0.1,m_3=0:2e-6' in display units (alpha deg, d m, m Wb m, theta_ds deg) -> Prior in SI."""
    index, mean, sigma = [], [], []
    for item in filter(None, (s.strip() for s in text.split(","))):
        name, eq, rest = item.partition("=")
        mu, colon, sd = rest.partition(":")
        if not eq or not colon or name.strip() not in NAMES:
            raise GGFitError(f"prior {item!r}: expected NAME=MEAN:SIGMA with NAME one of {', '.join(NAMES)}")
        u = UNKNOWNS[NAMES.index(name.strip())]
        try:
            mu_v, sd_v = float(mu), float(sd)
        except ValueError:
            raise GGFitError(f"prior {item!r}: MEAN and SIGMA must be numbers ({u.unit})") from None
        if not math.isfinite(mu_v):
            raise GGFitError(f"--prior {u.name}: MEAN must be a finite number ({u.unit}), got {mu.strip()!r}")
        if not (math.isfinite(sd_v) and sd_v > 0.0):
            raise GGFitError(
                f"--prior {u.name}: variance must be positive and finite, got SIGMA {sd.strip()!r} ({u.unit})")
        index.append(u.index)
        mean.append(mu_v / u.factor)
        sigma.append(sd_v / u.factor)
    return Prior(tuple(index), tuple(mean), tuple(sigma))


__all__ = ["BOOMS", "CONSIDERED", "FACTORS", "GROUPS", "NAMES", "N_PAPER", "PAPER", "PAPER_FACTORS", "PAPER_GROUPS",
           "PAPER_NAMES", "PAPER_SCALES", "PAPER_UNITS", "SCALES", "STATE_NAMES", "STATE_SCALES", "THETA_DS", "UNITS",
           "UNKNOWNS", "Prior", "Unknown", "carried", "from_json", "names", "parse_guess", "parse_prior",
           "parse_unknowns", "to_json"]
