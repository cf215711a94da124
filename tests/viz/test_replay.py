"""The interactive HTML replay: embedded data round-trips, self-containment, size, rendering."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import re
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fpmpc.scenarios.generator import generate
from fpmpc.scenarios.scenario import load_scenario, scenario_from_dict
from fpmpc.sim.simulate import Trajectory, simulate
from fpmpc.viz.replay import MAX_FRAMES, frame_periods, write_replay

_DATA_RE = re.compile(r'<script type="application/json" id="replay-data">(.*?)</script>', re.S)


def _chromium() -> str | None:
    if Path("/usr/bin/chromium").exists():
        return "/usr/bin/chromium"
    return shutil.which("chromium") or shutil.which("chromium-browser")


@contextlib.contextmanager
def _browser_page(path: Path) -> Iterator[tuple[Any, list[str]]]:
    """The page at ``path`` in headless Chromium, and the list its JavaScript errors go to."""
    exe = _chromium()
    if exe is None:
        pytest.skip("chromium is not installed (/usr/bin/chromium absent): cannot run the page")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=["--no-sandbox", "--disable-gpu"])
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(path.resolve().as_uri())
            yield page, errors
        finally:
            browser.close()


@pytest.fixture(scope="module")
def runs() -> dict[str, Trajectory]:
    sc = dataclasses.replace(load_scenario("case1"), duration=6.0)
    return {m: simulate(sc, m) for m in ("proposed", "conventional")}


@pytest.fixture(scope="module")
def pages(runs: dict[str, Trajectory], tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("replay")
    return {
        "one": write_replay([runs["proposed"]], d / "one.html"),
        "two": write_replay([runs["proposed"], runs["conventional"]], d / "two.html"),
    }


def _data(path: Path) -> dict[str, Any]:
    m = _DATA_RE.search(path.read_text(encoding="utf-8"))
    assert m is not None, "no embedded replay-data JSON"
    return json.loads(m.group(1))


def test_frame_periods_decimates_and_keeps_last() -> None:
    assert frame_periods(5).tolist() == [0, 1, 2, 3, 4]
    idx = frame_periods(1001)
    assert len(idx) <= MAX_FRAMES + 1 and idx[0] == 0 and idx[-1] == 1000
    assert np.all(np.diff(idx) > 0)


@pytest.mark.parametrize("which", ["one", "two"])
def test_embedded_data_matches_trajectories(
    which: str, pages: dict[str, Path], runs: dict[str, Trajectory]
) -> None:
    data = _data(pages[which])
    trajs = [runs["proposed"]] if which == "one" else [runs["proposed"], runs["conventional"]]
    times = np.array(data["frame_times"])
    assert times.size >= 2 and np.all(np.diff(times) > 0)
    assert len(data["runs"]) == len(trajs)
    n_arcs = 0
    for run, tr in zip(data["runs"], trajs, strict=True):
        assert run["method"] == tr.method and run["outcome"] == tr.outcome.value
        assert len(run["frames"]) == times.size
        t_rows = tr.column("t")
        for f, fr in enumerate(run["frames"]):
            i = fr["row"]
            # the shown period is the last one that started at or before the frame's time
            assert t_rows[i] <= times[f] + 1e-6
            assert i == tr.rows.shape[0] - 1 or t_rows[i + 1] > times[f] + 1e-6
            np.testing.assert_allclose(fr["pose"], tr.rows[i, 1:5], atol=1e-4)
            diag = tr.diagnostics[i]
            d = run["diags"][fr["diag"]]
            np.testing.assert_allclose(d["pred"], diag.predicted[:, :4], atol=1e-4)
            assert len(d["prohibited"]) == len(diag.prohibited)
            for got, want in zip(d["prohibited"], diag.prohibited, strict=True):
                assert len(got) == len(want)
                for (glo, ghi), (wlo, whi) in zip(got, want, strict=True):
                    assert abs(glo - wlo) <= 1e-4 and abs(ghi - whi) <= 1e-4
                    n_arcs += 1
            bounds = np.array([[np.nan if v is None else v for v in b] for b in d["psi_bounds"]])
            finite = np.isfinite(diag.psi_bounds)
            np.testing.assert_array_equal(np.isfinite(bounds), finite)
            np.testing.assert_allclose(bounds[finite], diag.psi_bounds[finite], atol=1e-4)
            assert len(d["pmf_t"]) == len(data["pmf_grid"]["psi_deg"])
            assert len(d["pmf_r"]) == len(data["pmf_grid"]["theta_deg"])
        np.testing.assert_allclose(run["rows"]["omega_r"], tr.column("omega_r"), atol=1e-4)
    assert n_arcs > 0, "the test run should show some prohibited arcs"


@pytest.mark.parametrize("which", ["one", "two"])
def test_page_is_self_contained_and_small(which: str, pages: dict[str, Path]) -> None:
    text = pages[which].read_text(encoding="utf-8")
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", text, re.I)
    assert "http://" not in text and "https://" not in text
    assert "<link" not in text.lower() and "@import" not in text
    for hook in ('id="time-slider"', 'id="play"', "window.fpmpcReplay", "setFrame", "arcsAt"):
        assert hook in text
    assert pages[which].stat().st_size < 3_000_000


def test_rejects_bad_input(runs: dict[str, Trajectory], tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        write_replay([], tmp_path / "x.html")
    with pytest.raises(ValueError):
        write_replay([runs["proposed"]] * 3, tmp_path / "x.html")


def test_headless_chromium_screenshot_not_blank(pages: dict[str, Path], tmp_path: Path) -> None:
    exe = _chromium()
    if exe is None:
        pytest.skip("chromium is not installed (/usr/bin/chromium absent): cannot render the page")
    from PIL import Image

    png = tmp_path / "shot.png"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", f"--screenshot={png}",
           "--window-size=1400,900", "--virtual-time-budget=3000", pages["two"].resolve().as_uri()]
    proc = subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    assert png.exists(), proc.stderr.decode(errors="replace")[-2000:]
    img = np.asarray(Image.open(png).convert("RGB"), dtype=float)
    assert img.shape[0] >= 800 and img.shape[1] >= 1300
    assert img.std() > 10.0
    assert len(np.unique(img.reshape(-1, 3)[::7], axis=0)) > 50


def test_js_hooks_in_browser(pages: dict[str, Path], runs: dict[str, Trajectory]) -> None:
    data = _data(pages["two"])
    with _browser_page(pages["two"]) as (page, errors):
        n = page.evaluate("window.fpmpcReplay.frameCount()")
        assert n == len(data["frame_times"])
        for f in (0, n // 3, n - 1):
            page.evaluate(f"window.fpmpcReplay.setFrame({f})")
            assert page.evaluate("window.fpmpcReplay.currentTime()") == pytest.approx(
                data["frame_times"][f], abs=1e-9)
            for r, name in enumerate(("proposed", "conventional")):
                tr, fr = runs[name], data["runs"][r]["frames"][f]
                pose = page.evaluate(f"window.fpmpcReplay.robotPose({r})")
                np.testing.assert_allclose(pose, tr.rows[fr["row"], 1:4], atol=1e-4)
                arcs = page.evaluate(f"window.fpmpcReplay.arcsAt({r})")
                want = tr.diagnostics[fr["row"]].prohibited[0]
                np.testing.assert_allclose(np.reshape(arcs, (-1, 2)), np.reshape(want, (-1, 2)),
                                           atol=1e-4)
        page.evaluate("window.fpmpcReplay.setFrame(0)")
        page.keyboard.press("ArrowRight")
        assert page.input_value("#time-slider") == "1"
        page.keyboard.press("ArrowLeft")
        assert page.input_value("#time-slider") == "0"
        page.click("#play")
        page.wait_for_timeout(400)
        page.keyboard.press("Space")  # pause
        assert int(page.input_value("#time-slider")) > 0
        assert errors == []


# ---------------------------------------------------------------------------------- walls, true motion


@pytest.fixture(scope="module")
def corridor(tmp_path_factory: pytest.TempPathFactory) -> tuple[Trajectory, Path]:
    """A generated corridor (walls with a cross aisle) plus a mover on waypoints, run for 3 s."""
    mapping = generate("corridor", 1, 0)[0]
    mapping["obstacles"].append({"radius": 0.3, "motion": {
        "type": "waypoints", "points": [[0.0, 4.0, 1.0], [1.5, 4.0, -1.0], [3.0, 5.0, -1.0]]}})
    sc = dataclasses.replace(scenario_from_dict(mapping), duration=3.0)
    traj = simulate(sc, "proposed")
    return traj, write_replay([traj], tmp_path_factory.mktemp("walls") / "walls.html")


def test_walls_and_true_obstacles_are_embedded(corridor: tuple[Trajectory, Path]) -> None:
    traj, page = corridor
    data = _data(page)
    sc = traj.scenario
    run = data["runs"][0]
    walls = run["scenario"]["walls"]
    assert sc.walls.count == 4
    np.testing.assert_allclose(walls["starts"], sc.walls.starts, atol=1e-4)
    np.testing.assert_allclose(walls["ends"], sc.walls.ends, atol=1e-4)
    np.testing.assert_allclose(walls["thickness"], sc.walls.thickness, atol=1e-4)
    # the view holds the walls
    xmin, xmax, ymin, ymax = data["bounds"]
    assert xmin < sc.walls.starts[:, 0].min() and xmax > sc.walls.ends[:, 0].max()
    assert ymin < sc.walls.starts[:, 1].min() and ymax > sc.walls.starts[:, 1].max()
    # every frame shows the obstacles where they really are (the waypoint one is not straight)
    for t, fr in zip(data["frame_times"], run["frames"], strict=True):
        when = min(t, traj.end_time)
        np.testing.assert_allclose(fr["obstacles"], sc.obstacles_at(when), atol=1e-4)
        np.testing.assert_allclose(fr["obstacle_velocities"], sc.velocities_at(when), atol=1e-4)
    last = run["frames"][-1]["obstacles"][-1]
    assert np.linalg.norm(np.subtract(last, sc.obstacles.positions[-1] + sc.obstacles.velocities[-1]
                                      * data["frame_times"][-1])) > 0.5


def test_walls_page_in_browser(corridor: tuple[Trajectory, Path]) -> None:
    traj, page_path = corridor
    data = _data(page_path)
    with _browser_page(page_path) as (page, errors):
        n = page.evaluate("window.fpmpcReplay.frameCount()")
        for f in (0, n // 2, n - 1):
            page.evaluate(f"window.fpmpcReplay.setFrame({f})")
            assert page.evaluate("window.fpmpcReplay.wallCount(0)") == traj.scenario.walls.count
            drawn = page.evaluate("window.fpmpcReplay.obstaclesAt(0)")
            np.testing.assert_allclose(drawn, data["runs"][0]["frames"][f]["obstacles"], atol=1e-9)
        assert errors == []
