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
    realistic: Annotated[
        bool,
        typer.Option(
            "--realistic",
            metavar="",
            help="--capture with what real swings show: 12 cm hub travel, hands' plane 7 deg "
            "steeper and 5 cm off the club's, 15 mm skin markers, lead elbow bent 20 deg at the "
            "top, trail shoulder seen in the last 15 % only (each option below overrides one)",
        ),
    ] = False,
    hub_travel_cm: Annotated[
        float | None,
        typer.Option("--hub-travel-cm", metavar="CM", help="--capture: the hub's travel"),
    ] = None,
    hands_tilt_deg: Annotated[
        float | None,
        typer.Option("--hands-tilt-deg", metavar="DEG", help="--capture: hands' plane steeper by"),
    ] = None,
    hands_offset_cm: Annotated[
        float | None,
        typer.Option(
            "--hands-offset-cm", metavar="CM", help="--capture: hands' plane off the club's by"
        ),
    ] = None,
    skin_mm: Annotated[
        float | None,
        typer.Option("--skin-mm", metavar="MM", help="--capture: wrist and shoulder markers off"),
    ] = None,
    elbow_bend_deg: Annotated[
        float | None,
        typer.Option(
            "--elbow-bend-deg", metavar="DEG", help="--capture: lead elbow's bend at the top"
        ),
    ] = None,
    occlude_shoulder: Annotated[
        float | None,
        typer.Option(
            "--occlude-shoulder",
            metavar="FRACTION",
            help="--capture: the trail shoulder unseen in this first fraction of the capture",
        ),
    ] = None,
    hands_only: Annotated[
        bool,
        typer.Option(
            "--hands-only", metavar="", help="--capture: only the hands and the club face"
        ),
    ] = False,
    as_json: Annotated[
        bool,
        typer.Option("--json", metavar="", help="the recording's JSON form instead of CSV"),
    ] = False,
) -> None:
    """A synthetic recording on stdout (CSV, or JSON): the preset's swing every 10 ms up to the
    ball; with ``--capture``, a C3D or TRC file of the whole swing (backswing to follow-through)."""
    model, params = setup(preset_name, sets or [])
    if capture is not None:
        from dataclasses import replace

        from sim.capture.synthetic import REALISTIC, Realism, write_capture

        given = {
            "hub_travel_m": None if hub_travel_cm is None else hub_travel_cm / 100.0,
            "hands_tilt_deg": hands_tilt_deg,
            "hands_offset_m": None if hands_offset_cm is None else hands_offset_cm / 100.0,
            "skin_m": None if skin_mm is None else skin_mm / 1000.0,
            "elbow_bend_deg": elbow_bend_deg,
            "occluded": occlude_shoulder,
        }
        base = REALISTIC if realistic else Realism()
        realism = replace(base, **{k: v for k, v in given.items() if v is not None})
        if not 0.0 <= realism.occluded < 1.0:
            fail(f"--occlude-shoulder {realism.occluded:g}: give a fraction from 0 to below 1")
        write_capture(
            capture,
            model,
            params,
            rate=rate,
            noise_mm=noise_mm,
            seed=seed,
            realism=realism,
            convention="hands-club" if hands_only else "plug-in-gait",
            ball=not hands_only,
        )
        return
    if (
        realistic
        or hands_only
        or any(
            v is not None
            for v in (hub_travel_cm, hands_tilt_deg, hands_offset_cm, skin_mm, elbow_bend_deg)
        )
        or occlude_shoulder is not None
    ):
        fail("--realistic, --hands-only and the options after them apply to --capture")
    recording = sim.synthesize(model, params, noise_mm=noise_mm, seed=seed, shoulder=shoulder)
    emit(recording.to_json(), as_json, lambda: typer.echo(recording.to_csv(), nl=False))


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
    restarts: Annotated[
        int,
        typer.Option(
            "--restarts",
            metavar="N",
            min=0,
            max=20,
            help="extra rounds of the global search (32 starts each), for a deeper search",
        ),
    ] = 0,
    as_json: Json = False,
) -> None:
    """Fit a swing model to a recording (sections 2(c), 3(a)); from a capture, the model's
    start (the top) is fitted too, within 30 ms of the segmented top.  A fit that explains the
    points less well than their noise says so on stderr (and under "warning" in --json)."""
    from sim.capture import fit_capture

    rec, capture = read_swing(recording, mapping, handedness_from(left_handed, right_handed))
    start = None
    if preset_name is not None or sets:
        if preset_name is None:
            fail("--set needs --preset (the parameters it overrides)")
        preset_model, start = setup(preset_name, sets or [])
        if preset_model != model:
            fail(f"preset {preset_name!r} is a {preset_model!r} swing, not {model!r}")
    # A capture's top is fitted, and a real swing gets its freedoms (docs/model.md).
    how = sim.fit if capture is None else fit_capture
    with progress_bar("fit") as bar:
        result = how(
            rec, model=model, start=start, progress=bar, time_budget=time_budget, restarts=restarts
        )
    payload = result.to_dict()
    if capture is not None:
        payload["capture"] = {
            "t_top": capture.segmentation.t_top + result.t_top,
            "segmentation": capture.segmentation.to_json(),
            "dropped": capture.dropped(),
        }

    if result.warning is not None:
        typer.echo(f"warning: {result.warning.message}", err=True)
    if result.body_note is not None:
        typer.echo(f"note: {result.body_note.message}", err=True)

    def human() -> None:
        noise = (
            ""
            if result.noise_mm is None or result.rms_ratio is None
            else f" ({result.rms_ratio:.2f}× the {result.noise_mm:.2f} mm noise of the points)"
        )
        sd = result.impact_speed_sigma
        typer.echo(
            f"{result.model}: impact speed {result.impact_speed:.2f}"
            f"{'' if sd is None else f' ± {sd:.2f}'} m/s, RMS residual "
            f"{result.rms_residual_mm:.2f} mm{noise}, {result.n_simulations} simulations, "
            f"{result.wall_time_s:.1f} s{' (stopped early)' if result.stopped_early else ''}"
        )
        if capture is not None:
            seg = capture.segmentation
            typer.echo(
                f"  top {seg.t_top + result.t_top:.4f} s on the capture's clock (segmented "
                f"{seg.t_top:.4f} s), impact {seg.t_impact:.4f} s; "
                f"{result.dropped_samples} dropped samples"
            )
        measured = result.measured
        if measured is not None and measured.measured_speed is not None:
            when = measured.time_difference_s
            typer.echo(
                f"  the capture measured {measured.measured_speed:.2f} m/s at impact: the fit's "
                f"{measured.fitted_speed:.2f} m/s is {measured.speed_difference_percent:+.1f} %"
                + ("" if when is None else f", its impact {1e3 * when:+.1f} ms from the capture's")
            )
        if measured is not None and measured.stated_speed is not None:
            at = measured.stated_time
            typer.echo(
                f"  stated {measured.stated_speed:.2f} m/s "
                + ("at impact" if at is None else f"{1e3 * at:.1f} ms after the segmented top")
                + f": the fit's head {measured.fitted_at_stated:.2f} m/s then is "
                f"{measured.stated_difference_percent:+.1f} %"
            )
        for name in result.free:
            sigma = result.uncertainties[name]
            flag = " *" if name in result.poorly_identified else ""
            typer.echo(
                f"  {name:12s} {result.parameters[name]:12.5g}  ± "
                f"{'-' if sigma is None else f'{sigma:.3g}'}{flag}"
            )

    emit(payload, as_json, human)
