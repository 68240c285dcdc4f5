"""The viewer's What-if folder: timing sliders that re-simulate the fitted swing and draw it.

The same what-if as the dashboard's (:func:`sim.whatif.what_if`): the timing the near-optimal
search frees moves, the golfer's strengths, body and club stay the fit's.  Each move is one
``sim`` call (a few milliseconds) in viser's callback thread; the re-simulated swing is drawn
over the fitted one in its own pale colours and follows the playback time.  Rates (τ_a1) move
on a log10 slider, as the search moves them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol, cast

import numpy as np
import viser

from app.viewer import text
from app.viewer.scene import Motion, SceneDataError, SwingScene, WhatIfSource, motion_from_history

#: Slider steps: about this many across each range.
STEPS = 500


class Nodes(Protocol):
    """The scene nodes of one drawn motion (:class:`app.viewer.view._MotionNodes`)."""

    plane: Any
    head: Any

    def show(self, t: float) -> None: ...

    def remove(self) -> None: ...


def _step(lower: float, upper: float) -> float:
    return 10.0 ** math.floor(math.log10((upper - lower) / STEPS))


class WhatIfPanel:
    """The What-if folder of one view, and the re-simulated swing's scene nodes."""

    def __init__(
        self,
        client: viser.ClientHandle,
        scene: SwingScene,
        source: WhatIfSource,
        draw: Callable[[Motion], Nodes],
        now: Callable[[], float],
    ) -> None:
        """``draw``: puts a motion's nodes on the scene; ``now``: the playback time (s)."""
        from sim.whatif import sliders

        self.client = client
        self.scene = scene
        self.source = source
        self._draw_nodes = draw
        self._now = now
        self.nodes: Nodes | None = None
        self.impact_speed: float | None = None
        self._quiet = False
        self._log: dict[str, bool] = {}
        gui = client.gui
        fitted = scene.motions[0].impact_speed
        with gui.add_folder("What-if", expand_by_default=False):
            self.readout = gui.add_markdown(
                "Move the timing: the golfer's strengths, body and club stay the fit's."
                + (f" Fit: {fitted:.2f} m/s at impact." if fitted else "")
            )
            self.sliders: dict[str, Any] = {}
            for s in sliders(source.model):
                if s.name not in source.parameters:
                    continue
                lo, hi = (math.log10(s.lower), math.log10(s.upper)) if s.log else (s.lower, s.upper)
                name = f"log10 {s.name} ({s.unit})" if s.log else f"{s.name} ({s.unit})"
                handle = gui.add_slider(
                    text.plain(name),
                    min=lo,
                    max=hi,
                    step=_step(lo, hi),
                    initial_value=self._position(s.name, source.parameters[s.name], s.log),
                    hint=text.plain(s.label),
                )
                handle.on_update(lambda _: self.update())
                self.sliders[s.name] = handle
                self._log[s.name] = s.log
            self.reset = gui.add_button("Back to the fit")
            self.reset.on_click(lambda _: self.load(source.parameters))
            self.optimal = gui.add_button("Jump to near-optimal", disabled=source.optimal is None)
            if source.optimal is not None:
                optimal = source.optimal
                self.optimal.on_click(lambda _: self.load(optimal))

    def _position(self, name: str, value: float, log: bool | None = None) -> float:
        log = self._log.get(name, False) if log is None else log
        return math.log10(value) if log else float(value)

    def value(self, name: str) -> float:
        """The slider's parameter value (SI), its position undone from log10 for a rate."""
        v = float(self.sliders[name].value)
        return 10.0**v if self._log[name] else v

    def changes(self) -> dict[str, float]:
        """The timing moved away from the fit (a slider at its fitted position is not)."""
        fit = self.source.parameters
        return {
            name: self.value(name)
            for name in self.sliders
            if not math.isclose(
                float(self.sliders[name].value), self._position(name, fit[name]), abs_tol=1e-12
            )
        }

    def load(self, params: dict[str, float]) -> None:
        """Put the sliders at ``params``' timing and re-simulate once."""
        self._quiet = True
        try:
            for name, handle in self.sliders.items():
                handle.value = self._position(name, params[name])
        finally:
            self._quiet = False
        self.update()

    def update(self) -> None:
        """Re-simulate with the sliders' timing and draw it (or say why not)."""
        if self._quiet:
            return
        from sim.models import ParameterError
        from sim.whatif import what_if

        try:
            out = what_if(self.source.model, self.source.parameters, self.changes())
        except ParameterError as exc:
            self.readout.content = f"**What-if refused**: {text.markdown(str(exc))}"
            return
        fitted = self.scene.motions[0].impact_speed
        if not out.reached_ball or out.impact_speed is None:
            self.impact_speed = None
            self.readout.content = f"**What-if**: {text.markdown(out.message)}"
            self._draw(None)
            return
        self.impact_speed = out.impact_speed
        delta = f" ({out.impact_speed - fitted:+.2f} m/s against the fit)" if fitted else ""
        self.readout.content = f"**What-if**: {out.impact_speed:.2f} m/s at impact{delta}"
        try:
            # A swing that reaches the ball has no missing sample: its history is all floats.
            history = cast("dict[str, list[float]]", out.history)
            motion = motion_from_history(
                "what-if", history, self.scene.phi, out.impact_time, out.impact_speed
            )
        except SceneDataError as exc:
            self.readout.content = f"**What-if**: {text.markdown(str(exc))}"
            return
        self._draw(motion)

    def _draw(self, motion: Motion | None) -> None:
        with self.client.atomic():
            if self.nodes is not None:
                self.nodes.remove()
                self.nodes = None
            if motion is not None:
                self.nodes = self._draw_nodes(motion)
                self.nodes.plane.visible = False  # the fitted swing's plane is the same plane
                self.nodes.show(self._now())

    def show(self, t: float) -> None:
        if self.nodes is not None:
            self.nodes.show(t)

    def head_position(self) -> np.ndarray | None:
        """Where the what-if's club head is drawn now (lab), if one is drawn."""
        return None if self.nodes is None else np.array(self.nodes.head.position, dtype=float)
