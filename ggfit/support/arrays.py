"""Small array helpers on the fit's path."""

from __future__ import annotations

import numpy as np


def unique_sorted(values) -> np.ndarray:
    """The sorted distinct values of an array, as np.unique gives them (which imports numpy.ma, slow on first use)."""
    out = np.sort(np.asarray(values).ravel())
    if out.size == 0:
        return out
    keep = np.empty(out.size, dtype=bool)
    keep[0] = True
    np.not_equal(out[1:], out[:-1], out=keep[1:])
    return out[keep]
