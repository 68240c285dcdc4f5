"""The scientist's ``downswing`` commands, one module per group of commands.

:data:`app` is the Typer application; every command is a plain function of a module here,
registered below (the service adds ``serve``, ``db`` and ``coach`` to the same app in
:mod:`app.cli`).  A new command: a function in a module of its own, one line in ``COMMANDS``
(or ``app.add_typer`` for a group of subcommands).
"""

from __future__ import annotations

import typer

from sim.cli import capture, identify, improve, release, session, swings

app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    help="downswing: the mechanics of the golf swing (R. S. Sharp) for coaches and scientists.",
)

COMMANDS = (
    swings.simulate,
    release.release,
    swings.sweep,
    identify.synth,
    identify.fit,
    improve.optimize,
    improve.study,
)
for command in COMMANDS:
    app.command()(command)
app.command(name="import")(capture.import_)
app.add_typer(session.app, name="session")


def main() -> None:
    """Entry point of ``python -m sim.cli``: the scientist's commands alone."""
    app()
