"""The one way a test waits: poll a condition until it holds, or fail saying what was awaited.

A test never sleeps for a fixed time in the hope that something has happened: it waits for the
thing itself.  ``timeout`` only bounds a hang (a broken build must not wait forever); it is not
a speed claim, so it is generous, and nothing is asserted about how long the wait took.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

#: Seconds between two looks at the condition.
INTERVAL = 0.05


def wait_for(
    predicate: Callable[[], T],
    timeout: float = 60.0,
    what: str = "the condition",
    interval: float = INTERVAL,
    alive: Callable[[], str | None] | None = None,
) -> T:
    """``predicate()``'s first truthy value, polled every ``interval`` s.

    ``alive``, if given, is asked before each look: a string it returns (say, a process that
    exited, with its log) fails the wait at once instead of at the timeout.
    """
    deadline = time.monotonic() + timeout
    while True:
        if alive is not None and (dead := alive()):
            raise AssertionError(f"while waiting for {what}: {dead}")
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(interval)
