"""Small array helpers on the fit's path."""

from __future__ import annotations

import numpy as np


def unique_sorted(values) -> np.ndarray:
    """The sorted distinct values of an array, as np.unique gives them without its options.

    numpy 2.4's np.unique asks np.ma whether its input is masked, which imports numpy.ma
    (35 ms, a sixth of a warm `ggfit fit`'s imports) the first time; this sorts and drops repeats.
    """
    out = np.sort(np.asarray(values).ravel())
    if out.size == 0:
        return out
    keep = np.empty(out.size, dtype=bool)
    keep[0] = True
    np.not_equal(out[1:], out[:-1], out=keep[1:])
    return out[keep]
