"""Tests for sim.recording: reading, validation, the 3-D plane fit and arm/club angles."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.recording import MAX_COLUMNS, MAX_SAMPLES, Recording, RecordingError

PHI = 0.6109  # plane inclination to the vertical used for the 3-D fits (35 deg)


def direction(theta):
    """Project angle convention: (sin θ, -cos θ) in (y, z)."""
    theta = np.asarray(theta, dtype=float)
    return np.stack([np.sin(theta), -np.cos(theta)], axis=-1)


def swing(n=40, shoulder=True, arm=0.72, club=1.10, shoulder_r=0.2, dt=0.01):
    """A plausible shoulder-arm-club downswing: Table 1's top-of-backswing angles to impact."""
    s = np.linspace(0.0, 1.0, n)
    theta_s = -np.pi / 2 + (np.pi / 2) * s  # shoulders turn 90 deg back to square
    theta_a = -2.792 + 3.0 * s**2
    theta_c = theta_a - 2.242 * (1.0 - s**3)  # wrist cock held, then released
    sh = shoulder_r * direction(theta_s)
    wrist = (sh if shoulder else 0.0) + arm * direction(theta_a)
    return Recording(
        t=dt * np.arange(n),
        wrist=wrist,
        club=wrist + club * direction(theta_c),
        shoulder=sh if shoulder else None,
    )


def csv_rows(rec: Recording) -> list[str]:
    return rec.to_csv().splitlines()


def raises(fn, row, field):
    with pytest.raises(RecordingError) as info:
        fn()
    err = info.value
    assert (err.row, err.field) == (row, field), str(err)
    if row is not None:
        assert f"row {row}" in str(err)
    if field is not None:
        assert f"column {field}" in str(err)
    return err


# -- round trips -------------------------------------------------------------------------


@pytest.mark.parametrize("with_shoulder", [True, False])
def test_csv_round_trip_is_exact(with_shoulder):
    rec = swing(shoulder=with_shoulder)
    back = Recording.from_csv(rec.to_csv())
    # repr floats are the shortest strings that read back to the same double: exact.
    for name in ("t", "wrist", "club", "shoulder"):
        a, b = getattr(rec, name), getattr(back, name)
        assert (a is None and b is None) or np.array_equal(a, b)
    assert csv_rows(rec)[0] == "t,wrist_y,wrist_z,club_y,club_z" + (
        ",shoulder_y,shoulder_z" if with_shoulder else ""
    )


def test_csv_columns_in_any_order_and_whitespace():
    rec = swing()
    rows = [r.split(",") for r in csv_rows(rec)]
    order = [6, 3, 0, 5, 1, 4, 2]
    text = "\r\n".join(" , ".join(row[i] for i in order) for row in rows) + "\r\n\r\n"
    back = Recording.from_csv(text)
    assert np.array_equal(back.club, rec.club) and np.array_equal(back.shoulder, rec.shoulder)


def test_json_round_trip_dict_and_string():
    rec = swing()
    obj = rec.to_json()
    assert set(obj) == {"t", "wrist_y", "wrist_z", "club_y", "club_z", "shoulder_y", "shoulder_z"}
    for back in (Recording.from_json(obj), Recording.from_json(json.dumps(obj))):
        assert np.array_equal(back.wrist, rec.wrist) and np.array_equal(back.t, rec.t)
        assert np.array_equal(back.shoulder, rec.shoulder)
        assert back.phi is None and back.plane_residual_mm is None


def test_json_carries_plane_fit_scalars():
    rec = Recording.from_markers_3d(*planar_markers()[:3], hub=planar_markers()[4])
    back = Recording.from_json(json.loads(json.dumps(rec.to_json())))
    assert back.phi == rec.phi and back.plane_residual_mm == rec.plane_residual_mm


def test_arrays_are_read_only_float64():
    rec = swing()
    for a in (rec.t, rec.wrist, rec.club, rec.shoulder):
        assert a.dtype == np.float64 and not a.flags.writeable
    with pytest.raises(ValueError):
        rec.wrist[0, 0] = 1.0
    assert rec.n == 40 and rec.dt == pytest.approx(0.01, rel=1e-12)


def test_with_noise_is_seeded_and_leaves_the_original():
    rec = swing(n=400, dt=0.002)
    a, b = rec.with_noise(0.003, seed=1), rec.with_noise(0.003, seed=1)
    assert np.array_equal(a.club, b.club)
    assert not np.array_equal(a.club, rec.with_noise(0.003, seed=2).club)
    d = np.concatenate(
        [
            (a.wrist - rec.wrist).ravel(),
            (a.club - rec.club).ravel(),
            (a.shoulder - rec.shoulder).ravel(),
        ]
    )
    # 2400 normal draws: the sample sd is within 3 % (about 2 standard errors) of sigma.
    assert np.std(d) == pytest.approx(0.003, rel=0.03)
    assert np.array_equal(a.t, rec.t) and rec.wrist.flags.writeable is False


# -- validation --------------------------------------------------------------------------


def edit_csv(rec: Recording, row: int, column: str, value: str) -> str:
    lines = csv_rows(rec)
    header = lines[0].split(",")
    cells = lines[row].split(",")
    cells[header.index(column)] = value
    lines[row] = ",".join(cells)
    return "\n".join(lines)


def test_non_number_names_row_and_column():
    text = edit_csv(swing(), 7, "club_z", "abc")
    err = raises(lambda: Recording.from_csv(text), 7, "club_z")
    assert str(err) == "row 7, column club_z: 'abc' is not a number"


@pytest.mark.parametrize("value", ["nan", "inf", "-Infinity"])
def test_non_finite_csv_value(value):
    text = edit_csv(swing(), 3, "wrist_y", value)
    raises(lambda: Recording.from_csv(text), 3, "wrist_y")


def test_missing_unknown_duplicate_and_half_pair_columns():
    lines = csv_rows(swing())

    def with_header(header):
        return "\n".join(
            [header] + [",".join(r.split(",")[: len(header.split(","))]) for r in lines[1:]]
        )

    raises(lambda: Recording.from_csv(with_header("t,wrist_y,wrist_z,club_y")), None, "club_z")
    err = raises(
        lambda: Recording.from_csv(with_header("t,wrist_y,wrist_z,club_y,club_z,elbow_y,elbow_z")),
        None,
        "elbow_y, elbow_z",
    )
    assert "unknown" in str(err)
    raises(
        lambda: Recording.from_csv(with_header("t,wrist_y,wrist_z,club_y,club_z,shoulder_y")),
        None,
        "shoulder_z",
    )
    duplicate = with_header("t,wrist_y,wrist_z,club_y,club_y")
    raises(lambda: Recording.from_csv(duplicate), None, "club_y")
    raises(lambda: Recording.from_csv(""), None, None)


def test_short_csv_row():
    lines = csv_rows(swing())
    lines[5] = ",".join(lines[5].split(",")[:4])
    raises(lambda: Recording.from_csv("\n".join(lines)), 5, "club_z")


def test_json_errors():
    obj = swing().to_json()
    short = dict(obj, club_z=obj["club_z"][:-3])
    raises(lambda: Recording.from_json(short), 38, "club_z")  # t has 40 samples
    bad = dict(obj, wrist_z=obj["wrist_z"][:9] + ["1.0"] + obj["wrist_z"][10:])
    raises(lambda: Recording.from_json(bad), 10, "wrist_z")
    boolean = dict(obj, t=[True] + obj["t"][1:])
    raises(lambda: Recording.from_json(boolean), 1, "t")
    inf = dict(obj, club_y=obj["club_y"][:4] + [float("inf")] + obj["club_y"][5:])
    raises(lambda: Recording.from_json(inf), 5, "club_y")
    raises(lambda: Recording.from_json(dict(obj, speed=[1.0] * 40)), None, "speed")
    raises(lambda: Recording.from_json({k: v for k, v in obj.items() if k != "t"}), None, "t")
    raises(lambda: Recording.from_json(dict(obj, phi=2.0)), None, "phi")  # beyond horizontal
    raises(lambda: Recording.from_json(dict(obj, phi="0.6")), None, "phi")
    raises(lambda: Recording.from_json("{not json"), None, None)
    raises(lambda: Recording.from_json("[1, 2]"), None, None)


def test_time_must_strictly_increase():
    rec = swing()
    text = edit_csv(rec, 12, "t", repr(float(rec.t[10])))  # row 12 repeats row 11's time
    err = raises(lambda: Recording.from_csv(text), 12, "t")
    assert "increase" in str(err)


def test_irregular_spacing():
    rec = swing()
    # Row 20 late by 1.5 ms: 15 % of the 10 ms spacing, beyond the 10 % allowed.
    text = edit_csv(rec, 20, "t", repr(float(rec.t[19] + 0.0015)))
    raises(lambda: Recording.from_csv(text), 20, "t")
    # 0.5 ms (5 %) of clock jitter is accepted.
    Recording.from_csv(edit_csv(rec, 20, "t", repr(float(rec.t[19] + 0.0005))))


def test_too_few_samples():
    raises(lambda: swing(n=7), None, "t")
    empty = {name: [] for name in ("t", "wrist_y", "wrist_z", "club_y", "club_z")}
    raises(lambda: Recording.from_json(empty), None, "t")
    raises(lambda: Recording.from_csv("t,wrist_y,wrist_z,club_y,club_z\n"), None, "t")
    assert swing(n=8, dt=0.015).n == 8


def test_size_guard():
    text = "t,wrist_y,wrist_z,club_y,club_z\n" + "0,0,0,0,0\n" * (MAX_SAMPLES + 1)
    err = raises(lambda: Recording.from_csv(text), None, None)
    assert "100000" in str(err)


def test_error_payload_is_plain_python():
    # Every error reaches JSON payloads: numpy indices must not leak into row.
    err = RecordingError("late sample", row=np.int64(12), field=np.str_("t"))
    assert type(err.row) is int and type(err.field) is str and type(err.problem) is str
    assert json.dumps({"row": err.row, "field": err.field}) == '{"row": 12, "field": "t"}'
    rec = swing()
    for row, value in ((12, rec.t[10]), (20, rec.t[19] + 0.0015), (40, rec.t[0])):
        text = edit_csv(rec, row, "t", repr(float(value)))  # duplicate, late, time going back
        err = raises(lambda: Recording.from_csv(text), row, "t")  # noqa: B023
        assert type(err.row) is int


@pytest.mark.parametrize(
    "value",
    [
        "\u0660.\u0660\u0661",  # Arabic-Indic 0.01
        "\uff10.\uff10\uff11",  # full-width 0.01
        "\u0967",  # Devanagari 1
        "1_000",
        "0x10",
        "1.0.0",
    ],
)
def test_csv_numbers_are_ascii_decimals(value):
    """(An empty cell is a gap, not a bad number: tests/test_capture.py.)"""
    text = edit_csv(swing(), 4, "club_y", value)
    err = raises(lambda: Recording.from_csv(text), 4, "club_y")
    assert "is not a number" in str(err)
    if not value.isascii():
        assert "ASCII digits" in str(err)


def test_csv_accepts_every_ascii_number_spelling():
    rec = swing()
    for value in ("+0.5", "5e-1", ".5", "5.E-1", " 0.5\t"):
        back = Recording.from_csv(edit_csv(rec, 4, "club_y", value))
        assert back.club[3, 0] == 0.5


def test_wide_header_is_refused_linearly_with_a_bounded_message():
    names = ",".join(f"x{i}" for i in range(100_000))
    err = raises(
        lambda: Recording.from_csv(f"t,wrist_y,wrist_z,club_y,club_z,{names}\n"), None, None
    )
    assert f"{MAX_COLUMNS} columns" in str(err)
    duplicates = "t,wrist_y,wrist_z,club_y,club_z" + ",t" * (MAX_COLUMNS - 10)
    err = raises(lambda: Recording.from_csv(duplicates + "\n"), None, "t")
    unknown = ",".join(f"{'q' * 1000}{i}" for i in range(MAX_COLUMNS - 10))
    with pytest.raises(RecordingError, match="unknown columns") as info:
        Recording.from_csv(f"t,{unknown}\n")
    assert len(str(info.value)) < 600 and str(info.value).endswith("and 241 more")
    with pytest.raises(RecordingError, match="columns, more than"):
        Recording.from_json({f"k{i}": [] for i in range(MAX_COLUMNS + 1)})


def test_time_axis_must_be_a_downswing():
    rec = swing()
    arrays = dict(wrist=rec.wrist, club=rec.club, shoulder=rec.shoulder)
    n = rec.n
    for t, row, words in [
        (3600.0 * np.arange(n), None, "Hz"),  # an hour apart
        (1e-300 * np.arange(n), None, "Hz"),
        (np.r_[-1e308, 0.01 * np.arange(1, n - 1), 1e308], 1, "first sample"),  # +-1e308
        (np.r_[0.01 * np.arange(n - 1), 1e308], n, "spacing"),
        (0.03 * np.arange(n), None, "Hz"),  # 33 Hz: below 50 Hz
        (5e-5 * np.arange(n), None, "Hz"),  # 20 kHz
        (0.002 * np.arange(n), None, "lasts"),  # 0.078 s
        (0.02 * np.arange(n), None, "lasts"),  # 0.78 s is fine ...
        (100.0 + 0.01 * np.arange(n), 1, "first sample"),  # ... a clock not reset is not
    ]:
        if words == "lasts" and 0.1 <= t[-1] - t[0] <= 1.5:
            Recording(t=t, **arrays)
            continue
        err = raises(lambda: Recording(t=t, **arrays), row, "t")  # noqa: B023
        assert words in str(err)
    slow = swing(n=200, dt=0.007)
    t = 0.008 * np.arange(200)  # 1.59 s
    err = raises(lambda: Recording(t=t, wrist=slow.wrist, club=slow.club), None, "t")
    assert "lasts" in str(err)
    Recording(t=-1.0 + 0.01 * np.arange(n), **arrays)  # a recording may start before the top


def with_row(rec: Recording, row: int, **points) -> Recording:
    """Copy of ``rec`` with sample ``row`` (1-based) of the named arrays replaced."""
    arrays = {name: np.array(getattr(rec, name)) for name in ("wrist", "club", "shoulder")}
    for name, p in points.items():
        arrays[name][row - 1] = p
    return Recording(t=rec.t, **arrays)


def test_construction_validates_directly():
    rec = swing()
    raises(lambda: Recording(t=rec.t, wrist=rec.wrist[:, :1], club=rec.club), None, "wrist")
    raises(lambda: Recording(t=rec.t, wrist=rec.wrist[:-1], club=rec.club), 40, "wrist")


# Segment bounds: each boundary is tested from both sides, 1 cm in and out, with the whole
# recording at that length so that rigidity is not what trips.
@pytest.mark.parametrize("length, ok", [(0.49, False), (0.51, True), (1.59, True), (1.61, False)])
def test_club_length_bounds(length, ok):
    make = lambda: swing(club=length)  # noqa: E731
    if ok:
        make()
    else:
        raises(make, 1, "club")


@pytest.mark.parametrize("length, ok", [(0.29, False), (0.31, True), (1.29, True), (1.31, False)])
def test_hub_wrist_bounds(length, ok):
    make = lambda: swing(shoulder=False, arm=length)  # noqa: E731
    if ok:
        assert make().shoulder is None
    else:
        raises(make, 1, "wrist")


@pytest.mark.parametrize("length, ok", [(0.39, False), (0.41, True), (1.09, True), (1.11, False)])
def test_arm_length_bounds(length, ok):
    make = lambda: swing(arm=length, shoulder_r=0.05)  # noqa: E731 - keeps |wrist| in bounds
    if ok:
        make()
    else:
        err = raises(make, 1, "wrist")
        assert "shoulder-to-wrist" in str(err)


def test_shoulder_bounds():
    swing(shoulder_r=0.49)
    err = raises(lambda: swing(shoulder_r=0.51), 1, "shoulder")
    assert "n0-to-shoulder" in str(err)


def test_single_sample_outside_bounds_names_its_row():
    rec = swing()
    far = rec.wrist[16] + np.array([1.7, 0.0])
    raises(lambda: with_row(rec, 17, club=far), 17, "club")


def test_non_rigid_club_names_the_row():
    rec = swing(club=1.0)
    # 1.3 m is a possible club but not 30 % longer than the same club 10 ms earlier.
    head = rec.wrist[19] + 1.3 * (rec.club[19] - rec.wrist[19])
    err = raises(lambda: with_row(rec, 20, club=head), 20, "club")
    assert "rigid" in str(err)
    # 20 % spread (within 25 %): accepted, e.g. a noisy shaft marker.
    with_row(rec, 20, club=rec.wrist[19] + 1.2 * (rec.club[19] - rec.wrist[19]))


def test_non_rigid_arm_names_the_row():
    rec = swing()
    wrist = rec.shoulder[29] + 1.3 * (rec.wrist[29] - rec.shoulder[29])
    club = rec.club[29] + (wrist - rec.wrist[29])  # keep the club rigid
    raises(lambda: with_row(rec, 30, wrist=wrist, club=club), 30, "wrist")


# -- 3-D plane fit -----------------------------------------------------------------------


def plane_basis(phi, yaw):
    """Lab unit vectors of in-plane y (horizontal, yaw from lab x) and z (phi from vertical)."""
    y = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    away = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    z = np.cos(phi) * np.array([0.0, 0.0, 1.0]) + np.sin(phi) * away
    return y, z


def planar_markers(phi=PHI, yaw=0.2, hub=(0.3, -1.1, 1.45), n=60):
    """Lab markers of ``swing()`` placed in a plane inclined ``phi``, turned ``yaw`` about
    the vertical and translated so that n0 sits at ``hub``."""
    rec = swing(n=n)
    y, z = plane_basis(phi, yaw)
    hub = np.asarray(hub, dtype=float)
    lab = lambda p: hub + p[:, :1] * y + p[:, 1:] * z  # noqa: E731
    return rec.t, lab(rec.wrist), lab(rec.club), lab(rec.shoulder), hub, rec


def assert_same_in_plane(fit: Recording, rec: Recording, tol: float):
    for name in ("wrist", "club", "shoulder"):
        np.testing.assert_allclose(getattr(fit, name), getattr(rec, name), rtol=0, atol=tol)


def test_plane_fit_recovers_phi_and_coordinates_with_hub():
    t, wrist, club, shoulder, hub, rec = planar_markers()
    fit = Recording.from_markers_3d(t, wrist, club, shoulder, hub)
    # Noise-free: everything is exact up to rounding in an SVD of ~1 m coordinates (1e-15 m),
    # so 1e-9 leaves six orders of margin while catching any axis or sign mistake.
    assert abs(fit.phi - PHI) < 1e-9
    assert fit.plane_residual_mm < 1e-9
    assert_same_in_plane(fit, rec, 1e-9)


def test_plane_fit_origin_from_shoulder_circle():
    t, wrist, club, shoulder, _, rec = planar_markers(yaw=-0.3)
    fit = Recording.from_json(
        {
            "t": t.tolist(),
            "markers": {
                "wrist": wrist.tolist(),
                "club": club.tolist(),
                "shoulder": shoulder.tolist(),
            },
        }
    )
    # The shoulder traces an exact circle about n0, so the algebraic fit is exact (rounding).
    assert abs(fit.phi - PHI) < 1e-9
    assert_same_in_plane(fit, rec, 1e-9)


def test_plane_fit_projects_an_off_plane_hub():
    t, wrist, club, shoulder, hub, rec = planar_markers()
    y, z = plane_basis(PHI, 0.2)
    fit = Recording.from_markers_3d(t, wrist, club, None, hub + 0.07 * np.cross(y, z))
    np.testing.assert_allclose(fit.club, rec.club, rtol=0, atol=1e-9)
    assert fit.shoulder is None


def test_plane_fit_vertical_plane():
    t, wrist, club, shoulder, hub, rec = planar_markers(phi=0.0)
    fit = Recording.from_markers_3d(t, wrist, club, shoulder, hub)
    assert abs(fit.phi) < 1e-9
    assert_same_in_plane(fit, rec, 1e-9)


def test_plane_fit_with_out_of_plane_noise():
    t, wrist, club, shoulder, hub, rec = planar_markers(n=60)
    y, z = plane_basis(PHI, 0.2)
    normal = np.cross(y, z)
    rng = np.random.default_rng(7)
    noisy = [p + rng.normal(0.0, 0.002, (len(p), 1)) * normal for p in (wrist, club, shoulder)]
    fit = Recording.from_markers_3d(t, *noisy, hub)
    # 180 points: the RMS of N normal draws has a relative sd of 1/sqrt(2N) = 5 %, and the
    # fitted plane absorbs 3 of the 180 degrees of freedom (-1 %); 15 % is about 3 sd.
    assert fit.plane_residual_mm == pytest.approx(2.0, rel=0.15)
    # Tilt error ~ sigma / (marker spread ~0.5 m * sqrt(N)) ~ 0.3 mrad; allow 10x.
    assert abs(fit.phi - PHI) < 3e-3
    # Out-of-plane noise barely moves the in-plane coordinates: second order in the tilt
    # plus the tilt times the ~1 m distance from the centroid, ~0.3 mm; allow 3 mm.
    assert_same_in_plane(fit, rec, 3e-3)


def test_plane_fit_needs_hub_or_shoulder():
    t, wrist, club, _, _, _ = planar_markers()
    raises(lambda: Recording.from_markers_3d(t, wrist, club), None, "hub")
    line = np.column_stack([np.linspace(0, 0.2, len(t)), np.zeros(len(t)), np.full(len(t), 1.4)])
    raises(lambda: Recording.from_markers_3d(t, wrist, club, line), None, "hub")


def test_plane_fit_rejects_mislabelled_lab_axes():
    t, wrist, club, shoulder, hub, _ = planar_markers(yaw=np.radians(60))
    raises(lambda: Recording.from_markers_3d(t, wrist, club, shoulder, hub), None, "markers")


def test_plane_fit_rejects_collinear_markers():
    t, *_ = planar_markers()
    n = len(t)
    along = np.linspace(0.0, 1.0, n)[:, None] * np.array([[1.0, 0.0, 0.2]])
    hub = np.array([0.0, 0.0, 1.5])
    wrist = hub + np.array([0.0, 0.0, -0.7]) + 0.0 * along
    club = wrist + np.array([0.0, 0.0, -1.1])
    rng = np.random.default_rng(3)
    noisy = [p + rng.normal(0.0, 0.001, p.shape) for p in (wrist, club)]  # 1 mm of noise
    err = raises(lambda: Recording.from_markers_3d(t, *noisy, hub=hub), None, "markers")
    assert "line" in str(err)


def test_plane_fit_bounds_lab_coordinates_and_reach():
    t, wrist, club, shoulder, hub, _ = planar_markers()
    err = raises(
        lambda: Recording.from_markers_3d(t, 1000 * wrist, 1000 * club, hub=1000 * hub), 1, "wrist"
    )
    assert "millimetres" in str(err)
    raises(lambda: Recording.from_markers_3d(t, wrist, club, hub=[1e300, 0.0, 0.0]), 1, "hub")
    far = club.copy()
    far[9] += 3.0 * np.cross(*plane_basis(PHI, 0.2))  # 3 m out of the plane
    err = raises(lambda: Recording.from_markers_3d(t, wrist, far, shoulder, hub), 10, "club")
    assert "reach" in str(err)


def test_plane_fit_json_errors():
    t, wrist, club, shoulder, hub, _ = planar_markers()
    obj = {
        "t": t.tolist(),
        "markers": {"wrist": wrist.tolist(), "club": club.tolist()},
        "hub": hub.tolist(),
    }
    Recording.from_json(obj)
    raises(lambda: Recording.from_json(dict(obj, markers={"wrist": wrist.tolist()})), None, "club")
    bad = wrist.tolist()
    bad[4] = [0.1, "x", 0.2]
    raises(
        lambda: Recording.from_json(dict(obj, markers={"wrist": bad, "club": club.tolist()})),
        5,
        "wrist",
    )
    raises(lambda: Recording.from_json(dict(obj, hub=[0.0, 1.0])), None, "hub")
    raises(lambda: Recording.from_json(dict(obj, t=obj["t"][:-1])), 60, "wrist")


# -- angles ------------------------------------------------------------------------------


def test_arm_club_angles_known_configuration():
    n = 40
    s = np.linspace(0.0, 1.0, n)
    theta_a = -2.792 + 2.99 * s  # Table 1's start to just past the bottom
    theta_c = theta_a - 2.242 * (1.0 - s)  # full wrist cock released to a straight line
    wrist = 0.9 * direction(theta_a)
    rec = Recording(t=0.01 * np.arange(n), wrist=wrist, club=wrist + 1.1 * direction(theta_c))
    arm, club = rec.arm_club_angles()
    # atan2 of exact sin/cos pairs: rounding only, ~1e-15 rad.
    np.testing.assert_allclose(arm, theta_a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(club, theta_c, rtol=0, atol=1e-12)
    assert arm[0] == pytest.approx(-2.792, abs=1e-12)
    assert club[0] == pytest.approx(-5.034, abs=1e-12)


@pytest.mark.parametrize("start", [-3.3, -2.79, -0.4, 0.3])
def test_arm_angle_branch(start):
    # Branch (-3π/2, π/2]: past-vertical backswings stay negative, a start past the bottom positive.
    theta_a = start + 0.02 * np.arange(10)
    wrist = 0.9 * direction(theta_a)
    rec = Recording(t=0.02 * np.arange(10), wrist=wrist, club=wrist + direction(theta_a - 1.0))
    arm, club = rec.arm_club_angles()
    np.testing.assert_allclose(arm, theta_a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(club - arm, -1.0, rtol=0, atol=1e-12)


# -- properties --------------------------------------------------------------------------


@st.composite
def recordings(draw):
    n = draw(st.integers(8, 200))
    # Any rate from 50 Hz to 10 kHz that keeps the downswing within 0.1-1.5 s.
    dt = draw(st.floats(max(1e-4, 0.1 / (n - 1) * (1 + 1e-9)), min(0.02, 1.5 / (n - 1))))
    t0 = draw(st.floats(-1.0, 1.0))
    angle = st.floats(-10.0, 10.0)
    theta_a = np.array(draw(st.lists(angle, min_size=n, max_size=n)))
    theta_c = np.array(draw(st.lists(angle, min_size=n, max_size=n)))
    arm = draw(st.floats(0.55, 1.0))
    club = draw(st.floats(0.6, 1.5))
    shoulder = None
    if draw(st.booleans()):
        theta_s = np.array(draw(st.lists(angle, min_size=n, max_size=n)))
        shoulder = draw(st.floats(0.0, 0.25)) * direction(theta_s)
    wrist = (0.0 if shoulder is None else shoulder) + arm * direction(theta_a)
    return Recording(
        t=t0 + dt * np.arange(n),
        wrist=wrist,
        club=wrist + club * direction(theta_c),
        shoulder=shoulder,
    )


@settings(max_examples=60, deadline=None)
@given(recordings())
def test_round_trips_of_random_valid_recordings(rec):
    for back in (Recording.from_csv(rec.to_csv()), Recording.from_json(json.dumps(rec.to_json()))):
        for name in ("t", "wrist", "club"):
            assert np.array_equal(getattr(back, name), getattr(rec, name))
        assert (rec.shoulder is None) == (back.shoulder is None)
        if rec.shoulder is not None:
            assert np.array_equal(back.shoulder, rec.shoulder)


@settings(max_examples=60, deadline=None)
@given(recordings())
def test_angles_rebuild_positions(rec):
    arm, club = rec.arm_club_angles()
    assert -1.5 * np.pi < arm[0] <= 0.5 * np.pi and -np.pi < club[0] - arm[0] <= np.pi
    # Directions rebuilt from the angles point along the segments (unit vectors, ~1e-15).
    for theta, v in ((arm, rec.wrist), (club, rec.club - rec.wrist)):
        unit = v / np.linalg.norm(v, axis=1, keepdims=True)
        np.testing.assert_allclose(direction(theta), unit, rtol=0, atol=1e-12)


# -- elementary swings: no club, or the shoulder alone ------------------------------------


@pytest.mark.parametrize(
    ("markers", "header"),
    [
        (("shoulder",), "t,shoulder_y,shoulder_z"),
        (("shoulder", "wrist"), "t,wrist_y,wrist_z,shoulder_y,shoulder_z"),
    ],
)
def test_elementary_recordings_round_trip(markers, header):
    full = swing()
    rec = Recording(
        t=full.t,
        wrist=full.wrist if "wrist" in markers else None,
        club=None,
        shoulder=full.shoulder,
    )
    assert rec.markers == markers
    assert csv_rows(rec)[0] == header
    back = Recording.from_csv(rec.to_csv(), markers=markers)
    assert back.markers == markers and np.array_equal(back.shoulder, rec.shoulder)
    back = Recording.from_json(json.dumps(rec.to_json()), markers=markers)
    assert back.markers == markers
    # Read as a full swing (the default), the missing club is named.
    missing = "wrist" if len(markers) == 1 else "club"
    raises(lambda: Recording.from_csv(rec.to_csv()), None, f"{missing}_y")
    raises(lambda: rec.arm_club_angles(), None, missing)


def test_club_without_wrist_or_no_marker_is_refused():
    full = swing()
    raises(lambda: Recording(t=full.t, wrist=None, club=full.club), None, "wrist")
    raises(lambda: Recording(t=full.t, wrist=None, club=None), None, "wrist")
    text = "t,club_y,club_z\n" + "".join(f"{0.01 * i},0.5,-1.0\n" for i in range(10))
    raises(lambda: Recording.from_csv(text, markers=()), None, "wrist")


def test_elementary_3d_markers():
    full = swing()
    lab = np.column_stack([full.shoulder[:, 0], np.zeros(full.n), full.shoulder[:, 1]])
    rec = Recording.from_json({"t": full.t.tolist(), "markers": {"shoulder": lab.tolist()}}, ())
    assert rec.markers == ("shoulder",)
    assert np.allclose(rec.shoulder, full.shoulder, atol=1e-9)
    raises(lambda: Recording.from_json({"t": [0.0], "markers": {"shoulder": []}}), None, "wrist")


def test_a_full_swing_fit_refuses_an_elementary_recording():
    from sim.fit import fit

    full = swing()
    rec = Recording(t=full.t, wrist=full.wrist, club=None, shoulder=full.shoulder)
    raises(lambda: fit(rec), None, "club")


# -- a capture's extras: the hub's track, the ball line, the impact it measured ---------------


def _captured() -> Recording:
    from sim.presets import preset
    from sim.synth import synthesize

    rec = synthesize(*preset("gmh"), noise_mm=0.0)
    hub = np.column_stack([0.3 * rec.t, 0.1 * rec.t])
    hub[3] = np.nan  # the hub unseen in a sample
    return Recording(
        t=rec.t,
        wrist=rec.wrist,
        club=rec.club,
        hub=hub,
        y_ball=0.12,
        impact_time=float(rec.t[-1]) + 0.004,
        impact_speed=52.1,
        stated_speed=51.2,
        stated_time=float(rec.t[-1]) - 0.003,
    )


def test_a_captures_extras_round_trip_through_csv_and_json():
    rec = _captured()
    back = Recording.from_json(json.loads(json.dumps(rec.to_json())))
    assert back.hub is not None and rec.hub is not None
    assert np.array_equal(back.hub, rec.hub, equal_nan=True)
    assert (back.y_ball, back.impact_time, back.impact_speed) == (
        rec.y_ball,
        rec.impact_time,
        rec.impact_speed,
    )
    assert (back.stated_speed, back.stated_time) == (rec.stated_speed, rec.stated_time)
    csv = Recording.from_csv(rec.to_csv())
    assert csv.hub is not None and np.array_equal(csv.hub, rec.hub, equal_nan=True)
    assert csv.impact_speed is None  # a CSV holds columns only


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"impact_speed": 120.0}, "impact_speed"),
        ({"impact_speed": -1.0}, "impact_speed"),
        ({"impact_time": 0.0}, "impact_time"),  # before the last sample
        ({"y_ball": 4.0}, "y_ball"),
        ({"y_ball": float("nan")}, "y_ball"),
        ({"stated_speed": 0.0 - 1e-9}, "stated_speed"),
        ({"stated_speed": 50.0, "stated_time": -0.01}, "stated_time"),  # before the top
        ({"stated_time": 0.2}, "stated_time"),  # an instant with no speed stated
    ],
)
def test_a_captures_extras_out_of_bounds_are_refused(change, field):
    rec = _captured()
    with pytest.raises(RecordingError) as err:
        Recording(t=rec.t, wrist=rec.wrist, club=rec.club, **change)
    assert err.value.field == field


def test_a_hub_track_beyond_a_golfers_travel_is_refused_naming_the_sample():
    rec = _captured()
    assert rec.hub is not None
    far = np.array(rec.hub)
    far[5] = (0.6, 0.0)
    with pytest.raises(RecordingError) as err:
        Recording(t=rec.t, wrist=rec.wrist, club=rec.club, hub=far)
    assert (err.value.field, err.value.row) == ("hub", 6)
    text = rec.to_csv().replace("hub_z", "hub_q", 1)
    with pytest.raises(RecordingError) as err:
        Recording.from_csv(text)
    assert err.value.field in ("hub_q", "hub_z")


def test_a_3d_hub_track_is_kept_for_the_base_motion():
    """From lab markers with the hub given per sample, the recording keeps the hub's track in
    the plane, about its mean: n0."""
    rec = _captured()
    t = rec.t
    assert rec.wrist is not None and rec.club is not None
    lift = np.array([[1.0, 0.0, 0.0], [0.0, 0.6, 0.8]])  # in-plane (y, z) -> lab, 37° tilt
    hub = np.column_stack([0.3 * t, 0.1 * t])
    lab = {k: (p + hub) @ lift + [0.5, -1.0, 1.4] for k, p in (("w", rec.wrist), ("c", rec.club))}
    three = Recording.from_markers_3d(t, lab["w"], lab["c"], hub=hub @ lift + [0.5, -1.0, 1.4])
    assert three.hub is not None
    np.testing.assert_allclose(three.hub, hub - hub.mean(axis=0), atol=1e-9)
    np.testing.assert_allclose(three.club, rec.club + hub - hub.mean(axis=0), atol=1e-9)
