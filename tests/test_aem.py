"""The AEM export read back by an independent CCSDS reader (ccsds-ndm), and its layout."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ggfit.io.aem import aem_text
from ggfit.io.ephemeris import parse_epoch_utc
from ggfit.support.errors import GGFitError

ndm = pytest.importorskip("ccsds_ndm.ndm_io")

EPOCH = parse_epoch_utc("1970-03-21T00:00:00")
T_S = np.array([0.0, 0.1, 1000.0, 20577.25])
ATTITUDE = np.radians([[0.1, -0.2, 3.5], [0.10001, -0.2, 3.4999], [-0.0673826, -0.1222404, -0.4447598],
                       [1e-9, 2.0, -179.9]])


def _read(tmp_path, text):
    path = tmp_path / "fit.aem"
    path.write_text(text, encoding="utf-8")
    return ndm.NdmIo().from_path(path).body.segment[0]


def _angles_deg(segment):
    rows = []
    for state in segment.data.attitude_state:
        r = state.euler_angle.rotation_angles
        keyed = {c.angle.value: c.value for c in (r.rotation1, r.rotation2, r.rotation3)}
        rows.append((keyed["X_ANGLE"], keyed["Y_ANGLE"], keyed["Z_ANGLE"]))
    return np.array(rows)


def test_utc_aem_parses_and_equals_the_attitude(tmp_path):
    segment = _read(tmp_path, aem_text(T_S, ATTITUDE, epoch=EPOCH))
    meta = segment.metadata
    assert (meta.ref_frame_a, meta.ref_frame_b, meta.attitude_dir.value) == ("LVLH", "SC_BODY_1", "A2B")
    assert (meta.time_system.value, meta.euler_rot_seq.value) == ("UTC", "321")
    assert meta.start_time == "1970-03-21T00:00:00.000000" and meta.stop_time == "1970-03-21T05:42:57.250000"
    np.testing.assert_allclose(_angles_deg(segment), np.degrees(ATTITUDE), rtol=0, atol=1e-9)  # deg
    epochs = [s.euler_angle.epoch for s in segment.data.attitude_state]
    assert epochs[1] == "1970-03-21T00:00:00.100000"


def test_aem_without_an_epoch_is_refused():
    with pytest.raises(GGFitError, match="AEM needs UTC dates"):
        aem_text(T_S, ATTITUDE, epoch=None)


@pytest.mark.parametrize(("t_s", "attitude", "message"), [
    (T_S[::-1], ATTITUDE, "times must increase"),
    (T_S, ATTITUDE[:, :2], "expected N times"),
    (T_S, np.where(ATTITUDE == ATTITUDE[0, 0], math.nan, ATTITUDE), "must be finite"),
])
def test_bad_series_are_refused(t_s, attitude, message):
    with pytest.raises(GGFitError, match=message):
        aem_text(t_s, attitude, epoch=EPOCH)
