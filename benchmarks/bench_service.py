"""Service benchmark: uploads per second through the API, and the end-to-end latency of fit
jobs (queued -> succeeded, from the job row's timestamps) with one and with two workers.

Runs a real uvicorn server and real Celery worker processes:

    .venv/bin/python benchmarks/bench_service.py                       # embedded defaults
    .venv/bin/python benchmarks/bench_service.py --backend postgres+redis
    .venv/bin/python benchmarks/bench_service.py --uploads 300 --fits 4 --fit-budget 5
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import secrets
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def swing_csv() -> str:
    from sim.presets import preset
    from sim.synth import synthesize

    model, params = preset("gmh")
    return synthesize(model, params, noise_mm=2.0, shoulder=True).to_csv()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(cmd: list[str], env: dict[str, str], log: Path) -> subprocess.Popen:
    return subprocess.Popen(
        cmd,
        cwd=ROOT,
        env={**os.environ, **env},
        stdout=open(log, "wb"),
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)


def wait_for(pred, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > deadline:
            raise TimeoutError(what)
        time.sleep(0.1)


def parse_ts(s: str) -> dt.datetime:
    return dt.datetime.fromisoformat(s.replace("Z", "+00:00"))


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--backend", choices=["embedded", "postgres+redis"], default="embedded")
    ap.add_argument("--database-url", default="postgresql+psycopg://postgres@127.0.0.1:5432/test")
    ap.add_argument("--redis-url", default="redis://127.0.0.1:6379/0")
    ap.add_argument("--uploads", type=int, default=200)
    ap.add_argument(
        "--fits", type=int, default=4, help="fit jobs submitted at once per worker count"
    )
    ap.add_argument("--fit-budget", type=float, default=3.0, help="time_budget of each fit, s")
    args = ap.parse_args()

    work = Path(tempfile.mkdtemp(prefix="downswing-bench-"))
    env = {
        "DOWNSWING_DATA_DIR": str(work / "data"),
        "DOWNSWING_ADMIN_TOKEN": secrets.token_hex(8),
        "DOWNSWING_QUEUE": f"bench-{secrets.token_hex(3)}",
    }
    schema = None
    if args.backend == "postgres+redis":
        import sqlalchemy as sa

        schema = f"bench_{secrets.token_hex(3)}"
        with sa.create_engine(args.database_url).begin() as c:
            c.execute(sa.text(f'CREATE SCHEMA "{schema}"'))
        env["DOWNSWING_DATABASE_URL"] = f"{args.database_url}?options=-csearch_path%3D{schema}"
        env["DOWNSWING_REDIS_URL"] = args.redis_url
    port = free_port()
    base = f"http://127.0.0.1:{port}/api/v1"
    api = start(
        [
            sys.executable,
            "-m",
            "uvicorn",
            "--factory",
            "app.main:create_app",
            "--port",
            str(port),
            "--log-level",
            "warning",
        ],
        env,
        work / "api.log",
    )
    procs = [api]
    report: dict = {"backend": args.backend, "cpus": os.cpu_count()}
    try:

        def healthy() -> bool:
            try:
                return httpx.get(f"{base}/health", timeout=2).status_code == 200
            except httpx.HTTPError:
                return False

        wait_for(healthy, 60, "API health")
        client = httpx.Client(base_url=base, timeout=60)
        token = client.post(
            "/coaches",
            json={"name": "bench"},
            headers={"Authorization": f"Bearer {env['DOWNSWING_ADMIN_TOKEN']}"},
        ).json()["token"]
        client.headers["Authorization"] = f"Bearer {token}"
        golfer = client.post("/golfers", json={"name": "B", "height_m": 1.83, "mass_kg": 90}).json()
        text = swing_csv()
        url = f"/golfers/{golfer['id']}/swings"

        def upload(c: httpx.Client) -> str:
            r = c.post(url, files={"file": ("s.csv", text)}, data={"club": "driver"})
            assert r.status_code == 201, r.text
            return r.json()["id"]

        for _ in range(5):  # warm up
            upload(client)
        t0 = time.perf_counter()
        for _ in range(args.uploads):
            upload(client)
        report["uploads_per_s_sequential"] = args.uploads / (time.perf_counter() - t0)
        clients = [
            httpx.Client(base_url=base, timeout=60, headers=client.headers) for _ in range(4)
        ]
        t0 = time.perf_counter()
        with ThreadPoolExecutor(4) as pool:
            list(pool.map(lambda i: upload(clients[i % 4]), range(args.uploads)))
        report["uploads_per_s_4_clients"] = args.uploads / (time.perf_counter() - t0)
        report["upload_bytes"] = len(text.encode())
        swing_id = upload(client)

        workers: list[subprocess.Popen] = []
        for n in (1, 2) if args.fits else ():
            while len(workers) < n:
                i = len(workers) + 1
                log = work / f"worker{i}.log"
                w = start(
                    [
                        sys.executable,
                        "-m",
                        "celery",
                        "-A",
                        "worker.celery_app",
                        "worker",
                        "--concurrency=1",
                        "-n",
                        f"bench{i}@%h",
                        "--loglevel=INFO",
                    ],
                    env,
                    log,
                )
                workers.append(w)
                procs.append(w)
                wait_for(
                    lambda: " ready." in log.read_text(errors="replace"), 60, f"worker {i} ready"
                )
            # Warm-up job: loads sim and numba's compiled code in every worker process.
            warm = [
                client.post(
                    f"/swings/{swing_id}/jobs", json={"kind": "fit", "time_budget": 0.5}
                ).json()
                for _ in range(n)
            ]
            for j in warm:
                wait_for(
                    lambda: client.get(f"/jobs/{j['id']}").json()["status"] == "succeeded",
                    300,
                    "warm-up",
                )
            t0 = time.perf_counter()
            jobs = [
                client.post(
                    f"/swings/{swing_id}/jobs", json={"kind": "fit", "time_budget": args.fit_budget}
                ).json()
                for _ in range(args.fits)
            ]
            finished = []
            for j in jobs:
                wait_for(
                    lambda: (
                        client.get(f"/jobs/{j['id']}").json()["status"] in ("succeeded", "failed")
                    ),
                    600,
                    "fit",
                )
                finished.append(client.get(f"/jobs/{j['id']}").json())
            makespan = time.perf_counter() - t0
            assert all(j["status"] == "succeeded" for j in finished), finished
            latency = [
                (parse_ts(j["finished_at"]) - parse_ts(j["created_at"])).total_seconds()
                for j in finished
            ]
            wait = [
                (parse_ts(j["started_at"]) - parse_ts(j["created_at"])).total_seconds()
                for j in finished
            ]
            report[f"fit_{n}_worker"] = {
                "jobs": args.fits,
                "time_budget_s": args.fit_budget,
                "makespan_s": round(makespan, 2),
                "latency_median_s": round(statistics.median(latency), 2),
                "latency_min_s": round(min(latency), 2),
                "latency_max_s": round(max(latency), 2),
                "queue_wait_first_s": round(min(wait), 3),
            }
    finally:
        for p in reversed(procs):
            stop(p)
        if schema:
            import sqlalchemy as sa

            with sa.create_engine(args.database_url).begin() as c:
                c.execute(sa.text(f'DROP SCHEMA "{schema}" CASCADE'))
    report["uploads_per_s_sequential"] = round(report["uploads_per_s_sequential"], 1)
    report["uploads_per_s_4_clients"] = round(report["uploads_per_s_4_clients"], 1)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
