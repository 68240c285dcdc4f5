"""The scientist's ``downswing`` commands: simulate, release, sweep (and the coaching ones).

Every command takes ``--json`` for machine-readable output on stdout.  Bad input (an unknown
preset or parameter, an impossible value, an unreadable file) is one line on stderr and exit
status 2.
"""

from __future__ import annotations

import functools
import json
import math
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import typer

from sim.cli_coach import register as register_coaching_commands
from sim.models import ParameterError, get_model
from sim.presets import PRESETS, preset
from sim.recording import RecordingError
from sim.release import phase1, printed_phase1, simulated_release
from sim.scaling import scale as scale_params
from sim.simulate import simulate as simulate_swing
from sim.simulate import simulate_batch

app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    help="downswing: the mechanics of the golf swing (R. S. Sharp) for coaches and scientists.",
)


def fail(message: str) -> None:
    """One line on stderr, exit status 2."""
    typer.echo(f"downswing: error: {message}", err=True)
    raise typer.Exit(2)


def input_errors(command: Callable[..., Any]) -> Callable[..., Any]:
    """Turn the core's validation errors into the one-line CLI error."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return command(*args, **kwargs)
        except (ParameterError, RecordingError) as exc:
            fail(str(exc))
        except OSError as exc:
            fail(f"{exc.filename or ''}: {exc.strerror or exc}")

    return wrapper


def emit(payload: dict[str, Any], as_json: bool, human: Callable[[], None]) -> None:
    """JSON on stdout (NaN as null), or the command's human-readable summary."""
    if as_json:
        typer.echo(json.dumps(_finite(payload), allow_nan=False))
    else:
        human()


def _finite(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _finite(obj.tolist())
    if isinstance(obj, np.generic):
        return _finite(obj.item())
    return obj


def parse_assignments(items: list[str], option: str) -> dict[str, str]:
    """``NAME=VALUE`` pairs of a repeated option."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            fail(f"{option} {item!r}: expected NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def _number(option: str, name: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        fail(f"{option} {name}={text!r}: not a number")
    if not math.isfinite(value):
        fail(f"{option} {name}={text!r}: not a finite number")
    return value


def setup(preset_name: str, sets: list[str], scale: float | None) -> tuple[str, dict[str, float]]:
    """Model and parameters of a preset with ``--set`` overrides, then ``--scale`` applied."""
    model, params = preset(preset_name)
    spec = get_model(model)
    for name, text in parse_assignments(sets, "--set").items():
        if name not in spec.parameters:
            raise ParameterError(
                f"unknown parameter {name!r} for model {model!r} "
                f"(known: {', '.join(sorted(spec.parameters))})"
            )
        params[name] = _number("--set", name, text)
    if scale is not None:
        scaled = scale_params(model, params, scale)
        params = {k: float(np.asarray(v).ravel()[0]) for k, v in scaled.items()}
    return model, params


PresetOption = typer.Option(..., "--preset", "-p", help=f"one of: {', '.join(PRESETS)}")
SetOption = typer.Option([], "--set", help="override a parameter: NAME=VALUE (SI units)")
JsonOption = typer.Option(False, "--json", help="machine-readable output on stdout")


@app.command()
@input_errors
def simulate(
    preset_name: str = PresetOption,
    sets: list[str] = SetOption,
    scale: float | None = typer.Option(None, "--scale", help="length factor L (section 4)"),
    sample: float | None = typer.Option(None, "--sample", help="history sampling interval, s"),
    as_json: bool = JsonOption,
) -> None:
    """Simulate one swing: impact speed and time, release, peak speed (and histories)."""
    if sample is not None and not (1e-4 <= sample <= 0.1):
        fail(f"--sample {sample!r}: expected an interval between 0.0001 and 0.1 s")
    if scale is not None and not (0.2 <= scale <= 5.0):
        fail(f"--scale {scale!r}: expected a length factor between 0.2 and 5")
    model, params = setup(preset_name, sets, scale)
    result = simulate_swing(model, params, sample=sample)
    payload = {"preset": preset_name, **result.to_dict()}

    def human() -> None:
        if not result.reached_ball:
            typer.echo(f"{preset_name}: the club head never reached the ball")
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


@app.command()
@input_errors
def release(
    preset_name: str = typer.Option("lampsas", "--preset", "-p", help="an arm-club preset"),
    sets: list[str] = SetOption,
    as_json: bool = JsonOption,
) -> None:
    """Section 1: the natural-release angle for step and ramp hub torques, closed form and simulated."""
    model, params = setup(preset_name, sets, None)
    if model != "arm-club":
        fail(
            f"release analysis needs an arm-club preset (lampsas, lampsas-2b), not {preset_name!r}"
        )
    printed = printed_phase1()
    own = phase1(
        params["z2"],
        params["z4"] - params["z2"],
        params["theta_w0"],
        params["I_a"],
        params["M_a"],
        params["z1"],
        params["I_c"],
        params["M_c"],
    )
    payload = {
        "theta_rel_step": printed.theta_release_step(),
        "theta_rel_ramp": printed.theta_release_ramp(),
        "printed_geometry": {
            "r": printed.r,
            "l": printed.l,
            "gamma": printed.gamma,
            "I_e": printed.I_e,
        },
        "table_geometry": {
            "r": own.r,
            "l": own.l,
            "gamma": own.gamma,
            "I_e": own.I_e,
            "theta_rel_step": own.theta_release_step(),
            "theta_rel_ramp": own.theta_release_ramp(),
        },
        "simulated": {
            geometry: {
                "l": l,
                "theta_rel_step": simulated_release(l, "step"),
                "theta_rel_ramp": simulated_release(l, "ramp"),
            }
            for geometry, l in (("printed", printed.l), ("table", own.l))
        },
    }

    def human() -> None:
        sim = payload["simulated"]
        typer.echo("natural release angle θ_rel (rad)      step     ramp")
        typer.echo(
            f"  closed form, printed geometry      {payload['theta_rel_step']:.4f}   {payload['theta_rel_ramp']:.4f}"
        )
        typer.echo(
            f"  closed form, table geometry        {own.theta_release_step():.4f}   {own.theta_release_ramp():.4f}"
        )
        for geometry in ("printed", "table"):
            g = sim[geometry]
            typer.echo(
                f"  simulated, near-rigid stop, l={g['l']:.3f}  {g['theta_rel_step']:.4f}   {g['theta_rel_ramp']:.4f}"
            )

    emit(payload, as_json, human)


def parse_ranges(items: list[str]) -> dict[str, tuple[float, float]]:
    """``NAME=LO:HI`` ranges of ``--vary``."""
    out = {}
    for name, text in parse_assignments(items, "--vary").items():
        lo, sep, hi = text.partition(":")
        if not sep:
            fail(f"--vary {name}={text!r}: expected NAME=LO:HI")
        low, high = _number("--vary", name, lo), _number("--vary", name, hi)
        if not low <= high:
            fail(f"--vary {name}={text!r}: LO must not exceed HI")
        out[name] = (low, high)
    return out


@app.command()
@input_errors
def sweep(
    preset_name: str = PresetOption,
    vary: list[str] = typer.Option([], "--vary", help="NAME=LO:HI, uniform random (repeatable)"),
    sets: list[str] = SetOption,
    n: int = typer.Option(1000, "--n", min=1, max=1_000_000, help="number of parameter sets"),
    seed: int = typer.Option(0, "--seed", help="random seed"),
    as_json: bool = JsonOption,
) -> None:
    """Simulate N random parameter sets in one batch; their impact speeds and the best."""
    if not vary:
        fail("--vary NAME=LO:HI is required at least once")
    model, params = setup(preset_name, sets, None)
    spec = get_model(model)
    ranges = parse_ranges(vary)
    for name in ranges:
        if name not in spec.parameters:
            raise ParameterError(f"unknown parameter {name!r} for model {model!r}")
    rng = np.random.default_rng(seed)
    table: dict[str, Any] = dict(params)
    for name, (lo, hi) in ranges.items():
        table[name] = rng.uniform(lo, hi, n)
    start = time.perf_counter()
    batch = simulate_batch(model, table, n)
    elapsed = time.perf_counter() - start
    speeds = np.where(batch.ok, batch.impact_speed, np.nan)
    best = int(np.nanargmax(speeds)) if np.isfinite(speeds).any() else None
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
        else {
            "index": best,
            "impact_speed": float(speeds[best]),
            "parameters": {k: float(table[k][best]) for k in ranges},
        },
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
            values = ", ".join(f"{k}={v:.5g}" for k, v in payload["best"]["parameters"].items())
            typer.echo(f"  best: {values}")

    emit(payload, as_json, human)


register_coaching_commands(app)


def main() -> None:
    """Entry point for ``python -m sim.cli``."""
    app()


if __name__ == "__main__":
    sys.exit(main())
