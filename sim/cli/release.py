"""``downswing release``: section 1's natural-release angle, closed form and simulated."""

from __future__ import annotations

from typing import Annotated

import typer

import sim
from sim.cli.common import Json, Sets, emit, fail, input_errors, setup


@input_errors
def release(
    preset_name: Annotated[
        str, typer.Option("--preset", "-p", metavar="NAME", help="an arm-club preset")
    ] = "lampsas",
    sets: Sets = None,
    as_json: Json = False,
) -> None:
    """Section 1: the natural-release angle for step and ramp hub torques, closed form and simulated."""
    model, params = setup(preset_name, sets or [])
    if model != "arm-club":
        fail(
            f"release analysis needs an arm-club preset (lampsas, lampsas-2b), not {preset_name!r}"
        )
    printed = sim.printed_phase1()
    own = sim.phase1(
        params["z2"],
        params["z4"] - params["z2"],
        params["theta_w0"],
        params["I_a"],
        params["M_a"],
        params["z1"],
        params["I_c"],
        params["M_c"],
    )
    simulated = {
        geometry: {
            "l": l,
            "theta_rel_step": sim.simulated_release(l, "step"),
            "theta_rel_ramp": sim.simulated_release(l, "ramp"),
        }
        for geometry, l in (("printed", printed.l), ("table", own.l))
    }
    payload = {
        "theta_rel_step": printed.theta_release_step(),
        "theta_rel_ramp": printed.theta_release_ramp(),
        "printed_geometry": {
            "r": printed.r,
            "l": printed.l,
            "gamma": printed.gamma,
            "I_e": printed.I_e,
        },
        "table_geometry": {
            "r": own.r,
            "l": own.l,
            "gamma": own.gamma,
            "I_e": own.I_e,
            "theta_rel_step": own.theta_release_step(),
            "theta_rel_ramp": own.theta_release_ramp(),
        },
        "simulated": simulated,
    }

    def human() -> None:
        typer.echo("natural release angle θ_rel (rad)      step     ramp")
        typer.echo(
            f"  closed form, printed geometry      {printed.theta_release_step():.4f}   "
            f"{printed.theta_release_ramp():.4f}"
        )
        typer.echo(
            f"  closed form, table geometry        {own.theta_release_step():.4f}   "
            f"{own.theta_release_ramp():.4f}"
        )
        for g in simulated.values():
            typer.echo(
                f"  simulated, near-rigid stop, l={g['l']:.3f}  {g['theta_rel_step']:.4f}   "
                f"{g['theta_rel_ramp']:.4f}"
            )

    emit(payload, as_json, human)
