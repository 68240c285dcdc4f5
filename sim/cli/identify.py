"""``downswing synth`` (a synthetic recording) and ``downswing fit`` (identification)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

import sim
from sim.cli.common import (
    Json,
    OptionalPreset,
    Preset,
    Sets,
    TimeBudget,
    emit,
    fail,
    input_errors,
    progress_bar,
    read_recording,
    setup,
)


@input_errors
def synth(
    preset_name: Preset,
    sets: Sets = None,
    noise_mm: Annotated[
        float, typer.Option("--noise-mm", metavar="MM", help="Gaussian noise per coordinate, mm")
    ] = 3.0,
    seed: Annotated[int, typer.Option("--seed", metavar="SEED", help="noise seed")] = 0,
    shoulder: Annotated[
        bool, typer.Option("--shoulder", metavar="", help="include the shoulder columns")
    ] = False,
) -> None:
    """A synthetic recording (CSV on stdout): the preset's swing every 10 ms up to the ball."""
    model, params = setup(preset_name, sets or [])
    recording = sim.synthesize(model, params, noise_mm=noise_mm, seed=seed, shoulder=shoulder)
    typer.echo(recording.to_csv(), nl=False)


@input_errors
def fit(
    recording: Annotated[
        Path, typer.Argument(metavar="RECORDING", help="swing recording, CSV (or .json)")
    ],
    model: Annotated[
        str,
        typer.Option(
            "--model",
            "-m",
            metavar="MODEL",
            help="shoulder-arm-club, arm-club-flex or arm-club",
        ),
    ] = "shoulder-arm-club",
    preset_name: OptionalPreset = None,
    sets: Sets = None,
    time_budget: TimeBudget = None,
    as_json: Json = False,
) -> None:
    """Fit a swing model to a recording (sections 2(c), 3(a))."""
    rec = read_recording(recording)
    start = None
    if preset_name is not None or sets:
        if preset_name is None:
            fail("--set needs --preset (the parameters it overrides)")
        preset_model, start = setup(preset_name, sets or [])
        if preset_model != model:
            fail(f"preset {preset_name!r} is a {preset_model!r} swing, not {model!r}")
    with progress_bar("fit") as bar:
        result = sim.fit(rec, model=model, start=start, progress=bar, time_budget=time_budget)

    def human() -> None:
        typer.echo(
            f"{result.model}: impact speed {result.impact_speed:.2f} m/s, RMS residual "
            f"{result.rms_residual_mm:.2f} mm, {result.n_simulations} simulations, "
            f"{result.wall_time_s:.1f} s{' (stopped early)' if result.stopped_early else ''}"
        )
        for name in result.free:
            sigma = result.uncertainties[name]
            flag = " *" if name in result.poorly_identified else ""
            typer.echo(
                f"  {name:12s} {result.parameters[name]:12.5g}  ± "
                f"{'-' if sigma is None else f'{sigma:.3g}'}{flag}"
            )

    emit(result.to_dict(), as_json, human)
