"""Browser-facing defences: same-origin checks on dashboard writes, and security headers.

Cross-site request forgery: the dashboard authenticates with a cookie, which a browser attaches
to a form that another site posts to us (``SameSite=Lax`` stops most of that, not all: not a
same-site sibling, not the login form, which has no cookie yet and so lets another site log the
coach in as someone else).  Every state-changing dashboard request (any method but GET, HEAD,
OPTIONS) must therefore come from the dashboard's own origin: browsers say where a request
comes from in ``Origin`` (on every POST), and in ``Referer`` and ``Sec-Fetch-Site`` too.  A
request that names another origin, or names none at all, is refused with 403 before it reaches
a route.  The REST API under ``/api/v1`` is not affected: it authenticates with a bearer
header, which no other site can make a browser send.

Headers, on every response: a Content-Security-Policy that lets the dashboard load scripts,
styles, images and connections from its own origin only and be framed by no one, plus
``X-Frame-Options: DENY`` for older browsers, ``X-Content-Type-Options: nosniff`` and
``Referrer-Policy: same-origin``.  The API docs page (Swagger UI, ``app.api.docs``) lives under
the same policy: its scripts and styles are files of this origin, its icons data: images.
"""

from __future__ import annotations

from urllib.parse import urlsplit

from starlette.datastructures import Headers
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.middleware import send_json

SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
PROTECTED_PREFIX = "/dashboard"

CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
    "connect-src 'self'; font-src 'self'; object-src 'none'; base-uri 'none'; "
    "form-action 'self'; frame-ancestors 'none'"
)
HEADERS = (
    (b"x-frame-options", b"DENY"),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"same-origin"),
)


def _host_of(url: str) -> str | None:
    netloc = urlsplit(url).netloc
    return netloc.lower() or None


def cross_site_reason(scope: Scope) -> str | None:
    """Why a dashboard write must be refused as cross-site, or None when it is our own page's.

    The request's origin is compared with the Host it was sent to, host and port, not the
    scheme: behind a proxy that ends TLS the app sees http while the browser's origin is https,
    and a page on the same host and port is ours whatever its scheme.
    """
    headers = Headers(scope=scope)
    own = (headers.get("host") or "").lower()
    if not own:
        return "the request names no Host"
    fetch_site = headers.get("sec-fetch-site")
    if fetch_site is not None and fetch_site not in ("same-origin", "none"):
        return f"the browser says it comes from a {fetch_site} page"
    origin = headers.get("origin")
    if origin is not None and origin != "null":
        return None if _host_of(origin) == own else f"it comes from {origin}"
    referer = headers.get("referer")
    if referer:
        came_from = _host_of(referer)
        return None if came_from == own else f"it comes from {came_from or 'an unknown page'}"
    return "it names no Origin or Referer, so where it comes from cannot be told"


class WebSecurity:
    """Pure ASGI middleware: refuses cross-site dashboard writes, adds the security headers."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        path: str = scope["path"]
        policy = CSP.encode()

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                present = {k.lower() for k, _ in message.get("headers", [])}
                extra = [(b"content-security-policy", policy), *HEADERS]
                message["headers"] = [
                    *message.get("headers", []),
                    *((k, v) for k, v in extra if k not in present),
                ]
            await send(message)

        if (path == PROTECTED_PREFIX or path.startswith(PROTECTED_PREFIX + "/")) and scope[
            "method"
        ] not in SAFE_METHODS:
            reason = cross_site_reason(scope)
            if reason is not None:
                await _refuse(send_with_headers, reason)
                return
        await self.app(scope, receive, send_with_headers)


async def _refuse(send: Send, reason: str) -> None:
    detail = f"cross-site request refused: {reason}. Use the dashboard's own pages."
    await send_json(send, 403, {"detail": detail})
