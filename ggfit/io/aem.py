"""CCSDS Attitude Ephemeris Message (AEM, KVN) text of a fitted or predicted attitude.

Version 2 (CCSDS 504.0-B-2) by default, 1 (504.0-B-1) for older readers. The attitude of the body frame b
(``SC_BODY_1``) relative to the orbit frame o (``LVLH``: z to nadir, y against the orbit normal, x along the
velocity) as 3-2-1 Euler angles in deg, each line in rotation order: yaw (Z), pitch (Y), roll (X). Version 2
always goes from REF_FRAME_A to REF_FRAME_B (EULER_ROT_SEQ = ZYX); version 1 says ATTITUDE_DIR = A2B and
EULER_ROT_SEQ = 321. Times are UTC labels through the leap-second table (ephemeris.utc_after); a record
without an epoch has no dates and is refused rather than given invented ones.
"""

from __future__ import annotations

import math
from datetime import UTC, datetime

import numpy as np

from ggfit.io.ephemeris import utc_after
from ggfit.support.errors import GGFitError

AEM_VERSIONS = (1, 2)
ORIGINATOR = "ggfit"
UNKNOWN = "UNKNOWN"  # CCSDS: the value of OBJECT_NAME and OBJECT_ID when not known or not disclosed
ANGLE_FORMAT = "{:.12f}"  # deg: 1e-12 deg, far below any fit's standard error


def _name(value: str, key: str) -> str:
    text = str(value).strip()
    if not text or any(ch in text for ch in "\r\n=") or not text.isprintable():
        raise GGFitError(f"AEM {key} must be one line of printable text without '=', got {value!r}")
    return text


def aem_text(t_s, attitude_rad, epoch: datetime, object_name: str = UNKNOWN, object_id: str = UNKNOWN,
             creation: datetime | None = None, version: int = 2) -> str:
    """The AEM of one segment: times t_s (s elapsed from the epoch), attitude (N, 3) roll, pitch, yaw (rad)."""
    if version not in AEM_VERSIONS:
        raise GGFitError(f"AEM version must be one of {', '.join(map(str, AEM_VERSIONS))}, got {version!r}")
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
    object_name, object_id = _name(object_name, "OBJECT_NAME"), _name(object_id, "OBJECT_ID")
    creation = creation or datetime.now(UTC)
    stamps = utc_after(epoch, t_s)
    direction = ["ATTITUDE_DIR = A2B"] if version == 1 else []
    lines = [f"CCSDS_AEM_VERS = {version}.0",
             f"CREATION_DATE = {creation.astimezone(UTC).strftime('%Y-%m-%dT%H:%M:%S')}", f"ORIGINATOR = {ORIGINATOR}",
             "", "META_START",
             "COMMENT attitude of the body frame relative to the orbit frame (LVLH), 3-2-1 Euler angles in deg",
             f"OBJECT_NAME = {object_name}", f"OBJECT_ID = {object_id}", "CENTER_NAME = EARTH", "REF_FRAME_A = LVLH",
             "REF_FRAME_B = SC_BODY_1", *direction, "TIME_SYSTEM = UTC", f"START_TIME = {stamps[0]}",
             f"STOP_TIME = {stamps[-1]}", "ATTITUDE_TYPE = EULER_ANGLE",
             f"EULER_ROT_SEQ = {'321' if version == 1 else 'ZYX'}", "META_STOP", "", "DATA_START"]
    for stamp, (roll, pitch, yaw) in zip(stamps, attitude):
        angles = (ANGLE_FORMAT.format(math.degrees(a)) for a in (yaw, pitch, roll))
        lines.append(f"{stamp} {' '.join(angles)}")
    lines += ["DATA_STOP", ""]
    return "\n".join(lines)


__all__ = ["AEM_VERSIONS", "aem_text"]
