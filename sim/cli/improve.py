"""``downswing optimize`` (the near-optimal swing) and ``downswing study`` (figure 16,
section 4, appendix D), on a preset golfer or a fitted one."""

from __future__ import annotations

from typing import Annotated, Literal, cast

import typer

import sim
from sim.cli.common import (
    FromFit,
    Json,
    OptionalPreset,
    Sets,
    TimeBudget,
    emit,
    fail,
    golfer,
    input_errors,
    progress_bar,
)

STUDIES = ("factoring", "scaling", "sensitivity")
FREE_SETS = ("paper", "timing")


@input_errors
def optimize(
    preset_name: OptionalPreset = None,
    from_fit: FromFit = None,
    sets: Sets = None,
    free: Annotated[
        str, typer.Option("--free", metavar="SET", help="paper (tau_a1, t_w) or timing")
    ] = "paper",
    time_budget: TimeBudget = None,
    as_json: Json = False,
) -> None:
    """Near-optimal swing: maximise the impact speed over the control parameters."""
    if free not in FREE_SETS:
        fail(f"--free {free!r}: expected one of {', '.join(FREE_SETS)}")
    model, params = golfer(preset_name, from_fit, sets or [])
    with progress_bar("optimize") as bar:
        result = sim.optimize(
            model,
            params,
            free=cast(Literal["paper", "timing"], free),
            progress=bar,
            time_budget=time_budget,
        )

    def human() -> None:
        typer.echo(
            f"impact speed {result.impact_speed:.2f} m/s (from "
            f"{result.baseline_speed:.2f}): gain {result.gain_percent:+.1f} %"
        )
        for name in result.free:
            typer.echo(f"  {name:8s} {result.parameters[name]:.5g}")

    emit(result.to_dict(), as_json, human)


@input_errors
def study(
    kind: Annotated[str, typer.Argument(metavar="KIND", help="factoring, scaling or sensitivity")],
    preset_name: OptionalPreset = None,
    from_fit: FromFit = None,
    sets: Sets = None,
    time_budget: TimeBudget = None,
    as_json: Json = False,
) -> None:
    """Torque factoring (figure 16), size scaling (section 4) or sensitivities (appendix D)."""
    if kind not in STUDIES:
        fail(f"unknown study {kind!r} (known: {', '.join(STUDIES)})")
    model, params = golfer(preset_name, from_fit, sets or [])
    with progress_bar(kind) as bar:
        out = sim.run_study(
            cast(Literal["factoring", "scaling", "sensitivity"], kind),
            model,
            params,
            progress=bar,
            time_budget=time_budget,
        )

    def human() -> None:
        for row in out["rows"]:
            typer.echo(
                "  "
                + ", ".join(
                    f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                    for k, v in row.items()
                    if k != "parameters"
                )
            )

    emit(out, as_json, human)
