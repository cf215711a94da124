"""Families of reactive pedestrians: the CrowdNav layouts and a factory aisle.

The families share the generator's frame (start at the origin facing +x, goal ``length`` along +x,
:mod:`fpmpc.scenarios.generator`) and its rules for a clear start and goal; their names are in
:data:`fpmpc.scenarios.generator.REACTIVE_FAMILIES`, and this module registers their builders in
:data:`fpmpc.scenarios.generator.REACTIVE_BUILDERS` when it is imported (the package imports it):

* ``circle_crossing_<n>_<visible|invisible>``: CrowdNav's circle crossing. ``n`` humans (5, 10, 20)
  stand on a circle through the start and the goal (centre the path's middle, radius ``length / 2``,
  CrowdNav's 4 m circle for its 8 m path scaled to this path), each shifted by up to
  ``CIRCLE_NOISE`` per axis, and walk to the point opposite their start;
* ``square_crossing_<n>_<visible|invisible>``: CrowdNav's square crossing. ``n`` humans start in a
  square of side ``SQUARE_SIDE * length`` centred on the path's middle, on one side of the path, and
  walk to a point drawn in the other half: they cross the robot's path;
* ``factory_aisle``: an aisle between two walls (as in ``corridor``), workers walking along it both
  ways (social force), some of them stopping at a station beside a wall for a while, and sometimes
  a forklift coming head-on at a constant velocity, which the workers avoid (a mixed scene).

CrowdNav's humans are ORCA agents whose preferred speed equals the robot's; here
``HUMAN_SPEED`` = the robot's 0.5 m/s and ``HUMAN_RADIUS`` = CrowdNav's 0.3 m. ``visible``: they see
the robot (``sees_robot: true``), ``invisible``: they do not react to it. Starts and goals of two
humans are at least ``2 HUMAN_RADIUS + DISCOMFORT`` apart (CrowdNav's rule). Besides the
generator's start rule (checked with each human walking straight to its first goal at its
preferred speed), no human's goal lies within the start or goal clearance of the robot, so that
nobody stands on the robot's goal at the end.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from fpmpc.errors import ScenarioError
from fpmpc.scenarios.generator import (
    CROWDNAV_HUMANS,
    CROWDNAV_LAYOUTS,
    CROWDNAV_VISIBILITY,
    GOAL_CLEARANCE,
    MAX_ATTEMPTS,
    REACTIVE_BUILDERS,
    ROBOT,
    SEPARATION,
    START,
    START_CLEARANCE,
    START_GRACE,
    Obstacle,
    Wall,
    _integer,
    _num,
    _off_walls,
    _place_walls,
    _symmetric,
    _uniform,
    _wall,
    aisle_spans,
    aisle_walls,
    goal_clearance,
    start_clearance,
)
from fpmpc.sim.motion import WaypointsMotion

# --------------------------------------------------------------------------- CrowdNav layouts

HUMAN_RADIUS = 0.3  # [m] CrowdNav's human radius
HUMAN_SPEED = ROBOT.speed  # [m/s] preferred speed: the robot's, as CrowdNav's humans and robot share v_pref
DISCOMFORT = 0.2  # [m] CrowdNav's discomfort distance: least surface gap of two starts (or goals)
CIRCLE_NOISE = 0.5  # [m] largest shift of a start on the circle, per axis (CrowdNav: 0.5 v_pref s)
SQUARE_SIDE = 1.25  # [-] side of the square, as a fraction of the length (CrowdNav: 10 m for 8 m)

# --------------------------------------------------------------------------- factory aisle

AISLE_WIDTH: tuple[float, float] = (2.5, 3.5)  # [m] free width between the walls' surfaces
AISLE_WALL_THICKNESS = 0.2  # [m]
AISLE_OVERHANG = 1.0  # [m] the walls run this far before the start and after the goal
AISLE_EXIT = 1.5  # [m] workers walk to this far beyond the walls' ends (out of the aisle)
WORKERS = (4, 8)  # [-] workers per scenario
WORKER_RADIUS = 0.25  # [m]
WORKER_SPEED: tuple[float, float] = (0.6, 1.2)  # [m/s] preferred walking speed
WORKER_WALL_GAP = 0.15  # [m] least surface gap between a worker's lane and a wall
WORKER_HEAD_ON = 0.5  # [-] probability that a worker walks against the robot (-x)
WORKER_X: tuple[float, float] = (0.1, 1.0)  # [-] a worker's start x, as a fraction of the length
STATION = 0.4  # [-] probability that a worker stops at a station on its way
STATION_GAP = 0.1  # [m] surface gap between a worker at a station and the wall beside it
STATION_DWELL: tuple[float, float] = (3.0, 10.0)  # [s] time at the station
FORKLIFT = 0.5  # [-] probability of a forklift coming head-on at a constant velocity
FORKLIFT_RADIUS = 0.5  # [m]
FORKLIFT_SPEED: tuple[float, float] = (0.3, 0.6)  # [m/s]
FORKLIFT_START: tuple[float, float] = (1.0, 6.0)  # [m] how far beyond the goal it starts
FORKLIFT_WALL_GAP = 0.15  # [m] surface gap between the forklift and the wall it keeps to

# --------------------------------------------------------------------------- factory aisle, invisible

BLIND_AISLE_WIDTH: tuple[float, float] = (2.4, 3.4)  # [m] free width between the walls' surfaces
BLIND_AISLE_BEHIND = 8.0  # [m] the walls run this far behind the start (overtakers come from there)
BLIND_AISLE_AHEAD = 8.0  # [m] ... and this far beyond the goal (oncoming workers come from there)
CROSS_AISLES = (1, 2)  # [-] cross aisles per scenario
CROSS_AISLE_X: tuple[float, float] = (0.2, 0.85)  # [-] where a cross aisle meets the aisle, fraction
CROSS_AISLE_WIDTH: tuple[float, float] = (1.6, 2.4)  # [m] free width of a cross aisle
CROSS_AISLE_APART = 1.5  # [m] least wall length between two cross aisles' openings
CROSS_AISLE_REACH = 5.0  # [m] how far a cross aisle's walls run out from the aisle's walls
BLIND_WORKERS = (4, 8)  # [-] workers per scenario
BLIND_WORKER_SPEED: tuple[float, float] = (0.8, 1.4)  # [m/s] walking speed
BLIND_KINDS = ("oncoming", "overtaking", "crossing")  # what a worker does, drawn with ...
BLIND_KIND_WEIGHTS = (0.35, 0.4, 0.25)  # [-] ... these probabilities
OVERTAKER_START: tuple[float, float] = (1.5, 7.5)  # [m] how far behind the start an overtaker starts
ONCOMING_START: tuple[float, float] = (0.3, 1.5)  # [-] an oncoming worker's start x, fraction of length
CROSSING_OFFSET = 3.0  # [s] largest |crosser's - straight robot's time| at the cross aisle
BLIND_STATION = 0.4  # [-] probability that an oncoming or overtaking worker stops at a station


def _reactive(kind: str, x: float, y: float, goals: list[tuple[float, float]], speed: float,
              radius: float, sees: bool, dwell: float = 0.0, moving: bool = False) -> Obstacle:
    gx, gy = goals[0]
    d = math.hypot(gx - x, gy - y)
    vx, vy = ((gx - x) / d * speed, (gy - y) / d * speed) if moving and d > 0.0 else (0.0, 0.0)
    return {"position": [_num(x), _num(y)], "velocity": [_num(vx), _num(vy)], "radius": _num(radius),
            "motion": {"type": kind, "goals": [[_num(a), _num(b)] for a, b in goals], "speed": _num(speed),
                       "sees_robot": sees, "dwell": _num(dwell), "loop": False}}


def _walk_velocity(o: Obstacle) -> tuple[float, float]:
    (x, y), (gx, gy) = o["position"], o["motion"]["goals"][0]
    d = math.hypot(gx - x, gy - y)
    s = o["motion"]["speed"]
    return ((gx - x) / d * s, (gy - y) / d * s) if d > 0.0 else (0.0, 0.0)


def _clear_reactive(o: Obstacle, length: float) -> bool:
    """The generator's start and goal rules, the human walking straight to its first goal, and
    every goal of it clear of the robot's start and goal."""
    walking = {**o, "velocity": list(_walk_velocity(o))}
    if not (start_clearance(walking, START_GRACE) > START_CLEARANCE
            and start_clearance(o, 0.0) > START_CLEARANCE
            and goal_clearance(o, length) > GOAL_CLEARANCE):
        return False
    for g in o["motion"]["goals"]:
        at_goal = {"position": g, "radius": o["radius"]}
        if not (start_clearance(at_goal) > START_CLEARANCE
                and goal_clearance(at_goal, length) > GOAL_CLEARANCE):
            return False
    return True


def _goals_apart(a: Obstacle, b: Obstacle) -> bool:
    (ax, ay), (bx, by) = a["motion"]["goals"][-1], b["motion"]["goals"][-1]
    return math.hypot(ax - bx, ay - by) - a["radius"] - b["radius"] >= DISCOMFORT


Draw = Callable[[np.random.Generator], Obstacle]


def _place(rng: np.random.Generator, draw: Draw, placed: list[Obstacle], length: float, what: str,
           walls: list[Wall] | None = None, gap: float = SEPARATION, goals_apart: bool = False) -> None:
    """Append ``draw(rng)`` to ``placed`` once it is clear of the start, the goal, the walls and the
    others (surface gap ``gap``; with ``goals_apart``, CrowdNav's rule for the goals too)."""
    for _ in range(MAX_ATTEMPTS):
        o = draw(rng)
        motion = o.get("motion") or {}
        clear = (_clear_reactive if "goals" in motion else _waypoints_clear if "points" in motion
                 else _fixed_clear)
        if (clear(o, length)
                and all(_gap(o, p) >= gap for p in placed)
                and (not goals_apart or all(_goals_apart(o, p) for p in placed))
                and _off_walls(o, walls or [])):
            placed.append(o)
            return
    raise ScenarioError(f"length: cannot place {what} clear of the start, the goal and the others in "
                        f"{MAX_ATTEMPTS} attempts with length {length:g} m")


def _waypoints_clear(o: Obstacle, length: float) -> bool:
    """The generator's start rule along the worker's waypoints over the first ``START_GRACE``
    (sampled every 0.05 s), the goal rule at t = 0, and no station near the start or goal."""
    points = np.array(o["motion"]["points"], dtype=float)
    walked = WaypointsMotion(points).position(np.arange(0.0, START_GRACE + 1e-9, 0.05))
    if any(start_clearance({"position": at, "radius": o["radius"]}) <= START_CLEARANCE for at in walked):
        return False
    stops = [p for a, p in itertools.pairwise(points) if a[1] == p[1] and a[2] == p[2]]
    return goal_clearance(o, length) > GOAL_CLEARANCE and all(
        start_clearance({"position": [p[1], p[2]], "radius": o["radius"]}) > START_CLEARANCE
        and goal_clearance({"position": [p[1], p[2]], "radius": o["radius"]}, length) > GOAL_CLEARANCE
        for p in stops)


def _fixed_clear(o: Obstacle, length: float) -> bool:
    return start_clearance(o, START_GRACE) > START_CLEARANCE and goal_clearance(o, length) > GOAL_CLEARANCE


def _gap(a: Obstacle, b: Obstacle) -> float:
    (ax, ay), (bx, by) = a["position"], b["position"]
    return math.hypot(ax - bx, ay - by) - a["radius"] - b["radius"]


def _crossing(layout: str, n: int, sees: bool) -> Callable[[np.random.Generator, float], tuple[list, str]]:
    def build(rng: np.random.Generator, length: float) -> tuple[list[Obstacle], str]:
        cx = START[0] + 0.5 * length

        def human(rng: np.random.Generator) -> Obstacle:
            if layout == "circle_crossing":
                angle = float(rng.uniform(0.0, 2.0 * math.pi))
                radius = 0.5 * length
                x = cx + radius * math.cos(angle) + _symmetric(rng, CIRCLE_NOISE)
                y = radius * math.sin(angle) + _symmetric(rng, CIRCLE_NOISE)
                gx, gy = 2.0 * cx - x, -y
            else:
                half = 0.5 * SQUARE_SIDE * length
                side = 1.0 if rng.random() < 0.5 else -1.0
                x, y = cx + _symmetric(rng, half), side * _uniform(rng, (0.0, half))
                gx, gy = cx + _symmetric(rng, half), -side * _uniform(rng, (0.0, half))
            return _reactive("orca", x, y, [(gx, gy)], HUMAN_SPEED, HUMAN_RADIUS, sees)

        placed: list[Obstacle] = []
        for _ in range(n):
            _place(rng, human, placed, length, "a human", gap=DISCOMFORT, goals_apart=True)
        what = "circle" if layout == "circle_crossing" else "square"
        return placed, (f"{n} ORCA humans crossing a {what} to the opposite side, the robot "
                        f"{'visible' if sees else 'invisible'} to them")

    return build


def _factory_aisle(rng: np.random.Generator, length: float) -> tuple[list[Obstacle], list[Wall], str]:
    thickness = AISLE_WALL_THICKNESS
    chosen: dict[str, float] = {}

    def aisle(rng: np.random.Generator) -> list[Wall]:
        width = _uniform(rng, AISLE_WIDTH)
        y_wall = 0.5 * (width + thickness)
        chosen["width"] = width
        x0, x1 = START[0] - AISLE_OVERHANG, length + AISLE_OVERHANG
        return [_wall(x0, side * y_wall, x1, side * y_wall, thickness) for side in (1.0, -1.0)]

    walls = _place_walls(rng, aisle, length, "the aisle walls")
    half = 0.5 * chosen["width"]
    exits = (START[0] - AISLE_OVERHANG - AISLE_EXIT, length + AISLE_OVERHANG + AISLE_EXIT)
    stations = [0]

    def worker(rng: np.random.Generator) -> Obstacle:
        r = WORKER_RADIUS
        speed = _uniform(rng, WORKER_SPEED)
        head_on = rng.random() < WORKER_HEAD_ON
        x = _uniform(rng, WORKER_X) * length
        y = _symmetric(rng, half - r - WORKER_WALL_GAP)
        end = (exits[0] if head_on else exits[1], y)
        goals, dwell = [end], 0.0
        if rng.random() < STATION:
            side = 1.0 if rng.random() < 0.5 else -1.0
            sx = _uniform(rng, (min(x, end[0]), max(x, end[0])))
            sx = min(max(sx, START[0]), length)  # inside the aisle
            goals = [(sx, side * (half - r - STATION_GAP)), end]
            dwell = _uniform(rng, STATION_DWELL)
        return _reactive("social_force", x, y, goals, speed, r, True, dwell, moving=True)

    placed: list[Obstacle] = []
    n = _integer(rng, WORKERS)
    for _ in range(n):
        _place(rng, worker, placed, length, "a worker", walls)
    stations[0] = sum(len(o["motion"]["goals"]) > 1 for o in placed)
    what = (f"an aisle of free width {chosen['width']:.3f} m, {n} social-force workers walking along it, "
            f"{stations[0]} stopping at a station")
    if rng.random() < FORKLIFT:
        def forklift(rng: np.random.Generator) -> Obstacle:
            r = FORKLIFT_RADIUS
            side = 1.0 if rng.random() < 0.5 else -1.0
            speed = _uniform(rng, FORKLIFT_SPEED)
            x = length + _uniform(rng, FORKLIFT_START)
            y = side * (half - r - FORKLIFT_WALL_GAP)
            return {"position": [_num(x), _num(y)], "velocity": [_num(-speed), 0.0], "radius": _num(r)}

        _place(rng, forklift, placed, length, "the forklift", walls)
        what += f", and obstacles[{n}] a forklift coming head-on at a constant velocity"
    return placed, walls, what


def _walk(points: list[tuple[float, float]], speed: float, dwell_at: int | None = None,
          dwell: float = 0.0) -> list[list[float]]:
    """Waypoints ``[t, x, y]`` through ``points`` at ``speed`` [m/s], from t = 0, standing ``dwell``
    [s] at point ``dwell_at``."""
    out, t = [[0.0, _num(points[0][0]), _num(points[0][1])]], 0.0
    for k in range(1, len(points)):
        (ax, ay), (bx, by) = points[k - 1], points[k]
        t += math.hypot(bx - ax, by - ay) / speed
        out.append([_num(t), _num(bx), _num(by)])
        if k == dwell_at:
            t += dwell
            out.append([_num(t), _num(bx), _num(by)])
    return out


def _factory_aisle_invisible(rng: np.random.Generator, length: float
                             ) -> tuple[list[Obstacle], list[Wall], str]:
    thickness = AISLE_WALL_THICKNESS
    chosen: dict[str, Any] = {}

    def aisles(rng: np.random.Generator) -> list[Wall]:
        width = _uniform(rng, BLIND_AISLE_WIDTH)
        half = 0.5 * width
        y_wall = half + 0.5 * thickness
        n = _integer(rng, CROSS_AISLES)
        room = (CROSS_AISLE_X[1] - CROSS_AISLE_X[0]) * length  # [m] where openings may be
        n = min(n, max(1, int((room + CROSS_AISLE_APART) // (CROSS_AISLE_WIDTH[1] + thickness
                                                             + CROSS_AISLE_APART))))
        x0, x1 = START[0] - BLIND_AISLE_BEHIND, length + BLIND_AISLE_AHEAD
        for _ in range(MAX_ATTEMPTS):  # openings at least CROSS_AISLE_APART of wall apart
            crossings = sorted((_uniform(rng, CROSS_AISLE_X) * length, _uniform(rng, CROSS_AISLE_WIDTH))
                               for _ in range(n))
            if all(b - a >= CROSS_AISLE_APART for a, b in aisle_spans(x0, x1, thickness, crossings)):
                break
        else:
            raise ScenarioError(f"length: cannot place {n} cross aisles {CROSS_AISLE_APART} m apart in "
                                f"{MAX_ATTEMPTS} attempts with length {length:g} m")
        walls = aisle_walls(x0, x1, y_wall, thickness, crossings)
        for xc, w in crossings:  # the cross aisle's own walls, out from the openings' edges
            for edge in (xc - 0.5 * (w + thickness), xc + 0.5 * (w + thickness)):
                walls += [_wall(edge, side * y_wall, edge, side * (y_wall + CROSS_AISLE_REACH), thickness)
                          for side in (1.0, -1.0)]
        chosen.update(width=width, crossings=crossings)
        return walls

    walls = _place_walls(rng, aisles, length, "the aisle and its cross aisles")
    half, crossings = 0.5 * chosen["width"], chosen["crossings"]
    r = WORKER_RADIUS
    lane = half - r - WORKER_WALL_GAP  # [m] largest |y| of a worker walking along the aisle

    def worker(rng: np.random.Generator) -> Obstacle:
        kind = BLIND_KINDS[int(rng.choice(len(BLIND_KINDS), p=BLIND_KIND_WEIGHTS))]
        speed = _uniform(rng, BLIND_WORKER_SPEED)
        if kind == "crossing":
            xc, w = crossings[int(rng.integers(len(crossings)))]
            x = xc + _symmetric(rng, 0.5 * w - r - WORKER_WALL_GAP)
            side = 1.0 if rng.random() < 0.5 else -1.0  # +1: from the robot's left
            far = half + CROSS_AISLE_REACH
            # timed to cross the aisle's centre line near when a straight-driving robot gets there
            t_c = max((x - START[0]) / ROBOT.speed + _symmetric(rng, CROSSING_OFFSET), 0.0)
            y0 = side * min(speed * t_c, far)
            points = _walk([(x, y0), (x, -side * far)], speed)
        else:
            y = _symmetric(rng, lane)
            if kind == "overtaking":
                x, end = START[0] - _uniform(rng, OVERTAKER_START), length + BLIND_AISLE_AHEAD
            else:
                # inside the aisle's far end, however long the aisle
                x = min(_uniform(rng, ONCOMING_START) * length, length + BLIND_AISLE_AHEAD - r)
                end = START[0] - BLIND_AISLE_BEHIND
            if rng.random() < BLIND_STATION:
                sx = _uniform(rng, (min(x, end), max(x, end)))
                sx = min(max(sx, START[0] + 1.0), length - 1.0)  # a station inside the aisle
                sy = (1.0 if rng.random() < 0.5 else -1.0) * (half - r - STATION_GAP)
                points = _walk([(x, y), (sx, sy), (end, sy)], speed, 1, _uniform(rng, STATION_DWELL))
            else:
                points = _walk([(x, y), (end, y)], speed)
        motion = {"type": "waypoints", "points": points}
        return {"position": points[0][1:], "radius": _num(r), "motion": motion}

    placed: list[Obstacle] = []
    n = _integer(rng, BLIND_WORKERS)
    for _ in range(n):
        _place(rng, worker, placed, length, "a worker", walls)
    counts = dict.fromkeys(BLIND_KINDS, 0)
    for o in placed:  # crossers keep their x; the others walk along +x (overtaking) or -x
        (_, xa, _), (_, xb, _) = o["motion"]["points"][0], o["motion"]["points"][-1]
        counts["crossing" if xa == xb else "overtaking" if xb > xa else "oncoming"] += 1
    stations = sum(len(o["motion"]["points"]) > 2 for o in placed)
    where = ", ".join(f"{xc:.2f}" for xc, _ in crossings)
    what = (f"an aisle of free width {chosen['width']:.3f} m with cross aisles at x = {where} m, {n} workers "
            f"who do not see the robot ({counts['oncoming']} oncoming, {counts['overtaking']} overtaking, "
            f"{counts['crossing']} crossing), {stations} stopping at a station")
    return placed, walls, what


def _no_walls(build: Callable[[np.random.Generator, float], tuple[list[Obstacle], str]]
              ) -> Callable[[np.random.Generator, float], tuple[list[Obstacle], list[Wall], str]]:
    def with_walls(rng: np.random.Generator, length: float) -> tuple[list[Obstacle], list[Wall], str]:
        obstacles, what = build(rng, length)
        return obstacles, [], what

    return with_walls


REACTIVE_BUILDERS.update(
    {f"{layout}_{n}_{vis}": _no_walls(_crossing(layout, n, sees))
     for layout in CROWDNAV_LAYOUTS for n in CROWDNAV_HUMANS for vis, sees in CROWDNAV_VISIBILITY.items()},
    factory_aisle=_factory_aisle, factory_aisle_invisible=_factory_aisle_invisible)
