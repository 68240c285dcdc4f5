"""Deployment pieces: docker-compose.yml validates offline, migrations apply and match the models."""

from __future__ import annotations

import shutil
import subprocess

import pytest
import sqlalchemy as sa
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlmodel import SQLModel

from app.migrate import alembic_config, upgrade
from tests.utils.services import ROOT, require_service, service_env, settings_from


def test_docker_compose_config_is_valid():
    exe = shutil.which("docker-compose")
    require_service(
        "docker-compose", exe is not None, "apt-get install docker-compose (./dev test does)"
    )
    check = subprocess.run(
        [exe, "-f", "docker-compose.yml", "config", "-q"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert check.returncode == 0, check.stderr
    import yaml

    config = yaml.safe_load(
        subprocess.run(
            [exe, "-f", "docker-compose.yml", "config"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=60,
            check=True,
        ).stdout
    )
    services = config["services"]
    assert set(services) == {"postgres", "redis", "migrations", "api", "worker", "viewer"}
    for name in ("postgres", "redis", "api", "worker", "viewer"):
        assert "healthcheck" in services[name], name
    for name in ("api", "worker", "viewer"):
        env = services[name]["environment"]
        assert env["DOWNSWING_REDIS_URL"].startswith("redis://redis")
        assert env["DOWNSWING_DATABASE_URL"].startswith("postgresql+psycopg://")
        assert (
            services[name]["depends_on"]["migrations"]["condition"]
            == "service_completed_successfully"
        )
    assert "replicas" not in services["worker"].get("deploy", {})  # scalable with --scale
    assert "container_name" not in services["worker"]
    # The viewer is its own service on a published port, bound to every interface in its
    # container, and it shares the link-signing key with the API (setting, or shared volume).
    viewer = services["viewer"]
    assert viewer["command"][:2] == ["downswing", "viewer"]
    assert viewer["command"][viewer["command"].index("--host") + 1] == "0.0.0.0"
    port = viewer["command"][viewer["command"].index("--port") + 1]
    assert any(str(p["target"]) == port and p.get("published") for p in viewer["ports"])
    for name in ("api", "viewer"):
        assert "DOWNSWING_VIEWER_SECRET" in services[name]["environment"]
        assert "DOWNSWING_VIEWER_PUBLIC_URL" in services[name]["environment"]
        assert "/data" in _mounts(services[name]).values(), name
    assert _mounts(services["api"]) == _mounts(services["viewer"])


def _mounts(service: dict) -> dict[str, str]:
    """Volume source -> target, from the long or the short syntax docker-compose prints."""
    out = {}
    for v in service.get("volumes", []):
        if isinstance(v, str):
            source, target = v.split(":")[:2]
        else:
            source, target = v["source"], v["target"]
        out[source] = target
    return out


def _schema_diff(url: str) -> list:
    engine = sa.create_engine(url)
    with engine.connect() as conn:
        ctx = MigrationContext.configure(conn, opts={"compare_type": True})
        diff = compare_metadata(ctx, SQLModel.metadata)
    engine.dispose()
    return diff


@pytest.mark.parametrize("backend", ["sqlite", "postgres"])
def test_migrations_upgrade_downgrade_and_match_the_models(request, tmp_path, backend):
    from alembic import command

    import app.models  # noqa: F401

    url = request.getfixturevalue("postgres_url") if backend == "postgres" else None
    settings = settings_from(service_env(tmp_path / "d", url))
    upgrade(settings)
    upgrade(settings)  # idempotent
    assert _schema_diff(settings.sqlalchemy_url) == []
    from app.db import get_engine

    cfg = alembic_config(settings)
    with get_engine(settings).connect() as conn:
        cfg.attributes["connection"] = conn
        command.downgrade(cfg, "base")
    assert set(sa.inspect(sa.create_engine(settings.sqlalchemy_url)).get_table_names()) <= {
        "alembic_version"
    }
    upgrade(settings)
    assert _schema_diff(settings.sqlalchemy_url) == []


INSERT_SWING = sa.text(
    "INSERT INTO swing (golfer_id, coach_id, recorded_on, club, label, source, n_samples,"
    " duration_s, has_shoulder, samples, created_at) VALUES"
    " (1, 1, '2024-05-01', '', '', 'csv', 2, 0.1, 0, x'00', :t)"
)


def test_migration_0002_keeps_every_row_and_stops_id_reuse_on_sqlite(tmp_path):
    """Rebuilding the SQLite tables (batch mode) must not cascade-delete children."""
    from alembic import command

    from app.db import get_engine

    settings = settings_from(service_env(tmp_path / "d"))
    upgrade(settings, "0001")
    engine = get_engine(settings)
    now = "2024-05-01 10:00:00"
    with engine.begin() as conn:
        conn.execute(
            sa.text("INSERT INTO coach (name, token_hash, created_at) VALUES ('c', 'h', :t)"),
            {"t": now},
        )
        conn.execute(
            sa.text(
                "INSERT INTO golfer (coach_id, name, handedness, height_m, mass_kg, notes,"
                " parameters, created_at, updated_at) VALUES (1, 'g', 'right', 1.8, 80, '', '{}',"
                " :t, :t)"
            ),
            {"t": now},
        )
        for _ in range(2):
            conn.execute(
                INSERT_SWING,
                {"t": now},
            )
        conn.execute(
            sa.text(
                "INSERT INTO job (swing_id, golfer_id, coach_id, kind, options, status, progress,"
                " message, cancel_requested, attempts, created_at) VALUES"
                " (1, 1, 1, 'fit', '{}', 'succeeded', 1, '', 0, 1, :t)"
            ),
            {"t": now},
        )
        conn.execute(
            sa.text(
                "INSERT INTO result (job_id, swing_id, golfer_id, coach_id, kind, summary, arrays,"
                " created_at) VALUES (1, 1, 1, 1, 'fit', '{}', x'00', :t)"
            ),
            {"t": now},
        )
    cfg = alembic_config(settings)
    with engine.connect() as conn:
        cfg.attributes["connection"] = conn
        command.upgrade(cfg, "head")
    counts = {}
    with engine.connect() as conn:
        for table in ("coach", "golfer", "swing", "job", "result"):
            counts[table] = conn.execute(sa.text(f"SELECT count(*) FROM {table}")).scalar()
        assert conn.execute(sa.text("PRAGMA foreign_keys")).scalar() == 1
    assert counts == {"coach": 1, "golfer": 1, "swing": 2, "job": 1, "result": 1}
    with engine.begin() as conn:
        conn.execute(sa.text("DELETE FROM swing WHERE id = 2"))
        conn.execute(
            INSERT_SWING,
            {"t": now},
        )
        assert conn.execute(sa.text("SELECT max(id) FROM swing")).scalar() == 3
    assert _schema_diff(settings.sqlalchemy_url) == []
