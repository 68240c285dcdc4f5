"""The ``downswing`` command: the scientist's commands of :mod:`sim.cli` plus the service's."""

from sim.cli import app


def main() -> None:
    app()
