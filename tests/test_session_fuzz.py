"""Property-based fuzzing of the session's parsers: a manifest, its additions and clubs, a body
version.  Whatever JSON comes in, the answer is a session (or club, or additions) or an
InputError that names a field — never another exception."""

from __future__ import annotations

import json
import math
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim.bodies import parse_additions
from sim.clubs import PAPER_DRIVER, parse_club
from sim.models import InputError
from sim.protocols import parse_protocol
from sim.session import from_manifest
from sim.session_fit import identified_start

SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)
JSON: st.SearchStrategy[Any] = st.recursive(
    SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)
KEYS = ("body", "mass_kg", "at_m", "inertia_kgm2")
ADDITION = st.dictionaries(
    st.sampled_from(KEYS + ("x",)),
    SCALARS | st.sampled_from(["shoulders", "grip", "club_head"]),
    max_size=5,
)
RECORDING = {
    "t": [0.01 * i for i in range(20)],
    "shoulder_y": [0.19 * math.cos(-1.5 + 0.07 * i) for i in range(20)],
    "shoulder_z": [0.19 * math.sin(-1.5 + 0.07 * i) for i in range(20)],
}


def swing_entry() -> st.SearchStrategy[dict[str, Any]]:
    return st.fixed_dictionaries(
        {"kind": st.sampled_from(["torso", "torso-arms", "full", "golf"])},
        optional={
            "additions": st.lists(ADDITION, max_size=3) | JSON,
            "club": st.sampled_from([None, "driver", "7-iron"]) | JSON,
            "label": JSON,
            "recording": st.just(RECORDING) | JSON,
            "file": JSON,
        },
    )


MANIFEST = st.fixed_dictionaries(
    {},
    optional={
        "format": st.just("downswing-session") | JSON,
        "version": st.just(1) | JSON,
        "golfer": st.fixed_dictionaries({}, optional={"height_m": SCALARS, "mass_kg": SCALARS})
        | JSON,
        "fixed": st.dictionaries(st.sampled_from(["z1", "M_h", "I_h", "I_s"]), SCALARS) | JSON,
        "clubs": st.dictionaries(st.text(max_size=5), JSON | st.just(PAPER_DRIVER.to_dict()))
        | JSON,
        "swings": st.lists(swing_entry(), max_size=3) | JSON,
    },
)


def named(exc: InputError, prefix: str = "") -> None:
    assert exc.field is None or (isinstance(exc.field, str) and str(exc).startswith(exc.field))
    assert exc.problem and "Traceback" not in str(exc)
    if prefix:
        assert exc.field is not None and exc.field.startswith(prefix)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(MANIFEST)
def test_manifest_parser_never_crashes(manifest: dict[str, Any]) -> None:
    for value in (manifest, json.dumps(manifest, allow_nan=True)):
        try:
            session = from_manifest(value)
        except InputError as exc:
            named(exc)
        else:
            assert session.swings


@settings(max_examples=300, deadline=None)
@given(JSON | st.lists(ADDITION, max_size=4), st.sampled_from(["torso", "torso-arms", "full"]))
def test_additions_parser(value: Any, kind: str) -> None:
    try:
        out = parse_additions(value, kind)
    except InputError as exc:
        named(exc, "additions")
    else:
        assert all(a.mass_kg >= 0 and a.at_m >= 0 for a in out)


@settings(max_examples=300, deadline=None)
@given(JSON | st.dictionaries(st.sampled_from(list(PAPER_DRIVER.to_dict())), SCALARS))
def test_club_parser(value: Any) -> None:
    try:
        parse_club(value)
    except InputError as exc:
        named(exc)


@settings(max_examples=200, deadline=None)
@given(JSON)
def test_protocol_and_body_version_parsers(value: Any) -> None:
    for parse in (parse_protocol, identified_start):
        try:
            parse(value)
        except InputError as exc:
            named(exc)
