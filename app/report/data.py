"""What a golfer's report holds, as plain data: no database rows, nothing to query."""

from __future__ import annotations

import datetime as dt
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from app.schemas import SessionPoint
from sim.models import get_model

#: The body and club a report lists, in the paper's symbols (shoulder-arm-club, Tables 3–4;
#: the arm-club models' own names where they differ).  Strengths and timing are the fit's
#: result, shown elsewhere in the report.
BODY = (
    "I_s",
    "y1",
    "M_a",
    "I_a",
    "z1",
    "z2",
    "M_g",
    "I_g",
    "z3",
    "z4",
    "z5",
    "M_s",
    "M_c",
    "I_c",
    "phi",
)


@dataclass(frozen=True)
class BodyRow:
    """One body or club value: its symbol, value (SI), unit and meaning."""

    name: str
    value: float
    unit: str
    meaning: str


@dataclass(frozen=True)
class ReportData:
    """A golfer's report.

    ``speed_now`` and ``speed_potential``: the fitted and near-optimal impact speeds (m/s);
    ``coaching``: :meth:`sim.cues.Coaching.to_dict`; ``sequence_fit``, ``sequence_opt``:
    :meth:`sim.sequence.KinematicSequence.to_dict`; ``trend``: the golfer's sessions, oldest
    first; ``body``: the body and club the fit used."""

    golfer: str
    title: str
    date: dt.date
    speed_now: float | None
    speed_potential: float | None = None
    coaching: Mapping[str, Any] | None = None
    sequence_fit: Mapping[str, Any] | None = None
    sequence_opt: Mapping[str, Any] | None = None
    trend: Sequence[SessionPoint] = field(default_factory=list)
    body: Sequence[BodyRow] = field(default_factory=list)
    coach: str = ""
    club: str = ""

    @property
    def gain_percent(self) -> float | None:
        if self.speed_now and self.speed_potential is not None:
            return 100.0 * (self.speed_potential / self.speed_now - 1.0)
        return None


def unit_text(unit: str) -> str:
    """A unit as printed: kg m^2 as kg m²."""
    return unit.replace("^2", "²")


def body_rows(model: str, params: Mapping[str, float]) -> list[BodyRow]:
    """The :data:`BODY` values of ``params`` with their units and meanings from ``model``."""
    spec = get_model(model).parameters
    return [
        BodyRow(name, float(params[name]), spec[name].unit, spec[name].doc)
        for name in BODY
        if name in spec and name in params
    ]
