"""What a viewer link may show: the grant checked against the database, then the scene built.

A grant's signature and expiry say only that some API process once let that coach view that
swing.  When the link connects, the database must still agree: the swing exists and belongs to
the coach named in the grant.  A deleted swing, or an id that names another coach's swing,
shows nothing.
"""

from __future__ import annotations

from collections.abc import Callable

from sqlmodel import Session

from app.core.config import Settings
from app.crud import SwingBundle, capture_of, stored_capture, swing_bundle
from app.db import get_engine
from app.models import Golfer, Swing, SwingCapture
from app.viewer.grants import Grant
from app.viewer.scene import Motion, SwingScene, build_scene, motion_from_capture


class NotGranted(LookupError):
    """The grant names a swing that is gone or no longer this coach's."""


def captured_motion(row: SwingCapture, phi: float) -> Motion:
    """The whole capture behind a swing, on the swing's clock (0 at its segmented top)."""
    capture = stored_capture(row)
    return motion_from_capture(
        "captured", capture.t - capture.segmentation.t_top, capture.in_plane(), phi
    )


def scene_for(
    bundle: SwingBundle, golfer: Golfer, capture: SwingCapture | None = None
) -> SwingScene:
    s = bundle.swing
    title = f"{golfer.name} — {s.recorded_on:%d %b %Y}" + (f", {s.label}" if s.label else "")
    captured = None if capture is None else captured_motion(capture, bundle.phi)
    return build_scene(title, bundle.phi, bundle.recording, bundle.fit, bundle.optimize, captured)


def granted_swing(session: Session, grant: Grant) -> Swing:
    """The swing a grant names, if it still exists and still belongs to the grant's coach."""
    swing = session.get(Swing, grant.swing_id)
    if swing is None or swing.coach_id != grant.coach_id:
        raise NotGranted(f"swing {grant.swing_id} is not viewable by coach {grant.coach_id}")
    return swing


def scene_loader(settings: Settings) -> Callable[[Grant], SwingScene]:
    """The viewer's loader: grant -> scene, read fresh from the database at each connect."""

    def load(grant: Grant) -> SwingScene:
        with Session(get_engine(settings), expire_on_commit=False) as session:
            swing = granted_swing(session, grant)
            golfer = session.get(Golfer, swing.golfer_id)
            if golfer is None:  # deleted since: the swing went with him
                raise NotGranted(f"swing {grant.swing_id} is gone")
            return scene_for(swing_bundle(session, swing), golfer, capture_of(session, swing))

    return load


def grant_holds(settings: Settings) -> Callable[[Grant], bool]:
    """Whether an open view's grant still holds: its swing is there and still the coach's."""

    def holds(grant: Grant) -> bool:
        with Session(get_engine(settings)) as session:
            try:
                granted_swing(session, grant)
            except NotGranted:
                return False
            return True

    return holds
