"""Figures: every function writes a real, non-blank PNG of the expected size, also for degenerate runs."""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from fpmpc.method.params import ControllerParams
from fpmpc.model.obstacles import Obstacles
from fpmpc.model.robot import RobotSpec
from fpmpc.scenarios.generator import generate
from fpmpc.scenarios.scenario import Scenario, load_scenario, scenario_from_dict
from fpmpc.sim.simulate import SimulationSettings, Trajectory, simulate
from fpmpc.viz import canvas, draw, figures, trajectory

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _scenario(duration: float, obstacles: Obstacles | None = None, start=(0.0, 0.0, 0.0, 0.0)):
    """A scenario built directly (unchecked, so it may start overlapping an obstacle)."""
    if obstacles is None:
        obstacles = Obstacles.from_arrays([[6, -0.3], [9, 4]], [[-0.25, 0], [0, -0.35]], [0.3, 0.3])
    return Scenario(name="demo", description="", robot=RobotSpec(), start=np.array(start, dtype=float),
                    goal=np.array([12.0, 0.0]), goal_tolerance=0.3, obstacles=obstacles,
                    duration=duration, controller=ControllerParams())


@pytest.fixture(scope="module")
def runs() -> dict[str, Trajectory]:
    no_obstacles = Obstacles.from_arrays(np.zeros((0, 2)), None, [])
    on_start = Obstacles.from_arrays([[0.3, 0.0]], [[0.0, 0.0]], [0.3])
    return {
        "proposed": simulate(_scenario(8.0), "proposed"),
        "conventional": simulate(_scenario(8.0), "conventional"),
        "no_obstacles": simulate(_scenario(3.0, no_obstacles), "proposed"),
        "no_diagnostics": simulate(_scenario(3.0), "proposed",
                                   SimulationSettings(record_diagnostics=False)),
        "ended_at_0": simulate(_scenario(3.0, on_start), "proposed"),  # starts overlapping
        "no_rows": simulate(_scenario(0.0), "proposed"),
    }


def _check_png(path: Path, width: float, height: tuple[float, float]) -> None:
    """A valid PNG of about ``width`` x ``height`` (range) pixels that is not blank."""
    import matplotlib.image as mpimg

    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_MAGIC
    img = mpimg.imread(path)
    h, w = img.shape[:2]
    assert abs(w - width) <= 0.05 * width + 2, (w, width)
    assert height[0] - 2 <= h <= height[1] + 2, (h, height)
    rgb = img[..., :3]
    assert float(np.std(rgb)) > 0.05
    non_background = np.any(rgb < 0.9, axis=-1).mean()
    assert non_background > 0.01


def _px(inches: float) -> float:
    return inches * canvas.DPI


CASES = ["proposed", "conventional", "no_obstacles", "no_diagnostics", "ended_at_0", "no_rows"]


@pytest.mark.parametrize("case", CASES)
def test_snapshots(runs, case, tmp_path):
    out = figures.plot_snapshots(runs[case], tmp_path / "snap.png", every=2.0)
    assert out == tmp_path / "snap.png"
    _check_png(out, _px(10.0), (_px(3.5), _px(11.0)))


def test_snapshots_at_given_times_including_after_the_end(runs, tmp_path):
    out = figures.plot_snapshots(runs["proposed"], tmp_path / "sub" / "snap.png", times=[0, 3.3, 99])
    _check_png(out, _px(10.0), (_px(3.5), _px(11.0)))


def test_snapshots_rejects_non_positive_every(runs, tmp_path):
    with pytest.raises(ValueError, match="every"):
        figures.plot_snapshots(runs["proposed"], tmp_path / "x.png", every=0.0)


@pytest.mark.parametrize("case", CASES)
def test_snapshot_panels(runs, case, tmp_path):
    times = [1.0, 4.0, 6.0, 15.0]  # the last is after the end of every run
    out = figures.plot_snapshot_panels(runs[case], tmp_path / "panels.png", times)
    _check_png(out, _px(16.0), (_px(5.0), _px(5.0)))


@pytest.mark.slow
def test_snapshot_panels_grid_and_whole_scene(runs, tmp_path):
    out = figures.plot_snapshot_panels(runs["proposed"], tmp_path / "p.png", [1, 2, 3, 4, 5],
                                       window=None)
    _check_png(out, _px(16.0), (_px(9.0), _px(9.0)))
    out = figures.plot_snapshot_panels(runs["proposed"], tmp_path / "none.png", [])
    _check_png(out, _px(4.0), (_px(5.0), _px(5.0)))


@pytest.mark.parametrize("case", CASES)
def test_inputs(runs, case, tmp_path):
    out = figures.plot_inputs(runs[case], tmp_path / "inputs.png")
    _check_png(out, _px(9.0), (_px(6.0), _px(6.0)))


@pytest.mark.slow
@pytest.mark.parametrize("pair", [("conventional", "proposed"), ("no_obstacles", "no_diagnostics"),
                                  ("ended_at_0", "no_rows")])
def test_prohibited_ranges(runs, pair, tmp_path):
    trajs = {name: runs[name] for name in pair}
    out = figures.plot_prohibited_ranges(trajs, 4.0, tmp_path / "ranges.png")
    _check_png(out, _px(5.5 * 2 + 1.2), (_px(7.5), _px(11.5)))


def test_prohibited_ranges_single_run_late_time(runs, tmp_path):
    out = figures.plot_prohibited_ranges({"proposed": runs["proposed"]}, 1e3, tmp_path / "r.png")
    _check_png(out, _px(5.5 + 1.2), (_px(7.5), _px(11.5)))


@pytest.mark.parametrize("names", [("proposed", "conventional"), ("no_obstacles",),
                                   ("ended_at_0", "no_rows", "no_diagnostics")])
def test_comparison(runs, names, tmp_path):
    out = figures.plot_comparison({n: runs[n] for n in names}, tmp_path / "cmp.png")
    _check_png(out, _px(10.0), (_px(3.5), _px(11.0)))


@pytest.mark.parametrize("fn", [figures.plot_comparison,
                                lambda trajs, path: figures.plot_prohibited_ranges(trajs, 1.0, path)])
def test_empty_mapping_is_an_error(fn, tmp_path):
    with pytest.raises(ValueError, match="trajs"):
        fn({}, tmp_path / "x.png")


def test_wrapped_spans_split_at_the_seam():
    def spans(lo_deg: float, hi_deg: float) -> np.ndarray:
        return np.array(draw.arc_spans(math.radians(lo_deg), math.radians(hi_deg)))

    np.testing.assert_allclose(spans(-30, 60), [[-30.0, 90.0]])
    np.testing.assert_allclose(spans(150, 250), [[150.0, 30.0], [-180.0, 70.0]])
    np.testing.assert_allclose(spans(-200, -100), [[160.0, 20.0], [-180.0, 80.0]])
    np.testing.assert_allclose(spans(0, 360), [[-180.0, 360.0]])


def test_state_between_periods_follows_the_recorded_inputs(runs):
    tr = runs["proposed"]
    t = tr.column("t")
    mid = 0.5 * (t[40] + t[41])
    x = trajectory.state_at(tr, mid)
    a, b = tr.rows[40, 1:3], tr.rows[41, 1:3]
    assert np.linalg.norm(x[:2] - 0.5 * (a + b)) < 1e-3
    assert np.allclose(trajectory.state_at(tr, 0.0), tr.rows[0, 1:5])


# ------------------------------------------------------------------------------ walls, true motion


@pytest.fixture(scope="module")
def corridor_run() -> Trajectory:
    """A generated corridor (walls with a cross aisle), one mover weaving and one on waypoints."""
    mapping = copy.deepcopy(generate("corridor", 1, 0)[0])
    assert len(mapping["walls"]) == 4
    mapping["obstacles"][0]["motion"] = {"type": "weave", "amplitude": 0.3, "period": 3.0}
    mapping["obstacles"].append({"radius": 0.3, "motion": {
        "type": "waypoints", "points": [[0.0, 4.0, 1.0], [1.5, 4.0, -1.0], [3.0, 5.0, -1.0]]}})
    scenario = dataclasses.replace(scenario_from_dict(mapping), duration=3.0)
    return simulate(scenario, "proposed")


@pytest.mark.slow
def test_figures_of_a_run_with_walls(corridor_run, tmp_path):
    tr = corridor_run
    assert tr.scenario.walls.count == 4 and tr.rows.shape[0] > 0
    _check_png(figures.plot_snapshots(tr, tmp_path / "snap.png", every=1.0), _px(10.0),
               (_px(3.5), _px(11.0)))
    _check_png(figures.plot_snapshot_panels(tr, tmp_path / "panels.png", [0.5, 1.5, 2.5]),
               _px(12.0), (_px(5.0), _px(5.0)))
    _check_png(figures.plot_snapshot_panels(tr, tmp_path / "scene.png", [1.0], window=None),
               _px(4.0), (_px(5.0), _px(5.0)))
    _check_png(figures.plot_prohibited_ranges({"proposed": tr}, 1.0, tmp_path / "ranges.png"),
               _px(5.5 + 1.2), (_px(7.5), _px(11.5)))
    _check_png(figures.plot_comparison({"proposed": tr}, tmp_path / "cmp.png"), _px(10.0),
               (_px(3.5), _px(11.0)))
    _check_png(figures.plot_inputs(tr, tmp_path / "inputs.png"), _px(9.0), (_px(6.0), _px(6.0)))


def test_walls_are_filled_capsules(corridor_run):
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    draw.draw_walls(ax, corridor_run)
    walls = corridor_run.scenario.walls
    assert len(ax.patches) == walls.count
    for patch, a, b, r in zip(ax.patches, walls.starts, walls.ends, walls.radii, strict=True):
        assert patch.get_fill()
        np.testing.assert_allclose(patch.get_facecolor()[:3], [0.3, 0.3, 0.3])
        xy = patch.get_xy()
        # the wall is along +x: its capsule spans the segment plus its radius (to the polygon's
        # resolution), and 2 radii across
        np.testing.assert_allclose([xy[:, 0].min(), xy[:, 0].max()], [a[0] - r, b[0] + r], atol=1e-3)
        np.testing.assert_allclose([xy[:, 1].min(), xy[:, 1].max()], [a[1] - r, a[1] + r], atol=1e-9)
    # ... and within the box of a whole-scene view
    x0, x1, y0, y1 = trajectory.scene_limits(corridor_run)
    assert x0 < walls.starts[:, 0].min() and x1 > walls.ends[:, 0].max()
    assert y0 < walls.starts[:, 1].min() and y1 > walls.starts[:, 1].max()


def test_obstacles_are_drawn_where_they_really_are(corridor_run):
    sc = corridor_run.scenario
    times = np.array([0.0, 1.0, 2.0, 2.9])
    np.testing.assert_array_equal(trajectory.obstacle_centres(corridor_run, times), sc.obstacles_at(times))
    np.testing.assert_array_equal(trajectory.obstacle_velocities(corridor_run, 2.0), sc.velocities_at(2.0))
    straight = sc.obstacles.positions + sc.obstacles.velocities * 2.0
    moved = np.linalg.norm(trajectory.obstacle_centres(corridor_run, 2.0) - straight, axis=1)
    assert moved[0] > 0.1 and moved[-1] > 0.1  # the weaving and the waypoint obstacles


@pytest.mark.slow
def test_the_viewer_imports_without_loading_matplotlib():
    """matplotlib is imported only when a figure is drawn."""
    import subprocess
    import sys

    modules = ("fpmpc", "fpmpc.viz.trajectory", "fpmpc.viz.canvas", "fpmpc.viz.draw",
               "fpmpc.viz.figures", "fpmpc.viz.campaign", "fpmpc.viz.animate", "fpmpc.viz.replay",
               "fpmpc.experiments.bench", "fpmpc.experiments.perf", "fpmpc.experiments.reproduce")
    code = f"import sys\nfor m in {modules!r}: __import__(m)\nprint('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_figures_frame_the_robots_surroundings_not_every_walk() -> None:
    from fpmpc.viz.trajectory import SURROUNDINGS, has_far_obstacles, scene_limits

    far = scenario_from_dict({
        "name": "far-walker", "start": {"position": [0.0, 0.0]}, "goal": {"position": [6.0, 0.0]},
        "obstacles": [{"position": [3.0, 4.0], "velocity": [0.0, 0.0], "radius": 0.3},
                      {"position": [60.0, 0.0], "velocity": [0.0, 0.5], "radius": 0.3}]})
    traj = simulate(far, "proposed")
    assert has_far_obstacles(traj)
    _, x1, _, y1 = scene_limits(traj)
    assert x1 < 60.0 - SURROUNDINGS  # the far walker is left out ...
    assert y1 >= 4.0  # ... the near obstacle is in
    assert not has_far_obstacles(simulate(load_scenario("case1"), "proposed"))
