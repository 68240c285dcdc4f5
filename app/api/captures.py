"""Capture files (C3D, TRC) through the upload route: the form fields that steer their import,
and the import itself (:func:`sim.capture.import_capture`), every problem a one-line 422.

The upload form's ``file`` is told apart by its content (:func:`sim.capture.sniff`), never by
its name: a C3D or TRC file is imported whole (markers mapped, axes and hand read off the swing,
the downswing segmented, the swing plane fitted), and the swing stores the downswing a fit takes
beside the whole capture; a CSV is read as before.  This runs where the rest of the upload is
read: in the thread pool, or for a large body in a reader process (:mod:`app.api.uploads`), so a
coach's saved mappings come in as data (:func:`app.crud.mapping_choices`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pydantic import TypeAdapter, ValidationError

from app.api.bodies import FORM_BLANKS, FilePart
from app.api.errors import invalid
from app.schemas import MappingName

if TYPE_CHECKING:
    from sim.capture import Capture, Handedness

CAPTURE_FIELDS = ("mapping", "left_handed", "units", "up_axis", "stated_speed", "stated_s")
_TRUE, _FALSE = ("true", "on", "1", "yes"), ("false", "off", "0", "no")
UP_AXES = ("x", "y", "z", "-x", "-y", "-z", "+x", "+y", "+z")
UNITS = ("mm", "cm", "m")
FORM_PROPERTIES: dict[str, Any] = {
    "mapping": {
        **TypeAdapter(MappingName).json_schema(),
        "description": "C3D/TRC only: marker mapping, a built-in (plug-in-gait, motive, opensim, "
        "gears, hands-club) or the id or name of one of the coach's (/mappings); default the one "
        "the file's maker names, else the first built-in that fits",
    },
    "left_handed": {
        "type": "boolean",
        "description": "C3D/TRC only: the golfer swings left-handed (true) or right-handed "
        "(false); default read off the swing",
    },
    "units": {
        "type": "string",
        "enum": list(UNITS),
        "description": "C3D/TRC only: the file's length unit; default the file's own",
    },
    "up_axis": {
        "type": "string",
        "enum": list(UP_AXES),
        "description": "C3D/TRC only: the lab's vertical axis; default read off the swing",
    },
    "stated_speed": {
        "type": "number",
        "exclusiveMinimum": 0,
        "maximum": 100,
        "description": "C3D/TRC only: a club-head speed another instrument measured (m/s, a "
        "launch monitor's): the fit's head speed is shown beside it",
    },
    "stated_s": {
        "type": "number",
        "minimum": 0,
        "description": "C3D/TRC only: the instant stated_speed applies to (s from the first "
        "frame); default impact",
    },
}
#: sim's names for the fields (sim.capture.import_capture), where they differ.
_SIM_FIELDS = {"t_stated": "stated_s"}


@dataclass(frozen=True)
class CaptureOptions:
    """What the form says about a capture's import (None: read it off the file)."""

    mapping: str | None = None
    left_handed: bool | None = None
    units: str | None = None
    up_axis: str | None = None
    stated_speed: float | None = None
    stated_s: float | None = None

    def given(self) -> list[str]:
        return [name for name in CAPTURE_FIELDS if getattr(self, name) is not None]


def pop_options(form: dict[str, str | FilePart]) -> CaptureOptions:
    """Take the capture fields out of a parsed form (a blank field is not given), or a 422
    naming the field."""
    values: dict[str, str] = {}
    for name in CAPTURE_FIELDS:
        value = form.pop(name, None)
        if isinstance(value, FilePart):
            raise invalid(("body", name), "a text field, not a file")
        if value is not None and value.strip(FORM_BLANKS):
            values[name] = value.strip(FORM_BLANKS)
    handed = values.get("left_handed")
    if handed is not None and handed.lower() not in _TRUE + _FALSE:
        raise invalid(("body", "left_handed"), "expected true or false", "bool_parsing")
    for name, allowed in (("units", UNITS), ("up_axis", UP_AXES)):
        if name in values and values[name].lower() not in allowed:
            raise invalid(("body", name), f"expected one of {', '.join(allowed)}", "enum")
    mapping = values.get("mapping")
    if mapping is not None:
        try:
            TypeAdapter(MappingName).validate_python(mapping)
        except ValidationError as exc:
            raise invalid(("body", "mapping"), exc.errors()[0]["msg"]) from None
    numbers = {name: _number(name, values.get(name)) for name in ("stated_speed", "stated_s")}
    return CaptureOptions(
        mapping=mapping,
        left_handed=None if handed is None else handed.lower() in _TRUE,
        units=values["units"].lower() if "units" in values else None,
        up_axis=values["up_axis"].lower() if "up_axis" in values else None,
        **numbers,
    )


def _number(name: str, value: str | None) -> float | None:
    """A form's number field, or a 422 naming it."""
    if value is None:
        return None
    try:
        number = TypeAdapter(float).validate_python(value)
    except ValidationError as exc:
        raise invalid(("body", name), exc.errors()[0]["msg"], "float_parsing") from None
    if not math.isfinite(number):
        raise invalid(("body", name), "expected a finite number", "finite_number")
    return number


def is_capture(content: bytes) -> bool:
    """Whether a file is a C3D or TRC capture, by its content.  Anything else goes on to the
    CSV reader, whose errors name the row and column (as before captures were taken)."""
    from sim.capture import CaptureError, sniff

    try:
        return sniff(content) in ("c3d", "trc")
    except CaptureError:
        return False


def read_capture(
    content: bytes, options: CaptureOptions, mappings: Mapping[str, dict[str, Any]]
) -> Capture:
    """Import a whole capture; ``mappings`` the coach's saved ones by id and name."""
    from sim.capture import BUILT_IN, CaptureError, MarkerMap, import_capture

    mapping: MarkerMap | str | None = None
    if options.mapping is not None:
        if options.mapping in mappings:
            try:
                mapping = MarkerMap.from_json(mappings[options.mapping])
            except CaptureError as exc:
                raise invalid(("body", "mapping"), str(exc), "mapping") from None
        elif options.mapping in BUILT_IN:
            mapping = options.mapping
        else:
            known = ", ".join([*BUILT_IN, *sorted(k for k in mappings if not k.isdigit())])
            raise invalid(
                ("body", "mapping"),
                f"no mapping {options.mapping!r} (the coach's ids, or one of: {known})",
                "mapping",
            )
    handedness: Handedness | None = None
    if options.left_handed is not None:
        handedness = "left" if options.left_handed else "right"
    try:
        return import_capture(
            content,
            mapping,
            handedness,
            up_axis=options.up_axis,
            units=options.units,
            stated_speed=options.stated_speed,
            t_stated=options.stated_s,
        )
    except CaptureError as exc:
        form_field = _SIM_FIELDS.get(exc.field or "", exc.field)
        if form_field in ("stated_speed", "stated_s"):
            raise invalid(("body", form_field), str(exc), "capture", field=form_field) from None
        raise invalid(("body", "file"), str(exc), "capture", field=exc.field) from None
    except (ValueError, TypeError, KeyError, IndexError, OverflowError) as exc:
        # A file sim did not foresee: still the upload's fault, and still a 4xx.
        raise invalid(("body", "file"), f"not a readable capture: {exc}", "capture") from None
