"""The main body as parts: a hub and four booms, and how they share Table 1's numbers.

Each main boom is a thin uniform tube of line density lambda (kg/m) from its root on the sphere
(radius r0) out to length L, with its tip mass m_t at r0 + L, along the unit axis

    u = (s1 sin(beta) cos(tau), sin(tau), s3 cos(beta) cos(tau))      (in b; s1, s3: satellite.BOOM_SIGNS)

beta its angle from the vertical b3 (Table 1), tau a small out-of-plane tilt toward +b2 (0 in Table 1:
the booms lie in the b1-b3 plane). About the sphere's centre the boom has mass lambda L + m_t, first
moment q u and inertia k (1 - u u') with

    q = lambda (r^2 - r0^2) / 2 + m_t r,   k = lambda (r^3 - r0^3) / 3 + m_t r^2,   r = r0 + L.

Table 1's inertia is the whole main body's about its centre of mass c (booms included, damper rod
excluded); the hub's share is what remains after the nominal booms: J_hub = J + M S(c) - sum J_boom
about the sphere's centre, S(c) = |c|^2 1 - c c'. Booms at other values then give the main body

    J' = J + sum (J_boom' - J_boom) + M S(c) - M' S(c'),   c' = (M c + sum (q' u' - q u)) / M',   M' = M + sum dm

so the nominal booms reproduce Table 1's numbers exactly whatever lambda is. The formulas take floats
or CasADi symbols alike (dynamics.build_model carries them symbolically, perturbed.corrected numerically).
"""

from __future__ import annotations

import casadi as ca


def boom_axis(beta, tilt, signs) -> list:
    """[u1, u2, u3]: the unit axis of a boom at angle beta from b3 and out-of-plane tilt (rad), in b."""
    s1, s3 = signs
    return [s1 * ca.sin(beta) * ca.cos(tilt), ca.sin(tilt), s3 * ca.cos(beta) * ca.cos(tilt)]


def boom_moments(root_m, length, tip_kg, density_kg_per_m) -> tuple:
    """(mass, q, k) of one boom about the sphere's centre: first moment q u, inertia k (1 - u u')."""
    r = root_m + length
    mass = density_kg_per_m * length + tip_kg
    q = density_kg_per_m * (r**2 - root_m**2) / 2.0 + tip_kg * r
    k = density_kg_per_m * (r**3 - root_m**3) / 3.0 + tip_kg * r**2
    return mass, q, k


def _offset_tensor(c) -> list:
    """S(c) = |c|^2 1 - c c' (the parallel-axis tensor per unit mass), as nested lists."""
    cc = c[0] ** 2 + c[1] ** 2 + c[2] ** 2
    return [[(cc if i == j else 0.0) - c[i] * c[j] for j in range(3)] for i in range(3)]


def booms_about_centre(root_m, booms) -> tuple:
    """(mass, first moment [3], inertia [[3x3]]) of booms about the sphere's centre; booms are
    (axis [3], length, tip mass, line density) each."""
    mass, first, inertia = 0.0, [0.0, 0.0, 0.0], [[0.0] * 3 for _ in range(3)]
    for axis, length, tip, density in booms:
        m, q, k = boom_moments(root_m, length, tip, density)
        mass = mass + m
        first = [first[i] + q * axis[i] for i in range(3)]
        inertia = [[inertia[i][j] + k * ((1.0 if i == j else 0.0) - axis[i] * axis[j]) for j in range(3)]
                   for i in range(3)]
    return mass, first, inertia


def moved_main_body(mass_kg, com_m, root_m, nominal, moved) -> tuple:
    """(dJ [[3x3]], centre of mass [3], mass) of the main body when its booms `nominal` take the values
    `moved` (each a booms_about_centre list): dJ is the change of the main body's inertia about its own
    centre of mass (module docstring); the centre of mass is from the sphere's centre, like com_m."""
    m0, q0, j0 = booms_about_centre(root_m, nominal)
    m1, q1, j1 = booms_about_centre(root_m, moved)
    mass = mass_kg + (m1 - m0)
    com = [(mass_kg * com_m[i] + q1[i] - q0[i]) / mass for i in range(3)]
    s0, s1 = _offset_tensor(com_m), _offset_tensor(com)
    d_inertia = [[j1[i][j] - j0[i][j] + mass_kg * s0[i][j] - mass * s1[i][j] for j in range(3)] for i in range(3)]
    return d_inertia, com, mass


__all__ = ["boom_axis", "boom_moments", "booms_about_centre", "moved_main_body"]
