"""CCSDS Attitude Ephemeris Message (AEM, CCSDS 504.0-B, KVN) text of a fitted or predicted attitude.

The attitude is that of the body frame b relative to the orbit frame o, as 3-2-1 Euler angles
(yaw about o3, then pitch, then roll; ggfit's convention). o is CCSDS's local-vertical
local-horizontal frame (z to nadir, y against the orbit normal, x completing the triad along the
velocity), named ``LVLH``; b is ``SC_BODY_1``; ATTITUDE_DIR = A2B. With EULER_ROT_SEQ = 321 each
data line gives the angles in the order of the rotations, in degrees: yaw (Z), pitch (Y), roll (X),
as the independent reader used in the tests (ccsds-ndm) reads them.

Times are UTC from the record's epoch. A record without an epoch (the paper's fixed sunline) has
no date: the message is refused rather than given invented dates (the registry's readers know
no mission-elapsed time system for AEM).
"""

from __future__ import annotations

import math
from datetime import UTC, datetime, timedelta

import numpy as np

from ggfit.support.errors import GGFitError

AEM_VERSION = "1.0"
ORIGINATOR = "ggfit"
ANGLE_FORMAT = "{:.12f}"  # deg: 1e-12 deg, far below any fit's standard error


def _utc_text(epoch: datetime, t_s: float) -> str:
    return (epoch + timedelta(seconds=float(t_s))).astimezone(UTC).strftime("%Y-%m-%dT%H:%M:%S.%f")


def aem_text(t_s, attitude_rad, epoch: datetime, object_name: str = "GGSAT", object_id: str = "UNKNOWN",
             creation: datetime | None = None) -> str:
    """The AEM of one segment: times t_s (s from the epoch), attitude (N, 3) roll, pitch, yaw (rad)."""
    if epoch is None:
        raise GGFitError("AEM needs UTC dates: give the record an epoch (epoch_utc in its header, or observe --epoch)")
    t_s = np.asarray(t_s, dtype=float)
    attitude = np.asarray(attitude_rad, dtype=float)
    if t_s.ndim != 1 or attitude.shape != (t_s.size, 3) or t_s.size == 0:
        raise GGFitError(f"AEM: expected N times and (N, 3) angles, got {t_s.shape} and {attitude.shape}")
    if not (np.all(np.isfinite(t_s)) and np.all(np.isfinite(attitude))):
        raise GGFitError("AEM: times and angles must be finite")
    if np.any(np.diff(t_s) <= 0.0):
        raise GGFitError("AEM: times must increase")
    creation = creation or datetime.now(UTC)
    lines = [
        f"CCSDS_AEM_VERS = {AEM_VERSION}",
        f"CREATION_DATE = {creation.astimezone(UTC).strftime('%Y-%m-%dT%H:%M:%S')}",
        f"ORIGINATOR = {ORIGINATOR}",
        "",
        "META_START",
        "COMMENT attitude of the body frame relative to the orbit frame (LVLH), 3-2-1 Euler angles in deg",
        f"OBJECT_NAME = {object_name}",
        f"OBJECT_ID = {object_id}",
        "CENTER_NAME = EARTH",
        "REF_FRAME_A = LVLH",
        "REF_FRAME_B = SC_BODY_1",
        "ATTITUDE_DIR = A2B",
        "TIME_SYSTEM = UTC",
        f"START_TIME = {_utc_text(epoch, t_s[0])}",
        f"STOP_TIME = {_utc_text(epoch, t_s[-1])}",
        "ATTITUDE_TYPE = EULER_ANGLE",
        "EULER_ROT_SEQ = 321",
        "META_STOP",
        "",
        "DATA_START",
    ]
    for t, (roll, pitch, yaw) in zip(t_s, attitude):
        angles = (ANGLE_FORMAT.format(math.degrees(a)) for a in (yaw, pitch, roll))
        lines.append(f"{_utc_text(epoch, t)} {' '.join(angles)}")
    lines += ["DATA_STOP", ""]
    return "\n".join(lines)


__all__ = ["aem_text"]
