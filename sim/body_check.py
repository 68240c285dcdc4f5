"""Does a swing show that the body its fit held is not the golfer's?  The held-body note.

A single-swing fit holds the body (inertias, arm mass, shoulder width): the golfer's identified
one once a session has measured it, else an assumed one, the paper's standard man scaled to the
golfer's height and mass.  The strengths absorb most of a wrong body (a heavier arm with a
stronger shoulder draws much the same swing), so an assumed body rarely shows in the residual
at all, and where it does the fitted strengths lean on it.  Neither is the fit-quality warning's
business (:mod:`sim.fit_quality`): its threshold is set for a fit whose model is right, and a
held body that is 30 % off can leave an RMS only 1.28× the noise.

The test is the score (Lagrange-multiplier) test of the held body.  At the fit's solution x,
with residuals r and Jacobian J_f over the fitted parameters, the columns J_b of the body's
parameters ``BODY`` (I_s, I_a, M_a, y1: between them the base parameters J_s, J_a, h_a and the
arm's mass through which the body moves a swing, docs/session.md) predict how far freeing the
body would lower Σ r² in one Gauss–Newton step beyond what the fitted parameters can:

    Δχ² = ‖P_b⊥ r‖² / s²,   P_b⊥ the projection onto J_b's columns with J_f's projected out,

s² = Σ r² / (m − n) the fit's own residual variance.  If the held body is the golfer's, Δχ² is
distributed as χ² with k = 4 degrees of freedom (the noise alone moves it), and it exceeds
``CHI2_LIMIT`` = χ²₄(0.99) = 13.28 once in a hundred fits; a body the data reject lowers it by
far more.  Using the fit's own s² (inflated by the very mismatch) rather than the noise the
recording shows keeps the test conservative, and makes it independent of the noise estimate's
own 14 % uncertainty.  The test costs one batch of 2k = 8 swings.

The note is raised only when the body was assumed: an identified body was measured, and its
uncertainty is the session's to report.  Measured rates (benchmarks/fit_acceptance.py,
benchmarks/bench_fit.py --population): docs/model.md, "The held body".
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from scipy.stats import chi2

#: The body's parameters the test frees (shoulder-arm-club), with (lower, upper, typical size)
#: for the finite-difference steps: a fraction of each typical size (sim.fit.FD_STEP).
BODY: dict[str, tuple[float, float, float]] = {
    "I_s": (0.05, 5.0, 0.3),
    "I_a": (0.02, 2.0, 0.1),
    "M_a": (1.0, 30.0, 3.0),
    "y1": (0.05, 0.4, 0.05),
}
#: The false-alarm rate the test is set to, and the Δχ² limit it implies (k = len(BODY)).
FALSE_ALARM = 0.01
CHI2_LIMIT = float(chi2.ppf(1.0 - FALSE_ALARM, len(BODY)))
#: The held body's parameters a fit's start must give for its body to count as given.
GIVEN = tuple(BODY)
MESSAGE = (
    "the body was assumed (the standard man scaled to the golfer's height and mass), and this "
    "swing shows it is not his: the fitted strengths rest on it"
)
ADVICE = "fit a session with elementary swings to identify his body, or give his height and mass"
#: What the note adds on a capture's fit (sim.capture.fit_capture): there the test's premise,
#: that the model describes the swing but for the body, holds less well (docs/model.md, "The
#: held-body note is a false alarm on these captures").
CAPTURE_CAVEAT = (
    "On a 3-D capture, what taking the swing into one plane leaves (the hub's travel, the hands' "
    "own plane, skin markers, a bending elbow) raises this test too: it was raised on two of "
    "four realistic synthetic captures of the standard man tried, so a session is the surer word"
)


@dataclass(frozen=True)
class BodyNote:
    """The held-body note: ``message`` (it starts with :data:`MESSAGE`), the χ² drop freeing the
    body would bring (``delta_chi2``), its limit, and the p-value of that drop were the body his."""

    message: str
    delta_chi2: float
    limit: float
    p_value: float

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def body_assumed(start: Mapping[str, float] | None) -> bool:
    """Whether a fit started from ``start`` holds an assumed body: none of it given."""
    return start is None or not all(name in start for name in GIVEN)


def delta_chi2(r: np.ndarray, J_fit: np.ndarray, J_body: np.ndarray, s2: float) -> float:
    """The score statistic of the module: the fall of Σ r² / s² a Gauss–Newton step with the
    body's columns ``J_body`` freed beside ``J_fit`` would bring beyond ``J_fit``'s alone."""
    if not (s2 > 0.0 and np.isfinite(s2)):
        return float("nan")
    Q, _ = np.linalg.qr(J_fit[:, np.linalg.norm(J_fit, axis=0) > 0.0])
    Jb = J_body - Q @ (Q.T @ J_body)
    rr = r - Q @ (Q.T @ r)
    coef, *_ = np.linalg.lstsq(Jb, rr, rcond=1e-10)
    explained = Jb @ coef
    return float(explained @ explained) / s2


def on_capture(note: BodyNote) -> BodyNote:
    """The note as a capture's fit gives it: with :data:`CAPTURE_CAVEAT` after its message."""
    return replace(note, message=f"{note.message}. {CAPTURE_CAVEAT}")


def assess_body(stat: float) -> BodyNote | None:
    """The note for a Δχ² of ``stat`` (NaN: no test), or None when the swing does not reject
    the held body."""
    if not (np.isfinite(stat) and stat > CHI2_LIMIT):
        return None
    p = float(chi2.sf(stat, len(BODY)))
    message = (
        f"{MESSAGE}. Freeing his body would lower χ² by {stat:.1f} (the noise alone exceeds "
        f"{CHI2_LIMIT:.1f} once in {round(1 / FALSE_ALARM)}; p = {p:.1g}): {ADVICE}"
    )
    return BodyNote(message, stat, CHI2_LIMIT, p)
