"""Start-up of the ``downswing`` command and the cold first use of the compiled kernels.

Each case is a whole process, timed from spawn to exit (wall clock):

- ``python``: an interpreter that does nothing (the baseline every ratio is against);
- ``import sim``: the library alone;
- ``--help``: the command line builds its commands and exits;
- ``simulate warm``: ``downswing simulate --preset gmh`` with numba's on-disk cache filled;
- ``simulate cold``: the same with an empty cache, so every kernel it needs compiles first;
- ``optimize warm`` / ``optimize cold``: a whole near-optimal search (the paper's, G. M. Hunt):
  cold minus warm is what a first search waits for the compiler.

Every process gets its own ``NUMBA_CACHE_DIR``: one shared, filled once before the warm runs,
or a fresh empty one per cold run, so that the repository's own cache plays no part.

``--against DIR`` times a second installation (the ``bin`` directory of another venv, e.g. one
made from an older commit) in the same run, the two alternating process by process so that the
machine's load falls on both alike; the last column is then its time over this one's.  The
machine is shared: the wall figure is the minimum over the runs (the run least disturbed), with
the median beside it, and the CPU figure (user + system time of the process, minimum) is what
the start costs whatever else the machine is doing.

    python benchmarks/bench_startup.py [--runs 7] [--cold-runs 2] [--against OTHER/bin] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CASES = {
    "python": ["python", "-c", "pass"],
    "import sim": ["python", "-c", "import sim"],
    "--help": ["downswing", "--help"],
    "simulate warm": ["downswing", "simulate", "--preset", "gmh"],
    "simulate cold": ["downswing", "simulate", "--preset", "gmh"],
    "optimize warm": ["downswing", "optimize", "--preset", "gmh"],
    "optimize cold": ["downswing", "optimize", "--preset", "gmh"],
}


def run(argv: list[str], cache_dir: str) -> tuple[float, float]:
    """Wall time and CPU time (user + system, s) of one process, which must succeed.  It runs
    in a neutral directory, so that ``python -c`` imports the installation, not the checkout."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(
        argv, env=env, cwd=tempfile.gettempdir(), capture_output=True, text=True, check=False
    )
    elapsed = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}):\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return elapsed, cpu


def command(bin_dir: Path, case: str) -> list[str]:
    program, *args = CASES[case]
    return [str(bin_dir / program), *args]


def time_case(
    bins: list[Path], warm: list[str], case: str, runs: int
) -> list[list[tuple[float, float]]]:
    """(wall, CPU) times of ``case`` for each installation, alternating between them."""
    times: list[list[tuple[float, float]]] = [[] for _ in bins]
    for _ in range(runs):
        for i, bin_dir in enumerate(bins):
            if case.endswith("cold"):
                with tempfile.TemporaryDirectory(prefix="numba-cold-") as cold:
                    times[i].append(run(command(bin_dir, case), cold))
            else:
                times[i].append(run(command(bin_dir, case), warm[i]))
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="processes per warm case")
    parser.add_argument("--cold-runs", type=int, default=2, help="processes per cold case")
    parser.add_argument("--against", type=Path, help="bin directory of another installation")
    parser.add_argument("--json", action="store_true", help="machine-readable output")
    args = parser.parse_args()
    bins = [Path(sys.executable).parent] + ([args.against] if args.against else [])
    caches = [tempfile.TemporaryDirectory(prefix="numba-warm-") for _ in bins]
    warm = [c.name for c in caches]
    for bin_dir, cache in zip(bins, warm):  # fill each installation's shared cache
        run(command(bin_dir, "simulate warm"), cache)
        run(command(bin_dir, "optimize warm"), cache)
    results: dict[str, list[dict[str, float]]] = {}
    for case in CASES:
        runs = args.cold_runs if case.endswith("cold") else args.runs
        results[case] = [
            {
                "min": min(w for w, _ in t),
                "median": statistics.median(w for w, _ in t),
                "cpu": min(c for _, c in t),
            }
            for t in time_case(bins, warm, case, runs)
        ]
    for cache in caches:
        cache.cleanup()
    if args.json:
        print(json.dumps({"installations": [str(b) for b in bins], "seconds": results}))
        return
    base = results["python"][0]["min"]
    header = f"{'case':15s} {'wall min':>8s} {'median':>7s} {'CPU':>6s} {'× python':>9s}"
    if args.against:
        header += f" | {'other wall':>10s} {'CPU':>6s} {'other/this wall':>15s} {'CPU':>5s}"
    print(header)
    for case, per_install in results.items():
        this = per_install[0]
        line = (
            f"{case:15s} {this['min']:8.3f} {this['median']:7.3f} {this['cpu']:6.3f}"
            f" {this['min'] / base:9.1f}"
        )
        if args.against:
            other = per_install[1]
            line += (
                f" | {other['min']:10.3f} {other['cpu']:6.3f} {other['min'] / this['min']:15.2f}"
                f" {other['cpu'] / max(this['cpu'], 1e-9):5.2f}"
            )
        print(line)


if __name__ == "__main__":
    main()
