"""Interactive viewing in MuJoCo's viewer (``mujoco.viewer.launch_passive``): a saved
run replayed (`replay`), or a scenario flown live with the controller in the loop
(`live`). The scene is the videos' (model.xml as the run wrote it: ground, sky,
helicopter shapes, the chase camera) with the same cable colours (`render.tension_rgba`:
near-black when lightly loaded, amber at 80 % of capacity, red at capacity, grey when
slack); a text panel shows time, speed, altitude, position error and the largest tension.

Keys (besides MuJoCo's own: mouse to orbit, [ ] cycle cameras, Esc free camera, Tab
and Shift+Tab MuJoCo's side panels, hidden at the start):

    Space        pause / play
    Left, Right  1 s back / forward (replay; also while paused)
    Down, Up     10 s back / forward (replay)
    Home         back to the start (replay)
    - =          half / double speed

A replay pauses at the last sample (Left or Home plays it again); a live run that
ends (its duration, or a stability check) stays on screen until the window is closed.
`max_frames` closes the window after that many drawn frames: what the tests do.

The viewer opens a GLFW window: it needs a display (X11 or Wayland; `xvfb-run` gives
a virtual one). `check_display` says in one line (`ViewerError`) when there is none,
before MuJoCo's own GLFW start-up would end the process. MuJoCo is imported here on
first use, after `prefer_glfw` has set ``MUJOCO_GL=glfw`` for this process where
MuJoCo is not loaded yet (an offscreen backend such as ``egl`` is what the video
renderer wants, not a window).
"""

from __future__ import annotations

import math
import os
import re
import sys
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

if TYPE_CHECKING:
    from multilift_mj.config import Scenario
    from multilift_mj.run.recorder import RunResult

#: Frames per second the viewer is fed (MuJoCo draws at the screen's own rate).
FPS = 60.0
#: Playback speeds the - and = keys move between.
SPEED_RANGE = (1 / 64, 256.0)
#: GLFW key codes the viewer reacts to (the key callback receives GLFW's codes).
KEY_SPACE, KEY_RIGHT, KEY_LEFT, KEY_DOWN, KEY_UP, KEY_HOME, KEY_MINUS, KEY_EQUAL = 32, 262, 263, 264, 265, 268, 45, 61


class ViewerError(RuntimeError):
    """The viewer cannot open here (no display, no GLFW); str(err) is one line."""


def prefer_glfw() -> None:
    """MUJOCO_GL=glfw for this process if MuJoCo is not imported yet (the viewer draws
    into a GLFW window; an offscreen backend set for videos does not apply to it)."""
    if "mujoco" not in sys.modules:
        os.environ["MUJOCO_GL"] = "glfw"
        os.environ.pop("PYOPENGL_PLATFORM", None)


_DISPLAY_OK: list[bool] = []


def check_display() -> None:
    """ViewerError (one line) unless a GLFW window with an OpenGL context can be opened.
    GLFW stays initialised after a successful probe (the viewer's own start-up then finds
    it so; terminating it could pull it from under a viewer still closing)."""
    if _DISPLAY_OK:
        return
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ViewerError(
            "no display for the viewer (DISPLAY is not set): run it on a desktop, over `ssh -X`, or under a virtual X server "
            "(xvfb-run -a multilift view …); `multilift render` makes a video without one"
        )
    try:
        import glfw
    except Exception as e:  # ImportError, or its library missing
        raise ViewerError(f"the viewer needs GLFW (pip install glfw): {type(e).__name__}: {e}") from None
    window = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ok = bool(glfw.init())
        if ok:
            glfw.window_hint(glfw.VISIBLE, glfw.FALSE)
            window = glfw.create_window(32, 32, "multilift probe", None, None)
            if window:
                glfw.destroy_window(window)
            glfw.default_window_hints()
        if not window:
            glfw.terminate()
    if not ok or not window:
        why = _glfw_message(str(caught[-1].message)) if caught else "no reason given"
        where = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or "the display"
        raise ViewerError(f"cannot open an OpenGL window on {where} ({why}); `multilift render` makes a video without one")
    _DISPLAY_OK.append(True)


def _glfw_message(text: str) -> str:
    """GLFWError text without its code and bytes quotes: "(65550) b'X11: …'" → "X11: …"."""
    m = re.fullmatch(r"\s*\(\d+\)\s*b?(['\"])(.*)\1\s*", text, re.S)
    return " ".join((m.group(2) if m else text).split())


# --------------------------------------------------------------------------- playback clock


@dataclass
class Clock:
    """Playback time of the viewer: advances with wall time × speed unless paused."""

    t: float
    t0: float
    t1: float
    speed: float = 1.0
    paused: bool = False
    seekable: bool = True

    def tick(self, wall_dt: float) -> None:
        if not self.paused:
            self.t = min(self.t + wall_dt * self.speed, self.t1)

    def seek(self, dt: float) -> None:
        self.t = min(max(self.t + dt, self.t0), self.t1)

    def key(self, code: int) -> None:
        """A key press (GLFW code); see the module docstring."""
        if code == KEY_SPACE:
            if self.paused and self.seekable and self.t >= self.t1:
                self.t = self.t0  # at the end, play again from the start
            self.paused = not self.paused
        elif code in (KEY_MINUS, KEY_EQUAL):
            lo, hi = SPEED_RANGE
            self.speed = min(max(self.speed * (0.5 if code == KEY_MINUS else 2.0), lo), hi)
        elif self.seekable and code in (KEY_LEFT, KEY_RIGHT, KEY_DOWN, KEY_UP):
            self.seek({KEY_LEFT: -1.0, KEY_RIGHT: 1.0, KEY_DOWN: -10.0, KEY_UP: 10.0}[code])
        elif self.seekable and code == KEY_HOME:
            self.t = self.t0


@dataclass
class ViewStats:
    """What a viewer session showed: frames drawn, the playback (or simulated) time span."""

    frames: int
    t_start: float
    t_end: float
    closed_by_user: bool


# --------------------------------------------------------------------------- shared


def _cable_ids(model: Any) -> np.ndarray:
    import mujoco

    from multilift_mj import names

    ids = (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, names.cable_tendon(k)) for k in range(1, model.ntendon + 1))
    return np.array([i for i in ids if i >= 0], int)


def _colour_cables(model: Any, cable_ids: np.ndarray, tension: np.ndarray | None, tension_max: float) -> None:
    from multilift_mj.render import tension_rgba

    if tension is not None and len(cable_ids) == len(tension):
        model.tendon_rgba[cable_ids] = tension_rgba(tension, tension_max)


def _panel(title: str, clock: Clock, state: str, values: dict[str, str], keys: str) -> list[tuple]:
    import mujoco

    rows = {"": title, "time": f"{clock.t:8.1f} s", "speed": f"{clock.speed:g}x  {state}", **values}
    left = "\n".join(rows)
    right = "\n".join(rows.values())
    grid = mujoco.mjtGridPos
    return [(None, grid.mjGRID_TOPLEFT, left, right), (mujoco.mjtFontScale.mjFONTSCALE_100, grid.mjGRID_BOTTOMLEFT, keys, "")]


def _launch(model: Any, data: Any, clock: Clock, camera: str | int | None, launcher: Callable[..., Any] | None) -> tuple[Any, list[threading.Thread]]:
    """The passive viewer on (model, data), keys going to `clock`, looking through
    `camera`; returns its handle and the threads it started (its window's)."""
    import mujoco

    from multilift_mj.render import RenderError, camera_id

    if launcher is None:
        check_display()
        import mujoco.viewer

        launcher = mujoco.viewer.launch_passive
    try:
        cam = camera_id(model, camera)
    except RenderError as e:
        raise ViewerError(str(e)) from None
    before = set(threading.enumerate())
    handle = launcher(model, data, key_callback=clock.key, show_left_ui=False, show_right_ui=False)  # Tab shows them
    threads = [t for t in threading.enumerate() if t not in before]
    with handle.lock():
        if cam >= 0:
            handle.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            handle.cam.fixedcamid = cam
    return handle, threads


def _close(handle: Any, threads: list[threading.Thread]) -> None:
    """Close the viewer and wait (a little) for its window thread to finish."""
    handle.close()
    for thread in threads:
        thread.join(timeout=10.0)


def _show(handle: Any, texts: list[tuple]) -> None:
    if hasattr(handle, "set_texts"):
        handle.set_texts(texts)
    handle.sync()


def _pace(started: float, fps: float) -> None:
    left = 1.0 / fps - (time.perf_counter() - started)
    if left > 0:
        time.sleep(left)


# --------------------------------------------------------------------------- replay


def replay(run_dir: str | os.PathLike, *, speed: float = 1.0, camera: str | int | None = None, max_frames: int | None = None,
           fps: float = FPS, launcher: Callable[..., Any] | None = None) -> ViewStats:  # fmt: skip
    """Replay a run folder (model.xml + timeseries.npz) in the viewer; returns when the
    window is closed or after `max_frames` frames. speed: sim seconds per wall second."""
    prefer_glfw()
    import mujoco

    from multilift_mj.constants import CABLE_TENSION_MAX_N
    from multilift_mj.render import load_replay, resample_qpos

    run_dir = Path(run_dir)
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"--speed = {speed}: must be a positive number")
    model, ts, rows = load_replay(run_dir, "replay")
    t, qpos = ts["t"][rows], ts["qpos"][rows]
    tension = ts["tension"][rows] if "tension" in ts else None
    pos = ts["payload_pos"][rows] if "payload_pos" in ts else None
    pos_des = ts["payload_pos_des"][rows] if "payload_pos_des" in ts else None
    from multilift_mj.run_folder import load_summary_file

    summary = load_summary_file(run_dir / "summary.json")  # checked: a mapping
    title = str(summary.get("scenario", run_dir.name))
    t_max = float((summary.get("config") or {}).get("control", {}).get("tension_max_N", CABLE_TENSION_MAX_N))
    data = mujoco.MjData(model)
    cables = _cable_ids(model)
    clock = Clock(t=float(t[0]), t0=float(t[0]), t1=float(t[-1]), speed=float(speed))
    keys = "Space pause/play   Left/Right -/+1 s   Down/Up -/+10 s   Home start   - = speed"

    def pose(tp: float) -> dict[str, str]:
        data.qpos[:] = resample_qpos(model, t, qpos, np.array([tp]))[0]
        values: dict[str, str] = {}
        if tension is not None:
            tens = np.array([np.interp(tp, t, tension[:, i]) for i in range(tension.shape[1])])
            _colour_cables(model, cables, tens, t_max)
            values["max tension"] = f"{np.nanmax(tens) / 1e3:8.1f} kN"
        if pos is not None:
            p = np.array([np.interp(tp, t, pos[:, j]) for j in range(3)])
            values["altitude"] = f"{-p[2]:8.1f} m"
            if pos_des is not None:
                pd_ = np.array([np.interp(tp, t, pos_des[:, j]) for j in range(3)])
                values["pos err"] = f"{np.linalg.norm(pd_ - p):8.2f} m"
        mujoco.mj_forward(model, data)
        return values

    pose(clock.t)
    handle, threads = _launch(model, data, clock, camera, launcher)
    frames, closed, last = 0, False, time.perf_counter()
    try:
        while True:
            if not handle.is_running():
                closed = True
                break
            now = time.perf_counter()
            clock.tick(now - last)
            last = now
            if clock.t >= clock.t1 and not clock.paused:
                clock.paused = True  # the end: hold the last sample
            with handle.lock():
                values = pose(clock.t)
            state = "paused" if clock.paused else "playing"
            _show(handle, _panel(title, clock, state, values, keys))
            frames += 1
            if max_frames is not None and frames >= max_frames:
                break
            _pace(now, fps)
    finally:
        _close(handle, threads)
    return ViewStats(frames, clock.t0, clock.t, closed)


# --------------------------------------------------------------------------- live


def live(sc: "Scenario", *, seed: int | None = None, speed: float = 1.0, camera: str | int | None = None, max_frames: int | None = None,
         fps: float = FPS, launcher: Callable[..., Any] | None = None) -> tuple[ViewStats, "RunResult"]:  # fmt: skip
    """Fly scenario `sc` in the viewer, the controller in the loop (the Python loop, one
    control step at a time, paced to `speed` × real time where the machine keeps up).
    Returns the view and the run's result (exit status INTERRUPTED if the window closed
    before the run ended)."""
    prefer_glfw()
    import mujoco  # noqa: F401  (after prefer_glfw)

    from multilift_mj.run import Recorder, Simulation
    from multilift_mj.run.step import ExitStatus

    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"--speed = {speed}: must be a positive number")
    sim = Simulation(sc, seed, loop="python")
    n_steps = int(round(sc.sim.duration_s / sim.dt_c))
    rec = Recorder(sim, n_steps)
    sim.wind.reset(sim.init.payload_pos, np.zeros(3))
    cables = _cable_ids(sim.model)
    t_max = float(sc.control.tension_max_N)
    t0 = float(sim.data.time)
    clock = Clock(t=t0, t0=t0, t1=math.inf, speed=float(speed), seekable=False)
    keys = "Space pause/play   - = speed"
    handle, threads = _launch(sim.model, sim.data, clock, camera, launcher)
    status: ExitStatus | None = None
    step, frames, closed, last = 0, 0, False, time.perf_counter()
    wall0 = time.perf_counter()
    values: dict[str, str] = {}
    try:
        while True:
            if not handle.is_running():
                closed = True
                break
            now = time.perf_counter()
            target = sim.data.time + (0.0 if clock.paused or status is not None else (now - last) * clock.speed)
            last = now
            with handle.lock():
                # Step until the clock is reached, within this frame's share of the wall time.
                while status is None and sim.data.time < target - 1e-9 and time.perf_counter() - now < 0.8 / fps:
                    status = sim.python_step(rec, step, n_steps, None)
                    step += 1
                _colour_cables(sim.model, cables, sim.hook.tension, t_max)
                pos, des = sim.observe_state()[0], sim.trajectory.sample(sim.data.time).pos
            clock.t = float(sim.data.time)
            values = {"max tension": f"{np.max(sim.hook.tension) / 1e3:8.1f} kN", "altitude": f"{-pos[2]:8.1f} m",
                      "pos err": f"{np.linalg.norm(des - pos):8.2f} m"}  # fmt: skip
            state = f"ended: {status.value}" if status is not None else ("paused" if clock.paused else "running")
            _show(handle, _panel(sc.scenario.name, clock, state, values, keys))
            frames += 1
            if max_frames is not None and frames >= max_frames:
                break
            _pace(now, fps)
    finally:
        _close(handle, threads)
    result = rec.finish(status if status is not None else ExitStatus.INTERRUPTED, time.perf_counter() - wall0, sim.fallback_steps)
    return ViewStats(frames, t0, float(sim.data.time), closed), result
