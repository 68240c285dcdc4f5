"""Running one job: claim the row, call :mod:`sim`, report progress, store the result.

The job row is the source of truth.  A delivery runs the job only if it can *claim* the row
in one conditional UPDATE: the job is queued, or it is running under this same Celery task id
(a retry or a redelivery of this message), or its heartbeat has stopped (its worker died).
Every later write is conditioned on the row still being claimed by this task, so a duplicate
delivery, a zombie process or a deleted job can never overwrite a newer state.  That makes the
task idempotent: run it twice and the second run does nothing.
"""

from __future__ import annotations

import logging
import threading
import time
import traceback
from typing import TYPE_CHECKING, Any

from celery.exceptions import SoftTimeLimitExceeded
from sqlalchemy import ColumnElement, and_, delete, or_, update
from sqlalchemy.exc import OperationalError
from sqlmodel import Session, col, select

from app import arrays
from app.core.config import Settings
from app.crud import row_id
from app.db import get_engine
from app.models import Golfer, Job, JobStatus, Result, Swing, utcnow
from sim.progress import Cancelled, Progress
from worker.lifecycle import given_up, worker_lost

if TYPE_CHECKING:
    from sim.recording import Recording
    from sim.results import SearchResult

log = logging.getLogger(__name__)

PROGRESS_EVERY_S = 0.5  # fewest seconds between two progress writes


class JobRunner:
    def __init__(self, settings: Settings, job_id: int, task_id: str, worker: str) -> None:
        self.settings = settings
        self.job_id = job_id
        self.task_id = task_id
        self.worker = worker
        self.engine = get_engine(settings)
        self._cancel = threading.Event()
        self._stop = threading.Event()
        self._last_progress = 0.0

    # -- row helpers ---------------------------------------------------------------------------
    def _mine(self) -> ColumnElement[bool]:
        return and_(
            col(Job.id) == self.job_id,
            col(Job.task_id) == self.task_id,
            col(Job.status) == JobStatus.running,
        )

    def _update_mine(self, **values: Any) -> bool:
        with Session(self.engine) as s:
            n = s.exec(update(Job).where(self._mine()).values(**values)).rowcount
            s.commit()
        return n == 1

    def claim(self) -> bool:
        now = utcnow()
        claimable = or_(
            col(Job.status) == JobStatus.queued,
            # a retry or redelivery of this same message, or a job whose worker is lost
            and_(col(Job.status) == JobStatus.running, col(Job.task_id) == self.task_id),
            worker_lost(self.settings, now),
        )
        with Session(self.engine) as s:
            n = s.exec(
                update(Job)
                .where(col(Job.id) == self.job_id, claimable, col(Job.cancel_requested).is_(False))
                .values(
                    status=JobStatus.running,
                    task_id=self.task_id,
                    worker=self.worker,
                    heartbeat_at=now,
                    attempts=col(Job.attempts) + 1,
                    message="started",
                )
            ).rowcount
            s.commit()
        return n == 1

    # -- the run -------------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        if not self.claim():
            return {"job_id": self.job_id, "skipped": self._skip_reason()}
        with Session(self.engine) as s:
            job = s.get(Job, self.job_id)
            if job is None:
                return {"job_id": self.job_id, "skipped": "job no longer exists"}
            # This claim was counted: the earlier ones each lost their worker.
            error = given_up(self.settings, job.attempts - 1)
            if error is None:
                if job.started_at is None:
                    job.started_at = utcnow()
                    s.add(job)
                    s.commit()
                swing, golfer = s.get(Swing, job.swing_id), s.get(Golfer, job.golfer_id)
                kind, options = job.kind, dict(job.options)
        # Outside the session: on SQLite its transaction holds the write lock _finish needs.
        if error is not None:
            self._finish(JobStatus.failed, error=error)
            return {"job_id": self.job_id, "status": JobStatus.failed}
        if swing is None or golfer is None:
            return {"job_id": self.job_id, "skipped": "its swing no longer exists"}

        beat = threading.Thread(
            target=self._heartbeat, name=f"job-{self.job_id}-heartbeat", daemon=True
        )
        beat.start()
        try:
            result = self._compute(kind, options, swing, golfer)
        except OperationalError:
            raise  # transient (database away): the task retries and re-claims under its task id
        except SoftTimeLimitExceeded:
            self._finish(
                JobStatus.failed,
                error=f"stopped at the soft time limit of {self.settings.job_soft_time_limit:g} s",
            )
            return {"job_id": self.job_id, "status": JobStatus.failed}
        except Exception as exc:  # noqa: BLE001 - any failure of the numerics is the job's outcome
            if isinstance(exc, Cancelled) or self._cancel.is_set():
                self._finish(JobStatus.cancelled, message="cancelled")
                return {"job_id": self.job_id, "status": JobStatus.cancelled}
            log.warning("job %s failed:\n%s", self.job_id, traceback.format_exc())
            self._finish(JobStatus.failed, error=f"{type(exc).__name__}: {exc}"[:5000])
            return {"job_id": self.job_id, "status": JobStatus.failed}
        finally:
            self._stop.set()
            beat.join(timeout=5)
        self._store(kind, swing, result)
        return {"job_id": self.job_id, "status": JobStatus.succeeded}

    def _skip_reason(self) -> str:
        with Session(self.engine) as s:
            job = s.get(Job, self.job_id)
            if job is None:
                return "job no longer exists"
            if job.status == JobStatus.queued and job.cancel_requested:
                # Cancelled before any worker took it: this delivery records the outcome.
                s.exec(
                    update(Job)
                    .where(col(Job.id) == self.job_id, col(Job.status) == JobStatus.queued)
                    .values(status=JobStatus.cancelled, finished_at=utcnow(), message="cancelled")
                )
                s.commit()
                return "cancelled before it started"
            return f"job is {job.status} under another delivery"

    def _compute(
        self, kind: str, options: dict[str, Any], swing: Swing, golfer: Golfer
    ) -> dict[str, Any]:
        # Budget: the caller's, never beyond the soft limit, so sim returns its best in time.
        ceiling = 0.9 * self.settings.job_soft_time_limit
        budget = min(float(options.get("time_budget") or ceiling), ceiling)
        progress, cancel = self._progress, self._cancel.is_set
        out: SearchResult
        if kind == "fit":
            from sim.capture import T_TOP_WINDOW
            from sim.fit import fit

            model = options.get("model", "shoulder-arm-club")
            # The golfer's scaled standard man is the natural starting point for his body.
            start = (
                dict(golfer.parameters)
                if model == "shoulder-arm-club" and golfer.parameters
                else None
            )
            out = fit(
                recording_of(swing),
                model=model,
                start=start,
                seed=int(options.get("seed", 0)),
                progress=progress,
                cancel=cancel,
                time_budget=budget,
                # A capture's top is segmented to a few ms: the fit finds it (docs/capture.md).
                t_top_window=T_TOP_WINDOW if swing.source in ("c3d", "trc") else 0.0,
            )
        elif kind == "optimize":
            from sim.optimize import optimize

            fitted = options["fit"]
            out = optimize(
                fitted["model"],
                fitted["parameters"],
                free=options.get("free", "paper"),
                progress=progress,
                cancel=cancel,
                time_budget=budget,
            )
        elif kind == "study":
            from sim.studies import run_study

            fitted = options["fit"]
            return run_study(
                options["study"],
                fitted["model"],
                fitted["parameters"],
                progress=progress,
                cancel=cancel,
                time_budget=budget,
            )
        else:
            raise ValueError(f"unknown job kind {kind!r}")
        return out.to_dict()

    # -- callbacks from sim and the heartbeat thread ------------------------------------------
    def _progress(self, p: Progress) -> None:
        now = time.monotonic()
        if now - self._last_progress < PROGRESS_EVERY_S and p.fraction < 1.0:
            return
        self._last_progress = now
        message = p.message if p.best_cost is None else f"{p.message} (best cost {p.best_cost:.4g})"
        self._touch("progress", progress=float(p.fraction), message=message[:500])

    def _heartbeat(self) -> None:
        while not self._stop.wait(self.settings.heartbeat_interval):
            self._touch("heartbeat")

    def _touch(self, what: str, **values: Any) -> None:
        """Write ``values`` and the heartbeat to our job row, and learn whether to stop."""
        try:
            with Session(self.engine) as s:
                row = s.exec(
                    update(Job)
                    .where(self._mine())
                    .values(heartbeat_at=utcnow(), **values)
                    .returning(col(Job.cancel_requested))
                ).first()
                s.commit()
        except OperationalError:
            log.warning("job %s: %s not recorded (database busy)", self.job_id, what)
            return
        if row is None or row[0]:
            self._cancel.set()  # cancelled, deleted, or taken over: stop at the next check

    # -- outcomes ------------------------------------------------------------------------------
    def _finish(
        self, status: JobStatus, error: str | None = None, message: str | None = None
    ) -> None:
        values: dict[str, Any] = {"status": status, "finished_at": utcnow(), "error": error}
        if message is not None:
            values["message"] = message
        self._update_mine(**values)

    def _store(self, kind: str, swing: Swing, out: dict[str, Any]) -> None:
        summary, blob = arrays.pack(out)
        speed = out.get("impact_speed")
        with Session(self.engine) as s:
            # Result and status change commit together: never a succeeded job without its result.
            claimed = s.exec(select(Job).where(self._mine()).with_for_update()).first()
            if claimed is None:
                return  # cancelled or deleted while finishing: nothing to record
            s.exec(delete(Result).where(col(Result.job_id) == self.job_id))
            s.add(
                Result(
                    job_id=self.job_id,
                    swing_id=row_id(swing),
                    golfer_id=swing.golfer_id,
                    coach_id=swing.coach_id,
                    kind=kind,
                    summary=summary,
                    arrays=blob,
                    impact_speed=float(speed) if isinstance(speed, (int, float)) else None,
                )
            )
            claimed.status = JobStatus.succeeded
            claimed.progress = 1.0
            claimed.message = "done"
            claimed.finished_at = utcnow()
            s.add(claimed)
            s.commit()


def recording_of(swing: Swing) -> Recording:
    """The :class:`sim.recording.Recording` stored in a swing row."""
    from sim.recording import Recording

    data = arrays.load_arrays(swing.samples)
    return Recording(
        t=data["t"],
        wrist=data["wrist"],
        club=data["club"],
        shoulder=data.get("shoulder"),
        phi=swing.phi,
        plane_residual_mm=swing.plane_residual_mm,
    )
