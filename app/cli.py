"""The ``downswing`` command: the scientist's commands of :mod:`sim.cli` plus the service's
``serve``, ``viewer``, ``db upgrade`` and ``coach create``."""

from __future__ import annotations

import os
import signal
import socket
import sys
from typing import TYPE_CHECKING, Any

import typer

from sim.cli import app

if TYPE_CHECKING:
    from app.core.config import Settings


def get_settings() -> Settings:
    """The service's settings, imported on first use: the scientist's commands start without
    pydantic-settings."""
    from app.core.config import get_settings as settings

    return settings()


class _Console:
    """Messages go to stderr, unwrapped (URLs stay whole); stdout carries only the token.
    rich's Console is made on first use, for the same reason as :func:`get_settings`."""

    def print(self, *args: Any, **kwargs: Any) -> None:
        from rich.console import Console

        Console(stderr=True, soft_wrap=True).print(*args, **kwargs)


console = _Console()
db_app = typer.Typer(no_args_is_help=True, help="Database schema (Alembic migrations).")
coach_app = typer.Typer(no_args_is_help=True, help="Coach accounts.")
app.add_typer(db_app, name="db")
app.add_typer(coach_app, name="coach")


@db_app.command("upgrade")
def db_upgrade(
    revision: str = typer.Argument("head", help="Alembic revision to upgrade to"),
) -> None:
    """Apply the migrations to DOWNSWING_DATABASE_URL (default: SQLite under DOWNSWING_DATA_DIR)."""
    from app.migrate import upgrade

    settings = get_settings()
    upgrade(settings, revision)
    console.print(f"database at [bold]{_redact(settings.sqlalchemy_url)}[/] is at {revision}")


@coach_app.command("create")
def coach_create(name: str = typer.Argument(..., help="the coach's name")) -> None:
    """Create a coach and print his API token (shown only this once)."""
    from sqlmodel import Session

    from app.db import get_engine
    from app.migrate import upgrade
    from app.security import create_coach

    settings = get_settings()
    upgrade(settings)
    with Session(get_engine(settings)) as session:
        coach, token = create_coach(session, name)
    console.print(
        f"coach {coach.id} [bold]{coach.name}[/]; token (keep it, it is not stored):", style="dim"
    )
    print(token)


@app.command()
def serve(
    host: str = typer.Option("127.0.0.1", help="interface for the API, dashboard and viewer"),
    port: int = typer.Option(8000, help="port of the API and dashboard"),
    workers: int = typer.Option(1, min=1, help="Celery worker processes to run beside the API"),
    viewer: bool = typer.Option(True, help="start the viser 3-D viewer"),
) -> None:
    """Start API + dashboard, a Celery worker and the 3-D viewer on one machine.

    With no DOWNSWING_* settings everything lives under ./data: SQLite database, embedded broker,
    the key that signs viewer links.  Ctrl-C (or SIGTERM) stops all of it.
    """
    import uvicorn

    from app.main import create_app
    from app.migrate import upgrade
    from app.serve import Child, Supervisor
    from app.viewer.grants import viewer_secret

    supervisor = Supervisor()
    supervisor.install_signal_handlers()
    try:
        settings = get_settings()
        upgrade(settings)
        if viewer and settings.viewer_port == 0:
            settings = settings.model_copy(update={"viewer_port": _free_port(host)})
        viewer_secret(settings)  # made once here, before the API and the viewer both need it
        env = {**os.environ, "DOWNSWING_VIEWER_PORT": str(settings.viewer_port)}
        supervisor.start(
            Child(
                "worker",
                [
                    *_celery,
                    "worker",
                    "--loglevel=INFO",
                    f"--concurrency={workers}",
                    "-n",
                    f"downswing-{os.getpid()}@%h",
                ],
                grace=30.0,  # warm shutdown: a running job may finish, or is re-queued later
            ),
            env,
        )
        if viewer:
            supervisor.start(
                Child(
                    "viewer",
                    [*_downswing, "viewer", "--host", host, "--port", str(settings.viewer_port)],
                    grace=10.0,
                ),
                env,
            )
        api = create_app(settings)
        shown = "127.0.0.1" if host in ("0.0.0.0", "::") else host
        base = f"http://{shown}:{port}"
        console.print(f"[bold]downswing[/] API       {base}/api/v1   (docs {base}/api/v1/docs)")
        console.print(f"[bold]downswing[/] dashboard {base}/dashboard/")
        if viewer:
            console.print(
                f"[bold]downswing[/] viewer    http://{shown}:{settings.viewer_port}/"
                "   (open a swing's 3-D view from the dashboard)"
            )
        console.print(
            f"database {_redact(settings.sqlalchemy_url)}; broker {_redact(settings.broker_url)}"
        )
        console.print("no coach yet? `downswing coach create NAME` prints a token", style="dim")
        supervisor.serve(
            uvicorn.Server(uvicorn.Config(api, host=host, port=port, log_level="info"))
        )
    except KeyboardInterrupt:
        pass  # a stop signal while starting: stop what has started
    finally:
        supervisor.stop()
    if supervisor.failed:
        console.print(f"[red]error:[/] {supervisor.failed}")
        raise typer.Exit(1)


@app.command("viewer")
def viewer_command(
    host: str = typer.Option("127.0.0.1", help="interface to bind (0.0.0.0: every interface)"),
    port: int = typer.Option(None, help="port to bind [default: DOWNSWING_VIEWER_PORT]"),
) -> None:
    """Run the 3-D viewer service: it opens the signed links the dashboard hands out.

    It reads the same database as the API and must share its DOWNSWING_VIEWER_SECRET (or, on one
    machine, its DOWNSWING_DATA_DIR, where the secret is kept when none is set).
    """
    import threading

    from app.viewer.grants import viewer_secret
    from app.viewer.server import start_viewer

    settings = get_settings()
    viewer_secret(settings)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, lambda *_: stop.set())
    handle = start_viewer(settings, host=host, port=port)
    console.print(f"[bold]downswing[/] viewer on {host}:{handle.port}")
    try:
        while not stop.wait(0.5):
            pass
    finally:
        handle.stop()


# Children are started with this interpreter, so serve works from any venv without PATH set.
_celery = [sys.executable, "-m", "celery", "-A", "worker.celery_app"]
_downswing = [sys.executable, "-m", "app.cli"]


def _free_port(host: str) -> int:
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def _redact(url: str) -> str:
    """The URL without its password, for printing."""
    from sqlalchemy.engine import make_url

    try:
        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # noqa: BLE001 - a redis:// URL is not an SQLAlchemy one
        from urllib.parse import urlsplit

        parts = urlsplit(url)
        return url.replace(f":{parts.password}@", ":***@") if parts.password else url


def main() -> None:
    app()


if __name__ == "__main__":
    main()
