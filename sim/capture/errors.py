"""The one error a capture file can raise: one line that names the marker, frames or field."""

from __future__ import annotations

from sim.recording import RecordingError


class CaptureError(RecordingError):
    """A capture file that cannot be read, mapped or segmented.

    ``marker`` is the file's label (or the mapping slot) at fault, ``frames`` the 1-based
    (first, last) frame numbers of the file concerned, ``field`` the header field or
    parameter (``POINT:RATE``, ``DataRate``, ``mapping.club``).  ``str()`` reads
    "marker LWRA, frames 120-135: <problem>" and is always one line.
    """

    def __init__(
        self,
        problem: str,
        marker: str | None = None,
        frames: tuple[int, int] | None = None,
        field: str | None = None,
    ) -> None:
        problem = " ".join(problem.split())
        self.marker = marker
        self.frames = frames
        where = []
        if field is not None:
            where.append(f"field {field}")
        if marker is not None:
            where.append(f"marker {marker}")
        if frames is not None:
            first, last = frames
            where.append(f"frame {first}" if first == last else f"frames {first}-{last}")
        super().__init__(problem, field=field if field is not None else marker)
        self.args = (": ".join([", ".join(where), problem]) if where else problem,)

    def __str__(self) -> str:
        return str(self.args[0])
