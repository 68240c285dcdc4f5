"""Capture files (C3D, TRC) of whole swings: read, map, orient, segment (docs/capture.md).

``import_capture(data)`` turns a file's bytes into a :class:`Capture`, whose ``recording``
is the downswing a fit takes; ``sniff(data)`` tells the formats apart by content.
"""

from sim.capture.capture import (
    HUB_LIFT,
    T_TOP_WINDOW,
    Capture,
    fit_capture,
    import_capture,
    read_markers,
)
from sim.capture.errors import CaptureError
from sim.capture.mapping import BUILT_IN, Handedness, MarkerMap
from sim.capture.markers import MarkerData
from sim.capture.segment import Segmentation
from sim.capture.sniff import sniff

__all__ = [
    "BUILT_IN",
    "HUB_LIFT",
    "T_TOP_WINDOW",
    "Capture",
    "CaptureError",
    "Handedness",
    "MarkerData",
    "MarkerMap",
    "Segmentation",
    "fit_capture",
    "import_capture",
    "read_markers",
    "sniff",
]
