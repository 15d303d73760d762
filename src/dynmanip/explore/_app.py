"""The page: viser's GUI controls and 3-D scene around an :class:`~._model.Explorer`.

This layer is thin on purpose.  Control callbacks only note that something
changed; one worker thread reads the current control values, asks the
Explorer for a :class:`~._model.Frame` (all the analysis and geometry) and
copies it into the :class:`~._scene.Scene` and the readouts, as one batch.
Moves that arrive while a frame is being drawn are folded into the next
one, so a fast drag never queues stale work.  Bad values from a client
(NaN, out of range, the wrong type) are clipped or ignored and logged; the
last good frame stays on the page; a malformed websocket frame is skipped
and logged by :mod:`._wire`.

viser is imported only when an :class:`ExplorerApp` is made (here, in
:mod:`._scene` and in :mod:`._wire`).
"""

from __future__ import annotations

import logging
import math
import threading
import time

import numpy as np

from . import _wire
from ._model import Explorer, Frame, direction_from_angles
from ._scene import Scene

__all__ = ["ExplorerApp"]

log = logging.getLogger("dynmanip.explore")

LEGEND = (
    '<div style="font-size:0.8em;padding:0 8px;color:#444">'
    '<span style="color:#4682dc">■</span> acceleration polytope (gravity + velocity) '
    '<span style="color:#eb7d1e">■</span> ellipsoid, gravity + velocity '
    '<span style="color:#787878">■</span> ellipsoid, gravity only '
    '<span style="color:#1eaa50">■</span> ball of radius r* '
    '<span style="color:#1e50e6">➔</span> ẍ_grav '
    '<span style="color:#0a0a0a">➔</span> ẍ_vel (from the tip of ẍ_grav) '
    '<span style="color:#c800c8">━</span> best acceleration along the direction</div>'
)

FRAME_INTERVAL = 1.0 / 30.0
"""Seconds between trajectory frames during playback."""


class ExplorerApp:
    """A viser server showing an :class:`Explorer`.

    Parameters
    ----------
    explorer : Explorer
    host : str
        Address to bind (the CLI defaults to 127.0.0.1).
    port : int
        Port; 0 picks a free one.
    meshes : list of (Visual, trimesh.Trimesh)
        The URDF visuals, in the order of ``explorer.visual_links``.
    q, qd : (n,) array_like, optional
        Starting state; by default the first preset.
    """

    def __init__(self, explorer: Explorer, *, host: str, port: int, meshes=(), q=None, qd=None):
        import viser

        self.explorer = explorer
        preset = explorer.presets[0]
        q0 = np.asarray(preset.q if q is None else q, dtype=float)
        qd0 = np.asarray(preset.qd if qd is None else qd, dtype=float)
        self._lock = threading.Condition()
        self._dirty = False
        self._stopping = False
        self._source = "sliders"  # or "trajectory": the state comes from the time slider
        self._playing = False
        self._quiet = 0  # > 0 while the sliders are set from the server side
        self.frames_drawn = 0
        self.last_frame: Frame | None = None

        _wire.install()  # malformed client messages: logged and skipped, connection kept
        server = viser.ViserServer(host=host, port=port, label="dynmanip explore", verbose=False)
        # Sharing would open a tunnel to a public relay: the explorer serves this machine only.
        server.request_share_url = self._refuse_share  # type: ignore[method-assign]
        server.gui.configure_theme(show_share_button=False, control_width="large")
        # The panel docked beside the scene, not floating over it: the scene is not hidden
        # behind it, and its canvas has a third fewer pixels to draw at 1280 px wide.
        server.gui.main_panel.dock_right()
        self.server = server
        self._scale = explorer.default_scale(q0, qd0)
        self._build_gui(q0, qd0, preset)
        self._scene = Scene(server, explorer, meshes, self._q_values(), self._scale)
        server.on_client_connect(self._on_connect)
        self._worker = threading.Thread(target=self._work, name="explore-frames", daemon=True)
        self._worker.start()
        self._player = threading.Thread(target=self._play, name="explore-player", daemon=True)
        self._player.start()
        self.request()

    # ------------------------------------------------------------------ info
    @property
    def port(self) -> int:
        """The port actually bound."""
        return int(self.server.get_port())

    def _refuse_share(self, *args, **kwargs) -> None:
        log.warning("refused a request for a public share URL: the explorer serves this machine")
        return None

    # ------------------------------------------------------------------- GUI
    def _build_gui(self, q0, qd0, preset) -> None:
        ex, gui = self.explorer, self.server.gui
        robot = ex.robot
        names = getattr(robot, "joint_names", None) or [f"q{i + 1}" for i in range(robot.n)]
        view = "in its plane" if ex.planar else "in 3-D (drag to orbit)"
        gui.add_markdown(
            f"**{robot.name}**, {robot.n} joints, task {''.join(robot.task_axes)}, seen {view}"
        )
        self._readouts = gui.add_html("")
        gui.add_html(LEGEND)
        with gui.add_folder("State"):
            self._preset = gui.add_dropdown(
                "preset", [p.name for p in ex.presets], initial_value=preset.name
            )
            self._preset.on_update(self._on_preset)
            self._stop_button = gui.add_button("stop: q̇ = 0")
            self._stop_button.on_click(self._on_stop)
        ranges = ex.q_ranges()
        q0 = ex.slider_q(q0)
        with gui.add_folder("Joint positions (rad)"):
            self._q = [
                gui.add_slider(f"{names[i]}", float(lo), float(hi), 0.001, float(q0[i]))
                for i, (lo, hi) in enumerate(ranges)
            ]
        speed = ex.speed_for(qd0)
        with gui.add_folder("Joint velocities (rad/s)"):
            self._speed = gui.add_number(
                "speed range ±", speed, min=0.1, max=1000.0, step=0.1, hint="rad/s"
            )
            self._speed.on_update(self._on_speed)
            self._qd = [
                gui.add_slider(f"{names[i]} dot", -speed, speed, 0.01, float(qd0[i]))
                for i in range(robot.n)
            ]
        with gui.add_folder("Model"):
            self._payload = None
            if ex.has_payload:
                self._payload = gui.add_slider("payload (kg)", 0.0, 10.0, 0.1, ex.payload)
            self._gravity = gui.add_slider("gravity (m/s²)", 0.0, 20.0, 0.01, ex.gravity)
        with gui.add_folder("Display"):
            self._scale_input = gui.add_number(
                "scale (m per m/s²)", self._scale, min=1e-6, max=10.0, step=1e-4
            )
            az = 180.0 if preset.direction and preset.direction[0] < 0 else 0.0
            self._azimuth = gui.add_slider("direction (deg)", -180.0, 180.0, 1.0, az)
            self._elevation = None
            if not ex.planar:
                self._elevation = gui.add_slider("elevation (deg)", -90.0, 90.0, 1.0, 0.0)
            self._show = {
                key: gui.add_checkbox(label, True)
                for key, label in (
                    ("polytope", "polytope"),
                    ("ellipsoids", "ellipsoids"),
                    ("ball", "ball r*"),
                    ("arrows", "bias arrows"),
                )
            }
            self._lock_view = None
            if ex.planar:
                self._lock_view = gui.add_checkbox("keep the view in the plane", True)
        self._time = self._play_button = self._rate = None
        if ex.trajectory is not None:
            t = ex.trajectory.t
            step = float(np.median(np.diff(t))) if t.size > 1 else 1.0
            with gui.add_folder("Trajectory"):
                self._time = gui.add_slider(
                    "time (s)", float(t[0]), float(t[-1]), step, float(t[0])
                )
                self._time.on_update(self._on_time)
                self._play_button = gui.add_button("play / pause")
                self._play_button.on_click(self._on_play)
                self._rate = gui.add_slider("playback speed", 0.05, 1.0, 0.05, 0.25)
                self._loop = gui.add_checkbox("loop", True)
        for handle in [*self._q, *self._qd, self._gravity, self._scale_input, self._azimuth]:
            handle.on_update(self._on_slider)
        for handle in [self._payload, self._elevation, *self._show.values()]:
            if handle is not None:
                handle.on_update(self._on_slider)

    def _on_connect(self, client) -> None:
        if not self.explorer.planar:
            return
        cam = self.server.initial_camera
        with client.atomic():  # position first: setting it moves look_at along
            client.camera.position = cam.position
            client.camera.look_at = cam.look_at
            client.camera.up_direction = (0.0, 1.0, 0.0)
        client.camera.on_update(self._keep_in_plane)

    def _keep_in_plane(self, camera) -> None:
        """Turn the view back to head-on when a drag has rotated it (zoom and pan stay)."""
        if self._lock_view is None or not self._lock_view.value:
            return
        look, pos = np.asarray(camera.look_at), np.asarray(camera.position)
        dist = float(np.linalg.norm(pos - look))
        if dist <= 0 or abs(pos[0] - look[0]) + abs(pos[1] - look[1]) < 1e-4 * dist:
            return
        look = np.array([look[0], look[1], 0.0])
        with camera.client.atomic():  # position first: setting it moves look_at along
            camera.position = look + [0.0, 0.0, dist]
            camera.look_at = look
            camera.up_direction = (0.0, 1.0, 0.0)

    # ------------------------------------------------------------- callbacks
    def request(self) -> None:
        """Ask the worker for a new frame from the current control values."""
        with self._lock:
            self._dirty = True
            self._lock.notify()

    def _on_slider(self, event) -> None:
        if self._quiet:  # set by the server itself, which draws the frame anyway
            return
        if event.client is not None and event.target in (*self._q, *self._qd):
            self._source = "sliders"
            self._playing = False
        self.request()

    def _on_speed(self, event) -> None:
        speed = self._speed.value
        if not (isinstance(speed, float) and math.isfinite(speed) and speed > 0):
            log.warning("ignored a speed range of %r", speed)
            return
        with self._quiet_updates():
            for h in self._qd:
                value = float(np.clip(h.value, -speed, speed)) if math.isfinite(h.value) else 0.0
                h.min, h.max = -speed, speed
                h.value = value
        self.request()

    def _on_preset(self, event) -> None:
        preset = next((p for p in self.explorer.presets if p.name == self._preset.value), None)
        if preset is None:
            log.warning("ignored an unknown preset %r", self._preset.value)
            return
        self._source, self._playing = "sliders", False
        self._set_sliders(preset.q, preset.qd)
        if preset.direction is not None:
            d = np.asarray(preset.direction, float)
            self._azimuth.value = float(np.degrees(np.arctan2(d[1], d[0])))
        self.request()

    def _on_stop(self, event) -> None:
        self._source, self._playing = "sliders", False
        with self._quiet_updates():
            for h in self._qd:
                h.value = 0.0
        self.request()

    def _on_time(self, event) -> None:
        self._source = "trajectory"
        if event.client is not None:
            self._playing = False
        self.request()

    def _on_play(self, event) -> None:
        if self._time is None:
            return
        self._source = "trajectory"
        if not self._playing and self._time.value >= self._time.max:
            self._time.value = self._time.min
        self._playing = not self._playing

    def _set_sliders(self, q, qd) -> None:
        speed = self.explorer.speed_for(qd)
        with self._quiet_updates():
            if speed > self._speed.value:
                self._speed.value = speed
                for h in self._qd:
                    h.min, h.max = -speed, speed
            self._show_state(q, qd)

    def _show_state(self, q, qd) -> None:
        """Move the joint sliders to (q, qd) (velocities clipped to the speed range); the
        caller holds :meth:`_quiet_updates` so that the move is not read back as input."""
        for h, v in zip(self._q, self.explorer.slider_q(q)):
            h.value = float(v)
        for h, v in zip(self._qd, np.clip(qd, -self._speed.value, self._speed.value)):
            h.value = float(v)

    class _Quiet:
        def __init__(self, app) -> None:
            self.app = app

        def __enter__(self):
            self.app._quiet += 1

        def __exit__(self, *exc):
            self.app._quiet -= 1

    def _quiet_updates(self):
        return self._Quiet(self)

    # ---------------------------------------------------------------- worker
    def _q_values(self):
        ranges = self.explorer.q_ranges()
        return np.clip([float(h.value) for h in self._q], ranges[:, 0], ranges[:, 1])

    def _state(self):
        """(q, qd, t) from the time slider or from the joint sliders, clipped to their ranges."""
        if self._source == "trajectory" and self._time is not None:
            i = self.explorer.index_at(float(self._time.value))
            q, qd = self.explorer.state_at(i)
            return q, qd, (i, float(self.explorer.trajectory.t[i]))
        speed = float(self._speed.value)
        qd = np.clip([float(h.value) for h in self._qd], -speed, speed)
        return self._q_values(), qd, None

    def _work(self) -> None:
        while True:
            with self._lock:
                while not self._dirty and not self._stopping:
                    self._lock.wait()
                if self._stopping:
                    return
                self._dirty = False
            try:
                self._draw_current()
            except ValueError as exc:  # a value the analysis refuses: keep the last frame
                log.warning("ignored the controls' values: %s", " ".join(str(exc).split()))
            except Exception:  # never let one bad frame stop the page
                log.exception("could not draw a frame")

    def _draw_current(self) -> None:
        ex = self.explorer
        payload = None if self._payload is None else float(self._payload.value)
        ex.set_model(payload=payload, gravity=float(self._gravity.value))
        q, qd, sample = self._state()
        el = 0.0 if self._elevation is None else float(self._elevation.value)
        d = direction_from_angles(ex.robot.m, float(self._azimuth.value), el)
        scale = float(self._scale_input.value)
        frame = ex.frame(q, qd, direction=d, scale=scale)
        if sample is not None:
            with self._quiet_updates():
                self._show_state(q, qd)
        self._draw(frame, scale, sample)

    def _draw(self, f: Frame, scale: float, sample) -> None:
        show = {k: bool(h.value) for k, h in self._show.items()}
        html = f.readouts.html(scale, self.frames_drawn + 1)
        if sample is not None:
            i, t = sample
            html = html.replace(
                "</table>",
                f'<tr><td>time</td><td id="dm-time" style="text-align:right;'
                f'font-family:monospace">{t:.3f}</td><td>s (sample {i})</td></tr></table>',
            )
        with self.server.atomic():  # the scene and the readouts reach the page as one batch
            self._scene.draw(f, show)
            self._readouts.content = html
        self.server.flush()
        self.last_frame = f
        self.frames_drawn += 1

    def _play(self) -> None:
        last = time.perf_counter()
        while not self._stopping:
            time.sleep(FRAME_INTERVAL)
            now = time.perf_counter()
            elapsed, last = now - last, now
            if not self._playing or self._time is None:
                continue
            t = float(self._time.value) + elapsed * float(self._rate.value)
            if t > self._time.max:
                if self._loop.value:
                    t = self._time.min
                else:
                    t, self._playing = self._time.max, False
            self._time.value = t

    # ------------------------------------------------------------------ stop
    def close(self) -> None:
        """Stop the worker threads and the server."""
        with self._lock:
            self._stopping = True
            self._lock.notify_all()
        self._worker.join(timeout=1.0)
        self._player.join(timeout=1.0)
        self.server.stop()
