"""Progress reporting, cancellation and time budgets for long-running work.

Every fit, search and study in :mod:`sim` takes a ``progress`` callback, a ``cancel``
predicate and a ``time_budget`` (seconds).  They meet here so that the CLI's progress bar
and the worker's job row see the same events.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Progress:
    """One progress event: ``fraction`` done in [0, 1], the best cost so far, a short message."""

    fraction: float
    best_cost: float | None
    message: str


ProgressCallback = Callable[[Progress], None]
CancelCheck = Callable[[], bool]


class Cancelled(Exception):
    """Raised inside long work when its ``cancel`` predicate answers True."""


class Tracker:
    """Forwards progress, checks cancellation and watches the time budget.

    ``expired`` turns True once ``time_budget`` seconds have passed; work then stops at its
    next clean point and returns the best it has, rather than raising.
    """

    def __init__(
        self,
        progress: ProgressCallback | None = None,
        cancel: CancelCheck | None = None,
        time_budget: float | None = None,
    ) -> None:
        self._progress = progress
        self._cancel = cancel
        self._deadline = None if time_budget is None else time.monotonic() + time_budget
        self.best_cost: float | None = None

    def report(self, fraction: float, message: str, best_cost: float | None = None) -> None:
        if best_cost is not None and (self.best_cost is None or best_cost < self.best_cost):
            self.best_cost = best_cost
        if self._cancel is not None and self._cancel():
            raise Cancelled(message)
        if self._progress is not None:
            self._progress(Progress(min(max(fraction, 0.0), 1.0), self.best_cost, message))

    @property
    def expired(self) -> bool:
        return self._deadline is not None and time.monotonic() > self._deadline

    @property
    def remaining(self) -> float | None:
        """Seconds left of the budget (None: no budget), the budget of a sub-task."""
        return None if self._deadline is None else max(0.0, self._deadline - time.monotonic())
