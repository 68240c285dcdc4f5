"""The reads and writes that the API, the dashboard and the 3-D viewer share: plain functions of
a database session (the ``crud.py`` of FastAPI's full-stack template).

Nothing here knows HTTP.  A row that is missing or another coach's is ``None``; a request that
the stored state cannot satisfy raises :class:`Conflict`; a job the queue refused raises
:class:`QueueUnavailable`.  Each caller answers those its own way: the API with 404, 409 and
503 (:mod:`app.api.errors`), the dashboard with a page that says so, the viewer with its notice.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, TypeVar

import numpy as np
from celery import Celery
from sqlalchemy import update
from sqlmodel import Session, SQLModel, col, func, select
from sqlmodel.sql.expression import Select, SelectOfScalar

from app import arrays
from app.jobs import send_job
from app.models import (
    TERMINAL,
    BodyVersion,
    Coach,
    Golfer,
    Job,
    JobStatus,
    LibraryClub,
    MarkerMapping,
    Result,
    Swing,
    SwingCapture,
    SwingSession,
    utcnow,
)
from app.schemas import ClubPublic, JobCreate, SessionFitJob, SessionPoint
from app.security import hash_token, new_token

T = TypeVar("T", bound=SQLModel)

#: The fitted strengths a golfer's history shows (N m).
STRENGTHS = ("tau_smx", "tau_amx", "tau_wmx")
#: Table 3's swing-plane angle φ (rad), for a 2-D recording fitted without one.
DEFAULT_PHI = 0.6109


class Conflict(Exception):
    """The request is well formed, but the stored state cannot satisfy it."""


class QueueUnavailable(Exception):
    """The job queue (the broker) refused the job; nothing was stored."""


# -- rows of a coach ---------------------------------------------------------------------------
def get_owned(session: Session, table: type[T], id_: int, coach: Coach) -> T | None:
    """The row of ``table`` with id ``id_`` if it belongs to ``coach``; otherwise None (another
    coach's row is as missing as one that never was)."""
    row = session.get(table, id_)
    if row is None or getattr(row, "coach_id", None) != coach.id:
        return None
    return row


def row_id(
    row: Coach
    | Golfer
    | Swing
    | Job
    | Result
    | SwingSession
    | LibraryClub
    | BodyVersion
    | MarkerMapping
    | SwingCapture,
) -> int:
    """The id of a stored row (a row read from the database always has one)."""
    if row.id is None:
        raise ValueError(f"{type(row).__name__} is not stored yet")
    return row.id


# -- coaches -----------------------------------------------------------------------------------
def create_coach(session: Session, name: str) -> tuple[Coach, str]:
    """A new coach and his token (the only time the token exists in clear)."""
    token = new_token()
    coach = Coach(name=name, token_hash=hash_token(token))
    session.add(coach)
    session.commit()
    session.refresh(coach)
    return coach, token


def coach_by_token(session: Session, token: str) -> Coach | None:
    """The coach whose token this is; None for an empty or unknown one.

    The read transaction ends here: on SQLite every transaction holds the write lock
    (:mod:`app.db`), and the caller may next await a request body with this session idle.
    """
    coach = None
    if token.strip():
        coach = session.exec(
            select(Coach).where(Coach.token_hash == hash_token(token.strip()))
        ).first()
    session.commit()
    return coach


def list_coaches(session: Session) -> list[Coach]:
    """Every coach, oldest first."""
    return list(session.exec(select(Coach).order_by(col(Coach.id))).all())


def coaches_named(session: Session, name: str) -> list[Coach]:
    """The coaches called ``name`` (names need not be unique), oldest first."""
    return list(session.exec(select(Coach).where(Coach.name == name).order_by(col(Coach.id))).all())


def rotate_token(session: Session, coach: Coach) -> str:
    """Give ``coach`` a new token; the old one stops working at once.  Returns the new one."""
    token = new_token()
    coach.token_hash = hash_token(token)
    session.add(coach)
    session.commit()
    session.refresh(coach)
    return token


# -- golfers -----------------------------------------------------------------------------------
def body_parameters(height_m: float, mass_kg: float) -> dict[str, float]:
    """The paper's standard man (90 kg, 1.83 m) scaled to the golfer, as it scaled Bernard Hunt."""
    from sim.presets import standard_man

    return {k: float(v) for k, v in standard_man(height_m, mass_kg).items()}


def create_golfer(session: Session, coach: Coach, fields: Mapping[str, Any]) -> Golfer:
    """A new golfer of ``coach`` (``fields``: name, handedness, height_m, mass_kg, notes); his
    body starts from the standard man scaled to his height and mass."""
    golfer = Golfer(
        coach_id=row_id(coach),
        parameters=body_parameters(fields["height_m"], fields["mass_kg"]),
        **fields,
    )
    session.add(golfer)
    session.commit()
    session.refresh(golfer)
    return golfer


def update_golfer(session: Session, golfer: Golfer, changes: Mapping[str, Any]) -> Golfer:
    """Apply ``changes``; a new height or mass rescales his body parameters."""
    for name, value in changes.items():
        setattr(golfer, name, value)
    if "height_m" in changes or "mass_kg" in changes:
        golfer.parameters = body_parameters(golfer.height_m, golfer.mass_kg)
    golfer.updated_at = utcnow()
    session.add(golfer)
    session.commit()
    session.refresh(golfer)
    return golfer


def list_golfers(
    session: Session, coach: Coach, offset: int = 0, limit: int | None = None, by_name: bool = False
) -> list[Golfer]:
    """The coach's golfers, by id (the API's stable order) or by name (the dashboard's)."""
    order = (col(Golfer.name), col(Golfer.id)) if by_name else (col(Golfer.id),)
    q = select(Golfer).where(Golfer.coach_id == coach.id).order_by(*order).offset(offset)
    return list(session.exec(q if limit is None else q.limit(limit)).all())


def delete(session: Session, row: Golfer | Swing | LibraryClub | MarkerMapping) -> None:
    """Delete a golfer, a swing, a library club or a marker mapping; the foreign keys cascade to
    swings, jobs, results and captures (a deleted club leaves its swings their resolved
    descriptor)."""
    session.delete(row)
    session.commit()


# -- swings ------------------------------------------------------------------------------------
def create_swing(
    session: Session,
    coach: Coach,
    golfer: Golfer,
    recording: Any,
    source: str,
    recorded_on: dt.date | None = None,
    club: str = "",
    label: str = "",
    capture: Any = None,
    session_fields: Mapping[str, Any] | None = None,
) -> Swing:
    """Store a :class:`sim.recording.Recording` as a swing of ``golfer`` (one row, one commit:
    a rejected upload has written nothing); with the :class:`sim.capture.Capture` it was
    imported from, if any, in a row of its own in the same commit.  ``session_fields``: its
    session_id, kind, additions, club_spec and club_id (:func:`swing_session_fields`)."""
    swing = Swing(
        golfer_id=row_id(golfer),
        coach_id=row_id(coach),
        recorded_on=recorded_on or dt.date.today(),
        club=club,
        label=label,
        source=source,
        n_samples=0,
        duration_s=0.0,
        has_shoulder=False,
        samples=b"",
        **(session_fields or {}),
    )
    _set_samples(swing, recording)
    session.add(swing)
    if capture is not None:
        session.flush()  # the swing's id, for its capture
        session.add(_capture_row(capture, swing))
    session.commit()
    session.refresh(swing)
    return swing


def _set_samples(swing: Swing, recording: Any) -> None:
    """The swing's samples and the scalars read off them, from a Recording."""
    samples = {"t": recording.t}
    for marker in ("wrist", "club", "shoulder"):  # an elementary swing has no club or wrist
        if getattr(recording, marker) is not None:
            samples[marker] = getattr(recording, marker)
    _, swing.samples = arrays.pack(samples)
    swing.n_samples = len(recording.t)
    swing.duration_s = float(recording.t[-1] - recording.t[0])
    swing.has_shoulder = recording.shoulder is not None
    swing.phi = recording.phi
    swing.plane_residual_mm = recording.plane_residual_mm


def list_swings(
    session: Session,
    golfer: Golfer,
    offset: int = 0,
    limit: int | None = None,
    newest_first: bool = False,
) -> list[Swing]:
    """The golfer's swings by recording date (then upload order)."""
    order = (col(Swing.recorded_on), col(Swing.id))
    q = (
        select(Swing)
        .where(Swing.golfer_id == golfer.id)
        .order_by(*(c.desc() for c in order) if newest_first else order)
        .offset(offset)
    )
    return list(session.exec(q if limit is None else q.limit(limit)).all())


def swing_counts(session: Session, coach: Coach) -> dict[int, int]:
    """Golfer id -> number of swings, for the coach's golfers that have any."""
    rows = session.exec(
        select(Swing.golfer_id, func.count(col(Swing.id)))
        .where(Swing.coach_id == coach.id)
        .group_by(col(Swing.golfer_id))
    ).all()
    return dict(rows)


# -- jobs --------------------------------------------------------------------------------------
def list_jobs(
    session: Session,
    coach: Coach,
    status: str | None = None,
    offset: int = 0,
    limit: int | None = None,
) -> list[Job]:
    """The coach's jobs, newest first, of one status if given."""
    q = select(Job).where(Job.coach_id == coach.id)
    if status:
        q = q.where(Job.status == status)
    q = q.order_by(col(Job.id).desc()).offset(offset)
    return list(session.exec(q if limit is None else q.limit(limit)).all())


def swing_jobs(session: Session, swing: Swing, newest_first: bool = False) -> list[Job]:
    """The swing's jobs, oldest (or newest) first."""
    order = col(Job.id).desc() if newest_first else col(Job.id)
    return list(session.exec(select(Job).where(Job.swing_id == swing.id).order_by(order)).all())


def queue_job(session: Session, celery: Celery, coach: Coach, swing: Swing, spec: JobCreate) -> Job:
    """Write a queued job row for ``spec`` and send it to the workers.

    An optimize or study job snapshots the fit it starts from (:func:`fit_snapshot`), so that it
    does not change when newer fits arrive.  If the queue refuses the job, the row is deleted
    again and :class:`QueueUnavailable` raised.
    """
    if swing.kind != "full":
        raise Conflict(
            f"swing {swing.id} is a {swing.kind} swing: it is fitted with its session "
            "(POST /sessions/{id}/jobs, kind session-fit)"
        )
    options = spec.model_dump(exclude={"kind"}, exclude_none=True)
    if spec.kind != "fit":
        options["fit"] = fit_snapshot(session, swing, options.pop("fit_job_id", None))
    job = Job(
        swing_id=row_id(swing),
        golfer_id=swing.golfer_id,
        coach_id=row_id(coach),
        kind=spec.kind,
        options=options,
        message="queued",
    )
    return _send(session, celery, job)


def _send(session: Session, celery: Celery, job: Job) -> Job:
    """Store the queued ``job`` and send it; deleted again if the queue refuses it."""
    session.add(job)
    session.commit()
    session.refresh(job)
    try:
        job.task_id = send_job(celery, row_id(job))
    except Exception as exc:  # whatever the broker raised, the job is not queued
        session.delete(job)
        session.commit()
        raise QueueUnavailable(f"the job queue is unavailable: {exc}") from exc
    session.add(job)
    session.commit()
    return job


def fit_snapshot(session: Session, swing: Swing, fit_job_id: int | None = None) -> dict[str, Any]:
    """The fit a search or study starts from: ``fit_job_id``'s, else the swing's latest
    succeeded fit, as ``{job_id, model, parameters}``.  :class:`Conflict` when there is none."""
    result = latest_result(session, row_id(swing), "fit", job_id=fit_job_id)
    if result is None:
        if fit_job_id is not None:
            raise Conflict(
                f"fit_job_id: job {fit_job_id} is not a succeeded fit of swing {swing.id}"
            )
        raise Conflict(
            f"swing {swing.id} has no succeeded fit yet: queue a fit job first "
            "(or name one with fit_job_id)"
        )
    return {
        "job_id": result.job_id,
        "model": result.summary["model"],
        "parameters": result.summary["parameters"],
        "body_version_id": result.body_version_id,
    }


def cancel_job(session: Session, job: Job) -> Job:
    """Cancel: a queued job at once, a running one at its worker's next progress check.
    :class:`Conflict` if it has already finished."""
    if job.status in TERMINAL:
        raise Conflict(f"job {job.id} has already {job.status}")
    # Conditional updates, because a worker may be changing the row at the same moment.
    session.exec(
        update(Job)
        .where(col(Job.id) == job.id, col(Job.status) == JobStatus.queued)
        .values(
            status=JobStatus.cancelled,
            cancel_requested=True,
            finished_at=utcnow(),
            message="cancelled before it started",
        )
    )
    session.exec(
        update(Job)
        .where(col(Job.id) == job.id, col(Job.status) == JobStatus.running)
        .values(cancel_requested=True, message="cancel requested")
    )
    session.commit()
    session.refresh(job)
    return job


# -- results -----------------------------------------------------------------------------------
Q = TypeVar("Q", SelectOfScalar[Result], Select[Result, Swing])


def _succeeded(query: Q) -> Q:
    """``query`` (of results) kept to the results of succeeded jobs: every "latest result" and
    every history is read through here."""
    return query.join(Job, col(Job.id) == col(Result.job_id)).where(
        col(Job.status) == JobStatus.succeeded
    )


def latest_result(
    session: Session, swing_id: int, kind: str, job_id: int | None = None
) -> Result | None:
    """The swing's newest succeeded result of ``kind`` (``job_id``'s, if given), or None."""
    q = _succeeded(select(Result)).where(col(Result.swing_id) == swing_id, col(Result.kind) == kind)
    if job_id is not None:
        q = q.where(col(Result.job_id) == job_id)
    return session.exec(q.order_by(col(Result.id).desc())).first()


def job_result(session: Session, job: Job) -> Result | None:
    """The result a job stored, if it has one (a succeeded job has exactly one)."""
    return session.exec(select(Result).where(Result.job_id == job.id)).first()


def list_results(
    session: Session,
    swing: Swing | None = None,
    golfer: Golfer | None = None,
    kind: str | None = None,
) -> list[Result]:
    """The results of one swing's or one golfer's jobs, of one kind if given, newest first."""
    q = select(Result)
    if swing is not None:
        q = q.where(Result.swing_id == swing.id)
    if golfer is not None:
        q = q.where(Result.golfer_id == golfer.id)
    if kind:
        q = q.where(Result.kind == kind)
    return list(session.exec(q.order_by(col(Result.id).desc())).all())


def store_with_result(session: Session, job_id: int, key: str, value: Any) -> None:
    """Add ``value`` under ``key`` to the data of job ``job_id``'s result (something computed
    from it later, such as its speed landscape), arrays packed as :func:`app.arrays.pack`."""
    result = session.exec(select(Result).where(Result.job_id == job_id)).first()
    if result is None:
        return  # deleted meanwhile: nothing to add to
    tree = arrays.unpack(result.summary, result.arrays)
    tree[key] = value
    result.summary, result.arrays = arrays.pack(tree)
    session.add(result)
    session.commit()


def histories(session: Session, golfer_ids: Iterable[int]) -> dict[int, list[SessionPoint]]:
    """Each golfer's fitted sessions, oldest first: one point per swing with a succeeded fit
    (its latest), with the swing's latest near-optimal search beside it.  One query for any
    number of golfers."""
    ids = sorted(set(golfer_ids))
    out: dict[int, list[SessionPoint]] = {golfer_id: [] for golfer_id in ids}
    if not ids:
        return out
    rows = session.exec(
        _succeeded(select(Result, Swing))
        .join(Swing, col(Swing.id) == col(Result.swing_id))
        .where(col(Result.golfer_id).in_(ids), col(Result.kind).in_(("fit", "optimize")))
        .order_by(col(Swing.recorded_on), col(Swing.id), col(Result.id))
    ).all()
    latest_fit: dict[int, tuple[Result, Swing]] = {}
    latest_opt: dict[int, Result] = {}
    for result, swing in rows:  # ascending ids: the last one seen per swing is the latest
        if result.kind == "fit":
            latest_fit[row_id(swing)] = (result, swing)
        else:
            latest_opt[row_id(swing)] = result
    for result, swing in latest_fit.values():
        out[swing.golfer_id].append(_session_point(result, swing, latest_opt.get(row_id(swing))))
    return out


def history(session: Session, golfer: Golfer) -> list[SessionPoint]:
    """The golfer's fitted sessions, oldest first (see :func:`histories`)."""
    return histories(session, [row_id(golfer)])[row_id(golfer)]


def _session_point(fit: Result, swing: Swing, opt: Result | None) -> SessionPoint:
    s = fit.summary
    params = s.get("parameters", {})
    return SessionPoint(
        swing_id=row_id(swing),
        date=swing.recorded_on,
        club=swing.club,
        label=swing.label,
        fit_job_id=fit.job_id,
        model=s.get("model", ""),
        impact_speed=fit.impact_speed,
        rms_residual_mm=s.get("rms_residual_mm"),
        strengths={k: params.get(k) for k in STRENGTHS if k in params},
        parameters=params,
        uncertainties=s.get("uncertainties", {}),
        optimized_speed=opt.impact_speed if opt else None,
        gain_percent=opt.summary.get("gain_percent") if opt else None,
    )


@dataclass
class GolferRow:
    """A line of the coach's golfer list."""

    golfer: Golfer
    n_swings: int
    latest: SessionPoint | None  # his most recent fitted session


def golfer_rows(session: Session, coach: Coach) -> list[GolferRow]:
    """The coach's golfers by name, each with his number of swings and latest fitted session:
    three queries, however many golfers."""
    golfers = list_golfers(session, coach, by_name=True)
    counts = swing_counts(session, coach)
    found = histories(session, [row_id(g) for g in golfers])
    return [
        GolferRow(g, counts.get(row_id(g), 0), found[row_id(g)][-1] if found[row_id(g)] else None)
        for g in golfers
    ]


@dataclass
class SwingBundle:
    """A swing with what its page and its 3-D view show: the recording, the latest fit and
    near-optimal search (as :func:`app.arrays.unpack` trees), and its jobs, newest first."""

    swing: Swing
    recording: dict[str, np.ndarray]
    fit: dict[str, Any] | None = None
    fit_job_id: int | None = None
    optimize: dict[str, Any] | None = None
    optimize_job_id: int | None = None
    jobs: Sequence[Job] = field(default_factory=list)

    @property
    def phi(self) -> float:
        """The plane inclination φ (rad): the recording's own (3-D upload), else the fitted
        model's, else Table 3's."""
        if self.swing.phi is not None:
            return float(self.swing.phi)
        params = (self.fit or {}).get("parameters", {})
        return float(params.get("phi") or DEFAULT_PHI)


def swing_bundle(session: Session, swing: Swing) -> SwingBundle:
    """The swing, its latest fit and near-optimal search, and its jobs."""
    bundle = SwingBundle(swing=swing, recording=arrays.load_arrays(swing.samples))
    fit = latest_result(session, row_id(swing), "fit")
    if fit is not None:
        bundle.fit = arrays.unpack(fit.summary, fit.arrays)
        bundle.fit_job_id = fit.job_id
    opt = latest_result(session, row_id(swing), "optimize")
    if opt is not None:
        bundle.optimize = arrays.unpack(opt.summary, opt.arrays)
        bundle.optimize_job_id = opt.job_id
    bundle.jobs = swing_jobs(session, swing, newest_first=True)
    return bundle


# -- captures ----------------------------------------------------------------------------------
def _capture_row(capture: Any, swing: Swing) -> SwingCapture:
    """A :class:`sim.capture.Capture` as stored: its points as npz, the rest as JSON."""
    from sim.jsonable import finite

    stored = capture.to_json()
    for key in ("lab", "recording", "segmentation"):
        stored.pop(key)
    _, points = arrays.pack({"lab": capture.lab})
    segmentation = capture.segmentation.to_json()
    return SwingCapture(
        swing_id=row_id(swing),
        coach_id=swing.coach_id,
        format=capture.source["format"],
        rate=float(capture.source["rate"]),
        n_frames=int(capture.source["n_frames"]),
        units=str(capture.source["units"])[:8],
        up_axis=capture.frame.up_axis,
        handedness=capture.frame.handedness,
        dropped_frames=int(stored["dropped"]["frames"]),
        overridden=bool(capture.segmentation.given),
        points=points,
        summary=finite(stored),
        segmentation=segmentation,
        automatic=segmentation,
    )


def capture_of(session: Session, swing: Swing) -> SwingCapture | None:
    """The capture a swing was imported from (None for a CSV or JSON upload)."""
    return session.exec(select(SwingCapture).where(SwingCapture.swing_id == swing.id)).first()


def stored_capture(row: SwingCapture, segmentation: Mapping[str, Any] | None = None) -> Any:
    """The :class:`sim.capture.Capture` a row holds, under its segmentation or ``segmentation``."""
    from sim.capture import Capture

    lab = {
        path.split(arrays.SEP, 1)[1]: points.tolist()
        for path, points in arrays.load_arrays(row.points).items()
    }
    seg = dict(segmentation if segmentation is not None else row.segmentation)
    return Capture.from_json({**row.summary, "lab": lab, "segmentation": seg})


def _retrim(session: Session, swing: Swing, row: SwingCapture, capture: Any) -> SwingCapture:
    _set_samples(swing, capture.recording)
    row.segmentation = capture.segmentation.to_json()
    row.overridden = bool(capture.segmentation.given)
    row.summary = {**row.summary, "dropped": capture.dropped()}
    session.add(swing)
    session.add(row)
    session.commit()
    session.refresh(row)
    return row


def set_segmentation(
    session: Session, swing: Swing, row: SwingCapture, t_top: float, t_impact: float
) -> SwingCapture:
    """A person's top and impact (s from the capture's first frame): the swing's samples are
    re-trimmed to the new downswing.  :class:`sim.capture.CaptureError` (nothing written) for
    times the capture cannot take."""
    capture = stored_capture(row).resegment(t_top=t_top, t_impact=t_impact)
    return _retrim(session, swing, row, capture)


def reset_segmentation(session: Session, swing: Swing, row: SwingCapture) -> SwingCapture:
    """Back to the automatic segmentation, the swing's samples re-trimmed to it."""
    return _retrim(session, swing, row, stored_capture(row, row.automatic))


# -- marker mappings ---------------------------------------------------------------------------
def list_mappings(session: Session, coach: Coach) -> list[MarkerMapping]:
    """The coach's saved marker mappings, by name."""
    q = select(MarkerMapping).where(MarkerMapping.coach_id == coach.id)
    return list(session.exec(q.order_by(col(MarkerMapping.name), col(MarkerMapping.id))).all())


def _check_name(session: Session, coach: Coach, name: str, own_id: int | None = None) -> None:
    from sim.capture import BUILT_IN

    if name in BUILT_IN:
        raise Conflict(f"name: {name!r} is a built-in mapping's name")
    for other in list_mappings(session, coach):
        if other.name == name and other.id != own_id:
            raise Conflict(f"name: the coach has a mapping {name!r} already (id {other.id})")


def create_mapping(session: Session, coach: Coach, labels: Mapping[str, Any]) -> MarkerMapping:
    """Save a marker mapping (a validated :class:`sim.capture.MarkerMap`'s JSON); a name the
    coach or a built-in has already is a :class:`Conflict`."""
    _check_name(session, coach, str(labels["name"]))
    row = MarkerMapping(coach_id=row_id(coach), name=str(labels["name"]), labels=dict(labels))
    session.add(row)
    session.commit()
    session.refresh(row)
    return row


def update_mapping(
    session: Session, coach: Coach, row: MarkerMapping, labels: Mapping[str, Any]
) -> MarkerMapping:
    """Replace a saved mapping's labels (and name) with a validated MarkerMap's JSON."""
    _check_name(session, coach, str(labels["name"]), row.id)
    row.name = str(labels["name"])
    row.labels = dict(labels)
    row.updated_at = utcnow()
    session.add(row)
    session.commit()
    session.refresh(row)
    return row


def mapping_choices(session: Session, coach: Coach) -> dict[str, dict[str, Any]]:
    """What an upload's ``mapping`` may name among the coach's own: each saved mapping's
    MarkerMap JSON under its id (as text) and under its name."""
    rows = list_mappings(session, coach)
    out = {row.name: row.labels for row in rows} | {str(row_id(row)): row.labels for row in rows}
    session.commit()  # the read transaction ends: the upload is read next (see coach_by_token)
    return out


# -- sessions, the club library, identified bodies (docs/session.md) -------------------------
#: Job kinds run on a session rather than a swing.
SESSION_JOBS = ("session-fit",)


class InvalidField(Exception):
    """A value the schema allowed but sim (or the stored state) refuses: ``loc`` names it."""

    def __init__(self, loc: tuple[str | int, ...], problem: str) -> None:
        super().__init__(problem)
        self.loc = loc
        self.problem = problem


def field_loc(field_name: str | None) -> tuple[str | int, ...]:
    """sim's field path (``additions[2].at_m``) as a location: ``("additions", 2, "at_m")``."""
    import re

    out: list[str | int] = []
    for part in re.findall(r"[^.\[\]]+", field_name or ""):
        out.append(int(part) if part.isdigit() else part)
    return tuple(out)


def create_session(
    session: Session, coach: Coach, golfer: Golfer, fields: Mapping[str, Any]
) -> SwingSession:
    """A new recording session of ``golfer`` (``fields``: date, label, notes, fixed)."""
    row = SwingSession(
        golfer_id=row_id(golfer),
        coach_id=row_id(coach),
        recorded_on=fields.get("date") or dt.date.today(),
        label=fields.get("label", ""),
        notes=fields.get("notes", ""),
        fixed=dict(fields.get("fixed") or {}),
    )
    session.add(row)
    session.commit()
    session.refresh(row)
    return row


def list_sessions(session: Session, golfer: Golfer) -> list[SwingSession]:
    """The golfer's sessions by date (then creation order)."""
    q = select(SwingSession).where(SwingSession.golfer_id == golfer.id)
    return list(session.exec(q.order_by(col(SwingSession.recorded_on), col(SwingSession.id))))


def session_swings(session: Session, swing_session: SwingSession) -> list[Swing]:
    """The session's swings in upload order."""
    q = select(Swing).where(Swing.session_id == swing_session.id).order_by(col(Swing.id))
    return list(session.exec(q).all())


def session_jobs(session: Session, swing_session: SwingSession) -> list[Job]:
    """The session's jobs, newest first."""
    q = select(Job).where(Job.session_id == swing_session.id).order_by(col(Job.id).desc())
    return list(session.exec(q).all())


def list_bodies(session: Session, golfer: Golfer) -> list[BodyVersion]:
    """The golfer's identified body versions, newest first."""
    q = select(BodyVersion).where(BodyVersion.golfer_id == golfer.id)
    return list(session.exec(q.order_by(col(BodyVersion.id).desc())).all())


def latest_body(
    session: Session, golfer_id: int, session_id: int | None = None
) -> BodyVersion | None:
    """The golfer's newest identified body (of one session, if given), or None."""
    q = select(BodyVersion).where(BodyVersion.golfer_id == golfer_id)
    if session_id is not None:
        q = q.where(BodyVersion.session_id == session_id)
    return session.exec(q.order_by(col(BodyVersion.id).desc())).first()


def body_version_dict(body: BodyVersion) -> dict[str, Any]:
    """A stored version as ``SessionFitResult.body_version`` wrote it (for
    :func:`sim.session_fit.identified_start`)."""
    from sim.session_fit import BODY_FORMAT

    return {
        "format": BODY_FORMAT,
        "version": 1,
        "values": dict(body.values),
        "sigma": dict(body.sigma),
        "fixed": dict(body.fixed),
        "base": dict(body.base),
        "determined": list(body.determined),
        "not_determined": list(body.not_determined),
        "session": body.session_id,
        "swings": body.n_swings,
        "rms_residual_mm": body.rms_residual_mm,
        "noise_mm": body.noise_mm,
    }


def session_status(swings: Sequence[Swing], jobs: Sequence[Job], body: BodyVersion | None) -> str:
    """empty (no swing), fitting (a session-fit queued or running), identified (a body from
    it), else recorded."""
    if not swings:
        return "empty"
    if any(j.status in (JobStatus.queued, JobStatus.running) for j in jobs):
        return "fitting"
    return "identified" if body is not None else "recorded"


# -- the club library --------------------------------------------------------------------------
def club_descriptor(fields: Mapping[str, Any]) -> dict[str, float]:
    """A checked descriptor (sim.clubs.parse_club: C_s from frequency_hz when given), without
    its name; :class:`InvalidField` names what sim refuses."""
    from sim.clubs import parse_club
    from sim.models import InputError

    given = {k: v for k, v in fields.items() if v is not None}
    try:
        club = parse_club(given, "club")
    except InputError as exc:
        raise InvalidField(field_loc(exc.field)[1:], exc.problem) from None
    assert club is not None  # a mapping always gives a club
    return {k: float(v) for k, v in asdict(club).items() if k != "name"}


def create_club(session: Session, coach: Coach, fields: Mapping[str, Any]) -> LibraryClub:
    """A new club in the coach's library (checked by sim first: nothing stored if refused)."""
    descriptor = club_descriptor(fields)
    row = LibraryClub(coach_id=row_id(coach), name=fields["name"], descriptor=descriptor)
    session.add(row)
    session.commit()
    session.refresh(row)
    return row


def update_club(session: Session, club: LibraryClub, changes: Mapping[str, Any]) -> LibraryClub:
    """Apply ``changes`` and check the merged descriptor again; a new frequency_hz sets C_s."""
    merged: dict[str, Any] = {**club.descriptor, "name": club.name}
    merged |= {k: v for k, v in changes.items() if v is not None}
    # The stored descriptor holds C_s: a new frequency replaces it (both at once are refused).
    if changes.get("frequency_hz") is not None and changes.get("C_s") is None:
        merged.pop("C_s", None)
    club.descriptor = club_descriptor(merged)
    club.name = merged["name"]
    club.updated_at = utcnow()
    session.add(club)
    session.commit()
    session.refresh(club)
    return club


def list_clubs(session: Session, coach: Coach) -> list[LibraryClub]:
    """The coach's library, by name."""
    q = select(LibraryClub).where(LibraryClub.coach_id == coach.id)
    return list(session.exec(q.order_by(col(LibraryClub.name), col(LibraryClub.id))).all())


def sim_club(name: str, descriptor: Mapping[str, float]) -> Any:
    """A :class:`sim.clubs.Club` from a stored descriptor."""
    from sim.clubs import Club

    return Club(name=name, **{k: float(v) for k, v in descriptor.items()})


def club_public(
    name: str, descriptor: Mapping[str, float], row: LibraryClub | None = None
) -> ClubPublic:
    """A library club or a preset as the API shows it."""
    club = sim_club(name, descriptor)
    return ClubPublic(
        id=None if row is None else row.id,
        name=name,
        descriptor=dict(descriptor),
        frequency_hz=club.frequency_hz,
        mass_kg=club.mass,
        created_at=None if row is None else row.created_at,
        updated_at=None if row is None else row.updated_at,
    )


def club_presets() -> list[ClubPublic]:
    """sim's preset clubs (docs/session.md) as the API shows them."""
    from sim.clubs import CLUBS

    return [
        club_public(name, {k: v for k, v in asdict(c).items() if k != "name"})
        for name, c in CLUBS.items()
    ]


# -- a swing's session fields ------------------------------------------------------------------
def swing_session_fields(
    session: Session,
    coach: Coach,
    golfer: Golfer,
    session_id: int | None,
    kind: str,
    additions: Sequence[Mapping[str, Any]],
    club: str,
    club_id: int | None,
) -> dict[str, Any]:
    """The columns an upload's session fields give its swing: the session (the golfer's own),
    the additions checked by sim for the kind, the club resolved from the coach's library
    (``club_id``) or a preset named by ``club``.  :class:`InvalidField` names what is refused;
    nothing is written here."""
    from sim.bodies import parse_additions
    from sim.clubs import CLUBS
    from sim.models import InputError

    if session_id is not None:
        row = get_owned(session, SwingSession, session_id, coach)
        if row is None or row.golfer_id != golfer.id:
            raise InvalidField(("session_id",), f"no session {session_id} of golfer {golfer.id}")
    try:
        parsed = parse_additions([dict(a) for a in additions], kind, "additions")
    except InputError as exc:
        raise InvalidField(field_loc(exc.field), exc.problem) from None
    spec: dict[str, Any] | None = None
    if club_id is not None:
        lib = get_owned(session, LibraryClub, club_id, coach)
        if lib is None:
            raise InvalidField(("club_id",), f"no club {club_id} in the coach's library")
        spec = {"name": lib.name, **lib.descriptor}
    elif club in CLUBS:
        spec = asdict(CLUBS[club])
    if kind != "full" and (spec is not None or club):
        raise InvalidField(("club_id" if club_id else "club",), f"a {kind} swing has no club")
    return {
        "session_id": session_id,
        "kind": kind,
        "additions": [a.to_dict() for a in parsed],
        "club_spec": spec,
        "club_id": club_id,
    }


def recording_of(swing: Swing) -> Any:
    """The :class:`sim.recording.Recording` stored in a swing row (an elementary swing's
    missing markers None)."""
    from sim.recording import Recording

    data = arrays.load_arrays(swing.samples)
    return Recording(
        t=data["t"],
        wrist=data.get("wrist"),
        club=data.get("club"),
        shoulder=data.get("shoulder"),
        phi=swing.phi,
        plane_residual_mm=swing.plane_residual_mm,
    )


def sim_swing(swing: Swing) -> Any:
    """The :class:`sim.session.SessionSwing` a stored swing is."""
    from sim.bodies import Addition
    from sim.session import SessionSwing

    recording = recording_of(swing)
    spec = swing.club_spec
    club = None
    if spec is not None:
        club = sim_club(spec["name"], {k: v for k, v in spec.items() if k != "name"})
    label = swing.label or f"swing {swing.id}"
    return SessionSwing(
        swing.kind, recording, tuple(Addition(**a) for a in swing.additions), club, label
    )


def sim_session(session: Session, swing_session: SwingSession) -> tuple[Any, list[int]]:
    """The :class:`sim.session.Session` of the stored swings (the golfer's height and mass, the
    session's fixed values), and the swing ids in its order.  :class:`Conflict` without
    swings."""
    from sim.session import Session as SimSession

    swings = session_swings(session, swing_session)
    if not swings:
        raise Conflict(f"session {swing_session.id} has no swings yet: upload them first")
    golfer = session.get(Golfer, swing_session.golfer_id)
    assert golfer is not None  # the foreign key cascades
    sim = SimSession(
        tuple(sim_swing(s) for s in swings),
        golfer.height_m,
        golfer.mass_kg,
        dict(swing_session.fixed),
    )
    return sim, [row_id(s) for s in swings]


def queue_session_job(
    session: Session, celery: Celery, coach: Coach, swing_session: SwingSession, spec: SessionFitJob
) -> Job:
    """Queue a session-fit of ``swing_session`` (:class:`Conflict` when it has no swings)."""
    if not session_swings(session, swing_session):
        raise Conflict(f"session {swing_session.id} has no swings yet: upload them first")
    job = Job(
        swing_id=None,
        session_id=row_id(swing_session),
        golfer_id=swing_session.golfer_id,
        coach_id=row_id(coach),
        kind=spec.kind,
        options=spec.model_dump(exclude={"kind"}, exclude_none=True),
        message="queued",
    )
    return _send(session, celery, job)


def latest_session_fit(session: Session, swing_session: SwingSession) -> Result | None:
    """The session's newest succeeded session-fit result."""
    q = _succeeded(select(Result)).where(
        col(Result.session_id) == swing_session.id, col(Result.kind) == "session-fit"
    )
    return session.exec(q.order_by(col(Result.id).desc())).first()


def plan(session: Session, swing_session: SwingSession) -> dict[str, Any]:
    """sim.plan_session for the session: linearised at its latest session-fit when that fit
    covers every swing it now holds, else (no fit, or swings added since) from no session, for
    the golfer's latest identified body or the standard man scaled to him."""
    from sim.bodies import standard_body
    from sim.clubs import CLUBS
    from sim.presets import standard_man
    from sim.protocols import Golfer as SimGolfer
    from sim.protocols import preset_golfer
    from sim.session_fit import SessionFitResult
    from sim.session_plan import golfer_of_fit, plan_session

    golfer = session.get(Golfer, swing_session.golfer_id)
    assert golfer is not None
    swings = session_swings(session, swing_session)
    names = [s.club_spec["name"] for s in swings if s.club_spec and s.club_spec["name"] in CLUBS]
    club = max(set(names), key=names.count) if names else "paper-driver"
    fit_row = latest_session_fit(session, swing_session)
    tree = {} if fit_row is None else arrays.unpack(fit_row.summary, fit_row.arrays)
    # (The ids come back from the result's arrays as floats.)
    fitted_ids = [int(i) for i in tree.get("swing_ids", [])]
    result, basis, fit_job_id = None, "", None
    if fit_row is not None and fitted_ids == [row_id(s) for s in swings]:
        fields = SessionFitResult.__dataclass_fields__
        fitted = SessionFitResult(**{k: v for k, v in tree.items() if k in fields})
        sim, _ = sim_session(session, swing_session)
        try:
            result = plan_session(golfer_of_fit(fitted, sim), sim, fitted, None, club)
            basis, fit_job_id = f"the session-fit of job {fit_row.job_id}", fit_row.job_id
        except (KeyError, ValueError):
            # A fit of torso swings alone leaves the arm unseen (no z2): nothing to linearise
            # the full swings at, so the plan starts from what is known of him instead.
            result = None
    if result is None:
        known = latest_body(session, row_id(golfer))
        man = standard_man(golfer.height_m, golfer.mass_kg)
        if known is not None:
            from sim.bodies import Body

            body = Body(**{k: known.values[k] for k in Body.__dataclass_fields__})
            strengths = {n: known.values.get(n, man[n]) for n in STRENGTHS}
            basis = f"no usable fit of these swings: body version {known.id}"
        else:
            body = standard_body(golfer.height_m, golfer.mass_kg)
            strengths = {n: man[n] for n in STRENGTHS}
            basis = "no usable fit of these swings: the standard man scaled to him"
        start = SimGolfer(
            body, strengths, preset_golfer("gmh").timing, golfer.height_m, golfer.mass_kg
        )
        result = plan_session(start, club=club)
    out = result.to_dict()
    return {
        "basis": basis,
        "fit_job_id": fit_job_id,
        **{k: out[k] for k in ("criterion", "noise_mm", "current", "ranking", "protocol")},
        **{k: out[k] for k in ("protocol_sigma", "meets_targets", "targets", "wall_time_s")},
    }
