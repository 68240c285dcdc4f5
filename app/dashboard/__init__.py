"""The coach's web dashboard (server-rendered pages) at /dashboard; see :mod:`app.dashboard.routes`."""

from app.dashboard import session_routes  # noqa: F401  (registers the session pages)
from app.dashboard.routes import router

__all__ = ["router"]
