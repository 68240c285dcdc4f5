"""What every ``downswing`` command shares: the one-line error (exit status 2), ``--json``
output, ``--set NAME=VALUE`` parsing, the golfer to work on and the progress bar.

The numerics are reached through :mod:`sim`'s lazy attributes, so that building the command
line imports none of them: each command loads what it uses when it runs.
"""

from __future__ import annotations

import contextlib
import functools
import json
import math
import sys
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NoReturn, ParamSpec, TypeVar

import numpy as np
import typer

import sim

if TYPE_CHECKING:
    from sim.progress import ProgressCallback

P = ParamSpec("P")
R = TypeVar("R")


def fail(message: str) -> NoReturn:
    """One line on stderr, exit status 2."""
    typer.echo(f"downswing: error: {message}", err=True)
    raise typer.Exit(2)


def input_errors(command: Callable[P, R]) -> Callable[P, R]:
    """Turn the core's validation errors into the one-line CLI error."""

    @functools.wraps(command)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return command(*args, **kwargs)
        except (sim.ParameterError, sim.RecordingError) as exc:
            fail(str(exc))
        except OSError as exc:
            fail(f"{exc.filename or ''}: {exc.strerror or exc}")

    return wrapper


def emit(payload: dict[str, Any], as_json: bool, human: Callable[[], None]) -> None:
    """JSON on stdout (NaN as null), or the command's human-readable summary."""
    if as_json:
        typer.echo(json.dumps(sim.finite(payload), allow_nan=False))
    else:
        human()


def parse_assignments(items: Iterable[str], option: str) -> dict[str, str]:
    """``NAME=VALUE`` pairs of a repeated option."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            fail(f"{option} {item!r}: expected NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def number(option: str, name: str, text: str) -> float:
    """The finite number ``text`` of ``option NAME=text``."""
    try:
        value = float(text)
    except ValueError:
        fail(f"{option} {name}={text!r}: not a number")
    if not math.isfinite(value):
        fail(f"{option} {name}={text!r}: not a finite number")
    return value


def check_names(option: str, names: Iterable[str], model: str) -> None:
    """Every name a parameter of ``model``."""
    known = sim.get_model(model).parameters
    for name in names:
        if name not in known:
            raise sim.ParameterError(
                f"unknown parameter {name!r} for model {model!r} (known: {', '.join(sorted(known))})"
            )


def overrides(sets: Iterable[str], model: str) -> dict[str, float]:
    """The ``--set NAME=VALUE`` overrides, checked against ``model``'s parameters."""
    pairs = parse_assignments(sets, "--set")
    check_names("--set", pairs, model)
    return {name: number("--set", name, text) for name, text in pairs.items()}


def setup(
    preset_name: str, sets: Iterable[str], scale: float | None = None
) -> tuple[str, dict[str, float]]:
    """Model and parameters of a preset with ``--set`` overrides, then ``--scale`` applied."""
    model, params = sim.preset(preset_name)
    params.update(overrides(sets, model))
    if scale is not None:
        scaled = sim.scale(model, params, scale)
        params = {k: float(np.asarray(v).ravel()[0]) for k, v in scaled.items()}
    return model, params


def golfer(
    preset_name: str | None, from_fit: Path | None, sets: Iterable[str]
) -> tuple[str, dict[str, float]]:
    """The swing to work on: a preset (with ``--set``) or a fit's JSON (``--from``)."""
    if preset_name is not None and from_fit is None:
        return setup(preset_name, sets)
    if from_fit is None or preset_name is not None:
        fail("give exactly one of --preset and --from")
    try:
        fitted = json.loads(from_fit.read_text())
        model, params = str(fitted["model"]), dict(fitted["parameters"])
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise sim.RecordingError(f"{from_fit}: not a fit's JSON output ({exc})") from None
    params.update(overrides(sets, model))
    return model, params


@contextlib.contextmanager
def progress_bar(what: str) -> Iterator[ProgressCallback | None]:
    """A rich progress bar on stderr when it is a terminal; otherwise no callback."""
    if not sys.stderr.isatty():
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, TextColumn, TimeElapsedColumn
    from rich.progress import Progress as Bar

    with Bar(
        TextColumn(what),
        BarColumn(),
        TextColumn("{task.percentage:>3.0f}%"),
        TextColumn("{task.description}"),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        transient=True,
    ) as bar:
        task = bar.add_task("", total=1.0)

        def update(p: sim.Progress) -> None:
            cost = "" if p.best_cost is None else f" (best {p.best_cost:.4g})"
            bar.update(task, completed=p.fraction, description=f"{p.message}{cost}")

        yield update


PRESET_HELP = "a preset golfer: lampsas, lampsas-2b, bjh, gmh or gw"
Preset = Annotated[str, typer.Option("--preset", "-p", metavar="NAME", help=PRESET_HELP)]
OptionalPreset = Annotated[
    str | None, typer.Option("--preset", "-p", metavar="NAME", help=PRESET_HELP)
]
FromFit = Annotated[
    Path | None, typer.Option("--from", metavar="FIT.json", help="a fit's JSON output")
]
Sets = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="NAME=VALUE",
        help="override a parameter, SI units (repeatable)",
    ),
]
Json = Annotated[bool, typer.Option("--json", metavar="", help="machine-readable output on stdout")]
TimeBudget = Annotated[
    float | None,
    typer.Option("--time-budget", metavar="SECONDS", help="stop with the best so far after this"),
]
