"""``python -m sim.cli``: the scientist's commands without the service's."""

from sim.cli import main

main()
