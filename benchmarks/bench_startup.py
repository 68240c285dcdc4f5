"""Start-up of the ``downswing`` command and the cold first use of the compiled kernels.

Each case is a whole process, timed from spawn to exit (wall clock), the median of several runs:

- ``python``: an interpreter that does nothing (the baseline every ratio is against);
- ``import sim``: the library alone;
- ``--help``: the command line builds its commands and exits;
- ``simulate warm``: ``downswing simulate --preset gmh`` with numba's on-disk cache filled;
- ``simulate cold``: the same with an empty cache, so every kernel it needs compiles first;
- ``optimize warm`` / ``optimize cold``: a first near-optimal search (``--time-budget 0`` ends
  it after its first batch: the compile and one batch are what a user waits for first).

Every process gets its own ``NUMBA_CACHE_DIR``: one shared, filled once before the warm runs,
or a fresh empty one per cold run, so that the repository's own cache plays no part.

    python benchmarks/bench_startup.py [--runs 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PYTHON = sys.executable
DOWNSWING = str(Path(sys.executable).with_name("downswing"))
SIMULATE = [DOWNSWING, "simulate", "--preset", "gmh"]
OPTIMIZE = [DOWNSWING, "optimize", "--preset", "gmh", "--time-budget", "0"]


def run(argv: list[str], cache_dir: str) -> float:
    """Wall time (s) of one process, which must succeed."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    start = time.perf_counter()
    done = subprocess.run(argv, env=env, capture_output=True, text=True, check=False)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}):\n{done.stderr}")
    return elapsed


def median_of(runs: int, argv: list[str], cache_dir: str | None = None) -> float:
    times = []
    for _ in range(runs):
        if cache_dir is None:
            with tempfile.TemporaryDirectory(prefix="numba-cold-") as cold:
                times.append(run(argv, cold))
        else:
            times.append(run(argv, cache_dir))
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="processes per warm case")
    parser.add_argument("--cold-runs", type=int, default=2, help="processes per cold case")
    parser.add_argument("--json", action="store_true", help="machine-readable output")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="numba-warm-") as warm:
        run(SIMULATE, warm)  # fill the shared cache
        run(OPTIMIZE, warm)
        cases = {
            "python": median_of(args.runs, [PYTHON, "-c", "pass"], warm),
            "import sim": median_of(args.runs, [PYTHON, "-c", "import sim"], warm),
            "--help": median_of(args.runs, [DOWNSWING, "--help"], warm),
            "simulate warm": median_of(args.runs, SIMULATE, warm),
            "simulate cold": median_of(args.cold_runs, SIMULATE),
            "optimize warm": median_of(args.runs, OPTIMIZE, warm),
            "optimize cold": median_of(args.cold_runs, OPTIMIZE),
        }
    base = cases["python"]
    if args.json:
        print(
            json.dumps(
                {"seconds": cases, "ratio_to_python": {k: v / base for k, v in cases.items()}}
            )
        )
        return
    print(f"{'case':16s} {'median s':>9s} {'× python':>9s}")
    for name, seconds in cases.items():
        print(f"{name:16s} {seconds:9.3f} {seconds / base:9.1f}")


if __name__ == "__main__":
    main()
