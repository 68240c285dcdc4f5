"""``downswing synth`` (a synthetic recording) and ``downswing fit`` (identification)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

import sim
from sim.cli.capture import LeftHanded, Mapping, RightHanded, handedness_from, read_swing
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
    capture: Annotated[
        Path | None,
        typer.Option(
            "--capture",
            metavar="FILE.c3d|FILE.trc",
            help="write instead a whole swing as a lab captures it (plug-in-gait markers, mm)",
        ),
    ] = None,
    rate: Annotated[
        float, typer.Option("--rate", metavar="HZ", help="frame rate of --capture")
    ] = 240.0,
) -> None:
    """A synthetic recording (CSV on stdout): the preset's swing every 10 ms up to the ball;
    with ``--capture``, a C3D or TRC file of the whole swing (backswing to follow-through)."""
    model, params = setup(preset_name, sets or [])
    if capture is not None:
        from sim.capture.synthetic import write_capture

        write_capture(capture, model, params, rate=rate, noise_mm=noise_mm, seed=seed)
        return
    recording = sim.synthesize(model, params, noise_mm=noise_mm, seed=seed, shoulder=shoulder)
    typer.echo(recording.to_csv(), nl=False)


@input_errors
def fit(
    recording: Annotated[
        Path,
        typer.Argument(
            metavar="RECORDING",
            help="swing recording: CSV or JSON, an imported swing, or a C3D or TRC capture",
        ),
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
    mapping: Mapping = None,
    left_handed: LeftHanded = False,
    right_handed: RightHanded = False,
    as_json: Json = False,
) -> None:
    """Fit a swing model to a recording (sections 2(c), 3(a)); from a capture, the model's
    start (the top) is fitted too, within 30 ms of the segmented top."""
    from sim.capture import T_TOP_WINDOW

    rec, capture = read_swing(recording, mapping, handedness_from(left_handed, right_handed))
    window = 0.0 if capture is None else T_TOP_WINDOW
    start = None
    if preset_name is not None or sets:
        if preset_name is None:
            fail("--set needs --preset (the parameters it overrides)")
        preset_model, start = setup(preset_name, sets or [])
        if preset_model != model:
            fail(f"preset {preset_name!r} is a {preset_model!r} swing, not {model!r}")
    with progress_bar("fit") as bar:
        result = sim.fit(
            rec,
            model=model,
            start=start,
            progress=bar,
            time_budget=time_budget,
            t_top_window=window,
        )
    payload = result.to_dict()
    if capture is not None:
        payload["capture"] = {
            "t_top": capture.segmentation.t_top + result.t_top,
            "segmentation": capture.segmentation.to_json(),
            "dropped": capture.dropped(),
        }

    def human() -> None:
        typer.echo(
            f"{result.model}: impact speed {result.impact_speed:.2f} m/s, RMS residual "
            f"{result.rms_residual_mm:.2f} mm, {result.n_simulations} simulations, "
            f"{result.wall_time_s:.1f} s{' (stopped early)' if result.stopped_early else ''}"
        )
        if capture is not None:
            seg = capture.segmentation
            typer.echo(
                f"  top {seg.t_top + result.t_top:.4f} s on the capture's clock (segmented "
                f"{seg.t_top:.4f} s), impact {seg.t_impact:.4f} s; "
                f"{result.dropped_samples} dropped samples"
            )
        for name in result.free:
            sigma = result.uncertainties[name]
            flag = " *" if name in result.poorly_identified else ""
            typer.echo(
                f"  {name:12s} {result.parameters[name]:12.5g}  ± "
                f"{'-' if sigma is None else f'{sigma:.3g}'}{flag}"
            )

    emit(payload, as_json, human)
