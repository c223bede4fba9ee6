"""A small bounded memo (the `size` most recently used entries) for what is costly to build: integrators,
Jacobians, kernels. Each model owns one (`Model.memo`), so what is built for it lives and dies with it.
"""

from __future__ import annotations

from collections import OrderedDict


class Memo:
    def __init__(self, size: int = 64):
        self.size = size
        self._entries: OrderedDict = OrderedDict()

    def get(self, key, build):
        """The value for key, built by build() on a miss."""
        if key in self._entries:
            self._entries.move_to_end(key)
            return self._entries[key]
        value = self._entries[key] = build()
        while len(self._entries) > self.size:
            self._entries.popitem(last=False)
        return value

    def call(self, function, *args):
        """function(*args), kept under its name and args (hashable)."""
        return self.get((function.__qualname__, *args), lambda: function(*args))

    def clear(self) -> None:
        self._entries.clear()

    def __len__(self) -> int:
        return len(self._entries)
