"""Independent AEM readers for the tests: ccsds-ndm (the test extra) reads version 1; ccsds-ndm-py reads
version 2 only. Both install as ``ccsds_ndm``, so the version-2 reader lives in its own directory
(GGFIT_AEM2_READER, default ~/.cache/ggfit/aem2-reader, installed there by pip on first use) and
is run in an isolated interpreter (python -I) that puts that directory first on its path.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

AEM2_READER = "ccsds-ndm-py==0.0.9"
_SCRIPT = """
import json, sys
sys.path.insert(0, sys.argv[1])
import ccsds_ndm
aem = ccsds_ndm.Aem.from_file(sys.argv[2])
seg = aem.segments[0]
m = seg.metadata
print(json.dumps({"version": aem.version, "object_name": m.object_name, "object_id": m.object_id,
                  "ref_frame_a": m.ref_frame_a, "ref_frame_b": m.ref_frame_b, "time_system": m.time_system,
                  "euler_rot_seq": m.euler_rot_seq, "start_time": m.start_time, "stop_time": m.stop_time,
                  "epochs": [s.epoch for s in seg.data.attitude_states],
                  "angles": [list(s.values) for s in seg.data.attitude_states]}))
"""


def _reader_dir() -> Path:
    target = Path(os.environ.get("GGFIT_AEM2_READER", Path.home() / ".cache" / "ggfit" / "aem2-reader"))
    if not (target / "ccsds_ndm").is_dir():
        done = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--target", str(target), AEM2_READER],
                              check=False, capture_output=True, text=True, timeout=600)
        if done.returncode != 0:
            pytest.skip(f"the AEM version 2 reader ({AEM2_READER}) could not be installed: {done.stderr[-200:]}")
    return target


def read_v2(path) -> tuple[dict, np.ndarray]:
    """(metadata with the epochs, angles (N, 3) in the file's order: Z, Y, X deg) by ccsds-ndm-py."""
    done = subprocess.run([sys.executable, "-I", "-c", _SCRIPT, str(_reader_dir()), str(path)],
                          check=False, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    return out, np.array(out.pop("angles"), dtype=float)


def read_v2_xyz(path) -> tuple[dict, np.ndarray]:
    """As read_v2, the angles reordered roll (X), pitch (Y), yaw (Z) for EULER_ROT_SEQ = ZYX."""
    meta, zyx = read_v2(path)
    assert meta["euler_rot_seq"] == "ZYX"
    return meta, zyx[:, ::-1]


def read_v1(path):
    """(metadata, epochs, angles (N, 3) roll, pitch, yaw deg) by ccsds-ndm (version 1)."""
    ndm = pytest.importorskip("ccsds_ndm.ndm_io")
    segment = ndm.NdmIo().from_path(path).body.segment[0]
    rows = []
    for state in segment.data.attitude_state:
        r = state.euler_angle.rotation_angles
        keyed = {c.angle.value: c.value for c in (r.rotation1, r.rotation2, r.rotation3)}
        rows.append((keyed["X_ANGLE"], keyed["Y_ANGLE"], keyed["Z_ANGLE"]))
    epochs = [s.euler_angle.epoch for s in segment.data.attitude_state]
    return segment.metadata, epochs, np.array(rows)
