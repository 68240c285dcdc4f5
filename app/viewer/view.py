"""One browser tab's 3-D view of one swing: scene nodes, GUI and playback.

Everything here is client-scoped (``client.scene`` / ``client.gui``): a viser page shows one
scene, and each coach's tab must show only the swing its link authorised.  Animation moves a
few handles (chain line points, joint spheres) per frame instead of resending geometry.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import viser

from app.viewer import text
from app.viewer.scene import SEGMENTS, Motion, SwingScene
from app.viewer.whatif import WhatIfPanel

# Segment colours (RGB) of the fitted swing and the near-optimal one: shoulders, arms, grip,
# lower shaft.  Lines are drawn unlit, so these exact colours reach the screen (tests count them).
PALETTES: dict[str, tuple[tuple[int, int, int], ...]] = {
    "fitted": ((230, 120, 20), (30, 80, 230), (20, 170, 60), (200, 20, 200)),
    # Dark tones: far from the fitted swing's, the pale plane and the bright speed trace.
    "near-optimal": ((120, 60, 0), (0, 0, 120), (0, 100, 0), (110, 0, 110)),
    # The whole capture behind a C3D or TRC swing: teals, the data rather than a model.
    "captured": ((0, 160, 160), (0, 130, 130), (0, 100, 100), (0, 70, 70)),
    # Pale tones: the what-if (app.viewer.whatif) drawn over both.
    "what-if": ((250, 190, 130), (140, 175, 250), (140, 225, 160), (240, 160, 240)),
}
HEAD_COLOUR = (220, 20, 20)
RECORDED_COLOUR = (10, 10, 10)
PLANE_COLOUR = (120, 170, 230)
SEGMENT_THICKNESS = {"shoulders": 0.05, "arms": 0.045, "grip": 0.035, "shaft": 0.025}
SPEEDS = {"1x (real time)": 1.0, "0.25x": 0.25, "0.1x": 0.1, "0.05x": 0.05, "0.02x": 0.02}
DEFAULT_SPEED = "0.1x"
FRAME_MARGIN = 0.08  # fraction of the field of view kept free around the framed box
# viser's floating control panel: control_width="large" is 24 em of 16 px, plus its 16 px gap
# to the edge; at or below Mantine's xs breakpoint (36 em) it becomes a bottom sheet instead.
PANEL_PX = 24 * 16 + 16
MOBILE_MAX_PX = 36 * 16
PLOT_MIN_INTERVAL = 0.08  # s between uPlot cursor updates while playing: the plots are heavier


def speed_colours(speed: np.ndarray) -> np.ndarray:
    """Blue (slow) through yellow to red (fastest) for each speed, as uint8 RGB (n, 3)."""
    top = float(np.max(speed)) if len(speed) and np.max(speed) > 0 else 1.0
    s = np.clip(np.asarray(speed, dtype=float) / top, 0.0, 1.0)
    stops = np.array([[40, 60, 220], [40, 200, 220], [250, 220, 30], [230, 30, 20]], dtype=float)
    pos = s * (len(stops) - 1)
    i = np.minimum(pos.astype(int), len(stops) - 2)
    f = (pos - i)[:, None]
    return ((1 - f) * stops[i] + f * stops[i + 1]).astype(np.uint8)


def _segments(frame: np.ndarray) -> np.ndarray:
    """The (4, 2, 3) line segments of one frame's (5, 3) chain points."""
    return np.stack([frame[:-1], frame[1:]], axis=1).astype(np.float32)


class _MotionNodes:
    """The scene nodes of one motion, grouped under a frame so the group can be moved or hidden."""

    def __init__(
        self, client: viser.ClientHandle, scene: SwingScene, index: int, motion: Motion
    ) -> None:
        self.motion = motion
        root = f"/swing/{index}"
        palette = PALETTES.get(motion.label, PALETTES["fitted"])
        self.frame = client.scene.add_frame(root, show_axes=False)
        # One line-segments node per segment: each keeps its own thickness.
        self.lines = [
            client.scene.add_line_segments(
                f"{root}/{name}",
                points=_segments(motion.points[0])[k : k + 1],
                colors=palette[k],
                thickness=SEGMENT_THICKNESS[name],
            )
            for k, name in enumerate(SEGMENTS)
        ]
        self.joints = [
            client.scene.add_icosphere(
                f"{root}/joint{k}", radius=0.025, color=(60, 60, 60), position=motion.points[0, k]
            )
            for k in range(1, 4)
        ]
        self.head = client.scene.add_icosphere(
            f"{root}/head", radius=0.06, color=HEAD_COLOUR, position=motion.points[0, 4]
        )
        head = motion.points[:, 4]
        colours = speed_colours(motion.head_speed)
        self.trace = client.scene.add_line_segments(
            f"{root}/trace",
            points=np.stack([head[:-1], head[1:]], axis=1),
            colors=np.stack([colours[:-1], colours[1:]], axis=1),
            thickness=0.012,
        )
        # Labels of overlaid swings are stacked so they do not print over each other.
        top = motion.points[:, :, 2].max() + 0.25 + 0.18 * index
        speed = f"{motion.impact_speed:.1f} m/s at impact" if motion.impact_speed else ""
        self.label = client.scene.add_label(
            f"{root}/label", text.plain(f"{motion.label} {speed}"), position=(0.0, 0.0, top)
        )
        self.plane = _add_plane(client, f"{root}/plane", scene)
        self.index = 0

    def remove(self) -> None:
        """Take these nodes off the scene."""
        for handle in (*self.lines, *self.joints, self.head, self.trace, self.label, self.plane):
            handle.remove()
        self.frame.remove()

    def show(self, t: float) -> None:
        i = self.motion.index_at(t)
        if i == self.index:
            return
        self.index = i
        frame = self.motion.points[i]
        segs = _segments(frame)
        for k, line in enumerate(self.lines):
            line.points = segs[k : k + 1]
        for k, joint in enumerate(self.joints, start=1):
            joint.position = frame[k]
        self.head.position = frame[4]


def _add_plane(client: viser.ClientHandle, name: str, scene: SwingScene) -> viser.MeshHandle:
    """The swing plane as a translucent quad spanning everything drawn, plus a margin."""
    lo, hi = scene.extent()
    margin = 0.3
    c, s = np.cos(scene.phi), np.sin(scene.phi)
    # Plane z of lab points: z_lab = z cos(phi); use it (not y_lab) unless the plane is horizontal.
    zs = np.array([lo[2], hi[2]]) / c if c > 1e-6 else -np.array([hi[1], lo[1]]) / s
    y0, y1 = lo[0] - margin, hi[0] + margin
    z0, z1 = zs.min() - margin, zs.max() + margin
    corners = [(y0, z0), (y1, z0), (y1, z1), (y0, z1)]
    verts = np.array([[y, -z * s, z * c] for y, z in corners], dtype=np.float32)
    faces = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
    return client.scene.add_mesh_simple(
        name,
        verts,
        faces,
        color=PLANE_COLOUR,
        opacity=0.18,
        side="double",
        cast_shadow=False,
        receive_shadow=False,
    )


class _TimePlot:
    """A uPlot chart of one motion's channels with a vertical line at the time cursor."""

    def __init__(
        self,
        client: viser.ClientHandle,
        motion: Motion,
        title: str,
        channels: list[tuple[str, np.ndarray, str]],
        span: tuple[float, float],
    ) -> None:
        self.t = motion.t
        self.values = [v for _, v, _ in channels]
        lo = float(min(v.min() for v in self.values))
        hi = float(max(v.max() for v in self.values))
        pad = 0.05 * (hi - lo or 1.0)
        self.lo, self.hi = lo - pad, hi + pad
        series: list[viser.uplot.Series] = [{"label": "t (s)"}]
        series += [{"label": label, "stroke": stroke, "width": 2} for label, _, stroke in channels]
        series.append({"label": "now", "stroke": "#333", "width": 1, "points": {"show": False}})
        self.handle = client.gui.add_uplot(
            data=self._data(0.0),
            series=tuple(series),
            title=title,
            scales={
                "x": {"time": False, "auto": False, "range": span},
                "y": {"auto": False, "range": (self.lo, self.hi)},
            },
            aspect=1.6,
        )

    def _data(self, tc: float) -> tuple[np.ndarray, ...]:
        # Insert two samples at the cursor time: the channels take their interpolated values
        # there, the cursor series is NaN elsewhere and spans lo..hi at the cursor.
        k = int(np.searchsorted(self.t, tc))
        x = np.insert(self.t, k, [tc, tc])
        cols = [np.insert(v, k, np.interp([tc, tc], self.t, v)) for v in self.values]
        cursor = np.full(len(x), np.nan)
        cursor[k], cursor[k + 1] = self.lo, self.hi
        return (x, *cols, cursor)

    def show(self, t: float) -> None:
        self.handle.data = self._data(min(t, float(self.t[-1])))


class SwingView:
    """The whole page for one client: scene, GUI, playback state."""

    def __init__(self, client: viser.ClientHandle, scene: SwingScene) -> None:
        self.client = client
        self.scene = scene
        self._lock = threading.Lock()
        self.playing = False
        self._last_tick = time.monotonic()
        self._last_plot = 0.0

        lo, hi = scene.extent()
        client.scene.add_grid(
            "/ground",
            width=6.0,
            height=6.0,
            plane="xy",
            position=(float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2, scene.ground_z),
            cell_size=0.25,
            section_size=1.0,
        )
        self.nodes = [_MotionNodes(client, scene, i, m) for i, m in enumerate(scene.motions)]
        self.recorded = None
        if scene.recorded:
            self.recorded = client.scene.add_point_cloud(
                "/recorded",
                points=np.concatenate(list(scene.recorded.values())).astype(np.float32),
                colors=RECORDED_COLOUR,
                point_size=0.03,
                point_shape="circle",
            )
        self._framed: tuple[np.ndarray, np.ndarray] | None = None  # the box the camera last framed
        self._build_gui()
        self._apply_layout()  # also frames the camera on what is shown
        self.show(0.0, force_plots=True)

    # -- GUI -----------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.client.gui
        lines = [f"### {text.markdown(self.scene.title)}"]
        for m in self.scene.motions:
            if m.impact_speed:
                lines.append(f"- **{text.markdown(m.label)}**: {m.impact_speed:.2f} m/s at impact")
        gui.add_markdown("\n".join(lines))
        with gui.add_folder("Playback"):
            self.buttons = gui.add_button_group("Playback", ("Play", "Pause"))
            self.buttons.on_click(self._on_button)
            self.time = gui.add_slider(
                "Time (s)",
                min=round(self.scene.t_start, 3),
                max=round(self.scene.t_end, 3),
                step=0.001,
                initial_value=0.0,
            )
            self.time.on_update(lambda _: self.show(self.time.value))
            self.speed = gui.add_dropdown("Speed", tuple(SPEEDS), initial_value=DEFAULT_SPEED)
            self.loop = gui.add_checkbox("Loop", initial_value=True)
        with gui.add_folder("Show"):
            self.layout = gui.add_dropdown(
                "Layout", ("overlay", "side by side"), initial_value="overlay"
            )
            self.layout.on_update(lambda _: self._apply_layout())
            self.toggles = []
            for nodes in self.nodes:
                box = gui.add_checkbox(
                    text.plain(f"{nodes.motion.label} swing"), initial_value=True
                )
                box.on_update(lambda _: self._apply_layout())
                self.toggles.append(box)
            self.show_trace = gui.add_checkbox("Head trace (colour = speed)", initial_value=True)
            self.show_trace.on_update(lambda _: self._apply_layout())
            self.show_recorded = gui.add_checkbox(
                "Recorded points", initial_value=True, disabled=self.recorded is None
            )
            self.show_recorded.on_update(lambda _: self._apply_layout())
            self.show_plane = gui.add_checkbox("Swing plane", initial_value=True)
            self.show_plane.on_update(lambda _: self._apply_layout())
        self.whatif = None
        if self.scene.whatif is not None:
            # Drawn after the scene's own motions, over them.
            index = len(self.scene.motions)
            self.whatif = WhatIfPanel(
                self.client,
                self.scene,
                self.scene.whatif,
                draw=lambda m: _MotionNodes(self.client, self.scene, index, m),
                now=lambda: float(self.time.value),
            )
        span = (self.scene.t_start, self.scene.t_end)
        self.plots: list[_TimePlot] = []
        for m in self.scene.motions:
            with gui.add_folder(
                text.plain(f"{m.label}: {'torques and ' if m.torques else ''}speeds"),
                expand_by_default=m is self.scene.motions[0],
            ):
                if m.torques:  # a capture has none
                    torques = [
                        ("shoulder τ_s (N m)", m.torques["tau_s"], "#e0781e"),
                        ("arm τ_a (N m)", m.torques["tau_a"], "#1e50e6"),
                        ("wrist τ_w (N m)", m.torques["tau_w"], "#14aa3c"),
                    ]
                    self.plots.append(
                        _TimePlot(self.client, m, text.plain(f"{m.label} torques"), torques, span)
                    )
                speeds = [
                    ("club head (m/s)", m.head_speed, "#d01414"),
                    ("wrist (m/s)", m.wrist_speed, "#555555"),
                ]
                self.plots.append(
                    _TimePlot(self.client, m, text.plain(f"{m.label} speeds"), speeds, span)
                )

    def _on_button(self, event: viser.GuiEvent) -> None:
        self.playing = self.buttons.value == "Play"
        self._last_tick = time.monotonic()

    def _offset(self) -> float:
        """How far along x each further swing is drawn: 0 when overlaid."""
        lo, hi = self.scene.extent()
        return float(hi[0] - lo[0]) + 0.6 if self.layout.value == "side by side" else 0.0

    def shown_points(self) -> np.ndarray:
        """Lab points (n, 3) of what is drawn now, layout offsets included.

        The visible swings' chains over the whole motion (their head traces are part of it),
        their label anchors and, when shown, the recorded points.  With nothing shown, every
        point of the scene.
        """
        offset = self._offset()
        pts = []
        for i, (nodes, box) in enumerate(zip(self.nodes, self.toggles)):
            if not box.value:
                continue
            shift = np.array([i * offset, 0.0, 0.0])
            pts.append(nodes.motion.points.reshape(-1, 3) + shift)
            pts.append(np.asarray(nodes.label.position, dtype=float)[None] + shift)
        if self.recorded is not None and self.recorded.visible:
            pts += [p for p in self.scene.recorded.values() if len(p)]
        if not pts:
            pts = [m.points.reshape(-1, 3) for m in self.scene.motions] + list(
                self.scene.recorded.values()
            )
        return np.concatenate([p for p in pts if len(p)], axis=0)

    def _view_direction(self) -> np.ndarray:
        # Square on to the swing plane from the ball's side (along its normal, nudged toward the
        # target so the chain is not seen edge-on): the whole arc is visible at true shape.
        phi = self.scene.phi
        direction = np.array([0.25, np.cos(phi), np.sin(phi)])
        return direction / np.linalg.norm(direction)

    def _view_basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, forward) unit vectors of the framing view; world z stays up on screen."""
        forward = -self._view_direction()
        right = np.cross(forward, np.array([0.0, 0.0, 1.0]))
        right /= np.linalg.norm(right)
        return right, np.cross(right, forward), forward

    def _frame_camera(self, points: np.ndarray, margin: float = FRAME_MARGIN) -> None:
        """Point this client's camera at the points' bounding box, far enough back that it fits.

        The box is taken in the view's own axes (right, up, along the view), so it hugs the
        nearly planar swing instead of the lab axes' box around the inclined plane.
        """
        camera = self.client.camera
        basis = np.stack(self._view_basis())  # rows: right, up, forward
        local = points @ basis.T
        lo, hi = local.min(axis=0), local.max(axis=0)
        centre = ((lo + hi) / 2) @ basis
        corners = np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        rel = corners - (lo + hi) / 2
        fov = float(camera.fov) if camera.fov > 0 else np.radians(75.0)  # vertical, radians
        width = camera.image_width if camera.image_height > 0 else 0
        aspect = camera.aspect if width else 4 / 3
        tan_v = np.tan(fov / 2) / (1.0 + margin)
        tan_h = tan_v * aspect
        # The control panel floats over the canvas's right edge on a desktop-sized page: keep
        # the swings in the part of the canvas left of it (fraction w of the width is covered).
        w = PANEL_PX / width if width > MOBILE_MAX_PX and PANEL_PX / width < 0.6 else 0.0
        a, b, c = rel[:, 0], rel[:, 1], rel[:, 2]
        # With the camera D back along the view and moved s = w D tan_h to the right, a corner
        # (a right, b up, c farther than the centre) lands at u = (a - s) / ((D + c) tan_h) and
        # v = b / ((D + c) tan_v); it fits when -1 <= u <= 1 - 2w and |v| <= 1.
        need = np.concatenate(
            [
                a / ((1 - w) * tan_h) - (1 - 2 * w) * c / (1 - w),
                -a / ((1 - w) * tan_h) - c / (1 - w),
                np.abs(b) / tan_v - c,
            ]
        )
        distance = max(float(need.max()), 0.5)
        target = centre + basis[0] * (w * distance * tan_h)
        camera.up_direction = (0.0, 0.0, 1.0)
        camera.position = target + distance * self._view_direction()
        camera.look_at = target

    def _apply_layout(self) -> None:
        offset = self._offset()
        first_visible = True
        with self.client.atomic():
            for i, (nodes, box) in enumerate(zip(self.nodes, self.toggles)):
                nodes.frame.position = (i * offset, 0.0, 0.0)
                nodes.frame.visible = box.value
                nodes.trace.visible = self.show_trace.value
                # Overlaid planes would stack their opacity: draw one unless side by side.
                nodes.plane.visible = self.show_plane.value and (offset > 0 or first_visible)
                first_visible = first_visible and not box.value
            if self.recorded is not None:
                self.recorded.visible = self.show_recorded.value and self.toggles[0].value
            # Re-frame only when what is shown moved or changed, so a coach's own orbiting is
            # kept across unrelated toggles (trace, plane).
            points = self.shown_points()
            bounds = (points.min(axis=0), points.max(axis=0))
            if self._framed is None or not (
                np.allclose(bounds[0], self._framed[0]) and np.allclose(bounds[1], self._framed[1])
            ):
                self._frame_camera(points)
                self._framed = bounds

    # -- playback ------------------------------------------------------------------------
    def show(self, t: float, force_plots: bool = False) -> None:
        with self._lock:
            with self.client.atomic():
                for nodes in self.nodes:
                    nodes.show(t)
                if self.whatif is not None:
                    self.whatif.show(t)
            now = time.monotonic()
            if force_plots or not self.playing or now - self._last_plot >= PLOT_MIN_INTERVAL:
                self._last_plot = now
                for plot in self.plots:
                    plot.show(t)

    def close(self, notice: str) -> None:
        """Take everything this view sent off the page and leave ``notice`` (markdown) instead."""
        with self._lock:
            self.playing = False
            self.client.scene.reset()
            self.client.gui.reset()
            self.client.gui.add_markdown(notice)

    def tick(self) -> None:
        """Advance the time cursor by the wall time since the last tick, scaled by the speed."""
        now = time.monotonic()
        dt, self._last_tick = now - self._last_tick, now
        if not self.playing:
            return
        t = self.time.value + dt * SPEEDS[self.speed.value]
        if t > self.scene.t_end:
            if self.loop.value:
                t = self.scene.t_start
            else:
                t, self.playing = self.scene.t_end, False
        # Runs the slider's callback, which shows the frame.  (viser 1.1.1's slider props declare
        # ``value`` read-only; the handle's own setter is the one that runs.)
        self.time.value = t  # type: ignore[misc]

    def head_position(self, index: int = 0) -> np.ndarray:
        """Where motion ``index``'s club head is drawn now (lab, without the layout offset)."""
        return np.array(
            self.nodes[index].head.position, dtype=float
        )  # a copy: viser updates its array in place
