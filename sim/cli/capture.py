"""``downswing import``: a capture file (C3D or TRC) of a whole swing to a stored swing JSON.

The file is told apart by its content; the markers are mapped (a built-in convention, or a
mapping's JSON file), the axes and the hand read off the swing (or given), the downswing
segmented.  The JSON written holds the whole capture, the segmentation with its reasons, the
mapping, the hand and the dropped frames (docs/capture.md); ``downswing fit`` takes it, or the
capture file itself.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

import sim
from sim.cli.common import Json, emit, fail, input_errors

if TYPE_CHECKING:
    from sim.capture import Capture, Handedness, MarkerMap
    from sim.recording import Recording

Mapping = Annotated[
    str | None,
    typer.Option(
        "--mapping",
        metavar="NAME|FILE",
        help="marker mapping: plug-in-gait, motive, opensim, gears, hands-club, or a mapping's "
        "JSON file (default: the one the file's maker names, else the first built-in that fits)",
    ),
]
LeftHanded = Annotated[
    bool, typer.Option("--left-handed", metavar="", help="the golfer swings left-handed")
]
RightHanded = Annotated[
    bool, typer.Option("--right-handed", metavar="", help="the golfer swings right-handed")
]
UpAxis = Annotated[
    str | None,
    typer.Option(
        "--up-axis",
        metavar="AXIS",
        help="the lab's vertical: x, y, z, -y ... (default: read off the swing)",
    ),
]
Units = Annotated[
    str | None, typer.Option("--units", metavar="UNITS", help="mm, cm or m (default: the file's)")
]


def mapping_from(option: str | None) -> MarkerMap | str | None:
    """A built-in's name as is; anything naming an existing file is a mapping's JSON."""
    from sim.capture import MarkerMap

    if option is None:
        return None
    path = Path(option)
    if path.is_file():
        return MarkerMap.from_json(path.read_bytes())
    return option


def handedness_from(left: bool, right: bool) -> Handedness | None:
    if left and right:
        fail("give at most one of --left-handed and --right-handed")
    return "left" if left else "right" if right else None


def read_swing(
    path: Path,
    mapping: str | None = None,
    handedness: Handedness | None = None,
    up_axis: str | None = None,
    units: str | None = None,
) -> tuple[Recording, Capture | None]:
    """The downswing in a file, told apart by content: a capture (C3D, TRC), an imported
    swing's JSON (with its capture), a recording's JSON or CSV (without)."""
    from sim.capture import Capture, import_capture, sniff
    from sim.recording import Recording

    data = path.read_bytes()
    kind = sniff(data)
    if kind in ("c3d", "trc"):
        capture = import_capture(
            data, mapping_from(mapping), handedness, up_axis=up_axis, units=units
        )
        return capture.recording, capture
    if mapping is not None or handedness is not None or up_axis is not None or units is not None:
        fail(f"{path}: --mapping, --left-handed, --up-axis and --units apply to C3D and TRC files")
    text = data.decode("utf-8", errors="replace")
    if kind == "json":
        try:
            obj = json.loads(text)
        # ValueError: also an integer of more digits than Python converts; RecursionError:
        # arrays nested deeper than the parser goes.
        except (ValueError, RecursionError) as exc:
            raise sim.RecordingError(f"{path}: invalid JSON: {exc}") from None
        if isinstance(obj, dict) and {"model", "parameters"} <= obj.keys():
            raise sim.RecordingError(
                f"{path} is a fit or search result, not a recording "
                f"(`downswing optimize --from {path}` works on a fit)"
            )
        if isinstance(obj, dict) and "segmentation" in obj:
            capture = Capture.from_json(obj)
            return capture.recording, capture
        return Recording.from_json(obj), None
    return Recording.from_csv(text), None


def summary(capture: Capture) -> dict[str, Any]:
    """What ``import`` reports: everything stored but the trajectories."""
    stored = {**capture.summary(), "segmentation": capture.segmentation.to_json()}
    stored["source"] = {k: v for k, v in stored["source"].items() if k != "labels"}
    return stored


def write_atomically(path: Path, text: str) -> None:
    """``text`` to ``path`` whole or not at all."""
    folder = path.resolve().parent
    with tempfile.NamedTemporaryFile("w", dir=folder, delete=False, suffix=".tmp") as out:
        out.write(text)
    os.replace(out.name, path)


@input_errors
def import_(
    capture_file: Annotated[Path, typer.Argument(metavar="FILE", help="capture file: C3D or TRC")],
    out: Annotated[
        Path, typer.Option("--out", metavar="SWING.json", help="where to write the swing")
    ],
    mapping: Mapping = None,
    left_handed: LeftHanded = False,
    right_handed: RightHanded = False,
    up_axis: UpAxis = None,
    units: Units = None,
    top: Annotated[
        float | None,
        typer.Option("--top", metavar="SECONDS", help="set the top (s from the first frame)"),
    ] = None,
    impact: Annotated[
        float | None,
        typer.Option("--impact", metavar="SECONDS", help="set impact (s from the first frame)"),
    ] = None,
    stated_speed: Annotated[
        float | None,
        typer.Option(
            "--stated-speed",
            metavar="M/S",
            help="a club-head speed another instrument measured (a launch monitor's): a fit "
            "shows its own beside it",
        ),
    ] = None,
    stated_at: Annotated[
        float | None,
        typer.Option(
            "--stated-at",
            metavar="SECONDS",
            help="the instant --stated-speed applies to (s from the first frame; default: impact)",
        ),
    ] = None,
    as_json: Json = False,
) -> None:
    """Import a whole-swing capture: map markers, read axes and hand, find the downswing."""
    from sim.capture import import_capture

    capture = import_capture(
        capture_file.read_bytes(),
        mapping=mapping_from(mapping),
        handedness=handedness_from(left_handed, right_handed),
        up_axis=up_axis,
        units=units,
        t_top=top,
        t_impact=impact,
        stated_speed=stated_speed,
        t_stated=stated_at,
    )
    write_atomically(out, json.dumps(capture.to_json(), allow_nan=False))
    report = summary(capture)

    def human() -> None:
        src, seg, frame = report["source"], capture.segmentation, capture.frame
        dropped = report["dropped"]
        typer.echo(
            f"{capture_file.name}: {src['format'].upper()}, {src['n_frames']} frames at "
            f"{src['rate']:g} Hz in {src['units']}; mapping {capture.resolved.mapping.name}"
        )
        typer.echo(f"  up {frame.up_axis}: {frame.up_reason}")
        typer.echo(f"  {frame.handedness}-handed: {frame.handedness_reason}")
        typer.echo(f"  top    {seg.t_top:.4f} s: {seg.top_reason}")
        typer.echo(f"  impact {seg.t_impact:.4f} s: {seg.impact_reason}")
        typer.echo(
            f"  swing plane {capture.plane.phi:.3f} rad from the vertical, "
            f"{capture.plane.residual_mm:.1f} mm RMS out of it"
        )
        made = capture.report
        for point in made.get("dropped_points", []):
            typer.echo(f"  dropped {point['label']}: {point['reason']}")
        for fill in made.get("filled", []):
            runs = ", ".join(f"{a}-{b}" for a, b in fill["frames"])
            typer.echo(f"  filled {fill['label']} in frames {runs}: {fill['how']}")
        if made.get("club"):
            typer.echo(f"  club: {made['club']['reason']}; {made['club']['face_reason']}")
        if made.get("hub"):
            hub = made["hub"]
            sigma = " and ".join(f"{s:.0f}" for s in hub["sigma_mm"])
            typer.echo(f"  hub: {hub['how']}; sigma {sigma} mm in the plane")
        stated = capture.source.get("stated")
        if stated:
            when = "impact" if stated["t"] is None else f"{stated['t']:.4f} s"
            typer.echo(f"  stated club-head speed {stated['speed']:.2f} m/s at {when}")
        typer.echo(
            f"  downswing {capture.recording.n} frames, {dropped['fitted_samples']} dropped "
            f"({dropped['frames']} in the whole capture); written to {out}"
        )

    emit(report, as_json, human)
