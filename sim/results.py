"""What a fit and a near-optimal search both return: the swing they arrived at."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sim.jsonable import finite_float

#: A history as JSON: name -> samples (NaN as None), as :func:`sim.simulate.history_to_json` gives.
HistoryJSON = dict[str, list[float | None]]


@dataclass(kw_only=True)
class SearchResult:
    """The swing a search over ``free`` parameters arrived at: the full parameter set (held
    ones included), its impact and sampled history, and what the search cost.  Lengths m,
    times s, torques N m, speeds m/s."""

    model: str
    free: tuple[str, ...]
    parameters: dict[str, float]
    impact_speed: float
    impact_time: float
    history: HistoryJSON
    n_simulations: int
    wall_time_s: float
    stopped_early: bool = False

    def to_dict(self) -> dict[str, Any]:
        """The shared keys, JSON-ready (docs/sim-api.md)."""
        return {
            "model": self.model,
            "free": list(self.free),
            "parameters": self.parameters,
            "impact_speed": finite_float(self.impact_speed),
            "impact_time": finite_float(self.impact_time),
            "history": self.history,
            "n_simulations": self.n_simulations,
            "wall_time_s": self.wall_time_s,
            "stopped_early": self.stopped_early,
        }
