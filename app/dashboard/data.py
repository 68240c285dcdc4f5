"""Read-side queries shared by the dashboard pages and the 3-D viewer (:mod:`app.viewer.load`).

Ownership is checked by the callers (``app.api.errors.owned``); these functions read what a
coach may see and shape it for display.  The per-session trend reuses the API's own
``GET /golfers/{id}/history`` logic so the dashboard and the API never disagree.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sqlmodel import Session, col, func, select

from app import arrays
from app.api.routes.golfers import history as golfer_history
from app.models import Coach, Golfer, Job, JobStatus, Result, Swing
from app.schemas import SessionPoint

DEFAULT_PHI = 0.6109  # Table 3's swing-plane angle, for a 2-D recording fitted without one


@dataclass
class GolferRow:
    golfer: Golfer
    n_swings: int
    latest: SessionPoint | None  # his most recent fitted session


def golfer_rows(session: Session, coach: Coach) -> list[GolferRow]:
    golfers = session.exec(
        select(Golfer).where(Golfer.coach_id == coach.id).order_by(Golfer.name)
    ).all()
    counts = dict(
        session.exec(
            select(Swing.golfer_id, func.count(Swing.id))
            .where(Swing.coach_id == coach.id)
            .group_by(Swing.golfer_id)
        ).all()
    )
    rows = []
    for g in golfers:
        sessions = golfer_history(g.id, coach, session).sessions
        rows.append(GolferRow(g, counts.get(g.id, 0), sessions[-1] if sessions else None))
    return rows


def golfer_sessions(session: Session, coach: Coach, golfer: Golfer) -> list[SessionPoint]:
    return golfer_history(golfer.id, coach, session).sessions


def golfer_swings(session: Session, golfer: Golfer) -> list[Swing]:
    q = (
        select(Swing)
        .where(Swing.golfer_id == golfer.id)
        .order_by(col(Swing.recorded_on).desc(), col(Swing.id).desc())
    )
    return list(session.exec(q).all())


@dataclass
class SwingBundle:
    swing: Swing
    recording: dict[str, np.ndarray]
    fit: dict[str, Any] | None = None
    fit_job_id: int | None = None
    optimize: dict[str, Any] | None = None
    jobs: list[Job] = field(default_factory=list)

    @property
    def phi(self) -> float:
        """The plane inclination: the recording's own (3-D upload), else the fitted model's."""
        if self.swing.phi is not None:
            return float(self.swing.phi)
        params = (self.fit or {}).get("parameters", {})
        return float(params.get("phi") or DEFAULT_PHI)


def _latest_result(session: Session, swing_id: int, kind: str) -> Result | None:
    q = (
        select(Result)
        .join(Job, Job.id == Result.job_id)
        .where(Result.swing_id == swing_id, Result.kind == kind, Job.status == JobStatus.succeeded)
        .order_by(col(Result.id).desc())
    )
    return session.exec(q).first()


def swing_bundle(session: Session, swing: Swing) -> SwingBundle:
    bundle = SwingBundle(swing=swing, recording=arrays.load_arrays(swing.samples))
    fit = _latest_result(session, swing.id, "fit")
    if fit is not None:
        bundle.fit = arrays.unpack(fit.summary, fit.arrays)
        bundle.fit_job_id = fit.job_id
    opt = _latest_result(session, swing.id, "optimize")
    if opt is not None:
        bundle.optimize = arrays.unpack(opt.summary, opt.arrays)
    bundle.jobs = list(
        session.exec(select(Job).where(Job.swing_id == swing.id).order_by(col(Job.id).desc())).all()
    )
    return bundle
