"""Turning stored rows back into API bodies."""

from __future__ import annotations

from app import arrays
from app.models import Result, Swing
from app.schemas import ResultPublic, ResultSummary, SwingDetail, SwingPublic
from sim.jsonable import finite


def result_public(result: Result, include_arrays: bool) -> ResultPublic:
    """A stored result as the API shows it: its summary, with its arrays put back if asked."""
    data = arrays.unpack(result.summary, result.arrays) if include_arrays else result.summary
    return ResultPublic.model_validate(
        {**ResultSummary.model_validate(result).model_dump(), "data": data}
    )


def swing_detail(swing: Swing) -> SwingDetail:
    """A stored swing with its samples in the 2-D column form."""
    data = arrays.load_arrays(swing.samples)
    recording: dict[str, list[float | None]] = {"t": data["t"].tolist()}
    for body in ("wrist", "club", "shoulder"):
        if body in data:
            # A marker not seen in a sample (a gap, NaN) is null.
            recording[f"{body}_y"] = finite(data[body][:, 0].tolist())
            recording[f"{body}_z"] = finite(data[body][:, 1].tolist())
    return SwingDetail(**SwingPublic.model_validate(swing).model_dump(), recording=recording)
