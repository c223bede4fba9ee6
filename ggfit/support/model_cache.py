"""A small per-model memo for CasADi functions that are costly to build (integrators, Jacobians).

Models are not hashable (they hold CasADi functions), so entries are keyed by identity and hold
the model itself, which keeps an id from being reused while its entry lives. The memo keeps the
most recently used `size` entries, so a long Monte Carlo or study over many geometries does not
grow it without bound.
"""

from __future__ import annotations

from collections import OrderedDict


class ModelCache:
    def __init__(self, size: int = 16):
        self.size = size
        self._entries: OrderedDict = OrderedDict()

    def get(self, model, key, build):
        """The value for (model, key), built by build() on a miss."""
        full_key = (id(model), key)
        hit = self._entries.get(full_key)
        if hit is not None and hit[0] is model:
            self._entries.move_to_end(full_key)
            return hit[1]
        value = build()
        self._entries[full_key] = (model, value)
        self._entries.move_to_end(full_key)
        while len(self._entries) > self.size:
            self._entries.popitem(last=False)
        return value

    def __len__(self) -> int:
        return len(self._entries)
