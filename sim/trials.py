"""Trial parameter vectors for fits and searches, evaluated many at a time.

A fit or a search moves a few free parameters of a model and holds the rest; each of its steps
(a population, a Jacobian's columns) is a matrix X of K trial vectors that becomes ONE
:func:`sim.simulate.simulate_batch` call, which is where the speed comes from.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from sim.models import Model, get_model
from sim.progress import Progress, ProgressCallback, Tracker
from sim.simulate import BatchResult, simulate_batch


def monotone(progress: ProgressCallback | None) -> ProgressCallback | None:
    """``progress`` seeing a fraction that never goes back: stages estimate their own shares, and
    a restart or a sub-search must not make a progress bar jump backwards."""
    if progress is None:
        return None
    done = [0.0]

    def report(p: Progress) -> None:
        done[0] = max(done[0], p.fraction)
        progress(Progress(done[0], p.best_cost, p.message))

    return report


class BudgetExpired(Exception):
    """The time budget ran out: the caller returns the best it has."""


@dataclass(frozen=True)
class Space:
    """Free parameters with their physical bounds and typical sizes (the ``x_scale``)."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    scale: np.ndarray

    @classmethod
    def of(cls, names: Sequence[str], ranges: Mapping[str, tuple[float, float, float]]) -> Space:
        lo, hi, sc = (np.array([ranges[n][i] for n in names], dtype=float) for i in range(3))
        return cls(tuple(names), lo, hi, sc)

    def vector(self, params: Mapping[str, float]) -> np.ndarray:
        """The free values of ``params``, clipped into the bounds."""
        return np.clip(
            np.array([params[n] for n in self.names], dtype=float), self.lower, self.upper
        )

    def subspace(self, names: Sequence[str]) -> Space:
        idx = [self.names.index(n) for n in names]
        return Space(tuple(names), self.lower[idx], self.upper[idx], self.scale[idx])


class Evaluator:
    """Simulates matrices of trial vectors of ``model`` around the held parameters ``base``.

    Counts the simulations, checks cancellation and the time budget before each batch.
    """

    def __init__(
        self,
        model: str | Model,
        base: Mapping[str, float],
        tracker: Tracker,
        t_samples: np.ndarray | None = None,
        t_post: float = 0.0,
    ) -> None:
        self.model = get_model(model) if isinstance(model, str) else model
        self.base = dict(base)
        self.tracker = tracker
        self.t_samples = t_samples
        self.t_post = t_post
        self.n_simulations = 0
        # Where the owner's work stands: reported (and cancellation checked) before each batch.
        self.fraction = 0.0
        self.message = "starting"

    def table(self, names: Sequence[str], X: np.ndarray) -> dict[str, np.ndarray | float]:
        table: dict[str, np.ndarray | float] = dict(self.base)
        for i, name in enumerate(names):
            table[name] = X[:, i]
        return table

    def run(
        self, names: Sequence[str], X: np.ndarray, t_samples: np.ndarray | None = None
    ) -> BatchResult:
        """One batch: the K rows of X (K, len(names)) as parameter sets, sampled at
        ``t_samples`` (default: the evaluator's)."""
        if self.tracker.expired:
            raise BudgetExpired
        self.tracker.report(self.fraction, self.message)
        X = np.atleast_2d(X)
        self.n_simulations += X.shape[0]
        return simulate_batch(
            self.model,
            self.table(names, X),
            X.shape[0],
            t_samples=self.t_samples if t_samples is None else t_samples,
            t_post=self.t_post,
        )

    def params(self, names: Sequence[str], x: np.ndarray) -> dict[str, float]:
        """The full parameter set (held and free) for one vector."""
        out = dict(self.base)
        out.update({n: float(v) for n, v in zip(names, x)})
        return out
