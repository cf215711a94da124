"""The HTML replay in a real browser: Debian's Chromium driven by Playwright (skipped without them)."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (apt-get install chromium)")]
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")

FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--no-first-run", "--disable-sync", "--disable-quic"]


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    from fpmpc.scenarios.scenario import load_scenario
    from fpmpc.sim.simulate import simulate
    from fpmpc.viz.replay import write_replay

    sc = dataclasses.replace(load_scenario("case1"), duration=10.0)
    traj = simulate(sc, "proposed")
    path = write_replay([traj], tmp_path_factory.mktemp("replay") / "replay.html")
    return traj, path


@pytest.fixture(scope="module")
def page(replay):
    _, path = replay
    errors: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        pg = browser.new_page(viewport={"width": 1400, "height": 900})
        pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.goto(Path(path).as_uri())
        pg.wait_for_function("window.fpmpcReplay !== undefined")
        yield pg, errors
        browser.close()


def _row_at(traj, t: float) -> int:
    return int(np.argmin(np.abs(traj.column("t") - t)))


def test_loads_without_console_errors(page):
    pg, errors = page
    assert pg.evaluate("window.fpmpcReplay.frameCount()") > 10
    assert errors == []


def test_slider_moves_the_robot_to_the_recorded_pose(page, replay):
    traj, _ = replay
    pg, _ = page
    n = pg.evaluate("window.fpmpcReplay.frameCount()")
    for frame in (0, n // 2, n - 1):
        pg.eval_on_selector("#time-slider", f"(s) => {{ s.value = {frame}; "
                            "s.dispatchEvent(new Event('input', {bubbles: true})); }")
        t = pg.evaluate("window.fpmpcReplay.currentTime()")
        x, y, th = pg.evaluate("window.fpmpcReplay.robotPose(0)")
        i = _row_at(traj, t)
        np.testing.assert_allclose([x, y, th], traj.rows[i, 1:4], atol=1e-3)


def test_arcs_drawn_match_the_diagnostics(page, replay):
    traj, _ = replay
    pg, _ = page
    n = pg.evaluate("window.fpmpcReplay.frameCount()")
    checked = 0
    for frame in range(0, n, max(1, n // 20)):
        pg.evaluate(f"window.fpmpcReplay.setFrame({frame})")
        t = pg.evaluate("window.fpmpcReplay.currentTime()")
        arcs = pg.evaluate("window.fpmpcReplay.arcsAt(0)")
        expected = traj.diagnostics[_row_at(traj, t)].prohibited[0]
        assert len(arcs) == len(expected)
        for (lo, hi), (elo, ehi) in zip(arcs, expected, strict=True):
            assert lo == pytest.approx(elo, abs=1e-3) and hi == pytest.approx(ehi, abs=1e-3)
        checked += len(expected)
    assert checked > 0  # some instants of this run have prohibited ranges


def test_play_advances_time(page):
    pg, _ = page
    pg.evaluate("window.fpmpcReplay.setFrame(0)")
    t0 = pg.evaluate("window.fpmpcReplay.currentTime()")
    pg.click("#play")
    pg.wait_for_timeout(1200)
    pg.click("#play")
    assert pg.evaluate("window.fpmpcReplay.currentTime()") > t0


def test_screenshot_is_not_blank(page, tmp_path):
    import matplotlib.image as mpimg

    pg, _ = page
    pg.evaluate("window.fpmpcReplay.setFrame(Math.floor(window.fpmpcReplay.frameCount() / 2))")
    shot = tmp_path / "replay.png"
    pg.screenshot(path=str(shot), full_page=True)
    img = mpimg.imread(shot)[..., :3]
    assert img.std() > 0.05
    assert (np.abs(img - img[0, 0]).sum(axis=-1) > 0.2).mean() > 0.02
