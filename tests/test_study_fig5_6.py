"""The figures 5 and 6 study at its reduced size (40 observations, case I, sun sensors, nine unknowns).

The study is computed once for the module; each test checks one claim of the paper or one property
of the construction (the linear curve is first order in the step, the IPOPT iterates start at p = 0).
"""

from __future__ import annotations

import numpy as np
import pytest

from ggfit.model.satellite import ACTUAL
from ggfit.studies import load_study
from ggfit.studies._common import REDUCED_COUNT

LAST_SHOWN_STDERR = load_study('fig5_6_iterations').LAST_SHOWN_STDERR
NAME = load_study('fig5_6_iterations').NAME
integrated = load_study('fig5_6_iterations').integrated
iterations_study = load_study('fig5_6_iterations').iterations_study
linear_prediction = load_study('fig5_6_iterations').linear_prediction
render = load_study('fig5_6_iterations').render

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study():
    return iterations_study(REDUCED_COUNT)


def test_second_estimate_removes_the_nonlinearity(study):
    # Paper, fig. 5: nonlinearity evident in the first estimate, eliminated by the second. The first
    # linear prediction misses the integrated motion by more than 0.15 deg (0.22 deg measured); the
    # second by less than a fifth of that and below 0.05 deg (0.030 deg measured), a small part of the
    # 0.1 deg accuracy. The bounds were 0.3 deg and a tenth (1.0 and 0.024 measured) before issue 9's
    # reading: with the straight booms' inertia in sunlight the truth moves less (case I yaw peak 3.6 deg,
    # was 4.75), the first step from p = 0 is smaller and so is its second-order gap.
    first, second = (float(np.max(e.gap_deg)) for e in study.estimates)
    assert first > 0.15
    assert second < 0.2 * first and second < 0.05


def test_linear_curve_is_first_order_in_the_step(study):
    # reference + A(t) dx with the exact A differs from the integrated motion by O(dx^2): halving the
    # step quarters the gap (0.22 and 0.25 measured); a wrong A would leave a gap of O(dx), ratio 0.5.
    fitter = study.fitter

    def gap(before, after, scale):
        p = before + scale * (after - before)
        return np.max(np.abs(linear_prediction(fitter, before, p)[:, 0:3] - integrated(fitter, p)[0][:, 0:3]))

    history = np.array(study.quasilinear.params)
    for k in (1, 2):
        assert 0.15 < gap(history[k - 1], history[k], 0.5) / gap(history[k - 1], history[k], 1.0) < 0.35


def test_third_estimate_changes_little(study):
    # Paper, fig. 6: a third estimate produced no further change. The first step moves the unknowns by
    # many standard errors and the attitude by degrees; the third by under 0.6 sd (0.27 measured) and
    # under 0.1 deg of attitude; the fourth by under 0.05 sd.
    ql = study.quasilinear
    steps = ql.steps_in_stderr(study.stderr)
    assert ql.final.converged and len(steps) >= 5
    assert steps[1] > 5.0 and ql.attitude_change_deg[1] > 1.0
    assert steps[3] < 0.6 and ql.attitude_change_deg[3] < 0.1
    assert steps[4] < 0.05


def test_both_methods_reach_the_same_estimate(study):
    # Same model, grid and readings: the final unknowns agree within 0.3 sd (0.16 measured). The rest
    # is the quasilinearization's finite-difference H, whose fixed point is not the minimum: one
    # Gauss-Newton step with the exact H brings it within 0.05 sd of multiple shooting (0.009 measured),
    # and multiple shooting's integrated cost is not above the quasilinearization's.
    assert study.shooting.final.converged
    assert study.methods_apart_stderr < 0.3
    assert study.exact_step_apart_stderr < 0.05
    assert study.shooting.simulated_cost[-1] <= study.quasilinear.simulated_cost[-1] + 1e-9


def test_shooting_iterates_start_at_zero_and_settle(study):
    # IPOPT's iterate 0 is the start: p = 0 on the reference motion, so its nodes are the integrated
    # motion and its cost is the quasilinearization's starting cost. The rows run 0, 1, ... and end with
    # the converged run; the last limited run is within LAST_SHOWN_STDERR of it or it is the one before.
    ms, ql = study.shooting, study.quasilinear
    assert np.all(ms.params[0] == 0.0) and ms.node_gap_deg[0] < 1e-9
    assert ms.iterate_cost[0] == pytest.approx(ql.simulated_cost[0], rel=1e-9)
    assert list(ms.iteration[:-1]) == list(range(len(ms.iteration) - 1)) and ms.iteration[-1] == ms.final.iterations
    last = np.max(np.abs(ms.params[-2] - ms.params[-1]) / ms.final.stderr)
    assert last < LAST_SHOWN_STDERR or ms.iteration[-2] == ms.final.iterations - 1
    # By iteration 3 both methods are within 0.1 sd of their own final estimate.
    for path in (ql, ms):
        assert path.distance_in_stderr(study.stderr, path.params[-1])[3] < 0.1


def test_dipole_is_estimated_within_its_standard_error(study):
    # Paper: the estimated dipole differs from the one present, the largest component by about 50%.
    # With issue 9's reading ggfit no longer reproduces that: the largest actual component (m_3,
    # -2.27e-6 Wb m) is estimated within two standard errors (0.16 sd measured at this size; 0.6 sd at
    # 100 observations), so the remaining model error does not bias the dipole beyond the noise. The
    # difference from the paper is reported by the study; before issue 9 it was off by 2.5 sd.
    m3 = study.quasilinear.params[-1][8]
    assert abs(m3 - ACTUAL.dipole_wb_m[2]) < 2.0 * study.stderr[8]


def test_render_writes_figure_and_truth_row(study, tmp_path, capsys):
    text = render(study, tmp_path)
    assert text.startswith("## ") and "Paper:" in capsys.readouterr().out
    assert (tmp_path / f"{NAME}.png").stat().st_size > 10_000
    table = (tmp_path / f"{NAME}.md").read_text()
    row = next(line for line in table.splitlines() if line.startswith("| Table 1 actual |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert [float(c) * 1e-6 for c in cells[8:11]] == pytest.approx(ACTUAL.dipole_wb_m, rel=1e-3)
