"""What a capture's fit gives back of a realistic synthetic capture (docs/model.md, "Real swings
in the planar model"): search or bias?

Each capture is ``synthetic_capture(model, params, rate=240, seed=S, realism=REALISTIC)`` of the
paper's three golfers, imported and fitted by :func:`sim.capture.fit_capture` (the tests' call,
tests/test_real_swing.py).  For each golfer and capture seed it prints the fit started three
ways:

- ``held``: no start, the standard man's body held (what a coach without body data gets, and
  what the tests call);
- ``own``: the golfer's own body and club given (the service's, once a session identified
  them), strengths and timing from the default start;
- ``truth``: started from the golfer's whole vector, body and all (the fit still runs its
  global stage about it and keeps the best).

A ``truth`` fit ending lower than ``own`` is a search failure; one ending in the same minimum,
its strengths still off, a bias of the capture against the model.  Columns: RMS (mm), cost
½Σr², the strengths' and the impact speed's errors against the truth (%), the held-body note's
Δχ² (and ``note`` when it is raised), the fit's simulations and time.  ``--restarts N`` fits
``held`` again with N more rounds of global starts (the deeper search a caller may ask for),
its simulations and time as ratios of the plain fit's in this process.  ``--ablate GOLFER``
fits that golfer's captures with each part of REALISTIC switched off, and each alone.
``--acromion GOLFER`` fits only that golfer's ``held`` captures, the hub first moved by 0, 1
and 2 × the acromion markers' skin offset (known here: the import takes the markers' midpoint
for the hub, 15 mm above the joints' centre), to see whether the cost would choose the right
offset and what it does to the strengths.

    python benchmarks/realistic_captures.py [--seeds 1 2] [--restarts N] [--ablate GOLFER]
                                            [--acromion GOLFER] [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

from sim.capture import fit_capture, import_capture
from sim.capture.synthetic import REALISTIC, Realism, synthetic_capture
from sim.presets import VECTOR_NAMES, preset
from sim.simulate import simulate

GOLFERS = ("gmh", "gw", "bjh")
STRENGTHS = ("tau_smx", "tau_amx", "tau_wmx")
PARTS = tuple(f.name for f in dataclasses.fields(Realism))


def starts(params: dict[str, float]) -> dict[str, dict[str, float] | None]:
    """The three starts; the plane's φ is the capture's own (measured), never the preset's."""
    body = {k: v for k, v in params.items() if k not in VECTOR_NAMES and k != "phi"}
    return {"held": None, "own": body, "truth": {k: v for k, v in params.items() if k != "phi"}}


def one_fit(
    golfer: str,
    seed: int,
    start: str,
    realism: Realism = REALISTIC,
    restarts: int = 0,
    acromion: float = 0.0,
) -> dict[str, Any]:
    """One fit; ``acromion`` × the acromion markers' known skin offset taken off the hub."""
    model, params = preset(golfer)
    md, truth = synthetic_capture(model, params, rate=240.0, seed=seed, realism=realism)
    assert truth.params is not None
    capture = import_capture(md)
    recording = capture.recording
    if acromion and recording.hub is not None:
        up = np.array([0.0, 0.0, realism.skin_m])  # the synthetic capture's lab is z-up
        to_plane = capture.plane.project
        skin = to_plane(capture.frame.to_model(up)) - to_plane(capture.frame.to_model(0 * up))
        recording = dataclasses.replace(recording, hub=recording.hub - acromion * skin)
    speed = simulate(model, truth.params).impact_speed
    t0 = time.perf_counter()
    result = fit_capture(recording, model, start=starts(params)[start], restarts=restarts)
    elapsed = time.perf_counter() - t0
    p = result.parameters
    return {
        "golfer": golfer,
        "seed": seed,
        "start": start,
        "restarts": restarts,
        "acromion": acromion,
        "rms_mm": result.rms_residual_mm,
        "cost": result.cost,
        **{f"{s}_err": 100.0 * (p[s] / params[s] - 1.0) for s in STRENGTHS},
        "speed_err": 100.0 * (result.impact_speed / speed - 1.0),
        "tau_a1": p["tau_a1"],
        "body_delta_chi2": result.body_delta_chi2,
        "body_note": result.body_note is not None,
        "n_simulations": result.n_simulations,
        "fit_s": elapsed,
    }


def line(label: str, r: dict[str, Any]) -> str:
    chi2 = r["body_delta_chi2"]
    note = "—" if chi2 is None else f"{chi2:6.1f}{' note' if r['body_note'] else '     '}"
    return (
        f"{label:<34} {r['rms_mm']:5.2f} {r['cost']:8.0f} "
        f"{r['tau_smx_err']:+6.1f} {r['tau_amx_err']:+7.1f} {r['tau_wmx_err']:+5.1f} "
        f"{r['speed_err']:+6.2f} {r['tau_a1']:7.0f} {note:>11} "
        f"{r['n_simulations']:6d} {r['fit_s']:5.1f}"
    )


HEADER = (
    f"{'':<34} {'RMS':>5} {'cost':>8} {'τ_smx%':>6} {'τ_amx%':>7} {'τ_wmx%':>5} "
    f"{'speed%':>6} {'τ_a1':>7} {'Δχ² body':>11} {'sims':>6} {'s':>5}"
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--restarts", type=int, default=0, metavar="N")
    ap.add_argument("--ablate", choices=GOLFERS, default=None, metavar="GOLFER")
    ap.add_argument("--acromion", choices=GOLFERS, default=None, metavar="GOLFER")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows: list[dict[str, Any]] = []

    def show(label: str, r: dict[str, Any]) -> None:
        rows.append({"label": label, **r})
        if not args.json:
            print(line(label, r), flush=True)

    if not args.json:
        print(HEADER)
    if args.acromion:
        for seed in args.seeds:
            for k in (0.0, 1.0, 2.0):
                r = one_fit(args.acromion, seed, "held", acromion=k)
                show(f"{args.acromion} seed {seed}, hub − {k:g} × skin", r)
        return
    for golfer in GOLFERS:
        for seed in args.seeds:
            # B. J. Hunt's body is not the standard man's; the others' is, so "own" is "held".
            for start in ("held", "own", "truth") if golfer == "bjh" else ("held", "truth"):
                show(f"{golfer} seed {seed}, {start}", one_fit(golfer, seed, start))
            if args.restarts:
                plain = rows[-2 if golfer != "bjh" else -3]
                deep = one_fit(golfer, seed, "held", restarts=args.restarts)
                show(f"{golfer} seed {seed}, held, restarts {args.restarts}", deep)
                rows[-1]["sims_ratio"] = deep["n_simulations"] / plain["n_simulations"]
                rows[-1]["time_ratio"] = deep["fit_s"] / plain["fit_s"]
                if not args.json:
                    print(
                        f"{'':<34} ÷ the plain fit: simulations "
                        f"{rows[-1]['sims_ratio']:.2f}, time {rows[-1]['time_ratio']:.2f}"
                    )
    if args.ablate:
        start = "own" if args.ablate == "bjh" else "held"
        for seed in args.seeds:
            show(
                f"{args.ablate} seed {seed}, nothing", one_fit(args.ablate, seed, start, Realism())
            )
            for part in PARTS:
                off = dataclasses.replace(REALISTIC, **{part: 0.0})
                show(
                    f"{args.ablate} seed {seed}, no {part}", one_fit(args.ablate, seed, start, off)
                )
            for part in PARTS:
                alone = Realism(**{part: getattr(REALISTIC, part)})
                show(
                    f"{args.ablate} seed {seed}, {part} only",
                    one_fit(args.ablate, seed, start, alone),
                )
    if args.json:
        print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
