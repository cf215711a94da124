"""Animations: a short run gives a real H.264 MP4 and a GIF of moving, non-blank frames."""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np
import pytest

from fpmpc.scenarios.scenario import scenario_from_dict
from fpmpc.sim.simulate import Trajectory, simulate

pytest.importorskip("imageio_ffmpeg")
Image = pytest.importorskip("PIL.Image")

from fpmpc.viz.animate import animate, frame_times  # noqa: E402  (after the skips)

DURATION = 4.0
FPS = 10


@pytest.fixture(scope="module")
def short_run() -> Trajectory:
    scenario = scenario_from_dict({
        "name": "short",
        "start": {"position": [0.0, 0.0]},
        "goal": {"position": [12.0, 0.0]},
        "obstacles": [{"position": [4.0, -0.3], "velocity": [-0.25, 0.0], "radius": 0.3},
                      {"position": [6.0, 3.0], "velocity": [0.0, -0.3], "radius": 0.3}],
        "duration": DURATION,
    })
    return simulate(scenario, "proposed")


def _gif_frames(path: Path) -> list[np.ndarray]:
    with Image.open(path) as im:
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB"), dtype=np.int16))
    return frames


def test_frame_times(short_run: Trajectory) -> None:
    times = frame_times(short_run, FPS)
    assert times[0] == 0.0
    assert times[-1] == pytest.approx(short_run.end_time)
    assert np.all(np.diff(times) > 0.0)
    assert np.all(np.diff(times) <= 1.0 / FPS + 1e-9)
    with pytest.raises(ValueError):
        frame_times(short_run, 0)


@pytest.mark.slow
def test_animate_writes_mp4_and_gif(short_run: Trajectory, tmp_path: Path) -> None:
    paths = animate(short_run, tmp_path / "anim", fps=FPS)

    assert set(paths) == {"mp4", "gif"}
    mp4 = paths["mp4"]
    assert mp4 == tmp_path / "anim" / "animation.mp4"
    data = mp4.read_bytes()
    assert len(data) > 1000
    assert data[4:8] == b"ftyp"

    gif = paths["gif"]
    assert gif == tmp_path / "anim" / "animation.gif"
    frames = _gif_frames(gif)
    assert len(frames) == len(frame_times(short_run, FPS))
    assert abs(len(frames) - DURATION * FPS) <= 2
    assert frames[0].shape[1] == 480
    for f in frames:
        assert float(np.std(f)) > 5.0  # not blank
        assert np.any(f < 200, axis=-1).mean() > 0.01
    diffs = [np.abs(a - b).sum() for a, b in itertools.pairwise(frames)]
    assert all(d > 0 for d in diffs)  # every frame differs from the previous one
    assert np.abs(frames[0] - frames[-1]).mean() > 0.5  # the robot and the obstacles moved


def test_animate_without_diagnostics_or_rows(tmp_path: Path) -> None:
    from fpmpc.sim.simulate import SimulationSettings

    scenario = scenario_from_dict({"name": "tiny", "start": {"position": [0.0, 0.0]},
                                   "goal": {"position": [3.0, 0.0]}, "duration": 0.5})
    run = simulate(scenario, "proposed", SimulationSettings(record_diagnostics=False))
    paths = animate(run, tmp_path, fps=5, hold=0.0, gif_width=None)
    assert paths["mp4"].read_bytes()[4:8] == b"ftyp"
    assert len(_gif_frames(paths["gif"])) == len(frame_times(run, 5))


def test_missing_imageio_ffmpeg_says_what_to_install(
    short_run: Trajectory, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from fpmpc.errors import FpmpcError
    from fpmpc.viz.animate import AnimationDependencyError

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # makes the import fail
    with pytest.raises(AnimationDependencyError, match="imageio-ffmpeg") as info:
        animate(short_run, tmp_path)
    assert isinstance(info.value, FpmpcError)
    assert not (tmp_path / "animation.mp4").exists()


def test_walls_and_true_motion_in_the_frames() -> None:
    from fpmpc.scenarios.generator import generate
    from fpmpc.viz.animate import _Scene

    mapping = generate("corridor", 1, 0)[0]
    mapping["obstacles"].append({"radius": 0.3, "motion": {
        "type": "waypoints", "points": [[0.0, 4.0, 1.0], [1.0, 4.0, -1.0]]}})  # then stands still
    scenario = scenario_from_dict({**mapping, "duration": 2.0})
    scene = _Scene(simulate(scenario, "proposed"))
    walls = [p for p in scene.ax.patches if not p.get_animated()
             and np.allclose(p.get_facecolor()[:3], [0.3, 0.3, 0.3])]
    assert len(walls) == scenario.walls.count == 4  # in the static background
    waypoint_arrow = scene.arrows[list(scene.arrow_of).index(scenario.obstacles.count - 1)]
    for t in (0.5, 1.5):
        frame = scene.render(t)
        assert frame.shape == (scene.size[1], scene.size[0], 3)
        centres = scenario.obstacles_at(t)
        for circle, centre in zip(scene.circles, centres, strict=True):
            np.testing.assert_allclose(circle.get_center(), centre)
        assert waypoint_arrow.get_visible() == (t < 1.0)
