"""The coach's web dashboard (server-rendered pages) at /dashboard; see :mod:`app.dashboard.routes`
and, for the what-if and the report, :mod:`app.dashboard.coaching`."""

from app.dashboard import coaching
from app.dashboard.routes import router

router.include_router(coaching.router)

__all__ = ["router"]
