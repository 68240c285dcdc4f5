"""Real captures and the import's new parts through the service, on both databases: the GEARS
export and the hands-and-club TRC uploaded with no mapping (what was dropped, filled and found
shown by GET /swings/{id}/capture), marker mappings with per-frame stand-ins stored and
validated by POST and PATCH /mappings, and hypothesis fuzzing of mappings and gaps through the
upload route: 201 or a 4xx, and nothing stored on a 4xx."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from app.api.bodies import FORM_BLANKS
from tests.service.test_captures import refused, upload

DATA = Path(__file__).parent.parent / "data"
GEARS = DATA / "gears_tour_average_iron.c3d"
NEAL = DATA / "neal_TW_wiffle.trc"

STAND_INS = {
    "name": "gears by hand",
    "left_wrist": ["LWristTop"],
    "right_wrist": ["RWristTop"],
    "left_shoulder": "LShoulderTop>LShoulderBack>BackLeft>BackTop",
    "right_shoulder": "RShoulderTop>RShoulderBack>BackRight>BackTop",
    "club": ["Marker_3:3:1", "Marker_2:2:1"],
}


@pytest.fixture
def coach(backend_api):
    token = backend_api.coach()
    return backend_api, token, backend_api.golfer(token)["id"]


def test_the_real_captures_upload_with_no_mapping(coach):
    api, token, golfer_id = coach
    r = upload(api, token, golfer_id, GEARS.read_bytes(), name="iron.c3d")
    assert r.status_code == 201, r.text[:500]
    cap = api.request("GET", f"/swings/{r.json()['id']}/capture", token).json()
    assert cap["mapping"] == "gears"
    assert [p["label"] for p in cap["dropped"]["points"]] == [
        "Marker_0:0:0",
        "Uname*36",
        "Uname*37",
        "pelvis",
    ]
    filled = {f["label"]: f for f in cap["filled"]}
    assert filled["RShoulderTop"]["frames"] == [[1, 562]]
    assert filled["RShoulderTop"]["from"][0] == "RShoulderBack"
    assert cap["club_found"]["shaft"] == ["Marker_3:3:1", "Marker_3:3:2", "Marker_3:3:3"]
    assert cap["hub_estimate"] is None and cap["dropped"]["fitted_samples"] == 0

    meta = json.loads((DATA / "neal_TW_wiffle.json").read_text())
    r = upload(api, token, golfer_id, NEAL.read_bytes(), name="neal.trc")
    assert r.status_code == 201, r.text[:500]
    cap = api.request("GET", f"/swings/{r.json()['id']}/capture", token).json()
    assert cap["mapping"] == "hands-club"
    assert abs(cap["segmentation"]["t_impact"] - meta["events_s"]["I"]) < 0.005
    assert cap["hub_estimate"]["sigma_mm"][0] > 0 and cap["filled"] == []
    detail = api.request("GET", f"/swings/{r.json()['id']}", token).json()
    assert "shoulder_y" not in detail["recording"] or detail["recording"]["shoulder_y"] is None


def test_mappings_with_stand_ins_are_stored_validated_and_used(coach):
    api, token, golfer_id = coach
    r = api.request("POST", "/mappings", token, json=STAND_INS)
    assert r.status_code == 201, r.text
    mapping = r.json()
    assert mapping["mapping"]["right_shoulder"] == STAND_INS["right_shoulder"]
    path = f"/mappings/{mapping['id']}"
    changed = api.request(
        "PATCH", path, token, json={"right_shoulder": "RShoulderTop>RShoulderBack"}
    )
    assert changed.status_code == 200 and changed.json()["mapping"]["right_shoulder"] == (
        "RShoulderTop>RShoulderBack"
    )
    before = api.rows()
    for bad in ("RShoulderTop>", ">RShoulderBack", "A>>B", "A>_", "A>b:"):
        body = {**STAND_INS, "name": "bad", "right_shoulder": bad}
        assert api.request("POST", "/mappings", token, json=body).status_code == 422, bad
        assert api.request("PATCH", path, token, json={"left_shoulder": bad}).status_code == 422
    assert api.rows() == before
    r = upload(api, token, golfer_id, GEARS.read_bytes(), mapping="gears by hand")
    assert r.status_code == 201, r.text[:500]
    cap = api.request("GET", f"/swings/{r.json()['id']}/capture", token).json()
    assert cap["labels_used"]["club"] == ["Marker_3:3:1", "Marker_2:2:1"]
    assert cap["labels_used"]["stand_ins"]["RShoulderTop"] == ["RShoulderBack"]
    # One stand-in: the offset, not a rigid fit.
    fill = next(f for f in cap["filled"] if f["label"] == "RShoulderTop")
    assert fill["how"] == "offset from RShoulderBack"
    # A club found by its motion: left out of the mapping, its face offset estimated.
    motion = {k: v for k, v in STAND_INS.items() if k != "club"} | {"name": "by motion"}
    assert api.request("POST", "/mappings", token, json=motion).status_code == 201
    r = upload(api, token, golfer_id, GEARS.read_bytes(), mapping="by motion")
    cap = api.request("GET", f"/swings/{r.json()['id']}/capture", token).json()
    assert "estimated at address" in cap["club_found"]["face_reason"]
    assert "lacks Nope" in refused(
        api,
        token,
        golfer_id,
        GEARS.read_bytes(),
        mapping=api.request(
            "POST", "/mappings", token, json={**STAND_INS, "name": "n", "club": ["Nope"]}
        ).json()["name"],
    )


# -- hypothesis ------------------------------------------------------------------------------------
GEARS_LABELS = [
    "LWristTop",
    "RWristTop",
    "LShoulderTop",
    "RShoulderTop",
    "LShoulderBack",
    "RShoulderBack",
    "BackTop",
    "BackLeft",
    "BackRight",
    "Marker_2:2:1",
    "Marker_3:3:1",
    "Marker_0:0:0",
    "pelvis",
    "1",
    "lwrist top",
    "Nope",
]


@st.composite
def labels(draw) -> str:
    """A slot's label: file labels (some inexact, some absent), | alternatives and > stand-ins."""
    chain = draw(
        st.lists(
            st.lists(st.sampled_from(GEARS_LABELS), min_size=1, max_size=2).map("|".join),
            min_size=1,
            max_size=4,
        )
    )
    return ">".join(chain)


@st.composite
def mappings(draw) -> dict:
    """Mappings near the GEARS file's labels: the lead wrist mostly there, stand-ins anywhere."""
    body: dict = {"name": "fuzz"}
    if draw(st.integers(0, 3)):
        body["left_wrist"] = [
            draw(st.sampled_from(["LWristTop", "lwrist_top", "LWristTop>RWristTop"]))
        ]
    for slot in ("right_wrist", "hub"):
        if draw(st.integers(0, 3)) == 0:
            body[slot] = draw(st.lists(labels(), min_size=1, max_size=2))
    for slot in ("left_shoulder", "right_shoulder"):
        if draw(st.booleans()):
            body[slot] = draw(labels())
    if draw(st.integers(0, 2)) == 0:
        body["club"] = draw(st.lists(labels(), min_size=1, max_size=2))
    if draw(st.booleans()):
        body["face_offset_m"] = draw(st.floats(-0.5, 0.5, allow_nan=False))
    return body


@lru_cache
def gappy_gears(seed: int) -> bytes:
    """The GEARS export with blocks of frames of a few markers occluded."""
    from sim.capture import read_markers
    from sim.capture.markers import MarkerData

    md = read_markers(GEARS.read_bytes())
    rng = np.random.default_rng(seed)
    points = np.array(md.points)
    for _ in range(6):
        m = int(rng.integers(len(md.labels)))
        start = int(rng.integers(md.n_frames))
        points[start : start + int(rng.integers(1, 200)), m] = np.nan
    return MarkerData(md.labels, md.rate, points).to_c3d()


def _stored_whole_or_refused(api, token, golfer_id, data: bytes, form: dict, what: str) -> None:
    before = api.rows()
    u = upload(api, token, golfer_id, data, name="g.c3d", **form)
    assert u.status_code == 201 or 400 <= u.status_code < 500, (u.status_code, u.text[:500])
    event(f"{what} {u.status_code}")
    if u.status_code != 201:
        assert u.json()["detail"] and api.rows() == before, u.text[:500]
        return
    assert api.rows()["SwingCapture"] == before["SwingCapture"] + 1
    cap = api.request("GET", f"/swings/{u.json()['id']}/capture", token)
    assert cap.status_code == 200


@settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(body=mappings(), seed=st.sampled_from([None, 1, 2, 3]))
def test_fuzzed_mappings_and_gaps_through_the_upload_route(target, body, seed):
    """A fuzzed mapping (stored, or refused with nothing stored) names the GEARS file's labels;
    the file, or the file with blocks of frames occluded, is uploaded with it and with the
    built-in GEARS mapping (whose stand-ins fill the gaps)."""
    api, token, golfer_id = target
    before = api.rows()
    r = api.request("POST", "/mappings", token, json=body)
    assert r.status_code in (201, 409, 422), r.text[:500]
    event(f"mapping {r.status_code}")
    data = GEARS.read_bytes() if seed is None else gappy_gears(seed)
    if r.status_code == 201:
        form = {"mapping": str(r.json()["id"])}
        _stored_whole_or_refused(api, token, golfer_id, data, form, "fuzzed mapping")
        api.request("DELETE", f"/mappings/{r.json()['id']}", token)
    else:
        assert api.rows() == before
    _stored_whole_or_refused(api, token, golfer_id, data, {"mapping": "gears"}, "gears")


def _number_text() -> st.SearchStrategy[str]:
    """What a form's number field may hold: numbers of every size and sign, and not numbers."""
    return st.one_of(
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.floats(0.0, 120.0).map(lambda x: f"{x:.3f}"),
        st.integers(-(10**30), 10**30).map(str),
        st.text(max_size=12),
    )


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(speed=st.none() | _number_text(), at=st.none() | _number_text())
def test_fuzzed_stated_speeds_through_the_upload_route(target, speed, at):
    """A stated speed and instant with the hands-and-club TRC: stored as sent (201), or refused
    naming its own field with nothing stored (422)."""
    api, token, golfer_id = target
    form = {k: v for k, v in (("stated_speed", speed), ("stated_s", at)) if v is not None}
    before = api.rows()
    u = upload(api, token, golfer_id, NEAL.read_bytes(), name="n.trc", **form)
    assert u.status_code in (201, 422), (u.status_code, u.text[:500])
    event(f"stated {u.status_code}")
    if u.status_code == 422:
        assert api.rows() == before, u.text[:500]
        (problem,) = u.json()["detail"]
        assert problem["loc"][-1] in ("stated_speed", "stated_s", "file"), problem
        return
    cap = api.request("GET", f"/swings/{u.json()['id']}/capture", token).json()
    for name, value in form.items():
        given = value.strip(FORM_BLANKS)
        assert cap[name] == (float(given) if given else None), (form, cap[name])
