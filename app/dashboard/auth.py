"""Dashboard sessions: the coach's token, checked once at login, kept in an HttpOnly cookie.

The database holds only the token's SHA-256, so the cookie carries the token itself (as a
browser keeps a bearer credential) and every request re-checks it the way the API does.
HttpOnly keeps page scripts from reading it; SameSite=Lax keeps other sites' forms from
posting with it.
"""

from __future__ import annotations

from typing import Annotated
from urllib.parse import urlencode

from fastapi import Depends, HTTPException, Request, Response, status

from app import crud
from app.api.deps import SessionDep
from app.models import Coach

COOKIE = "downswing_session"
COOKIE_MAX_AGE = 12 * 3600


def set_session(response: Response, request: Request, token: str) -> None:
    response.set_cookie(
        COOKIE,
        token.strip(),
        max_age=COOKIE_MAX_AGE,
        httponly=True,
        samesite="lax",
        secure=request.url.scheme == "https",
        path="/dashboard",
    )


def clear_session(response: Response) -> None:
    response.delete_cookie(COOKIE, path="/dashboard", httponly=True, samesite="lax")


def page_coach(request: Request, session: SessionDep) -> Coach:
    """The logged-in coach of an HTML page; otherwise off to the login form."""
    coach = crud.coach_by_token(session, request.cookies.get(COOKIE, ""))
    if coach is None:
        # A redirect raised as an exception: the router needs no app-wide exception handler.
        target = "/dashboard/login?" + urlencode({"next": request.url.path})
        raise HTTPException(status.HTTP_303_SEE_OTHER, "log in first", headers={"Location": target})
    return coach


def json_coach(request: Request, session: SessionDep) -> Coach:
    """The logged-in coach of a dashboard JSON endpoint (polled by page scripts): 401 if none."""
    coach = crud.coach_by_token(session, request.cookies.get(COOKIE, ""))
    if coach is None:
        raise HTTPException(status.HTTP_401_UNAUTHORIZED, "not logged in to the dashboard")
    return coach


PageCoach = Annotated[Coach, Depends(page_coach)]
JsonCoach = Annotated[Coach, Depends(json_coach)]
