"""A bounded least-recently-used store: what a process keeps between computations that share a part.

One class for every such store of the package: the layered ground's Green's
function tables (:data:`urva_exudyn.soil.layered_green.TABLES`), the soil's
transfers to the receivers (:class:`urva_exudyn.soil.propagate.TransferCache`)
and the wheel-centre path tables (:func:`urva_exudyn.passby_plan.centre_path_table`).
"""
from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable

__all__ = ["Kept"]


class Kept:
    """Values by key, bounded by their total size; the least recently used go first.

    Thread-safe (a Dask worker may run several tasks in threads).  A value
    larger than the bound on its own is not kept.

    Parameters
    ----------
    max_size : float
        Bound on the total size of the kept values (0: keep none).
    size : callable, optional
        ``size(value) -> float``; default 1 per value (the bound is then a count).
    """

    def __init__(self, max_size: float, size: Callable[[object], float] | None = None):
        self.max_size = max_size
        self._size = size or (lambda value: 1)
        self._items: OrderedDict = OrderedDict()
        self._total = 0
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def get(self, key):
        """The value kept under ``key`` (now the most recently used), or None.

        Parameters
        ----------
        key : hashable
            The key.

        Returns
        -------
        object or None
            The value, or None when nothing is kept under ``key``.
        """
        with self._lock:
            value = self._items.get(key)
            if value is None:
                self.misses += 1
            else:
                self._items.move_to_end(key)
                self.hits += 1
            return value

    def put(self, key, value) -> None:
        """Keep ``value`` under ``key`` (unless it alone exceeds ``max_size``); drop the least recently used
        beyond ``max_size``.

        Parameters
        ----------
        key : hashable
            The key.
        value : object
            The value (not None).
        """
        with self._lock:
            old = self._items.pop(key, None)
            if old is not None:
                self._total -= self._size(old)
            size = self._size(value)
            if size > self.max_size:
                return
            self._items[key] = value
            self._total += size
            while self._total > self.max_size:
                _, dropped = self._items.popitem(last=False)
                self._total -= self._size(dropped)

    def clear(self) -> None:
        """Forget every kept value."""
        with self._lock:
            self._items.clear()
            self._total = 0

    @property
    def total(self) -> float:
        """The total size of the kept values."""
        return self._total

    def __len__(self) -> int:
        return len(self._items)
