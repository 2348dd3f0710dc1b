"""`multilift view` (multilift_mj.viewer): a saved run replayed and a scenario flown live
in MuJoCo's passive viewer.

The playback logic runs everywhere against a stand-in for the viewer's handle. The
real viewer runs under a virtual X server: the tests start their own Xvfb (installed
by .ci/run), and are skipped, saying why, only where none can be started outside CI;
under CI (CI=true) a missing Xvfb fails instead.
"""

from __future__ import annotations

import contextlib
import os
import select
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from multilift_mj import names, storage, viewer
from multilift_mj.render import tension_rgba

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "hover_mc_cable_angle"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from multilift_mj.config import load_scenario
    from multilift_mj.run import run_scenario

    out = tmp_path_factory.mktemp("run") / "hover"
    storage.write_run(out, run_scenario(load_scenario(SCENARIO, {"sim.duration_s": 2.0})))
    return out


@pytest.fixture
def keep_gl_env(monkeypatch):
    """The viewer sets MUJOCO_GL=glfw for its process where MuJoCo is not loaded yet;
    in the test process that must not outlive the test."""
    for var in ("MUJOCO_GL", "PYOPENGL_PLATFORM"):
        if var in os.environ:
            monkeypatch.setenv(var, os.environ[var])
        else:
            monkeypatch.delenv(var, raising=False)


class FakeHandle:
    """What `mujoco.viewer.launch_passive` returns, without a window: counts syncs and
    presses the keys of `script` ({sync number: key code}) as the key callback would."""

    def __init__(self, model, data, key_callback, script=None, **kw):
        import mujoco

        self.model, self.data, self.key = model, data, key_callback
        self.cam = mujoco.MjvCamera()
        self.kw = kw
        self.script = dict(script or {})
        self.syncs, self.times, self.texts, self.closed = 0, [], [], False

    def lock(self):
        return contextlib.nullcontext()

    def is_running(self):
        return not self.closed

    def set_texts(self, texts):
        self.texts.append(texts)

    def sync(self):
        self.syncs += 1
        self.times.append(float(self.data.time))
        if self.syncs in self.script:
            self.key(self.script[self.syncs])

    def close(self):
        self.closed = True


def _launcher(store, script=None):
    def launch(model, data, key_callback=None, **kw):
        store.append(FakeHandle(model, data, key_callback, script, **kw))
        return store[-1]

    return launch


def test_clock_keys():
    c = viewer.Clock(t=0.0, t0=0.0, t1=10.0)
    c.tick(2.0)
    assert c.t == 2.0
    c.key(viewer.KEY_SPACE)
    c.tick(5.0)
    assert c.paused and c.t == 2.0
    c.key(viewer.KEY_RIGHT)
    c.key(viewer.KEY_UP)
    assert c.t == 10.0  # clamped at the end
    c.key(viewer.KEY_LEFT)
    assert c.t == 9.0
    c.key(viewer.KEY_HOME)
    assert c.t == 0.0
    c.key(viewer.KEY_EQUAL)
    c.key(viewer.KEY_EQUAL)
    c.key(viewer.KEY_MINUS)
    assert c.speed == 2.0
    c.t = 10.0
    c.key(viewer.KEY_SPACE)  # play at the end: from the start again
    assert not c.paused and c.t == 0.0
    live = viewer.Clock(t=0.0, t0=0.0, t1=np.inf, seekable=False)
    live.key(viewer.KEY_LEFT)
    assert live.t == 0.0


def test_replay_poses_the_model_from_the_run_and_colours_the_cables(run_dir, keep_gl_env):
    handles = []
    # Pause at the 5th frame, step back 1 s at the 10th (the run is 2 s long at 20x: it ends fast).
    script = {5: viewer.KEY_SPACE, 10: viewer.KEY_LEFT}
    stats = viewer.replay(run_dir, speed=20.0, max_frames=20, fps=200.0, launcher=_launcher(handles, script))
    (h,) = handles
    assert stats.frames == h.syncs == 20 and h.closed and not stats.closed_by_user
    assert h.kw == {"show_left_ui": False, "show_right_ui": False}
    ts = storage.load_timeseries(run_dir)
    import mujoco

    assert h.cam.type == mujoco.mjtCamera.mjCAMERA_FIXED and h.cam.fixedcamid == mujoco.mj_name2id(h.model, mujoco.mjtObj.mjOBJ_CAMERA, "chase")
    # Paused after frame 5, then 1 s back: the shown pose is the run's qpos at that time.
    t_shown = stats.t_end
    assert 0.0 <= t_shown < ts["t"][-1] - 0.5
    from multilift_mj.render import resample_qpos

    assert np.allclose(h.data.qpos, resample_qpos(h.model, ts["t"], ts["qpos"], np.array([t_shown]))[0])
    tension = np.array([np.interp(t_shown, ts["t"], ts["tension"][:, i]) for i in range(ts["tension"].shape[1])])
    cables = [mujoco.mj_name2id(h.model, mujoco.mjtObj.mjOBJ_TENDON, names.cable_tendon(i + 1)) for i in range(len(tension))]
    assert np.allclose(h.model.tendon_rgba[cables], tension_rgba(tension))
    panel = "\n".join(t[2] + t[3] for t in h.texts[-1])
    assert "paused" in panel and "max tension" in panel and SCENARIO in panel


def test_live_flies_the_scenario_with_the_controller_and_pauses(keep_gl_env):
    from multilift_mj.config import load_scenario

    sc = load_scenario(SCENARIO, {"sim.duration_s": 1.0})
    handles = []
    stats, result = viewer.live(sc, speed=20.0, max_frames=40, fps=100.0, launcher=_launcher(handles, {3: viewer.KEY_SPACE, 8: viewer.KEY_SPACE}))
    (h,) = handles
    assert stats.frames == 40 and h.closed
    times = [float(t) for t in h.times]
    assert times[3] == times[7] and times[2] > 0  # paused between the two key presses
    assert stats.t_end == pytest.approx(1.0) and result.summary["exit_status"] == "COMPLETED"
    assert result.summary["stability_code"] == 0.0 and result.timeseries["t"][-1] == pytest.approx(1.0)
    assert np.all(np.isfinite(result.timeseries["qpos"]))


def test_window_closed_before_the_end_is_an_interrupted_run(keep_gl_env):
    from multilift_mj.config import load_scenario

    handles = []

    def launch(model, data, key_callback=None, **kw):
        h = FakeHandle(model, data, key_callback, **kw)
        h.sync = lambda: setattr(h, "closed", h.closed or float(data.time) > 0.2)  # the user closes the window
        handles.append(h)
        return h

    stats, result = viewer.live(load_scenario(SCENARIO, {"sim.duration_s": 5.0}), speed=50.0, fps=100.0, launcher=launch)
    assert stats.closed_by_user and 0.2 < stats.t_end < 5.0
    assert result.summary["exit_status"] == "INTERRUPTED" and result.summary["interrupted"]


# --------------------------------------------------------------------------- the real viewer


def _cli(*args: str, env: dict | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    e = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]), **(env or {})}
    return subprocess.run([sys.executable, "-m", "multilift_mj", *args], cwd=ROOT, env=e, capture_output=True, text=True, timeout=timeout)


def test_no_display_is_one_line_exit_2(run_dir):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    e = {**env, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    for target in (str(run_dir), SCENARIO):
        p = subprocess.run([sys.executable, "-m", "multilift_mj", "view", target], cwd=ROOT, env=e, capture_output=True, text=True, timeout=120)
        assert p.returncode == 2, p.stderr
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and "no display" in lines[0] and "xvfb-run" in lines[0], p.stderr
    p = _cli("view", str(run_dir), "--set", "sim.duration_s=3")
    assert p.returncode == 2 and "replayed as it was" in p.stderr
    p = _cli("view", str(run_dir.parent))
    assert p.returncode == 2 and "not a run folder" in p.stderr


@pytest.fixture(scope="module")
def xvfb():
    """DISPLAY of an Xvfb server of this module's own (GLX through Mesa)."""
    exe = shutil.which("Xvfb")
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("Xvfb is missing: CI must run the viewer tests (.ci/run installs the xvfb package)")
        pytest.skip("no virtual X server here (apt-get install xvfb to run the viewer tests)")
    r, w = os.pipe()
    proc = subprocess.Popen([exe, "-displayfd", str(w), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                            pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    os.close(w)
    try:
        ready, _, _ = select.select([r], [], [], 30)
        number = os.read(r, 64).decode().strip() if ready else ""
        if not number.isdigit():
            proc.kill()
            msg = f"Xvfb did not start: {proc.communicate(timeout=10)[1].decode(errors='replace')[-300:]}"
            if os.environ.get("CI"):
                pytest.fail(msg)
            pytest.skip(msg)
        yield f":{number}"
    finally:
        os.close(r)
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()


def test_view_replays_a_run_in_a_window(run_dir, xvfb):
    # MUJOCO_GL=egl (what the Makefile sets for the videos) must not keep the window from opening.
    p = _cli("view", str(run_dir), "--speed", "4", "--max-frames", "30", env={"DISPLAY": xvfb, "MUJOCO_GL": "egl"})
    assert p.returncode == 0, p.stderr
    assert "viewer: 30 frames, t = 0.0.." in p.stdout


def test_view_flies_a_scenario_live_in_a_window(xvfb, tmp_path):
    # Plain Python: no numba compile in the child when the sources just changed.
    out = tmp_path / "live"
    p = _cli("view", SCENARIO, "--set", "sim.duration_s=1", "--speed", "2", "--max-frames", "30", "--out", str(out),
             env={"DISPLAY": xvfb, "MULTILIFT_NO_NUMBA": "1"})  # fmt: skip
    assert p.returncode == 0, p.stderr
    first = p.stdout.splitlines()[0]
    assert first.startswith("viewer: 30 frames, t = 0.0..") and not first.endswith("..0.0 s"), p.stdout  # the simulation advanced
    assert f"{SCENARIO}: " in p.stdout and (out / "timeseries.npz").is_file()
