"""The ``downswing`` command: the scientist's commands of :mod:`sim.cli` plus the service's
``serve``, ``db upgrade`` and ``coach create``."""

from __future__ import annotations

import os
import signal
import subprocess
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

    With no DOWNSWING_* settings everything lives under ./data: SQLite database, embedded broker.
    """
    import uvicorn

    from app.main import create_app
    from app.migrate import upgrade

    settings = get_settings()
    upgrade(settings)
    worker = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "celery",
            "-A",
            "worker.celery_app",
            "worker",
            "--loglevel=INFO",
            f"--concurrency={workers}",
            "-n",
            f"downswing-{os.getpid()}@%h",
        ],
        env=os.environ.copy(),
    )
    api = create_app(settings)
    handle = None
    if viewer:
        # The viewer (app.viewer, issue 5) runs in this process; the dashboard links to it.
        from app.viewer import start_viewer

        handle = start_viewer(settings, host=host)
        api.state.viewer = handle
    base = f"http://{host}:{port}"
    console.print(f"[bold]downswing[/] API       {base}/api/v1   (docs {base}/api/v1/docs)")
    console.print(f"[bold]downswing[/] dashboard {base}/")
    if handle is not None:
        console.print(f"[bold]downswing[/] viewer    http://{host}:{handle.port}/")
    console.print(
        f"database {_redact(settings.sqlalchemy_url)}; broker {_redact(settings.broker_url)}"
    )
    console.print("no coach yet? `downswing coach create NAME` prints a token", style="dim")
    try:
        uvicorn.run(api, host=host, port=port, log_level="info")
    finally:
        if handle is not None:
            handle.stop()
        worker.send_signal(signal.SIGTERM)  # warm shutdown: running jobs finish or are re-queued
        try:
            worker.wait(timeout=30)
        except subprocess.TimeoutExpired:
            worker.kill()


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
