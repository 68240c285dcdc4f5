"""The paper's data: Table 1 (Lampsas), Tables 2–4 and the three golfers' best-fit vectors.

Golfer vectors are read as NOTES.md corrects them (thin spaces restored, Wolstenholme's
``5234.416.274`` is ``5234.4, 16.274``; starting angles relative; τ_s2, τ_a2 signed slopes).
"""

from __future__ import annotations

from sim.models import ParameterError

TABLE_1 = {
    "M_a": 7.312,
    "M_c": 0.394,
    "I_a": 0.373,
    "I_c": 0.077,
    "z1": 0.326,
    "z2": 0.615,
    "z4": 1.624,
    "z5": 1.72,
    "phi": 0.785,
    "theta_a0": -2.792,
    "theta_w0": -2.242,
    "C_w": 1000.0,
    "D_w": 5.0,
}

TABLE_2 = {"C_d": 0.4, "A": 0.0036, "rho": 1.227}

LAMPSAS_TORQUES = {
    "tau_a0": 9.5,
    "tau_a1": 811.0,
    "tau_amx": 265.0,
    "tau_w0": 9.5,
    "tau_w1": 63.52,
    "tau_w2": 73.81,
}

# Section 2(b): the paper's optimum τa0 = 0, τa1 = 16 236 N m/s, t_w = 0.14 s, maxima 265 and 36.
SECTION_2B_TORQUES = {
    "tau_a0": 0.0,
    "tau_a1": 16236.0,
    "tau_amx": 265.0,
    "tau_wmx": 36.0,
    "t_w": 0.14,
    "lam": 100.0,
}

TABLE_3 = {
    "bjh": {
        "I_a": 0.4369,
        "I_g": 0.01367,
        "I_c": 0.02571,
        "M_a": 11.526,
        "M_g": 1.8994,
        "M_s": 0.2924,
        "z1": 0.3048,
        "z2": 0.675,
        "z3": 1.005,
        "z4": 1.661,
        "z5": 1.785,
    },
    "gmh": {
        "I_a": 0.354,
        "I_g": 0.0104,
        "I_c": 0.02571,
        "M_a": 9.8,
        "M_g": 1.63,
        "M_s": 0.2924,
        "z1": 0.2888,
        "z2": 0.64,
        "z3": 0.97,
        "z4": 1.626,
        "z5": 1.750,
    },
}
TABLE_3["gw"] = dict(TABLE_3["gmh"])
TABLE_3_COMMON = {
    "A": 0.0036,
    "C_d": 0.4,
    "C_s": 109.2,
    "C_w": 1000.0,
    "D_s": 1.0,
    "D_w": 5.0,
    "lam": 100.0,
    "phi": 0.6109,
    "rho": 1.227,
}

TABLE_4 = {
    "bjh": {
        "I_s": 0.8,
        "I_a": 0.354,
        "M_a": 8.644,
        "C_sa": 5000.0,
        "D_sa": 5.0,
        "y1": 0.21,
        "z1": 0.343,
    },
    "gmh": {
        "I_s": 0.61,
        "I_a": 0.27,
        "M_a": 7.35,
        "C_sa": 5000.0,
        "D_sa": 5.0,
        "y1": 0.19,
        "z1": 0.322,
    },
}
TABLE_4["gw"] = dict(TABLE_4["gmh"])

VECTOR_NAMES = (
    "tau_smx",
    "tau_amx",
    "tau_wmx",
    "tau_s2",
    "tau_a1",
    "tau_a2",
    "t_s",
    "t_a",
    "t_w",
    "z2",
    "z5",
    "theta_arm0",
    "theta_grip0",
)
VECTORS = {
    "bjh": (
        272.64,
        209.34,
        34.67,
        0.0,
        20332.0,
        -121.67,
        0.298,
        0.0,
        0.019,
        -0.8538,
        -1.084,
        -1.056,
        -1.556,
    ),
    "gmh": (
        185.54,
        162.04,
        31.70,
        35.30,
        4095.0,
        0.0,
        0.328,
        0.0913,
        0.0,
        -0.7181,
        -1.057,
        -1.203,
        -2.354,
    ),
    "gw": (
        236.84,
        208.57,
        29.638,
        -14.696,
        5234.4,
        16.274,
        0.263,
        0.0638,
        0.0,
        -0.7220,
        -1.102,
        -1.101,
        -1.748,
    ),
}
POORLY_INFLUENTIAL = {
    "bjh": ("tau_s2", "t_s"),
    "gmh": ("tau_a2", "t_s"),
    "gw": ("tau_s2", "t_s", "t_a"),
}

GOLFER_NAMES = {"bjh": "B. J. Hunt", "gmh": "G. M. Hunt", "gw": "G. Wolstenholme"}
PAPER_IMPACT_SPEED = {"bjh": 55.3, "gmh": 53.7, "gw": 57.7}
PAPER_NEAR_OPTIMAL = {
    "bjh": (3326.0, 0.1317, 56.28),
    "gmh": (2712.0, 0.1215, 57.21),
    "gw": (5188.0, 0.1237, 59.61),
}

STANDARD_HEIGHT = 1.83
STANDARD_MASS = 90.0


#: How the shaft-and-head mass centre is read when z5 differs from Table 3's club (a fitted
#: face): "table" keeps it where Table 3 puts it (z4), "face" moves it with the face.
HEAD_READINGS = ("table", "face")


def shoulder_arm_club(golfer: str, head: str = "table") -> dict[str, float]:
    """Shoulder-arm-club parameters of one of the paper's golfers (Tables 3, 4 and his vector).

    ``head``: the reading of the shaft-and-head mass centre (:data:`HEAD_READINGS`; the models'
    ``z4`` and ``head_follows_face``, docs/session.md).
    """
    if head not in HEAD_READINGS:
        raise ParameterError(f"unknown head reading {head!r} (known: {', '.join(HEAD_READINGS)})")
    t3 = TABLE_3[golfer]
    params = {
        **TABLE_3_COMMON,
        "I_g": t3["I_g"],
        "I_c": t3["I_c"],
        "M_g": t3["M_g"],
        "M_s": t3["M_s"],
        # The grip body's shaft joint sits z3 − z2 below the wrist (Table 3 distances are from
        # n0 in the arm-club line-up), the shaft-and-head mass centre z4 − z2 below it, and in
        # the face reading it sits z5 − z4 behind the face.
        "z3": -(t3["z3"] - t3["z2"]),
        "z4": -(t3["z4"] - t3["z2"]),
        "head_follows_face": 1.0 if head == "face" else 0.0,
        "d_face": t3["z5"] - t3["z4"],
        **TABLE_4[golfer],
        **dict(zip(VECTOR_NAMES, VECTORS[golfer])),
    }
    return params


def standard_man(
    height_m: float = STANDARD_HEIGHT, mass_kg: float = STANDARD_MASS
) -> dict[str, float]:
    """Shoulder-arm-club parameters for a golfer scaled from the paper's standard man.

    The standard man (90 kg, 1.83 m; G. M. Hunt's and G. Wolstenholme's body data in Tables 3–4)
    is scaled as the paper scaled B. J. Hunt: body lengths by s_L = height/1.83, body masses by
    s_M = mass/90, body inertias by s_M s_L², torques by s_M s_L (muscle force ∝ mass, lever ∝
    length).  The club is equipment and keeps its data.  Strengths and timing start from the
    mean of the two standard-body golfers' vectors: a neutral first guess for a fit.
    """
    if not (1.0 <= height_m <= 2.5):
        raise ParameterError(f"height {height_m!r} m is outside 1.0–2.5 m")
    if not (30.0 <= mass_kg <= 250.0):
        raise ParameterError(f"mass {mass_kg!r} kg is outside 30–250 kg")
    s_l = height_m / STANDARD_HEIGHT
    s_m = mass_kg / STANDARD_MASS
    gmh, gw = shoulder_arm_club("gmh"), shoulder_arm_club("gw")
    params = {k: 0.5 * (gmh[k] + gw[k]) for k in gmh}
    for name in ("y1", "z1", "z2"):
        params[name] *= s_l
    for name in ("M_a", "M_g"):
        params[name] *= s_m
    for name in ("I_s", "I_a", "I_g"):
        params[name] *= s_m * s_l**2
    for name in ("tau_smx", "tau_amx", "tau_wmx", "tau_s2", "tau_a1", "tau_a2"):
        params[name] *= s_m * s_l
    return params


def _lampsas() -> tuple[str, dict[str, float]]:
    return "arm-club", {**TABLE_1, **LAMPSAS_TORQUES}


def _lampsas_2b() -> tuple[str, dict[str, float]]:
    return "arm-club", {**TABLE_1, **SECTION_2B_TORQUES}


PRESETS = {
    "lampsas": ("Table 1 arm-club with Lampsas's torque polynomials", _lampsas),
    "lampsas-2b": ("Table 1 arm-club with the section 2(b) optimum laws", _lampsas_2b),
    **{
        g: (
            f"{GOLFER_NAMES[g]}: shoulder-arm-club, best-fit vector (section 3)",
            lambda g=g: ("shoulder-arm-club", shoulder_arm_club(g)),
        )
        for g in VECTORS
    },
}


def preset(name: str) -> tuple[str, dict[str, float]]:
    """``(model name, parameters)`` of a preset; a :class:`ParameterError` names unknown ones."""
    try:
        _, make = PRESETS[name]
    except KeyError:
        raise ParameterError(f"unknown preset {name!r} (known: {', '.join(PRESETS)})") from None
    return make()


__all__ = ["PRESETS", "preset", "shoulder_arm_club", "standard_man"]
