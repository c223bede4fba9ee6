"""The AEM export read back by an independent CCSDS reader (ccsds-ndm), and its layout."""

from __future__ import annotations

import math

import numpy as np
import pytest
from aem_readers import read_v1, read_v2_xyz

from ggfit.io.aem import aem_text
from ggfit.io.ephemeris import parse_epoch_utc
from ggfit.support.errors import GGFitError

EPOCH = parse_epoch_utc("1970-03-21T00:00:00")
T_S = np.array([0.0, 0.1, 1000.0, 20577.25])
ATTITUDE = np.radians([[0.1, -0.2, 3.5], [0.10001, -0.2, 3.4999], [-0.0673826, -0.1222404, -0.4447598],
                       [1e-9, 2.0, -179.9]])
# 1970 is before 1972: UTC then ran slow of SI seconds by 3e-8 (ERFA's table), so 20577.25 s elapsed
# is labelled 0.6 ms short of the uniform count.
STOP_1970 = "1970-03-21T05:42:57.249383"


def test_version_1_aem_is_read_back_by_ccsds_ndm_and_equals_the_attitude(tmp_path):
    path = tmp_path / "fit.aem"
    path.write_text(aem_text(T_S, ATTITUDE, epoch=EPOCH, version=1), encoding="utf-8")
    meta, epochs, angles = read_v1(path)
    assert (meta.ref_frame_a, meta.ref_frame_b, meta.attitude_dir.value) == ("LVLH", "SC_BODY_1", "A2B")
    assert (meta.time_system.value, meta.euler_rot_seq.value) == ("UTC", "321")
    assert meta.start_time == "1970-03-21T00:00:00.000000" and meta.stop_time == STOP_1970
    np.testing.assert_allclose(angles, np.degrees(ATTITUDE), rtol=0, atol=1e-9)  # deg
    assert epochs[1] == "1970-03-21T00:00:00.100000"


def test_version_2_aem_is_read_back_by_ccsds_ndm_py_with_its_names(tmp_path):
    path = tmp_path / "fit.aem"
    text = aem_text(T_S, ATTITUDE, epoch=EPOCH, object_name="ERS 1", object_id="1991-050A")
    assert text.startswith("CCSDS_AEM_VERS = 2.0\n") and "ATTITUDE_DIR" not in text
    path.write_text(text, encoding="utf-8")
    meta, angles = read_v2_xyz(path)
    assert meta["version"] == "2.0" and (meta["object_name"], meta["object_id"]) == ("ERS 1", "1991-050A")
    assert (meta["ref_frame_a"], meta["ref_frame_b"], meta["time_system"]) == ("LVLH", "SC_BODY_1", "UTC")
    assert meta["start_time"] == "1970-03-21T00:00:00.000000" and meta["stop_time"] == STOP_1970
    np.testing.assert_allclose(angles, np.degrees(ATTITUDE), rtol=0, atol=1e-9)  # deg


def test_aem_stamps_across_the_2016_leap_second(tmp_path):
    """Elapsed seconds from 23:59:58 on 2016-12-31: the third is 23:59:60, the 63rd 00:01:00 less one second."""
    epoch = parse_epoch_utc("2016-12-31T23:59:58")
    t_s = np.array([0.0, 1.0, 2.0, 2.5, 3.0, 62.0, 3600.0])
    path = tmp_path / "leap.aem"
    path.write_text(aem_text(t_s, np.zeros((len(t_s), 3)), epoch=epoch), encoding="utf-8")
    meta, _ = read_v2_xyz(path)
    assert meta["epochs"] == ["2016-12-31T23:59:58.000000", "2016-12-31T23:59:59.000000",
                              "2016-12-31T23:59:60.000000", "2016-12-31T23:59:60.500000",
                              "2017-01-01T00:00:00.000000", "2017-01-01T00:00:59.000000",
                              "2017-01-01T00:59:57.000000"]
    assert meta["stop_time"] == "2017-01-01T00:59:57.000000"


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"version": 3}, "AEM version must be one of 1, 2"),
    ({"object_name": "A = B"}, "OBJECT_NAME must be one line"),
    ({"object_id": ""}, "OBJECT_ID must be one line"),
    ({"object_name": "two\nlines"}, "OBJECT_NAME must be one line"),
])
def test_bad_aem_options_are_refused(kwargs, message):
    with pytest.raises(GGFitError, match=message):
        aem_text(T_S, ATTITUDE, epoch=EPOCH, **kwargs)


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
