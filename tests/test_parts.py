"""The main body as parts (model/parts.py): the booms' rows move the inertia and the centre of mass they imply,
in the fitting model and in perturbed.corrected alike, and alpha's truth is the tilt of the principal axes."""

import dataclasses
import math

import numpy as np
import pytest

from ggfit.model import parts
from ggfit.model.cases import CASES
from ggfit.model.dynamics import build_model, euler_321
from ggfit.model.perturbed import corrected, principal_tilt, row_sigma, true_unknowns
from ggfit.model.satellite import ACTUAL, ASSUMED, BOOM_SIGNS
from ggfit.model.unknowns import BOOMS, CONSIDERED, NAMES, UNKNOWNS

CASE_I = CASES["I"]
STATES = (np.array([0.01, 0.02, -0.03, 1e-5, -1e-3, 2e-5, 0.05, 1e-4]),
          np.array([-0.02, 0.01, 0.04, -2e-5, -1.1e-3, 1e-5, -0.1, -2e-4]),
          np.array([0.0, -0.03, 0.1, 3e-5, -0.9e-3, -1e-5, 0.2, 3e-4]))
P9 = np.r_[0.0, 0.0, 0.0, 0.1, -0.05, 0.02, 1e-6, -2e-6, 3e-6]  # alpha 0: the truth's own frame


def _boom_rows(scale: float, seed: int = 5) -> dict:
    """Every boom length, angle, tilt and tip mass off by up to `scale` of its 1-sigma (seeded)."""
    rng = np.random.default_rng(seed)
    kinds = ("length", "beta", "tilt", "tip_mass")
    return {f"{k}_{b}": float(scale * rng.uniform(-1, 1) * row_sigma(ASSUMED, f"{k}_{b}")) for k in kinds for b in BOOMS}


def test_the_nominal_booms_keep_table_1s_numbers_and_the_hub_takes_the_rest():
    """Whatever the line density, the satellite with its own booms is Table 1's (exactly); the hub's share plus the
    booms' (about the sphere's centre) is Table 1's tensor moved there."""
    for satellite in (ASSUMED, ACTUAL):
        same = corrected(satellite, {})
        assert same.inertia_kg_m2 == pytest.approx(satellite.inertia_kg_m2, rel=0, abs=1e-9)
        assert same.com_offset_m == pytest.approx(satellite.com_offset_m, abs=1e-15)
        assert same.mass_kg == satellite.mass_kg
    light = dataclasses.replace(ASSUMED, booms=tuple(dataclasses.replace(b, line_density_kg_per_m=0.0)
                                                    for b in ASSUMED.booms))
    # the tubes' share of I11: 4 lambda ((r0 + L)^3 - r0^3) / 3 cos^2(beta), beta 26.7 deg, lambda 0.02 kg/m
    r0, length, beta = ASSUMED.sphere_radius_m, 30.0, math.radians(26.7)
    tubes_11 = 4 * 0.02 * ((r0 + length) ** 3 - r0**3) / 3 * math.cos(beta) ** 2
    assert light.hub_inertia_v()[0, 0] - ASSUMED.hub_inertia_v()[0, 0] == pytest.approx(tubes_11, rel=1e-12)


def test_a_longer_boom_moves_the_centre_of_mass_along_it_by_its_first_moment():
    """Boom a 0.5 m longer: the centre of mass moves by (lambda ((r + 0.5)^2 - r^2)/2 + m_t 0.5) u / M', M' = M +
    0.5 lambda, and d's truth follows it (true_unknowns: d = nominal - this centre of mass)."""
    boom, u = ASSUMED.booms[0], ASSUMED.boom_axes_b()[0]
    r = ASSUMED.sphere_radius_m + boom.length_m
    lam, tip = boom.line_density_kg_per_m, boom.tip_mass_kg
    moved = corrected(ASSUMED, {"length_a": 0.5})
    shift = (lam * ((r + 0.5) ** 2 - r**2) / 2 + tip * 0.5) * u / (ASSUMED.mass_kg + 0.5 * lam)
    np.testing.assert_allclose(moved.com_offset_m, shift, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(true_unknowns(moved, ASSUMED)[3:6], -shift, rtol=1e-12, atol=1e-15)
    assert moved.mass_kg == pytest.approx(ASSUMED.mass_kg + 0.5 * lam, rel=1e-15)


def test_the_model_at_considered_values_is_the_model_of_the_corrected_satellite():
    """Every boom row at once (up to 2 sigma) and the other rows at 1 sigma: the model carrying the rows equals the
    nine-unknown model of corrected(satellite, rows) in its state derivative (1e-9 of its size) and in its inertia
    and centre of mass (1e-9 kg m^2, m) at three states; the rows move both (the gravity-gradient torque
    and the solar lever arm follow them). At zero rows the carrying model is the nine-unknown one (1e-12)."""
    values = _boom_rows(2.0) | {NAMES[i]: row_sigma(ASSUMED, NAMES[i]) for i in CONSIDERED
                                 if UNKNOWNS[i].group in ("hub", "products", "inertia", "damper")}
    n_ext = len(UNKNOWNS)
    carrying = build_model(ASSUMED, CASE_I, n_params=n_ext)
    rebuilt = build_model(corrected(ASSUMED, values), CASE_I, n_params=9)
    nominal = build_model(ASSUMED, CASE_I, n_params=9)
    p = np.r_[P9, np.zeros(n_ext - 9)]
    for name, v in values.items():
        p[NAMES.index(name)] = v
    p_zero = np.r_[P9, np.zeros(n_ext - 9)]
    for t, x in zip((100.0, 1234.0, 4000.0), STATES):
        ours, theirs = (np.array(m.f(t, x, q)).ravel() for m, q in ((carrying, p), (rebuilt, P9)))
        base = np.array(nominal.f(t, x, P9)).ravel()
        assert np.max(np.abs(ours - theirs)) <= 1e-9 * np.max(np.abs(base))
        assert np.max(np.abs(np.array(carrying.f(t, x, p_zero)).ravel() - base)) <= 1e-12 * np.max(np.abs(base))
        j_ours, c_ours = (np.array(v) for v in carrying.mass_properties(t, x, p, 1.0))
        j_theirs, c_theirs = (np.array(v) for v in rebuilt.mass_properties(t, x, P9, 1.0))
        j_base, c_base = (np.array(v) for v in nominal.mass_properties(t, x, P9, 1.0))
        np.testing.assert_allclose(j_ours, j_theirs, rtol=0, atol=1e-9)
        np.testing.assert_allclose(c_ours, c_theirs, rtol=0, atol=1e-9)
        assert np.max(np.abs(j_ours - j_base)) > 10.0 and np.max(np.abs(c_ours - c_base)) > 1e-3


def test_true_alpha_is_the_small_rotation_a_product_of_inertia_gives():
    """A satellite whose only change is a small product integral (2 kg m^2): its true alpha is the closed-form
    small rotation of the principal axes, alpha_1 = J23/(I3 - I2), alpha_2 = J13/(I1 - I3), alpha_3 = J12/(I2 - I1)
    (J = -product, I the whole satellite's moments at rest), to 1e-3 of itself (second order in 2/700); and the
    nominal tensor turned by it matches the satellite's off-diagonal elements to 1e-3 kg m^2."""
    moments = np.diag(ASSUMED.total_inertia_v())
    pairs = {"product_23": (0, (1, 2)), "product_13": (1, (0, 2)), "product_12": (2, (0, 1))}
    for name, (axis, (i, j)) in pairs.items():
        tilted = corrected(ASSUMED, {name: 2.0})
        alpha = true_unknowns(tilted, ASSUMED)[0:3]
        want = {0: -2.0 / (moments[2] - moments[1]), 1: -2.0 / (moments[0] - moments[2]),
                2: -2.0 / (moments[1] - moments[0])}[axis]
        assert alpha[axis] == pytest.approx(want, rel=1e-3), name
        assert np.max(np.abs(np.delete(alpha, axis))) < 1e-3 * abs(want), name
        c_bv = np.array(euler_321(alpha))
        turned = c_bv @ ASSUMED.total_inertia_v() @ c_bv.T
        off = ~np.eye(3, dtype=bool)
        assert np.max(np.abs((turned - tilted.total_inertia_v())[off])) < 1e-3, name
    assert np.all(principal_tilt(ASSUMED) == 0.0)


def test_the_booms_rows_spread_the_products_as_their_tolerances_imply():
    """A seeded parts draw (the default tolerances: 1 deg, 0.5 m, 0.5 deg tilt, 2% tip mass; 400 sets of booms;
    parts.moved_main_body, as corrected applies it, without the rigid-body check a nearly planar main body can
    fail): I12 spreads by about 7 kg m^2, I13 by 33, I23 by 13 (the booms alone; the hub's 3 kg m^2 comes on
    top). Bounds: the sampling error of a sd from 400 draws is 3.5%; 15% either way."""
    rng = np.random.default_rng(11)
    nominal = ASSUMED.boom_parts()
    products = []
    for _ in range(400):
        moved = [(parts.boom_axis(math.radians(b.angle_deg + rng.normal(0.0, 1.0)),
                                  math.radians(rng.normal(0.0, 0.5)), signs),
                  b.length_m + rng.normal(0.0, 0.5), b.tip_mass_kg * (1 + rng.normal(0.0, 0.02)),
                  b.line_density_kg_per_m) for b, signs in zip(ASSUMED.booms, BOOM_SIGNS)]
        d, _, _ = parts.moved_main_body(ASSUMED.mass_kg, [0.0, 0.0, 0.0], ASSUMED.sphere_radius_m, nominal, moved)
        products.append([-d[0][1], -d[0][2], -d[1][2]])
    np.testing.assert_allclose(np.std(products, axis=0), [6.9, 32.5, 13.4], rtol=0.15)


# `ggfit fit --case I --json F` on main before the parts (7b9f924): the fit's parameters and noise stderr.
MAIN_CASE_I = {"parameters": {"alpha_deg": [-0.11132692605776971, -0.08770152188631795, -0.422190253390177],
                              "d_m": [1.048800752441871, -0.0811431771057845, 0.5801213779036657],
                              "m_Wbm": [-1.3340938050083214e-06, 6.79308689485764e-07, -2.5932154378064325e-06]},
               "stderr": {"alpha_deg": [0.051567948343600845, 0.06353376399807609, 0.03846063784474952],
                          "d_m": [3.494242507789667, 0.054359211952549086, 0.893943134249591],
                          "m_Wbm": [1.866080755121047e-07, 2.806959391703963e-08, 5.019541384694815e-07]}}


def test_the_papers_case_i_fit_is_unchanged_by_the_parts(tmp_path):
    """The fit holds the considered rows at zero, where the parts give Table 1's numbers: the same estimate and
    noise stderr as before them, to 1e-9 relative (only the consider analysis sees the parts)."""
    import json

    from ggfit import cli

    out = tmp_path / "fit.json"
    assert cli.main(["fit", "--case", "I", "--no-consider", "--json", str(out)]) == 0
    fit = json.loads(out.read_text())
    for block, keys in MAIN_CASE_I.items():
        for key, want in keys.items():
            np.testing.assert_allclose(fit[block][key], want, rtol=1e-9, atol=0, err_msg=f"{block} {key}")


def test_the_truths_sensitivity_to_the_rows_is_the_principal_tilts_and_the_centre_of_mass():
    """truth_sensitivity: d alpha_2 / d product_13 = -1/(I1 - I3) (the closed form above, per kg m^2) and
    d d / d length_a = -(lambda r + m_t) u / M (the centre of mass moves out along boom a), to 1e-6."""
    from ggfit.model.perturbed import truth_sensitivity

    t = truth_sensitivity(ASSUMED, ["product_13", "length_a"], ASSUMED)
    moments = np.diag(ASSUMED.total_inertia_v())
    assert t[1, 0] == pytest.approx(-1.0 / (moments[0] - moments[2]), rel=1e-6)
    boom = ASSUMED.booms[0]
    r = ASSUMED.sphere_radius_m + boom.length_m
    want = -(boom.line_density_kg_per_m * r + boom.tip_mass_kg) * ASSUMED.boom_axes_b()[0] / ASSUMED.mass_kg
    np.testing.assert_allclose(t[3:6, 1], want, rtol=1e-6, atol=1e-12)
