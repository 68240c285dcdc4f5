"""The viser 3-D viewer: one server, one client-scoped scene per browser tab.

Access: the dashboard, after checking that the logged-in coach owns a swing, asks
:meth:`ViewerHandle.url_for` for a link.  The link carries an unguessable token in the
*websocket* path (``?websocket=ws://host:port/swing/<token>``: the viser client connects to
whatever that parameter names), the server reads the path of each connection and builds that
client's scene only if the token is live.  A tab without a valid token gets a notice and no
data.  The server binds 127.0.0.1 unless told otherwise: viser itself has no authentication.

Use from ``downswing serve``::

    viewer = start_viewer(settings)          # binds settings.viewer_port on 127.0.0.1
    app.state.viewer = viewer                # the dashboard's "3-D view" link uses it
    ...
    viewer.stop()
"""

from __future__ import annotations

import logging
import secrets
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import viser

from app.core.config import Settings
from app.viewer_scene import SceneDataError, SwingScene
from app.viewer_view import SwingView

log = logging.getLogger(__name__)

TOKEN_PATH = "/swing/"
TOKEN_TTL_S = 12 * 3600.0
TICK_S = 0.02  # 50 Hz playback loop

SceneLoader = Callable[[int], SwingScene]


@dataclass
class _Grant:
    swing_id: int
    expires: float


class ViewerHandle:
    """A running viewer: hands out per-swing links and keeps one :class:`SwingView` per tab."""

    def __init__(self, server: viser.ViserServer, loader: SceneLoader, public_host: str) -> None:
        self.server = server
        self._loader = loader
        self._public_host = public_host
        self._grants: dict[str, _Grant] = {}
        self._views: dict[int, SwingView] = {}
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        server.on_client_connect(self._on_connect)
        server.on_client_disconnect(self._on_disconnect)
        self._ticker = threading.Thread(target=self._tick_loop, name="viewer-playback", daemon=True)
        self._ticker.start()

    @property
    def port(self) -> int:
        return self.server.get_port()

    def url_for(self, swing_id: int) -> str:
        """A fresh link to swing ``swing_id``'s 3-D view; call only for an authorised coach."""
        token = secrets.token_urlsafe(24)
        now = time.monotonic()
        with self._lock:
            self._grants = {k: g for k, g in self._grants.items() if g.expires > now}
            self._grants[token] = _Grant(swing_id, now + TOKEN_TTL_S)
        base = f"{self._public_host}:{self.port}"
        return f"http://{base}/?websocket=ws://{base}{TOKEN_PATH}{token}"

    def views(self) -> list[SwingView]:
        with self._lock:
            return list(self._views.values())

    def view_of(self, client_id: int) -> SwingView | None:
        with self._lock:
            return self._views.get(client_id)

    def stop(self) -> None:
        self._stopping.set()
        self._ticker.join(timeout=2)
        self.server.stop()

    # -- connections ---------------------------------------------------------------------
    def _swing_for(self, client: viser.ClientHandle) -> int | None:
        path = _connection_path(self.server, client)
        if path is None or not path.startswith(TOKEN_PATH):
            return None
        with self._lock:
            grant = self._grants.get(path[len(TOKEN_PATH) :])
        if grant is None or grant.expires < time.monotonic():
            return None
        return grant.swing_id

    def _on_connect(self, client: viser.ClientHandle) -> None:
        swing_id = self._swing_for(client)
        if swing_id is None:
            client.gui.add_markdown(
                "**This viewer link is not valid or has expired.**\n\n"
                "Open the 3-D view from the swing's page in the dashboard."
            )
            return
        try:
            scene = self._loader(swing_id)
        except (SceneDataError, LookupError) as exc:
            client.gui.add_markdown(f"**Nothing to show for swing {swing_id}:** {exc}")
            return
        view = SwingView(client, scene)
        with self._lock:
            self._views[client.client_id] = view

    def _on_disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self._views.pop(client.client_id, None)

    def _tick_loop(self) -> None:
        while not self._stopping.wait(TICK_S):
            for view in self.views():
                try:
                    view.tick()
                except Exception:  # a tab closing mid-update must not stop everyone's playback
                    log.exception(
                        "viewer playback tick failed for client %s", view.client.client_id
                    )


def _connection_path(server: viser.ViserServer, client: viser.ClientHandle) -> str | None:
    """The request path of the client's websocket.

    viser 1.1.1 has no public accessor; the live connection is kept by its websocket server.
    Anything unexpected yields None, which denies access (fail closed).
    """
    connections = getattr(getattr(server, "_websock_server", None), "_live_connections", {})
    request = getattr(connections.get(client.client_id), "request", None)
    path = getattr(request, "path", None)
    return path.partition("?")[0] if isinstance(path, str) else None


def start_viewer(
    settings: Settings,
    loader: SceneLoader | None = None,
    host: str = "127.0.0.1",
    port: int | None = None,
    public_host: str | None = None,
) -> ViewerHandle:
    """Start the viewer on ``host:port`` (default ``settings.viewer_port``; 0 picks a free port).

    ``loader`` turns a swing id into a :class:`SwingScene`; by default it reads the service's
    database.  ``public_host`` is the host name written into links (default ``host``, or
    127.0.0.1 when binding every interface).
    """
    if loader is None:
        from app.dashboard.data import scene_loader

        loader = scene_loader(settings)
    server = viser.ViserServer(
        host=host, port=settings.viewer_port if port is None else port, verbose=False
    )
    server.gui.configure_theme(control_width="large", show_logo=False, show_share_button=False)
    link_host = public_host or ("127.0.0.1" if host in ("0.0.0.0", "::") else host)
    return ViewerHandle(server, loader, link_host)
