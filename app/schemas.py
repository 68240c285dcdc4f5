"""Request and response bodies of the REST API (the tables are in app.models)."""

from __future__ import annotations

import datetime as dt
import re
from typing import TYPE_CHECKING, Annotated, Any, Literal, TypeAlias

from pydantic import (
    AfterValidator,
    AliasChoices,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    TypeAdapter,
    WithJsonSchema,
)

from app.roles import Role


def _as_utc(value: dt.datetime) -> dt.datetime:
    # SQLite hands timestamps back without their zone; they were written in UTC.
    return value.replace(tzinfo=dt.UTC) if value.tzinfo is None else value.astimezone(dt.UTC)


UTCDateTime = Annotated[dt.datetime, AfterValidator(_as_utc)]
Model = Literal["arm-club", "arm-club-flex", "shoulder-arm-club"]

# Text fields hold no control characters, C0 (a NUL, which PostgreSQL cannot store, above all),
# DEL or C1 (U+0080–U+009F: NEL, CSI, which terminals act on): a one-line text none at all,
# notes only their tabs and line breaks.  Both databases then give the same answer, a 422, and
# the pattern tells clients so in the schema.  Every free text of a request is one of the types
# below, or a marker label (whose pattern refuses the same characters).
_CONTROL = "\\x00-\\x1f\\x7f-\\x9f"
_LINE = f"[^{_CONTROL}]"
_PARAGRAPH = "[^\\x00-\\x08\\x0b\\x0c\\x0e-\\x1f\\x7f-\\x9f]"


def _text_type(max_length: int, min_length: int = 0, paragraphs: bool = False) -> Any:
    allowed = _PARAGRAPH if paragraphs else _LINE
    refused = re.compile(allowed.replace("[^", "[", 1))

    def printable(value: str) -> str:
        bad = refused.search(value)
        if bad:
            raise ValueError(f"contains the control character U+{ord(bad.group()):04X}")
        return value

    schema = {"type": "string", "minLength": min_length, "maxLength": max_length}
    return Annotated[
        str,
        Field(min_length=min_length, max_length=max_length),
        AfterValidator(printable),
        WithJsonSchema(schema | {"pattern": f"^{allowed}*$"}),
    ]


if TYPE_CHECKING:  # to the type checker they are strings; the checks are pydantic's
    Name: TypeAlias = str
    Club: TypeAlias = str
    Label: TypeAlias = str
    Notes: TypeAlias = str
    ClubName: TypeAlias = str
else:
    Name = _text_type(200, min_length=1)
    Club = _text_type(40)
    Label = _text_type(200)
    Notes = _text_type(10_000, paragraphs=True)
    ClubName = _text_type(40, min_length=1)


def _iso_date(value: object) -> object:
    """A date is written YYYY-MM-DD in ASCII digits: no epoch seconds, no other digits."""
    if isinstance(value, dt.date) and not isinstance(value, dt.datetime):
        return value
    if isinstance(value, str) and re.fullmatch(r"[0-9]{4}-[0-9]{2}-[0-9]{2}", value):
        try:
            return dt.date.fromisoformat(value)
        except ValueError:
            raise ValueError(f"{value} is not a day of the calendar") from None
    raise ValueError("a date is written YYYY-MM-DD")


ISODate = Annotated[
    dt.date,
    BeforeValidator(_iso_date),
    WithJsonSchema({"type": "string", "format": "date"}),
]


class Strict(BaseModel):
    """A request body: unknown keys refused, and no coercion that hides a mistake ("10" or
    true for a number)."""

    model_config = ConfigDict(extra="forbid", strict=True)


class Out(BaseModel):
    model_config = ConfigDict(from_attributes=True)


# -- coaches ---------------------------------------------------------------------------------
class CoachCreate(Strict):
    name: Name


class CoachPublic(Out):
    id: int
    name: str
    academy_id: int
    role: Role
    created_at: UTCDateTime


class CoachCreated(CoachPublic):
    token: str = Field(description="the coach's bearer token; shown only this once")


# -- academies -------------------------------------------------------------------------------
InvitedRole = Annotated[
    Literal["coach", "assistant"],
    Field(description="coach: golfers in his charge; assistant: reads and uploads only"),
]
#: An email as the dashboard's forms take it: something@somewhere.tld, no spaces or controls.
_MAILBOX = f"[^@\\s{_CONTROL}]"
Email = Annotated[
    str,
    Field(max_length=254, pattern=f"^{_MAILBOX}{{1,64}}@{_MAILBOX}+\\.{_MAILBOX}+$"),
]


class MemberPublic(Out):
    id: int
    name: str
    role: Role
    golfers: int = Field(0, description="how many golfers are in his charge")


class AcademyPublic(BaseModel):
    id: int
    name: str
    you: MemberPublic = Field(description="the member who asks")
    members: list[MemberPublic] = Field(description="the owner first, then by id")


class AcademyUpdate(Strict):
    name: Name


class InvitationCreate(Strict):
    role: InvitedRole
    email: Email | None = Field(None, description="sent the link by mail, if the server can")


class InvitationPublic(Out):
    id: int
    role: Role
    email: str | None
    created_at: UTCDateTime
    expires_at: UTCDateTime


class InvitationCreated(InvitationPublic):
    link: str = Field(description="the one-time invitation link; shown only this once")
    mailed: bool = Field(description="whether the link was sent to the email")


class MemberUpdate(Strict):
    role: InvitedRole


class GolferMove(Strict):
    coach_id: int = Field(ge=1, le=2**31 - 1, description="the coach (or owner) to take charge")


# -- golfers ---------------------------------------------------------------------------------
Height = Annotated[float, Field(ge=1.0, le=2.5, description="standing height, m")]
Mass = Annotated[float, Field(ge=30.0, le=250.0, description="body mass, kg")]
Handedness = Literal["right", "left"]


class GolferCreate(Strict):
    name: Name
    handedness: Handedness = "right"
    height_m: Height
    mass_kg: Mass
    notes: Notes = ""


class GolferUpdate(Strict):
    name: Name | None = None
    handedness: Handedness | None = None
    height_m: Height | None = None
    mass_kg: Mass | None = None
    notes: Notes | None = None


class GolferPublic(Out):
    id: int
    name: str
    handedness: str
    height_m: float
    mass_kg: float
    notes: str
    parameters: dict[str, float] = Field(
        description="shoulder-arm-club body parameters: the paper's standard man scaled to him"
    )
    created_at: UTCDateTime
    updated_at: UTCDateTime


# -- swings ----------------------------------------------------------------------------------
#: Kinds of swing a session records (sim.bodies.KIND_MODEL): the torso alone, torso and arms,
#: or a full swing; a full swing may also be named by its model, shoulder-arm-club, and is
#: stored as sim names it, full.
SwingKind = Annotated[
    Literal["torso", "torso-arms", "full", "shoulder-arm-club"],
    AfterValidator(lambda kind: "full" if kind == "shoulder-arm-club" else kind),
]
RowId = Annotated[int, Field(ge=1, le=2**31 - 1)]


class Addition(Strict):
    """A known mass added for a swing (sim.bodies.Addition, SI); per-body limits and the bodies
    each kind carries are checked by sim, each error naming the field."""

    body: Literal["shoulders", "grip", "club_head"] = Field(
        description="shoulders: worn about n0; grip: at_m below the wrist; club_head: at_m "
        "below the shaft joint"
    )
    mass_kg: float = Field(ge=0.0, le=50.0)
    at_m: float = Field(ge=0.0, le=2.0, description="distance from the body's joint, m")
    inertia_kgm2: float = Field(0.0, ge=0.0, le=10.0, description="own inertia, kg m²")


class SwingMeta(Strict):
    date: ISODate | None = Field(None, description="day of the session; default today")
    club: Club = Field(
        "",
        description="the club as the coach names it; a preset name (driver, 3-wood, 5-iron, "
        "wedge, paper-driver) also gives the model its descriptor",
    )
    label: Label = ""
    session_id: RowId | None = Field(None, description="a recording session of this golfer")
    kind: SwingKind = "full"
    # Inline, not a $ref: the upload routes put this schema into the OpenAPI document whole.
    additions: Annotated[
        list[Addition],
        WithJsonSchema({"type": "array", "maxItems": 10, "items": Addition.model_json_schema()}),
    ] = Field(default_factory=list, max_length=10, description="known additions it carried")
    club_id: RowId | None = Field(None, description="a club of the coach's library")


class SwingJSON(SwingMeta):
    recording: dict[str, Any] = Field(
        description="a sim recording: 2-D columns {t, wrist_y, wrist_z, club_y, club_z[, shoulder_y, "
        "shoulder_z]} or 3-D {t, markers: {wrist, club[, shoulder]}, hub?}"
    )


class SwingPublic(Out):
    id: int
    golfer_id: int
    date: dt.date = Field(validation_alias=AliasChoices("recorded_on", "date"))
    club: str
    label: str
    source: str
    n_samples: int
    duration_s: float = Field(description="first to last sample, s")
    has_shoulder: bool
    phi: float | None
    plane_residual_mm: float | None
    created_at: UTCDateTime
    session_id: int | None
    kind: str
    additions: list[dict[str, Any]]
    club_id: int | None
    club_spec: dict[str, Any] | None = Field(
        description="the club's descriptor (sim.clubs.Club, SI) when known"
    )


class SwingDetail(SwingPublic):
    recording: dict[str, list[float | None]] = Field(
        description="swing-plane samples in the 2-D column form (null where a marker was not seen)"
    )


# -- jobs ------------------------------------------------------------------------------------
def _whole(value: object) -> object:
    # JSON Schema's integer includes 7.0; strict mode alone would refuse it.
    return int(value) if isinstance(value, float) and value.is_integer() else value


JobId = Annotated[int, Field(ge=1, le=2**31 - 1), BeforeValidator(_whole)]
Seed = Annotated[int, Field(ge=0, le=2**31 - 1), BeforeValidator(_whole)]
Budget = Annotated[
    float, Field(gt=0, le=86_400, description="seconds; the work returns its best so far")
]


Restarts = Annotated[
    int,
    Field(ge=0, le=20, description="extra rounds of the fit's global search, for a deeper search"),
    BeforeValidator(_whole),
]


class FitJob(Strict):
    kind: Literal["fit"]
    model: Model = "shoulder-arm-club"
    seed: Seed = 0
    restarts: Restarts = 0
    time_budget: Budget | None = None


class OptimizeJob(Strict):
    kind: Literal["optimize"]
    free: Literal["paper", "timing"] = "paper"
    fit_job_id: JobId | None = Field(
        None, description="fit to start from; default the swing's latest"
    )
    time_budget: Budget | None = None


class StudyJob(Strict):
    kind: Literal["study"]
    study: Literal["factoring", "scaling", "sensitivity"]
    fit_job_id: JobId | None = Field(None, description="fit to study; default the swing's latest")
    time_budget: Budget | None = None


class SessionFitJob(Strict):
    kind: Literal["session-fit"]
    time_budget: Budget | None = None
    late: bool = Field(False, description="free each swing's late torque slopes too")


JobCreate = Annotated[FitJob | OptimizeJob | StudyJob, Field(discriminator="kind")]
Status = Literal["queued", "running", "succeeded", "failed", "cancelled"]


class JobPublic(Out):
    id: int
    swing_id: int | None = Field(description="the swing of a fit, search or study")
    session_id: int | None = Field(None, description="the session of a session-fit")
    golfer_id: int
    kind: str
    options: dict[str, Any]
    status: Status
    progress: float = Field(description="fraction done, 0-1")
    message: str
    error: str | None
    attempts: int
    created_at: UTCDateTime
    started_at: UTCDateTime | None
    finished_at: UTCDateTime | None


# -- results ---------------------------------------------------------------------------------
class ResultSummary(Out):
    id: int
    job_id: int
    swing_id: int | None
    session_id: int | None = None
    golfer_id: int
    kind: str
    body_version_id: int | None = Field(
        None, description="the identified body used; null: the standard man scaled to him"
    )
    impact_speed: float | None
    created_at: UTCDateTime


class ResultPublic(ResultSummary):
    data: dict[str, Any] = Field(
        description="the sim result: FitResult, OptimizeResult or study dict"
    )


class SessionPoint(BaseModel):
    swing_id: int
    date: dt.date
    club: str
    label: str
    fit_job_id: int
    model: str
    impact_speed: float | None
    rms_residual_mm: float | None
    strengths: dict[str, float | None] = Field(description="fitted tau_smx, tau_amx, tau_wmx, N m")
    parameters: dict[str, float | None]
    uncertainties: dict[str, float | None]
    optimized_speed: float | None = Field(None, description="near-optimal impact speed, m/s")
    gain_percent: float | None = None


class GolferHistory(BaseModel):
    golfer_id: int
    sessions: list[SessionPoint]


# -- sessions, clubs, identified bodies -------------------------------------------------------
Fixable = Literal["z1", "M_h", "I_h"]


class SessionCreate(Strict):
    date: ISODate | None = Field(None, description="day of the session; default today")
    label: Label = ""
    notes: Notes = ""
    fixed: dict[Fixable, Annotated[float, Field(gt=0.0, le=10.0)]] = Field(
        default_factory=dict,
        description="body values measured instead of the tables': z1 m, M_h kg, I_h kg m²",
    )


class SessionPublic(Out):
    id: int
    golfer_id: int
    date: dt.date = Field(validation_alias=AliasChoices("recorded_on", "date"))
    label: str
    notes: str
    fixed: dict[str, float]
    created_at: UTCDateTime


class BodyVersionPublic(Out):
    id: int
    golfer_id: int
    session_id: int | None
    job_id: int | None
    values: dict[str, float] = Field(
        description="I_s, y1, M_a, I_a, z1, z2, M_h, I_h (SI) and tau_smx, tau_amx, tau_wmx (N m)"
    )
    sigma: dict[str, float | None] = Field(description="1σ given the fixed values")
    base: dict[str, Any] = Field(description="J_s, J_a, h_a: what the data determine, with σ")
    fixed: dict[str, Any]
    determined: list[str]
    not_determined: list[str]
    n_swings: int
    rms_residual_mm: float | None
    noise_mm: float | None
    created_at: UTCDateTime


class SessionDetail(SessionPublic):
    status: Literal["empty", "recorded", "fitting", "identified"] = Field(
        description="no swings; swings, not fitted; a session-fit queued or running; identified"
    )
    kinds: dict[str, int] = Field(description="swings recorded of each kind")
    swings: list[SwingPublic]
    body: BodyVersionPublic | None = Field(description="the latest body it identified")
    jobs: list[JobPublic] = Field(description="its session-fit jobs, newest first")


MGrip = Annotated[float, Field(gt=0.0, le=2.0, description="grip part above the joint, kg")]
IGrip = Annotated[float, Field(gt=0.0, le=1.0, description="its inertia, kg m²")]
DGrip = Annotated[float, Field(ge=0.0, le=1.0, description="its mass centre below the wrist, m")]
Z3 = Annotated[float, Field(gt=-0.8, lt=0.0, description="shaft joint (negative: below), m")]
MS = Annotated[float, Field(gt=0.0, le=5.0, description="shaft and head below the joint, kg")]
IC = Annotated[float, Field(gt=0.0, le=5.0, description="their inertia about their centre")]
Z4 = Annotated[float, Field(ge=-1.6, lt=0.0, description="their mass centre, m")]
Z5 = Annotated[float, Field(ge=-1.6, le=-0.5, description="face centre, m")]
CS = Annotated[float, Field(gt=0.0, le=1e5, description="shaft stiffness, N m/rad")]
Hz = Annotated[float, Field(ge=1.0, le=20.0, description="lowest shaft frequency, grip held")]
DS = Annotated[float, Field(ge=0.0, le=100.0, description="shaft damping, N m s/rad")]
Area = Annotated[float, Field(ge=0.0, le=0.1, description="head's drag area, m²")]
Cd = Annotated[float, Field(ge=0.0, le=5.0, description="drag coefficient")]


class ClubCreate(Strict):
    """A club descriptor (sim.clubs.Club, SI, lengths along the club from the wrist, signed as
    the model's: below the wrist is negative).  Give the shaft stiffness C_s or the lowest
    frequency frequency_hz; the whole is checked by sim (each error names the field)."""

    name: ClubName
    m_grip: MGrip
    I_grip: IGrip
    d_grip: DGrip = 0.0
    z3: Z3
    M_s: MS
    I_c: IC
    z4: Z4
    z5: Z5
    C_s: CS | None = None
    frequency_hz: Hz | None = None
    D_s: DS = 1.0
    A: Area = 0.0036
    C_d: Cd = 0.4


class ClubUpdate(Strict):
    """Fields to change; the merged descriptor is checked again as a whole."""

    name: ClubName | None = None
    m_grip: MGrip | None = None
    I_grip: IGrip | None = None
    d_grip: DGrip | None = None
    z3: Z3 | None = None
    M_s: MS | None = None
    I_c: IC | None = None
    z4: Z4 | None = None
    z5: Z5 | None = None
    C_s: CS | None = None
    frequency_hz: Hz | None = None
    D_s: DS | None = None
    A: Area | None = None
    C_d: Cd | None = None


class ClubPublic(BaseModel):
    id: int | None = Field(description="the library club's id; null for a preset")
    name: str
    descriptor: dict[str, float] = Field(description="sim.clubs.Club's fields, SI")
    frequency_hz: float = Field(description="lowest shaft frequency, grip held, Hz")
    mass_kg: float = Field(description="grip part, shaft and head, kg")
    created_at: UTCDateTime | None = None
    updated_at: UTCDateTime | None = None


class PlanPublic(BaseModel):
    basis: str = Field(description="where the model is linearised: the session's fit, or none")
    fit_job_id: int | None
    criterion: str
    noise_mm: float
    current: dict[str, float | None] = Field(description="relative σ now (null: undetermined)")
    ranking: list[dict[str, Any]] = Field(description="the next swings to record, best first")
    protocol: list[dict[str, Any]] = Field(description="the smallest protocol to record next")
    protocol_sigma: dict[str, float]
    meets_targets: bool
    targets: dict[str, float]
    wall_time_s: float


class Health(BaseModel):
    status: Literal["ok", "unavailable"]
    database: str
    broker: str


# -- captures and marker mappings (docs/capture.md) --------------------------------------------
# A label, or |-separated alternatives, each with something to match after any "Subject:"
# prefix besides blanks and _ - . (which matching ignores: sim.capture.mapping); then, after
# each >, a per-frame stand-in written the same way.
_ALTERNATIVE = f"[^|>{_CONTROL}]*?[^\\s_\\-.:|>{_CONTROL}][^:|>{_CONTROL}]*"
_CHOICE = f"{_ALTERNATIVE}(\\|{_ALTERNATIVE})*"
LABEL_PATTERN = f"^{_CHOICE}(>{_CHOICE})*$"
MarkerLabel = Annotated[
    str,
    Field(
        min_length=1,
        max_length=200,
        pattern=LABEL_PATTERN,
        description="a label; `A|B` alternatives; `A>B>C` B, else C, stands in where A is not seen",
    ),
]
#: An upload's ``mapping`` that reads as an id: ASCII digits (between the blanks a form trims).
ID_LIKE = " *[0-9]+ *"


def _not_an_id(name: str) -> str:
    """A saved mapping's name is never read as an id, so an id and a name never pick two
    mappings."""
    if re.fullmatch(ID_LIKE, name):
        raise ValueError("digits alone are read as a mapping's id: the name needs a word too")
    return name


if TYPE_CHECKING:
    MappingName: TypeAlias = str
    SavedMappingName: TypeAlias = str
else:
    #: What an upload's ``mapping`` names: a built-in, or a saved mapping's id or name.
    MappingName = _text_type(64, min_length=1)
    SavedMappingName = Annotated[
        MappingName,
        AfterValidator(_not_an_id),
        WithJsonSchema(
            TypeAdapter(MappingName).json_schema() | {"not": {"pattern": f"^{ID_LIKE}$"}}
        ),
    ]
MarkerLabels = Annotated[
    list[MarkerLabel],
    Field(min_length=1, max_length=2, description="one label, or two averaged; `A|B` alternatives"),
]
FaceOffset = Annotated[
    float,
    Field(
        ge=-0.5,
        le=0.5,
        description="m from the second club marker (or the head cluster) to the face, along the "
        "shaft; null: 0, or estimated at address for a club found by its motion",
    ),
]


class MappingCreate(Strict):
    """A marker mapping: which of a lab's labels are which body point (sim.capture.MarkerMap)."""

    name: SavedMappingName
    left_wrist: MarkerLabels | None = None
    right_wrist: MarkerLabels | None = None
    left_shoulder: MarkerLabel | None = None
    right_shoulder: MarkerLabel | None = None
    club: MarkerLabels | None = Field(
        None,
        description="the face centre, or two shaft markers grip side first; left out, the club "
        "is found by its motion (its fastest rigid cluster is the head, the next the shaft)",
    )
    face_offset_m: FaceOffset | None = None
    hub: MarkerLabels | None = Field(None, description="overrides the shoulders' midpoint")
    ball: MarkerLabel | None = Field(None, description="with it, impact is the ball-line crossing")


class MappingUpdate(Strict):
    """Changes to a saved mapping; a slot set to null is removed (name and club: unchanged)."""

    name: SavedMappingName | None = None
    left_wrist: MarkerLabels | None = None
    right_wrist: MarkerLabels | None = None
    left_shoulder: MarkerLabel | None = None
    right_shoulder: MarkerLabel | None = None
    club: MarkerLabels | None = None
    face_offset_m: FaceOffset | None = None
    hub: MarkerLabels | None = None
    ball: MarkerLabel | None = None


class MappingPublic(BaseModel):
    id: int | None = Field(description="null for a built-in mapping")
    name: str
    built_in: bool
    mapping: dict[str, Any] = Field(description="the MarkerMap: each slot's labels")
    created_at: UTCDateTime | None = None
    updated_at: UTCDateTime | None = None


CaptureTime = Annotated[
    float, Field(ge=0.0, le=1000.0, description="s from the capture's first frame")
]


class SegmentationSet(Strict):
    top_s: CaptureTime
    impact_s: CaptureTime


class SegmentationPublic(BaseModel):
    t_top: float = Field(description="top of the backswing, s from the capture's first frame")
    t_impact: float = Field(description="impact, s from the capture's first frame")
    top_reason: str
    impact_reason: str
    window: list[float] = Field(description="the downswing with its margin, s: shown, not fitted")
    given: bool = Field(description="set by a person")


class CapturePublic(BaseModel):
    swing_id: int
    format: str = Field(description="c3d or trc")
    rate: float = Field(description="frame rate, Hz")
    n_frames: int
    duration_s: float = Field(description="first to last frame, s")
    units: str = Field(description="the file's length unit (stored in m)")
    up_axis: str
    up_reason: str
    handedness: str
    handedness_reason: str
    mapping: str = Field(description="the marker mapping applied")
    labels_used: dict[str, Any] = Field(description="the file's labels behind each point")
    segmentation: SegmentationPublic
    automatic: SegmentationPublic = Field(description="the segmentation read off the capture")
    overridden: bool
    dropped_frames: int = Field(description="frames with a point not seen, whole capture")
    dropped: dict[str, Any] = Field(
        description="frames, downswing_frames, fitted_samples, each point's gaps as "
        "[first, last] file frames, and the file's points dropped with the reason (points)"
    )
    filled: list[dict[str, Any]] = Field(
        default_factory=list,
        description="each marker's frames rebuilt from its stand-ins: label, frames ([first, "
        "last] file frames), n_frames, from (the stand-ins), how, rms_mm (the same rule's error "
        "where the marker is seen)",
    )
    club_found: dict[str, Any] | None = Field(
        None,
        description="the club found by its motion: head and shaft clusters, face_offset_m, "
        "with the reasons",
    )
    hub_estimate: dict[str, Any] | None = Field(
        None,
        description="without shoulders: the hub as the centre of the hands' arc (how, "
        "sigma_mm in the plane, radius_m, arc_rms_mm)",
    )
    phi: float = Field(description="the downswing's swing-plane inclination, rad")
    plane_residual_mm: float
    stated_speed: float | None = Field(
        None, description="a club-head speed another instrument measured (m/s), as uploaded"
    )
    stated_s: float | None = Field(
        None,
        description="the instant stated_speed applies to (s from the first frame); null: impact",
    )
