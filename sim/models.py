"""The paper's swing models, built on :mod:`sim.chain`.

The three models of sections 2 and 3, and the two elementary swings its conclusions ask for
(torso only; torso and arms), which a session records beside full swings to separate the
golfer's inertias from his strengths (docs/session.md).  Each model names its parameters with
the paper's symbols (SI units) and turns a table of them — one value or one array per name, for
a batch — into chain rows.  Choices the paper leaves open are made here, each where it is made,
with the reason.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim.chain import (
    B_CY,
    B_CZ,
    B_I,
    B_LY,
    B_LZ,
    B_M,
    BODY,
    FACE,
    G_ARM_Y,
    G_ARM_Z,
    G_FY,
    G_FZ,
    G_GE,
    G_HUB_IDT,
    G_HUB_OFF,
    G_HUB_Y,
    G_HUB_Z,
    G_JREL,
    G_KD,
    G_NB,
    G_Q0,
    G_TMAX,
    G_WRIST_Y,
    G_WRIST_Z,
    G_YBALL,
    HUB_POINTS,
    J_A,
    J_BASE,
    J_C0,
    J_C1,
    J_C2,
    J_CAP,
    J_CSPR,
    J_CSTOP,
    J_DSPR,
    J_DSTOP,
    J_LAM,
    J_QLIM,
    J_S,
    J_T2,
    J_TSW,
    JOINT,
    empty_rows,
)

ArrayLike = float | np.ndarray


class ParameterError(ValueError):
    """A parameter is unknown, missing or physically impossible; the message names it."""


class InputError(ParameterError):
    """A session, its manifest, a swing's additions or a club that cannot be used.

    ``field`` is the path of the offending entry (``swings[3].additions[0].mass_kg``),
    ``problem`` the message alone; ``str()`` reads "<field>: <problem>".
    """

    def __init__(self, problem: str, field: str | None = None) -> None:
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}" if field else problem)


@dataclass(frozen=True)
class Param:
    """One model parameter: its unit, meaning, default and physically allowed range."""

    unit: str
    doc: str
    default: float | None = None
    lower: float = -math.inf
    upper: float = math.inf
    lower_open: bool = False
    #: Without a default, an optional parameter left out is simply absent from the table (the
    #: model then does without it); a required one raises.
    optional: bool = False
    #: The only values allowed (a switch), or None.
    choices: tuple[float, ...] | None = None


def _positive(unit: str, doc: str, default: float | None = None) -> Param:
    return Param(unit, doc, default, 0.0, math.inf, True)


def _nonneg(unit: str, doc: str, default: float | None = None) -> Param:
    return Param(unit, doc, default, 0.0)


#: The hub's prescribed path in the plane (docs/model.md, "A moving hub"): a uniform cubic
#: B-spline of HUB_POINTS control points on the recording's clock.  All optional: left out, the
#: hub is fixed at n0, as in the paper.
HUB: dict[str, Param] = {
    "hub_dt": Param("s", "hub path: spacing of its knots", None, 0.0, math.inf, True, True),
    "hub_ta": Param("s", "hub path: recording-clock time of its first knot", optional=True),
    "hub_t0": Param("s", "hub path: recording-clock time of the model's t = 0", optional=True),
    **{
        f"hub_{axis}{k}": Param("m", f"hub path: control point {k}, {axis}", optional=True)
        for axis in "yz"
        for k in range(HUB_POINTS)
    },
}
HUB_NAMES = tuple(HUB)
#: Where the recorded hub sits off n0 (m, in the plane): a hub taken from markers on the
#: acromions lies above the shoulders' centre of turn, and the path n0 follows is the recorded
#: one less this (docs/model.md, "The recorded hub's offset").  Zero unless set or fitted
#: (a capture's fit frees hub_ez: sim.capture.HUB_LIFT).
HUB_OFFSET: dict[str, Param] = {
    "hub_ey": Param("m", "recorded hub's offset from n0, y (the hub path less it is n0's)", 0.0),
    "hub_ez": Param("m", "recorded hub's offset from n0, z (the hub path less it is n0's)", 0.0),
}

COMMON: dict[str, Param] = {
    "phi": Param("rad", "inclination of the swing plane to the vertical", None, 0.0, math.pi / 2),
    "g": _nonneg("m/s^2", "gravitational acceleration (in-plane part is g cos φ)", 9.81),
    "C_d": _nonneg("1", "club-head drag coefficient (0: no drag)", 0.0),
    "A": _nonneg("m^2", "club-head cross-sectional area (Table 2)", 0.0036),
    "rho": _nonneg("kg/m^3", "air density (Table 2)", 1.227),
    "y_ball": Param("m", "ball line: y of the ball in front of n0", 0.15),
    "lam": _positive("1/s", "tanh switch-rate parameter λ", 100.0),
    "t_max": _positive("s", "longest downswing simulated before giving up on impact", 1.0),
    **HUB,
    **HUB_OFFSET,
}


@dataclass(frozen=True)
class Model:
    """A swing model: named parameters, bodies, joints and the row builder.

    Joint j drives body j relative to body j−1 (joint 0 relative to the ground at n0) and sits
    at the end of body j−1, so the 'arm' joint of the shoulder-arm-club chain is the left
    shoulder and the arm-club chain's 'arm' joint is the hub itself.

    ``markers`` names the points a recording of this swing holds and where they sit on the
    chain: k is the end of body k−1's lever (joint k for k < bodies, 0 the hub n0), and
    :data:`sim.chain.FACE` the face point — the club-face centre, or what ends an elementary
    swing.
    """

    name: str
    doc: str
    bodies: tuple[str, ...]
    joints: tuple[str, ...]
    parameters: dict[str, Param]
    build: Callable[[dict[str, Any], np.ndarray], None]
    limits: dict[str, str] = field(default_factory=dict)
    release_joint: int = 1
    markers: dict[str, int] = field(default_factory=dict)

    def value(self, params: Mapping[str, float], name: str) -> float:
        """``params[name]``, or the parameter's default; a required one missing is an error."""
        if name in params:
            return float(params[name])
        default = self.parameters[name].default
        if default is None:
            raise ParameterError(f"parameter {name!r} of model {self.name!r} is required")
        return default

    def table(self, params: Mapping[str, ArrayLike], n: int | None = None) -> dict[str, np.ndarray]:
        """Validated parameter table: every name as a float array of one common length."""
        unknown = sorted(set(params) - set(self.parameters))
        if unknown:
            raise ParameterError(
                f"unknown parameter {unknown[0]!r} for model {self.name!r} "
                f"(known: {', '.join(sorted(self.parameters))})"
            )
        arrays = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in params.items()}
        size = n if n is not None else max((a.size for a in arrays.values()), default=1)
        table: dict[str, np.ndarray] = {}
        for name, spec in self.parameters.items():
            if name in arrays:
                value = arrays[name]
            elif name in self.limits:
                continue
            elif spec.default is not None:
                value = np.array([spec.default])
            elif spec.optional:
                continue
            else:
                raise ParameterError(f"parameter {name!r} of model {self.name!r} is required")
            if value.size not in (1, size):
                raise ParameterError(f"parameter {name!r} has {value.size} values, expected {size}")
            table[name] = np.broadcast_to(value, (size,)).astype(float)
        for limit, start in self.limits.items():
            table[limit] = np.broadcast_to(arrays.get(limit, table[start]), (size,)).astype(float)
        self._check(table)
        return table

    def _check(self, table: dict[str, np.ndarray]) -> None:
        for name, values in table.items():
            spec = self.parameters[name]
            bad = ~np.isfinite(values)
            if spec.lower_open:
                bad |= values <= spec.lower
            else:
                bad |= values < spec.lower
            bad |= values > spec.upper
            if spec.choices is not None:
                bad |= ~np.isin(values, spec.choices)
            if bad.any():
                i = int(np.argmax(bad))
                where = f" (set {i})" if values.size > 1 else ""
                bounds = f"{'(' if spec.lower_open else '['}{spec.lower:g}, {spec.upper:g}]"
                if spec.choices is not None:
                    bounds = "{" + ", ".join(f"{c:g}" for c in spec.choices) + "}"
                raise ParameterError(
                    f"parameter {name!r} = {values[i]:g}{where} is outside {bounds} {spec.unit}: "
                    f"{spec.doc}"
                )
        for limit, start in self.limits.items():
            bad = table[start] < table[limit]
            if bad.any():
                i = int(np.argmax(bad))
                raise ParameterError(
                    f"start {start!r} = {table[start][i]:g} rad violates its stop "
                    f"{limit!r} = {table[limit][i]:g} rad (the stop keeps the angle at or above it)"
                )

    def rows(self, params: Mapping[str, ArrayLike], n: int | None = None) -> np.ndarray:
        """Chain rows (N, ROW) for a parameter table."""
        table = self.table(params, n)
        return self.build_rows(table, next(iter(table.values())).size)

    def build_rows(self, table: Mapping[str, ArrayLike], size: int) -> np.ndarray:
        """Chain rows (``size``, ROW) from a complete table — every parameter, limits included,
        each a float or an array of ``size`` — taken as valid: :meth:`rows` checks first, and a
        caller that builds trial tables by the thousand checks its own way."""
        table = dict(table)
        rows = empty_rows(size)
        rows[:, G_NB] = len(self.bodies)
        rows[:, G_JREL] = self.release_joint
        # Models without gravity, drag or a ball line (the torso swing) leave them at zero.
        if "phi" in table:
            rows[:, G_GE] = table["g"] * np.cos(table["phi"])
        if "C_d" in table:
            rows[:, G_KD] = 0.5 * table["C_d"] * table["rho"] * table["A"]
        if "y_ball" in table:
            rows[:, G_YBALL] = table["y_ball"]
        rows[:, G_TMAX] = table["t_max"]
        if "hub_dt" in table:
            _hub_path(table, rows)
        self.build(table, rows)
        return rows


Offset = tuple[ArrayLike, ArrayLike]


def _hub_path(p: Mapping[str, ArrayLike], rows: np.ndarray) -> None:
    """The hub path's spline into the rows: every one of its parameters is needed."""
    missing = [name for name in HUB_NAMES if name not in p]
    if missing:
        raise ParameterError(f"parameter {missing[0]!r} is required with a hub path (hub_dt)")
    rows[:, G_HUB_IDT] = 1.0 / np.asarray(p["hub_dt"])
    rows[:, G_HUB_OFF] = np.asarray(p["hub_t0"]) - np.asarray(p["hub_ta"])
    # The spline's weights sum to one, so moving every control point moves the path whole.
    ey, ez = p.get("hub_ey", 0.0), p.get("hub_ez", 0.0)
    for k in range(HUB_POINTS):
        rows[:, G_HUB_Y + k] = np.asarray(p[f"hub_y{k}"]) - ey
        rows[:, G_HUB_Z + k] = np.asarray(p[f"hub_z{k}"]) - ez


def _body(
    rows: np.ndarray, k: int, m: ArrayLike, inertia: ArrayLike, c: Offset, nxt: Offset
) -> None:
    o = BODY * k
    rows[:, o + B_M] = m
    rows[:, o + B_I] = inertia
    rows[:, o + B_CY], rows[:, o + B_CZ] = c
    rows[:, o + B_LY], rows[:, o + B_LZ] = nxt


def _joint(rows: np.ndarray, j: int, **slots: ArrayLike) -> None:
    names = {
        "q_lim": J_QLIM,
        "C_stop": J_CSTOP,
        "D_stop": J_DSTOP,
        "C_spring": J_CSPR,
        "D_spring": J_DSPR,
        "c0": J_C0,
        "c1": J_C1,
        "c2": J_C2,
        "cap": J_CAP,
        "A": J_A,
        "lam": J_LAM,
        "t_sw": J_TSW,
        "s": J_S,
        "t2": J_T2,
    }
    for key, value in slots.items():
        rows[:, J_BASE + JOINT * j + names[key]] = value


def _face(rows: np.ndarray, face: Offset) -> None:
    rows[:, G_FY], rows[:, G_FZ] = face


# --- arm-club (Table 1) ------------------------------------------------------------------------

ARM_CLUB_PARAMS: dict[str, Param] = {
    "M_a": _positive("kg", "arm mass"),
    "I_a": _positive("kg m^2", "arm principal inertia (about its mass centre)"),
    "z1": _nonneg("m", "n0 to arm mass centre"),
    "z2": _positive("m", "n0 to wrist hinge"),
    "M_c": _positive("kg", "club mass"),
    "I_c": _positive("kg m^2", "club principal inertia (about its mass centre)"),
    "z4": _positive("m", "n0 to driver mass centre (arm and club in line)"),
    "z5": _positive("m", "n0 to driver face centre (arm and club in line)"),
    "theta_a0": Param("rad", "starting arm angle (0 hanging down, + downswing)"),
    "theta_w0": Param("rad", "starting wrist-cock angle, club relative to arm"),
    "theta_wlim": Param("rad", "wrist-cock limit angle (default: the start, just touching)"),
    "C_w": _nonneg("N m/rad", "wrist limit-stop stiffness", 1000.0),
    "D_w": _nonneg("N m s/rad", "wrist limit-stop damping coefficient", 5.0),
    "tau_a0": Param("N m", "arm torque: constant term", 0.0),
    "tau_a1": Param("N m/s", "arm torque: rate", 0.0),
    "tau_a2": Param("N m/s^2", "arm torque: quadratic coefficient", 0.0),
    "tau_amx": _positive("N m", "maximum arm torque magnitude", 265.0),
    "tau_w0": Param("N m", "wrist torque polynomial: constant term", 0.0),
    "tau_w1": Param("N m/s", "wrist torque polynomial: rate", 0.0),
    "tau_w2": Param("N m/s^2", "wrist torque polynomial: quadratic coefficient", 0.0),
    "tau_wmx": _nonneg("N m", "wrist torque switch amplitude: τ_wmx tanh(λ(t − t_w))", 0.0),
    "t_w": Param("s", "wrist-torque switch time", 0.0),
    **COMMON,
}


def _build_arm_club(p: dict[str, np.ndarray], rows: np.ndarray) -> None:
    # Table 1's distances run from n0 with arm and club in line; the club's own offsets are
    # measured from the wrist.  Club-head speed and drag are at the face centre (docs/model.md,
    # "The three models").
    _body(rows, 0, p["M_a"], p["I_a"], (0.0, -p["z1"]), (0.0, -p["z2"]))
    _body(rows, 1, p["M_c"], p["I_c"], (0.0, -(p["z4"] - p["z2"])), (0.0, 0.0))
    _face(rows, (0.0, -(p["z5"] - p["z2"])))
    _joint(rows, 0, c0=p["tau_a0"], c1=p["tau_a1"], c2=p["tau_a2"], cap=p["tau_amx"])
    # Lampsas's wrist polynomial and the 2(b) tanh switch share one law; tanh bounds itself,
    # so the wrist law has no cap.
    _joint(
        rows,
        1,
        q_lim=p["theta_wlim"],
        C_stop=p["C_w"],
        D_stop=p["D_w"],
        c0=p["tau_w0"],
        c1=p["tau_w1"],
        c2=p["tau_w2"],
        A=p["tau_wmx"],
        lam=p["lam"],
        t_sw=p["t_w"],
    )
    rows[:, G_Q0] = p["theta_a0"]
    rows[:, G_Q0 + 1] = p["theta_w0"]


ARM_CLUB = Model(
    "arm-club",
    "two-link arm and rigid club about the hub n0 (section 2, Table 1)",
    ("arm", "club"),
    ("arm", "wrist"),
    ARM_CLUB_PARAMS,
    _build_arm_club,
    {"theta_wlim": "theta_w0"},
    1,
    # No shoulder body: the shoulder is the hub, and the shaft (no flex joint) the wrist.
    {"shoulder": 0, "wrist": 1, "shaft": 1, "head": FACE},
)


# --- arm-club with compliant shaft (Table 3) ---------------------------------------------------

GRIP_PARAMS: dict[str, Param] = {
    "M_g": _positive("kg", "mass of grip (the hands are part of it)"),
    "I_g": _positive("kg m^2", "grip principal inertia"),
    # The paper gives no position for the grip-plus-hands mass centre.  The hands, which carry
    # most of that mass, close round the club just below the wrist hinge: we put the mass centre
    # at the hinge (z_g = 0); its effect is in docs/model.md, "Open modelling choices".
    "z_g": _nonneg("m", "wrist hinge to grip-plus-hands mass centre", 0.0),
    "M_s": _positive("kg", "mass of shaft and head"),
    "I_c": _positive("kg m^2", "club (shaft and head) principal inertia"),
    "C_s": _positive("N m/rad", "shaft-joint stiffness", 109.2),
    "D_s": _nonneg("N m s/rad", "shaft-joint damping coefficient", 1.0),
    "C_w": _nonneg("N m/rad", "wrist limit-stop stiffness", 1000.0),
    "D_w": _nonneg("N m s/rad", "wrist limit-stop damping coefficient", 5.0),
    "t_w": Param("s", "wrist-torque switch time", 0.0),
    "tau_wmx": _nonneg("N m", "maximum wrist torque: τ_wmx tanh(λ(t − t_w))"),
}

ARM_CLUB_FLEX_PARAMS: dict[str, Param] = {
    "M_a": _positive("kg", "mass of arms"),
    "I_a": _positive("kg m^2", "arm principal inertia"),
    "z1": _nonneg("m", "n0 to arm mass centre"),
    "z2": _positive("m", "n0 to wrist joint"),
    "z3": _positive("m", "n0 to shaft joint (all in line)"),
    "z4": _positive("m", "n0 to head mass centre (all in line)"),
    "z5": _positive("m", "n0 to club-face centre (all in line)"),
    "theta_a0": Param("rad", "starting arm angle Q(1)"),
    "theta_w0": Param("rad", "starting wrist-cock angle Q(2), grip relative to arm"),
    "theta_wlim": Param("rad", "wrist-cock limit angle (default: the start)"),
    "tau_a0": Param("N m", "arm torque τa0 + τa1 t + τa2 t²: constant term", 0.0),
    "tau_a1": Param("N m/s", "arm torque rate", 0.0),
    "tau_a2": Param("N m/s^2", "arm torque quadratic coefficient", 0.0),
    # No cap is given for the fitted arm polynomial; 400 N m is above any human arm torque, so
    # it never binds on a realistic swing but keeps a wild optimiser trial finite.
    "tau_amx": _positive("N m", "maximum arm torque magnitude", 400.0),
    **GRIP_PARAMS,
    **COMMON,
}


def _build_arm_club_flex(p: dict[str, np.ndarray], rows: np.ndarray) -> None:
    _body(rows, 0, p["M_a"], p["I_a"], (0.0, -p["z1"]), (0.0, -p["z2"]))
    _body(rows, 1, p["M_g"], p["I_g"], (0.0, -p["z_g"]), (0.0, -(p["z3"] - p["z2"])))
    _body(rows, 2, p["M_s"], p["I_c"], (0.0, -(p["z4"] - p["z3"])), (0.0, 0.0))
    _face(rows, (0.0, -(p["z5"] - p["z3"])))
    _joint(rows, 0, c0=p["tau_a0"], c1=p["tau_a1"], c2=p["tau_a2"], cap=p["tau_amx"])
    _joint(
        rows,
        1,
        q_lim=p["theta_wlim"],
        C_stop=p["C_w"],
        D_stop=p["D_w"],
        A=p["tau_wmx"],
        lam=p["lam"],
        t_sw=p["t_w"],
        cap=p["tau_wmx"],
    )
    _joint(rows, 2, C_spring=p["C_s"], D_spring=p["D_s"])
    rows[:, G_Q0] = p["theta_a0"]
    rows[:, G_Q0 + 1] = p["theta_w0"]


ARM_CLUB_FLEX = Model(
    "arm-club-flex",
    "arm, grip and shaft-with-head joined by a torsion spring (section 2(c))",
    ("arm", "grip", "shaft"),
    ("arm", "wrist", "shaft"),
    ARM_CLUB_FLEX_PARAMS,
    _build_arm_club_flex,
    {"theta_wlim": "theta_w0"},
    1,
    {"shoulder": 0, "wrist": 1, "shaft": 2, "head": FACE},
)


# --- shoulder-arm-club with compliant shaft (Tables 3 and 4) -----------------------------------

SAC_PARAMS: dict[str, Param] = {
    "I_s": _positive("kg m^2", "shoulder inertia about n0"),
    "y1": _positive("m", "arm-joint (left shoulder) y-coordinate in the shoulder body"),
    "M_a": _positive("kg", "mass of arms"),
    "I_a": _positive("kg m^2", "arm principal inertia"),
    # Table 4 says 'arm mass centre to n0'; in the three-link chain the arm's own joint is the
    # shoulder, and 0.343 m is 0.40 of the 0.854 m arm, where a straight arm's mass centre sits,
    # so we measure it from the shoulder joint.
    "z1": _nonneg("m", "shoulder joint to arm mass centre"),
    "z2": Param(
        "m",
        "wrist joint in the arm body (signed: the arm points along −z)",
        None,
        -math.inf,
        0.0,
        True,
    ),
    "z3": Param(
        "m", "shaft joint in the grip body (signed, −: below the wrist)", None, -math.inf, 0.0, True
    ),
    "z5": Param(
        "m",
        "club-face centre in the grip body with the shaft straight (signed)",
        None,
        -math.inf,
        0.0,
        True,
    ),
    # The paper fits z5 alone and leaves open whether the shaft-and-head mass centre moves with
    # a fitted face.  Two readings (docs/session.md measures both and says why the first is the
    # default): the mass centre stays at z4, where the club puts it (Table 3 read literally; the
    # presets and the club library give z4), or it follows the face d_face behind it (Table 3:
    # z5 − z4 = 0.124 m), so that a fitted longer club is a longer club.  A parameter set
    # without z4 (saved before it existed) reads the second way.
    "z4": Param(
        "m",
        "shaft-and-head mass centre in the grip body with the shaft straight (signed)",
        None,
        -math.inf,
        0.0,
        True,
        optional=True,
    ),
    "head_follows_face": Param(
        "1",
        "1: the shaft-and-head mass centre follows the face (z5 + d_face); 0: it stays at z4",
        0.0,
        0.0,
        1.0,
        choices=(0.0, 1.0),
    ),
    "d_face": _nonneg("m", "head mass centre to face centre along the shaft (face reading)", 0.124),
    "e_wy": Param("m", "recorded wrist point's offset from the wrist hinge across the grip", 0.0),
    "e_wz": Param("m", "recorded wrist point's offset from the wrist hinge along the grip", 0.0),
    "e_ay": Param("m", "recorded wrist point's offset from the wrist hinge across the arm", 0.0),
    "e_az": Param("m", "recorded wrist point's offset from the wrist hinge along the arm", 0.0),
    "C_sa": _nonneg("N m/rad", "arm-stop stiffness", 5000.0),
    "D_sa": _nonneg("N m s/rad", "arm-stop damping coefficient", 5.0),
    # A 90° shoulder turn at the top of the backswing; over −2.0 … −1.0 rad the speed moves by
    # −7 … +1 % (docs/model.md, "Open modelling choices").
    "theta_s0": Param("rad", "starting shoulder angle", -math.pi / 2),
    "theta_arm0": Param("rad", "starting arm angle, relative to the shoulders"),
    "theta_grip0": Param("rad", "starting wrist-cock angle, grip relative to the arm"),
    "theta_armlim": Param("rad", "arm-stop limit angle (default: the start)"),
    "theta_griplim": Param("rad", "wrist-stop limit angle (default: the start)"),
    "tau_smx": _nonneg("N m", "maximum shoulder torque"),
    "tau_amx": _nonneg("N m", "maximum arm torque"),
    "tau_wmx": _nonneg("N m", "maximum wrist torque"),
    "tau_s2": Param("N m/s", "signed slope added to the shoulder torque after t_s", 0.0),
    "tau_a1": Param("N m/s", "rate of build-up of arm torque"),
    "tau_a2": Param("N m/s", "signed slope added to the arm torque after t_a", 0.0),
    "t_s": Param("s", "time after which the shoulder slope acts", 1.0),
    "t_a": Param("s", "time after which the arm slope acts", 1.0),
    "t_w": Param("s", "wrist-torque switch time"),
    "tau_w2": Param("N m/s", "signed slope added to the wrist torque after t_w2", 0.0),
    "t_w2": Param("s", "time after which the wrist slope acts", 1.0),
    **{k: v for k, v in GRIP_PARAMS.items() if k not in ("t_w", "tau_wmx")},
    **COMMON,
}


def _shoulder_torque(rows: np.ndarray, p: dict[str, np.ndarray]) -> None:
    """Section 3's shoulder torque on joint 0: full τ_smx after a tanh(λt) build-up, then the
    signed slope τ_s2 after t_s, held within ±τ_smx (the reading under which the asterisks fit: docs/model.md,
    "Best-fit vectors")."""
    _joint(
        rows,
        0,
        A=p["tau_smx"],
        lam=p["lam"],
        t_sw=0.0,
        s=p["tau_s2"],
        t2=p["t_s"],
        cap=p["tau_smx"],
    )


def _arm_torque(rows: np.ndarray, p: dict[str, np.ndarray]) -> None:
    """Section 3's arm torque on joint 1 (the shoulder joint), reacted on the shoulders: a ramp
    at τ_a1 up to τ_amx, the signed slope τ_a2 after t_a; with the arm stop."""
    _joint(
        rows,
        1,
        q_lim=p["theta_armlim"],
        C_stop=p["C_sa"],
        D_stop=p["D_sa"],
        c1=p["tau_a1"],
        s=p["tau_a2"],
        t2=p["t_a"],
        cap=p["tau_amx"],
    )


def _build_sac(p: dict[str, np.ndarray], rows: np.ndarray) -> None:
    # The shoulder body turns about the fixed hub: only its inertia about n0 matters, so it has
    # no mass of its own and no gravity load.
    _body(rows, 0, 0.0, p["I_s"], (0.0, 0.0), (p["y1"], 0.0))
    _body(rows, 1, p["M_a"], p["I_a"], (0.0, -p["z1"]), (0.0, p["z2"]))
    _body(rows, 2, p["M_g"], p["I_g"], (0.0, -p["z_g"]), (0.0, p["z3"]))
    follows = p["z5"] + p["d_face"]
    z4 = np.where(p["head_follows_face"] > 0.5, follows, p["z4"]) if "z4" in p else follows
    _body(rows, 3, p["M_s"], p["I_c"], (0.0, z4 - p["z3"]), (0.0, 0.0))
    _face(rows, (0.0, p["z5"] - p["z3"]))
    _shoulder_torque(rows, p)
    _arm_torque(rows, p)
    _joint(
        rows,
        2,
        q_lim=p["theta_griplim"],
        C_stop=p["C_w"],
        D_stop=p["D_w"],
        A=p["tau_wmx"],
        lam=p["lam"],
        t_sw=p["t_w"],
        s=p["tau_w2"],
        t2=p["t_w2"],
        cap=p["tau_wmx"],
    )
    _joint(rows, 3, C_spring=p["C_s"], D_spring=p["D_s"])
    rows[:, G_Q0] = p["theta_s0"]
    rows[:, G_Q0 + 1] = p["theta_arm0"]
    rows[:, G_Q0 + 2] = p["theta_grip0"]
    rows[:, G_WRIST_Y] = p["e_wy"]
    rows[:, G_WRIST_Z] = p["e_wz"]
    rows[:, G_ARM_Y] = p["e_ay"]
    rows[:, G_ARM_Z] = p["e_az"]


SHOULDER_ARM_CLUB = Model(
    "shoulder-arm-club",
    "shoulders about n0, arms on the left shoulder joint, grip and flexible shaft (section 3)",
    ("shoulders", "arm", "grip", "shaft"),
    ("shoulders", "arm", "wrist", "shaft"),
    SAC_PARAMS,
    _build_sac,
    {"theta_armlim": "theta_arm0", "theta_griplim": "theta_grip0"},
    2,
    {"shoulder": 1, "wrist": 2, "shaft": 3, "head": FACE},
)


# --- elementary swings (section 5): torso, then torso and arms ---------------------------------
#
# Same chain, same names.  The hands' mass centre sits at the wrist in both, as it does in the
# full swing (the grip body's z_g = 0), and the folded arms ride at the shoulder joints' radius:
# so every swing of a session depends on the golfer's body through the same few combinations
# (sim.bodies, docs/session.md).

_SHOULDER_TORQUE = {
    "tau_smx": SAC_PARAMS["tau_smx"],
    "tau_s2": SAC_PARAMS["tau_s2"],
    "t_s": SAC_PARAMS["t_s"],
    "theta_s0": SAC_PARAMS["theta_s0"],
}
_HANDS = {
    "M_h": _nonneg("kg", "mass of the hands (in a full swing, part of the grip body's M_g)"),
}

TORSO_PARAMS: dict[str, Param] = {
    "I_s": SAC_PARAMS["I_s"],
    "y1": SAC_PARAMS["y1"],
    "M_a": SAC_PARAMS["M_a"],
    **_HANDS,
    **_SHOULDER_TORQUE,
    "lam": COMMON["lam"],
    "t_max": COMMON["t_max"],
    **HUB,
}


def _build_torso(p: dict[str, np.ndarray], rows: np.ndarray) -> None:
    # Arms folded on the chest: the upper arms hang from the shoulder joints and the forearms
    # cross the chest at about the same distance from the spine, so the arms and hands are
    # carried at the shoulder joints' radius y1 about n0 (Dempster's segment data put the
    # folded arms' radius of gyration about the hub 3 % above y1 for the standard man,
    # docs/session.md).
    # Left and right arm balance about the hub: no gravity moment, as for the shoulders.
    inertia = p["I_s"] + (p["M_a"] + p["M_h"]) * p["y1"] ** 2
    _body(rows, 0, 0.0, inertia, (0.0, 0.0), (p["y1"], 0.0))
    # The swing ends with the shoulders square (θ_s = 0): a pointer y1 long across the chest
    # crosses y = 0 rising there, and its speed at that instant is the shoulder joint's.
    _face(rows, (0.0, -p["y1"]))
    rows[:, G_YBALL] = 0.0
    _shoulder_torque(rows, p)
    rows[:, G_Q0] = p["theta_s0"]


TORSO = Model(
    "torso",
    "the shoulders turning about n0 with the arms folded on the chest (section 5)",
    ("shoulders",),
    ("shoulders",),
    TORSO_PARAMS,
    _build_torso,
    {},
    0,
    {"shoulder": 1},
)

TORSO_ARMS_PARAMS: dict[str, Param] = {
    **{
        k: SAC_PARAMS[k]
        for k in (
            "I_s",
            "y1",
            "M_a",
            "I_a",
            "z1",
            "z2",
            "C_sa",
            "D_sa",
            "theta_arm0",
            "theta_armlim",
            "tau_amx",
            "tau_a1",
            "tau_a2",
            "t_a",
        )
    },
    **_HANDS,
    "I_h": _nonneg("kg m^2", "inertia of the hands about their mass centre (at the wrist)"),
    **_SHOULDER_TORQUE,
    **{k: COMMON[k] for k in ("phi", "g", "y_ball", "lam", "t_max")},
    **HUB,
}


def _build_torso_arms(p: dict[str, np.ndarray], rows: np.ndarray) -> None:
    _body(rows, 0, 0.0, p["I_s"], (0.0, 0.0), (p["y1"], 0.0))
    # Straight arms, hands together and no club: the wrists are held, so the hands ride at the
    # end of the arm body (their mass centre at the wrist, as in the full swing's grip body).
    m = p["M_a"] + p["M_h"]
    c = (p["M_a"] * p["z1"] - p["M_h"] * p["z2"]) / m
    inertia = p["I_a"] + p["M_a"] * (p["z1"] - c) ** 2 + p["I_h"] + p["M_h"] * (p["z2"] + c) ** 2
    _body(rows, 1, m, inertia, (0.0, -c), (0.0, p["z2"]))
    # The swing ends as the hands reach the ball line.
    _face(rows, (0.0, p["z2"]))
    _shoulder_torque(rows, p)
    _arm_torque(rows, p)
    rows[:, G_Q0] = p["theta_s0"]
    rows[:, G_Q0 + 1] = p["theta_arm0"]


TORSO_ARMS = Model(
    "torso-arms",
    "shoulders and straight arms, hands together, no club (section 5)",
    ("shoulders", "arm"),
    ("shoulders", "arm"),
    TORSO_ARMS_PARAMS,
    _build_torso_arms,
    {"theta_armlim": "theta_arm0"},
    1,
    {"shoulder": 1, "wrist": 2},
)

MODELS: dict[str, Model] = {
    m.name: m for m in (ARM_CLUB, ARM_CLUB_FLEX, SHOULDER_ARM_CLUB, TORSO, TORSO_ARMS)
}


def get_model(name: str) -> Model:
    """The model called ``name``, or a :class:`ParameterError` listing the known ones."""
    try:
        return MODELS[name]
    except KeyError:
        raise ParameterError(f"unknown model {name!r} (known: {', '.join(MODELS)})") from None
