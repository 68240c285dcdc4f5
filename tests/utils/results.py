"""Stored results for tests: sim's own output written as a worker leaves it (a succeeded job
with its result row), so that a test needs no fit or search run to reach what follows one."""

from __future__ import annotations

from typing import Any

from sqlmodel import Session

from app import arrays
from app.db import get_engine
from app.models import Job, JobStatus, Result, Swing


def store_result(settings: Any, swing_id: int, kind: str, out: dict[str, Any]) -> int:
    """Store ``out`` (a ``to_dict()`` of a sim result) as the succeeded ``kind`` job of swing
    ``swing_id``; returns the job id."""
    with Session(get_engine(settings)) as s:
        swing = s.get(Swing, swing_id)
        assert swing is not None, f"no swing {swing_id}"
        job = Job(
            swing_id=swing_id,
            golfer_id=swing.golfer_id,
            coach_id=swing.coach_id,
            kind=kind,
            status=JobStatus.succeeded,
            progress=1.0,
        )
        s.add(job)
        s.commit()
        summary, blob = arrays.pack(out)
        s.add(
            Result(
                job_id=job.id,
                swing_id=swing_id,
                golfer_id=swing.golfer_id,
                coach_id=swing.coach_id,
                kind=kind,
                summary=summary,
                arrays=blob,
                impact_speed=out.get("impact_speed"),
            )
        )
        s.commit()
        assert job.id is not None
        return job.id


def gmh_results(near_optimal: dict[str, float]) -> tuple[dict[str, Any], dict[str, Any]]:
    """G. M. Hunt's fitted vector (the paper's Table 4) and his swing with the timing
    ``near_optimal``, as sim's fit and near-optimal results would hold them (model, parameters,
    impact speed, 5 ms history; no residual or uncertainties, since nothing was fitted)."""
    from sim.presets import preset
    from sim.simulate import simulate

    model, params = preset("gmh")
    fit = simulate(model, params, sample=0.005).to_dict()
    opt = simulate(model, {**params, **near_optimal}, sample=0.005).to_dict()
    # What a fit adds to its swing: here the vector is given, not fitted to a recording.
    fit.update(rms_residual_mm=None, uncertainties={}, poorly_identified=[])
    opt["free"] = sorted(near_optimal)
    opt["gain_percent"] = 100.0 * (opt["impact_speed"] / fit["impact_speed"] - 1.0)
    return fit, opt
