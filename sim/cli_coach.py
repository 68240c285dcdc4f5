"""The coaching commands of ``downswing``: synth, fit, optimize, study.

``register(app)`` adds them to the lead's typer app (sim/cli.py), sharing its one-line errors
(exit status 2), ``--set`` overrides and ``--json`` output.  Long work shows a progress bar on
stderr when stderr is a terminal.
"""

from __future__ import annotations

import contextlib
import json
import sys
from collections.abc import Iterator
from pathlib import Path

import typer

from sim.progress import Progress, ProgressCallback
from sim.recording import Recording, RecordingError

MODEL_OPTION = typer.Option(
    "shoulder-arm-club", "--model", "-m", help="shoulder-arm-club, arm-club-flex or arm-club"
)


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

        def update(p: Progress) -> None:
            cost = "" if p.best_cost is None else f" (best {p.best_cost:.4g})"
            bar.update(task, completed=p.fraction, description=f"{p.message}{cost}")

        yield update


def _read_recording(path: Path) -> Recording:
    text = path.read_text()
    if path.suffix.lower() == ".json":
        return Recording.from_json(text)
    return Recording.from_csv(text)


def register(app: typer.Typer) -> None:
    """Add ``synth``, ``fit``, ``optimize`` and ``study`` to ``app``."""
    from sim.cli import JsonOption, PresetOption, SetOption, emit, fail, input_errors, setup

    @app.command()
    @input_errors
    def synth(
        preset_name: str = PresetOption,
        sets: list[str] = SetOption,
        noise_mm: float = typer.Option(3.0, "--noise-mm", help="Gaussian noise per coordinate, mm"),
        seed: int = typer.Option(0, "--seed", help="noise seed"),
        shoulder: bool = typer.Option(False, "--shoulder", help="include the shoulder columns"),
    ) -> None:
        """A synthetic recording (CSV on stdout): the preset's swing every 10 ms up to the ball."""
        from sim.synth import synthesize

        model, params = setup(preset_name, sets, None)
        typer.echo(
            synthesize(model, params, noise_mm=noise_mm, seed=seed, shoulder=shoulder).to_csv(),
            nl=False,
        )

    @app.command()
    @input_errors
    def fit(
        recording: Path = typer.Argument(..., help="swing recording, CSV (or .json)"),
        model: str = MODEL_OPTION,
        preset_name: str | None = typer.Option(
            None, "--preset", "-p", help="start from a preset's parameters"
        ),
        sets: list[str] = SetOption,
        time_budget: float | None = typer.Option(None, "--time-budget", help="seconds"),
        as_json: bool = JsonOption,
    ) -> None:
        """Fit a swing model to a recording (sections 2(c), 3(a))."""
        from sim.fit import fit as run_fit

        rec = _read_recording(recording)
        start = None
        if preset_name is not None or sets:
            if preset_name is None:
                fail("--set needs --preset (the parameters it overrides)")
            preset_model, start = setup(preset_name, sets, None)
            if preset_model != model:
                fail(f"preset {preset_name!r} is a {preset_model!r} swing, not {model!r}")
        with progress_bar("fit") as bar:
            result = run_fit(rec, model=model, start=start, progress=bar, time_budget=time_budget)
        payload = result.to_dict()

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

        emit(payload, as_json, human)

    @app.command()
    @input_errors
    def optimize(
        preset_name: str | None = typer.Option(None, "--preset", "-p", help="a preset golfer"),
        from_fit: Path | None = typer.Option(None, "--from", help="a fit's JSON output"),
        sets: list[str] = SetOption,
        free: str = typer.Option("paper", "--free", help="paper (tau_a1, t_w) or timing"),
        time_budget: float | None = typer.Option(None, "--time-budget", help="seconds"),
        as_json: bool = JsonOption,
    ) -> None:
        """Near-optimal swing: maximise the impact speed over the control parameters."""
        from sim.optimize import optimize as run_optimize

        model, params = _golfer(preset_name, from_fit, sets, fail, setup)
        with progress_bar("optimize") as bar:
            result = run_optimize(model, params, free=free, progress=bar, time_budget=time_budget)

        def human() -> None:
            typer.echo(
                f"impact speed {result.impact_speed:.2f} m/s (from "
                f"{result.baseline_speed:.2f}): gain {result.gain_percent:+.1f} %"
            )
            for name in result.free:
                typer.echo(f"  {name:8s} {result.parameters[name]:.5g}")

        emit(result.to_dict(), as_json, human)

    @app.command()
    @input_errors
    def study(
        kind: str = typer.Argument(..., help="factoring, scaling or sensitivity"),
        preset_name: str | None = typer.Option(None, "--preset", "-p", help="a preset golfer"),
        from_fit: Path | None = typer.Option(None, "--from", help="a fit's JSON output"),
        sets: list[str] = SetOption,
        time_budget: float | None = typer.Option(None, "--time-budget", help="seconds"),
        as_json: bool = JsonOption,
    ) -> None:
        """Torque factoring (figure 16), size scaling (section 4) or sensitivities (appendix D)."""
        from sim.studies import run_study

        if kind not in ("factoring", "scaling", "sensitivity"):
            fail(f"unknown study {kind!r} (known: factoring, scaling, sensitivity)")
        model, params = _golfer(preset_name, from_fit, sets, fail, setup)
        with progress_bar(kind) as bar:
            out = run_study(kind, model, params, progress=bar, time_budget=time_budget)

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


def _golfer(preset_name, from_fit, sets, fail, setup) -> tuple[str, dict[str, float]]:
    """The swing to work on: a preset (with ``--set``) or a fit's JSON (``--from``)."""
    if (preset_name is None) == (from_fit is None):
        fail("give exactly one of --preset and --from")
    if preset_name is not None:
        return setup(preset_name, sets, None)
    try:
        fitted = json.loads(from_fit.read_text())
        model, params = fitted["model"], dict(fitted["parameters"])
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise RecordingError(f"{from_fit}: not a fit's JSON output ({exc})") from None
    from sim.cli import _number, parse_assignments

    for name, text in parse_assignments(sets, "--set").items():
        params[name] = _number("--set", name, text)
    return model, params
