"""``downswing simulate`` (one swing) and ``downswing sweep`` (N random parameter sets)."""

from __future__ import annotations

import time
from typing import Annotated, Any

import numpy as np
import typer

import sim
from sim.cli.common import (
    Json,
    Preset,
    Sets,
    check_names,
    emit,
    fail,
    input_errors,
    number,
    parse_assignments,
    setup,
)


@input_errors
def simulate(
    preset_name: Preset,
    sets: Sets = None,
    scale: Annotated[
        float | None, typer.Option("--scale", metavar="L", help="length factor L (section 4)")
    ] = None,
    sample: Annotated[
        float | None,
        typer.Option("--sample", metavar="SECONDS", help="history sampling interval, s"),
    ] = None,
    as_json: Json = False,
) -> None:
    """Simulate one swing: impact speed and time, release, peak speed (and histories)."""
    if sample is not None and not (1e-4 <= sample <= 0.1):
        fail(f"--sample {sample!r}: expected an interval between 0.0001 and 0.1 s")
    if scale is not None and not (0.2 <= scale <= 5.0):
        fail(f"--scale {scale!r}: expected a length factor between 0.2 and 5")
    model, params = setup(preset_name, sets or [], scale)
    result = sim.simulate(model, params, sample=sample)
    payload = {"preset": preset_name, **result.to_dict()}

    def human() -> None:
        if not result.reached_ball:
            typer.echo(f"{preset_name}: {result.outcome}")
            return
        typer.echo(f"{preset_name} ({model})")
        typer.echo(
            f"  impact speed   {result.impact_speed:8.3f} m/s at t = {result.impact_time:.4f} s"
        )
        typer.echo(
            f"  maximum speed  {result.max_speed:8.3f} m/s at t = {result.max_speed_time:.4f} s"
        )
        typer.echo(f"  release        t = {result.release_time:.4f} s")
        if sample is not None:
            typer.echo(
                f"  history        {len(result.history['t'])} samples every {sample} s (use --json)"
            )

    emit(payload, as_json, human)


def parse_ranges(items: list[str]) -> dict[str, tuple[float, float]]:
    """``NAME=LO:HI`` ranges of ``--vary``."""
    out = {}
    for name, text in parse_assignments(items, "--vary").items():
        lo, sep, hi = text.partition(":")
        if not sep:
            fail(f"--vary {name}={text!r}: expected NAME=LO:HI")
        low, high = number("--vary", name, lo), number("--vary", name, hi)
        if not low <= high:
            fail(f"--vary {name}={text!r}: LO must not exceed HI")
        out[name] = (low, high)
    return out


@input_errors
def sweep(
    preset_name: Preset,
    vary: Annotated[
        list[str] | None,
        typer.Option(
            "--vary", metavar="NAME=LO:HI", help="uniform random range of a parameter (repeatable)"
        ),
    ] = None,
    sets: Sets = None,
    n: Annotated[
        int, typer.Option("--n", metavar="N", min=1, max=1_000_000, help="number of parameter sets")
    ] = 1000,
    seed: Annotated[int, typer.Option("--seed", metavar="SEED", help="random seed")] = 0,
    as_json: Json = False,
) -> None:
    """Simulate N random parameter sets in one batch; their impact speeds and the best."""
    if not vary:
        fail("--vary NAME=LO:HI is required at least once")
    model, params = setup(preset_name, sets or [])
    ranges = parse_ranges(vary)
    check_names("--vary", ranges, model)
    rng = np.random.default_rng(seed)
    table: dict[str, Any] = dict(params)
    for name, (lo, hi) in ranges.items():
        table[name] = rng.uniform(lo, hi, n)
    # Load the compiled kernels first: the rate reported is the simulator's, not the time a
    # new process takes to read numba's cache (about a third of a second).
    sim.warm_up()
    start = time.perf_counter()
    batch = sim.simulate_batch(model, table, n)
    elapsed = time.perf_counter() - start
    speeds = np.where(batch.ok, batch.impact_speed, np.nan)
    best = int(np.nanargmax(speeds)) if np.isfinite(speeds).any() else None
    best_parameters = {} if best is None else {k: float(table[k][best]) for k in ranges}
    payload = {
        "preset": preset_name,
        "model": model,
        "n": n,
        "seed": seed,
        "vary": {k: list(v) for k, v in ranges.items()},
        "impact_speed": speeds.tolist(),
        "parameters": {k: table[k].tolist() for k in ranges},
        "reached_ball": int(batch.ok.sum()),
        "best": None
        if best is None
        else {"index": best, "impact_speed": float(speeds[best]), "parameters": best_parameters},
        "wall_time_s": elapsed,
    }

    def human() -> None:
        typer.echo(
            f"{n} swings of {preset_name} in {elapsed:.3f} s ({n / elapsed:,.0f} swings/s); "
            f"{payload['reached_ball']} reached the ball"
        )
        if best is not None:
            finite = speeds[np.isfinite(speeds)]
            typer.echo(
                f"  impact speed: min {finite.min():.2f}, median {np.median(finite):.2f}, "
                f"max {finite.max():.2f} m/s"
            )
            values = ", ".join(f"{k}={v:.5g}" for k, v in best_parameters.items())
            typer.echo(f"  best: {values}")

    emit(payload, as_json, human)
