"""Benchmark: the spread of the main body's inertia and centre of mass from the booms' rows alone, a seeded parts-model
draw (model/parts.py; 4000 sets of booms each, Table 1 assumed). PYTHONPATH=. python benchmarks/parts_spread.py
"""

import math

import numpy as np

from ggfit.model import parts
from ggfit.model.satellite import ASSUMED, BOOM_SIGNS

rng = np.random.default_rng(24)


def spread(angle_deg, length_frac, tilt_deg, tip_frac, n=4000):
    out = []
    nominal = ASSUMED.boom_parts()
    for _ in range(n):
        moved = []
        for boom, signs in zip(ASSUMED.booms, BOOM_SIGNS):
            beta = math.radians(boom.angle_deg) + rng.normal(0, math.radians(angle_deg))
            tilt = rng.normal(0, math.radians(tilt_deg))
            moved.append((parts.boom_axis(beta, tilt, signs), boom.length_m * (1 + rng.normal(0, length_frac)),
                          boom.tip_mass_kg * (1 + rng.normal(0, tip_frac)), boom.line_density_kg_per_m))
        d, com, _ = parts.moved_main_body(ASSUMED.mass_kg, list(ASSUMED.com_offset_m), ASSUMED.sphere_radius_m,
                                          nominal, moved)
        d = np.array(d)
        out.append([d[0, 0], d[1, 1], d[2, 2], -d[0, 1], -d[0, 2], -d[1, 2], *(1000 * np.array(com))])
    sd = np.std(out, axis=0)
    return "  ".join(f"{k} {v:.1f}" for k, v in zip(("I11", "I22", "I33", "I12", "I13", "I23", "c1_mm", "c2_mm",
                                                     "c3_mm"), sd))


for label, args in (("1 deg, 1%, tilt 0.5 deg", (1, 0.01, 0.5, 0)),
                    ("1 deg, 1%, tilt 0.5 deg, tip 2%", (1, 0.01, 0.5, 0.02)),
                    ("1 deg", (1, 0, 0, 0)), ("1%", (0, 0.01, 0, 0)), ("tilt 0.5 deg", (0, 0, 0.5, 0)),
                    ("tip 2%", (0, 0, 0, 0.02)),
                    ("defaults: 1 deg, 0.5 m, tilt 0.5 deg, tip 2%", (1, 0.5 / 30, 0.5, 0.02))):
    print(f"{label:48s} {spread(*args)}")
