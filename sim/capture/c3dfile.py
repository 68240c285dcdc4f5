"""C3D files through the ``c3d`` library (py-c3d, pure Python).

Why this library and not ``ezc3d``: both install here from PyPI and read a 1500-frame,
40-marker file in the same ~30 ms, but ezc3d is C++ and, fed byte-flipped files, crashed its
process (segmentation fault) on 2 of 40 and hung on 1; py-c3d raised a Python exception on
every one.  An upload service must answer a corrupt file with an error, not lose a worker.
py-c3d also reads from memory (an upload needs no temporary file) and its writer makes the
test files.

Every failure is a one-line :class:`CaptureError`: truncated files (fewer frame bytes than
the header promises), corrupt header or parameter sections, unknown units, a frame rate no
capture system records at, a file without markers.  Missing markers (residual word −1, the
C3D convention, or all three coordinates exactly zero, as some systems write) become NaN.
"""

from __future__ import annotations

import io
import warnings

import numpy as np

from sim.capture.errors import CaptureError
from sim.capture.markers import MAX_FRAMES, MAX_MARKERS, MarkerData, check_rate, unit_scale

HEADER_BYTES = 512
#: Second byte of every C3D file (the header's "key", 0x50).
MAGIC = 0x50


def read_c3d(data: bytes, units: str | None = None) -> MarkerData:
    """Read a C3D file's markers; ``units`` overrides the file's POINT:UNITS."""
    import c3d  # type: ignore[import-untyped]

    if len(data) < HEADER_BYTES:
        raise CaptureError(
            f"truncated C3D: {len(data)} bytes, shorter than its {HEADER_BYTES}-byte header",
            field="header",
        )
    if data[1] != MAGIC:
        raise CaptureError(
            f"not a C3D file: header key {data[1]:#04x}, expected {MAGIC:#04x}", field="header"
        )
    start = (data[0] - 1) * HEADER_BYTES
    if data[0] < 2 or len(data) < start + 4:
        raise CaptureError(
            f"truncated C3D: the parameter section starts at byte {start}, the file has "
            f"{len(data)}",
            field="header",
        )
    end = start + data[start + 2] * HEADER_BYTES
    if len(data) < end:
        raise CaptureError(
            f"truncated C3D: the parameter section runs to byte {end}, the file has {len(data)}",
            field="parameters",
        )
    with warnings.catch_warnings():
        # The library warns about oddities it reads past; every one that matters is checked.
        warnings.simplefilter("ignore")
        try:
            reader = c3d.Reader(io.BytesIO(data))
        # The library signals a corrupt header or parameter section with whatever its parsing
        # hit (struct.error, ValueError, IndexError, AssertionError, KeyError ...): all of them
        # mean "not a readable C3D" and become the one-line error.
        except Exception as exc:  # noqa: BLE001
            raise CaptureError(
                f"corrupt C3D header or parameter section ({type(exc).__name__}: {exc})",
                field="parameters",
            ) from None
        n_markers = int(reader.point_used)
        if n_markers == 0:
            raise CaptureError("the file has no markers (POINT:USED is 0)", field="POINT:USED")
        if n_markers > MAX_MARKERS:
            raise CaptureError(
                f"{n_markers} markers, more than the {MAX_MARKERS} allowed", field="POINT:USED"
            )
        rate = check_rate(float(reader.point_rate), "POINT:RATE")
        labels = _labels(reader, n_markers)
        scale = unit_scale(units if units is not None else _units(reader), "POINT:UNITS")
        first = int(reader.first_frame)
        n_frames = int(reader.last_frame) - first + 1
        if not 0 < n_frames <= MAX_FRAMES:
            raise CaptureError(
                f"{n_frames} frames (1 to {MAX_FRAMES} allowed)", field="POINT:FRAMES"
            )
        word = 4 if reader.point_scale < 0 else 2
        per_frame = word * (4 * n_markers + int(reader.analog_used) * int(reader.analog_per_frame))
        start = (int(reader.header.data_block) - 1) * HEADER_BYTES
        held = max(0, len(data) - start) // per_frame
        if held < n_frames:
            raise CaptureError(
                f"truncated C3D: the header promises {n_frames} frames, the file holds {held}",
                frames=(first + held, first + n_frames - 1),
            )
        try:
            frames = [p for _, p, _ in reader.read_frames(copy=True)]
        except Exception as exc:  # noqa: BLE001 - as above: corrupt data blocks
            raise CaptureError(
                f"corrupt C3D data ({type(exc).__name__}: {exc})", field="data"
            ) from None
    if len(frames) != n_frames:
        raise CaptureError(
            f"truncated C3D: the header promises {n_frames} frames, the file holds {len(frames)}",
            frames=(first + len(frames), first + n_frames - 1),
        )
    block = np.stack(frames).astype(np.float64)
    xyz = block[:, :, :3] * scale
    missing = (block[:, :, 3] < 0) | (xyz == 0.0).all(axis=2) | ~np.isfinite(xyz).all(axis=2)
    xyz[missing] = np.nan
    return MarkerData(
        labels=labels,
        rate=rate,
        points=xyz,
        first_frame=first,
        units=(units or _units(reader)).strip(),
        source="c3d",
    )


def _labels(reader: object, n_markers: int) -> tuple[str, ...]:
    try:
        labels = [str(s).strip() for s in reader.point_labels]  # type: ignore[attr-defined]
    except Exception as exc:  # noqa: BLE001 - a malformed LABELS parameter, whatever it raised
        raise CaptureError(
            f"unreadable marker labels ({type(exc).__name__})", field="POINT:LABELS"
        ) from None
    if len(labels) < n_markers:
        raise CaptureError(f"{len(labels)} labels for {n_markers} markers", field="POINT:LABELS")
    labels = labels[:n_markers]
    # Unlabelled markers get the name a lab's software shows for them.
    labels = [label or f"*{i + 1}" for i, label in enumerate(labels)]
    seen: dict[str, int] = {}
    for i, label in enumerate(labels):
        if label in seen:
            raise CaptureError(
                f"label {label!r} names markers {seen[label] + 1} and {i + 1}",
                field="POINT:LABELS",
            )
        seen[label] = i
    return tuple(labels)


def _units(reader: object) -> str:
    param = reader.get("POINT:UNITS")  # type: ignore[attr-defined]
    if param is None:
        return "mm"  # the C3D default: every system that omits the parameter writes mm
    try:
        return str(param.string_value).strip() or "mm"
    except Exception as exc:  # noqa: BLE001 - a malformed UNITS parameter
        raise CaptureError(
            f"unreadable units ({type(exc).__name__})", field="POINT:UNITS"
        ) from None
