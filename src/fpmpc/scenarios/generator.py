"""Families of generated scenarios, for campaigns beyond the paper's two cases.

:func:`generate` returns schema-v1 mappings (see :mod:`fpmpc.scenarios.scenario`) of one family;
:func:`write_scenarios` writes them as YAML files, one per scenario. Every family shares the same
frame: the robot starts at the origin facing +x (``theta_r = theta_t = 0``) and the goal lies
``length`` metres along +x. What the families put between them is described in :data:`FAMILIES`
and, with the distributions, in ``docs/scenarios.md``.

Two rules hold for every scenario:

- **Start and goal are clear at t = 0.** No obstacle is within ``half-diagonal + radius +
  START_CLEARANCE`` of the start (so it cannot touch the robot's rectangle, whatever its attitude),
  and none comes that close during the first ``START_GRACE`` seconds either (a mover must not be
  about to hit a robot that has had no time to react); none is within ``radius + goal tolerance +
  GOAL_CLEARANCE`` of the goal. Walls (``walls`` key, capsules of half their thickness) keep the
  same distances from the start and the goal, and no obstacle starts within ``SEPARATION`` of a
  wall. An obstacle (or a gap family's whole wall of circles, or a corridor's walls) that breaks
  the rule, or that overlaps an obstacle already placed, is drawn again from the same random
  stream, up to ``MAX_ATTEMPTS`` times, after which a :class:`~fpmpc.errors.ScenarioError` is
  raised.
- **Determinism.** Scenario ``i`` of ``(family, seed)`` is drawn from its own generator,
  ``numpy.random.default_rng([seed, family_stream, i])``, so it is the same for any ``count`` and
  on any machine with the same numpy random API.

Numbers are rounded to ``DECIMALS`` places *before* the checks, so the mapping returned, the file
written and the scenario loaded back are the same values.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fpmpc.errors import ScenarioError
from fpmpc.method.params import brief
from fpmpc.model.geometry import point_segment_distance
from fpmpc.model.robot import RobotSpec
from fpmpc.scenarios.scenario import SCHEMA_VERSION, scenario_from_dict

Obstacle = dict[str, Any]
Wall = dict[str, Any]
Range = tuple[float, float]

#: Family name -> one-line description. New families go at the end: a family's position is its
#: random stream id (``FAMILY_STREAMS``), so reordering would change every generated scenario.
FAMILIES: dict[str, str] = {
    "crossing": "movers crossing the straight start-goal path at 30-150 deg, timed to meet the robot",
    "head_on": "movers coming against the robot along or near the path",
    "overtaking": "slower movers ahead on or near the path, moving towards the goal",
    "gap": "a wall of static circles across the path with one gap narrower than the robot's width",
    "static": "random clutter of static circles between start and goal",
    "crowd": "many movers at random positions with random velocities",
    "corridor": "an aisle between two walls with people walking along it, one maybe crossing it",
}
FAMILY_STREAMS: dict[str, int] = {name: k for k, name in enumerate(FAMILIES)}
#: Families of reactive pedestrians (:mod:`fpmpc.scenarios.crowdnav`): the CrowdNav layouts with
#: 5, 10 and 20 humans, the robot visible or invisible to them, and a factory aisle. They are kept
#: apart from ``FAMILIES`` (the default campaign); their streams start at ``REACTIVE_STREAM``.
REACTIVE_STREAM = 100
CROWDNAV_LAYOUTS = ("circle_crossing", "square_crossing")
CROWDNAV_HUMANS = (5, 10, 20)  # [-] the families' numbers of humans
CROWDNAV_VISIBILITY = {"visible": True, "invisible": False}  # sees_robot of the humans
REACTIVE_FAMILIES: dict[str, str] = {
    **{f"{layout}_{n}_{vis}": f"CrowdNav {layout.replace('_', ' ')}: {n} ORCA humans, the robot {vis} to them"
       for layout in CROWDNAV_LAYOUTS for n in CROWDNAV_HUMANS for vis in CROWDNAV_VISIBILITY},
    "factory_aisle": "an aisle between walls, social-force workers walking both ways, some stopping at "
                     "stations, maybe a forklift",
    "factory_aisle_invisible": "an aisle with cross aisles, workers who do not see the robot coming "
                               "towards it, overtaking it, crossing at the openings, stopping at stations",
}

# --------------------------------------------------------------------------- common frame

ROBOT = RobotSpec()  # width 1.0 m, depth 0.4 m, speed 0.5 m/s (the schema's defaults)
START = (0.0, 0.0)  # [m] start position; theta_r = theta_t = 0 rad (facing the goal)
DEFAULT_LENGTH = 12.0  # [m] start-goal distance along +x
MIN_LENGTH = 5.0  # [m] shortest start-goal distance accepted (room for the clear zones)
MAX_LENGTH = 1000.0  # [m] longest start-goal distance accepted
GOAL_TOLERANCE = 0.3  # [m] goal reached within this distance
DURATION = 60.0  # [s] run length at the default length ...
DURATION_PER_DRIVE = 2.5  # [-] ... and at least this many straight-drive times (length / v_c)
OBSTACLE_RADIUS: Range = (0.2, 0.4)  # [m] radius of movers
STATIC_RADIUS: Range = (0.2, 0.5)  # [m] radius of static obstacles (static and gap families)
START_CLEARANCE = 0.3  # [m] free distance beyond (half-diagonal + radius) around the start ...
START_GRACE = 2.0  # [s] ... from t = 0 until this time, obstacles moving as the scenario says
GOAL_CLEARANCE = 0.3  # [m] free distance beyond (radius + goal tolerance) around the goal at t = 0
SEPARATION = 0.1  # [m] least surface gap between two obstacles, or an obstacle and a wall, at t = 0
MAX_ATTEMPTS = 1000  # [-] draws per obstacle (or per set of walls) before giving up
MAX_COUNT = 100_000  # [-] most scenarios per call
MAX_SEED = 2**63 - 1  # [-] largest seed
DECIMALS = 4  # [-] decimal places of every generated number

# --------------------------------------------------------------------------- crossing

CROSSING_MOVERS = (1, 3)  # [-] movers per scenario
CROSSING_SPEED: Range = (0.1, 0.6)  # [m/s]
CROSSING_ANGLE: Range = (30.0, 150.0)  # [deg] velocity to the path direction (+x); 90 = square
CROSSING_X: Range = (0.25, 0.8)  # [-] crossing point, as a fraction of the length
CROSSING_TIME_OFFSET = 1.0  # [s] largest |mover's - robot's straight-line arrival| at the crossing

# --------------------------------------------------------------------------- head-on

HEAD_ON_MOVERS = (1, 3)  # [-] movers per scenario
HEAD_ON_SPEED: Range = (0.1, 0.6)  # [m/s]
HEAD_ON_HEADING = 10.0  # [deg] largest deviation of the velocity from -x
HEAD_ON_MEET_X: Range = (0.3, 0.8)  # [-] where a straight-driving robot meets it, fraction of length
HEAD_ON_LATERAL = 0.5  # [m] largest |y| of the mover when it meets the robot

# --------------------------------------------------------------------------- overtaking

OVERTAKING_MOVERS = (1, 3)  # [-] movers per scenario
OVERTAKING_SPEED: Range = (0.05, 0.3)  # [m/s] below the robot's 0.5 m/s
OVERTAKING_HEADING = 10.0  # [deg] largest deviation of the velocity from +x
OVERTAKING_CATCH_X: Range = (0.35, 0.85)  # [-] where a straight-driving robot catches it, fraction
OVERTAKING_LATERAL = 0.5  # [m] largest |y| of the mover when the robot catches it

# --------------------------------------------------------------------------- gap

GAP_WIDTH: Range = (0.55, 0.95)  # [m] free width between the two jambs' surfaces
GAP_X: Range = (0.4, 0.6)  # [-] where the wall crosses the path, fraction of the length
GAP_CENTRE_OFFSET = 0.2  # [m] largest offset of the gap's centre from the path, along the wall
GAP_TILT = 15.0  # [deg] largest tilt of the wall from square to the path
GAP_WALL_EXTENT: Range = (4.0, 6.0)  # [m] wall length on each side of the gap, from its centre
GAP_CHINK: Range = (0.0, 0.1)  # [m] surface gap between neighbouring wall circles (< depth 0.4)

# --------------------------------------------------------------------------- static clutter

STATIC_COUNT = (3, 10)  # [-] circles per scenario
STATIC_X: Range = (0.15, 0.85)  # [-] x of the centres, fraction of the length
STATIC_Y = 2.0  # [m] largest |y| of the centres

# --------------------------------------------------------------------------- crowd

CROWD_COUNT = (5, 15)  # [-] movers per scenario
CROWD_SPEED: Range = (0.0, 0.5)  # [m/s], in a uniformly random direction
CROWD_X: Range = (0.0, 1.0)  # [-] x of the centres, fraction of the length
CROWD_Y = 3.0  # [m] largest |y| of the centres

# --------------------------------------------------------------------------- corridor

CORRIDOR_WIDTH: Range = (2.5, 3.5)  # [m] free width of the aisle, between the walls' surfaces
CORRIDOR_WALL_THICKNESS = 0.2  # [m] thickness of both walls (capsules of radius 0.1 m)
CORRIDOR_OVERHANG = 1.0  # [m] the walls run from this far before the start to this far after the goal
CORRIDOR_MOVERS = (2, 5)  # [-] people walking along the aisle
CORRIDOR_SPEED: Range = (0.2, 0.8)  # [m/s] walking speed (along the aisle, and of the crosser)
CORRIDOR_HEAD_ON = 0.5  # [-] probability that a mover walks against the robot (-x), else with it (+x)
CORRIDOR_MEET_X: Range = (0.25, 0.85)  # [-] where a straight-driving robot meets a mover, fraction
CORRIDOR_WALL_GAP = 0.15  # [m] least surface gap between a mover walking along the aisle and a wall
CORRIDOR_CROSSING = 0.5  # [-] probability of a cross aisle with one person crossing through it
CORRIDOR_OPENING_X: Range = (0.3, 0.7)  # [-] centre of the cross aisle, fraction of the length
CORRIDOR_OPENING: Range = (1.2, 2.0)  # [m] free width of the openings, between the wall ends' surfaces
CORRIDOR_TIME_OFFSET = 1.0  # [s] largest |crosser's - robot's straight-line arrival| at the path


# --------------------------------------------------------------------------- small helpers


def _num(x: float) -> float:
    """``x`` rounded to ``DECIMALS`` places, with ``-0.0`` written as ``0.0``."""
    return round(float(x), DECIMALS) + 0.0


def _obstacle(x: float, y: float, vx: float, vy: float, radius: float) -> Obstacle:
    return {"position": [_num(x), _num(y)], "velocity": [_num(vx), _num(vy)], "radius": _num(radius)}


def _wall(x0: float, y0: float, x1: float, y1: float, thickness: float) -> Wall:
    return {"from": [_num(x0), _num(y0)], "to": [_num(x1), _num(y1)], "thickness": _num(thickness)}


def _uniform(rng: np.random.Generator, bounds: Range) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _symmetric(rng: np.random.Generator, half: float) -> float:
    return float(rng.uniform(-half, half))


def _integer(rng: np.random.Generator, bounds: tuple[int, int]) -> int:
    return int(rng.integers(bounds[0], bounds[1] + 1))


def half_diagonal(robot: RobotSpec = ROBOT) -> float:
    """Half the rectangle's diagonal [m]: the farthest any part of the robot is from its centre."""
    return math.hypot(robot.half_width, robot.half_depth)


def start_clearance(obstacle: Obstacle, until: float = 0.0) -> float:
    """Least distance [m] from the obstacle to the circle covering the robot at the start, over
    ``0 <= t <= until`` [s] with the obstacle at constant velocity (the robot held at the start).

    A generated obstacle has more than ``START_CLEARANCE`` for ``until = START_GRACE``.
    """
    x, y = obstacle["position"][0] - START[0], obstacle["position"][1] - START[1]
    vx, vy = obstacle.get("velocity", (0.0, 0.0))
    speed2 = vx * vx + vy * vy
    t = min(max(-(x * vx + y * vy) / speed2, 0.0), until) if speed2 > 0.0 else 0.0
    return math.hypot(x + vx * t, y + vy * t) - half_diagonal() - obstacle["radius"]


def goal_clearance(obstacle: Obstacle, length: float) -> float:
    """Distance [m] from the obstacle at t = 0 to the goal circle (goal tolerance around the goal).

    ``GOAL_CLEARANCE`` is the least value a generated obstacle has (strictly more).
    """
    x, y = obstacle["position"]
    return math.hypot(x - length, y) - obstacle["radius"] - GOAL_TOLERANCE


def _segment_distance(point: tuple[float, float], wall: Wall) -> float:
    """Distance [m] from ``point`` to the wall's centre segment (its capsule's axis)."""
    return float(point_segment_distance(point, wall["from"], wall["to"]))


def wall_start_clearance(wall: Wall) -> float:
    """Distance [m] from the wall's surface to the circle covering the robot at the start.

    A generated wall has more than ``START_CLEARANCE``, so the rectangle clears it at any attitude.
    """
    return _segment_distance(START, wall) - 0.5 * wall["thickness"] - half_diagonal()


def wall_goal_clearance(wall: Wall, length: float) -> float:
    """Distance [m] from the wall's surface to the goal circle (goal tolerance around the goal).

    ``GOAL_CLEARANCE`` is the least value a generated wall has (strictly more).
    """
    return _segment_distance((length, 0.0), wall) - 0.5 * wall["thickness"] - GOAL_TOLERANCE


def wall_gap(obstacle: Obstacle, wall: Wall) -> float:
    """Surface gap [m] between the obstacle at t = 0 and the wall (negative: they overlap)."""
    x, y = obstacle["position"]
    return _segment_distance((x, y), wall) - obstacle["radius"] - 0.5 * wall["thickness"]


def _clear(obstacle: Obstacle, length: float) -> bool:
    return (
        start_clearance(obstacle, START_GRACE) > START_CLEARANCE
        and goal_clearance(obstacle, length) > GOAL_CLEARANCE
    )


def _apart(a: Obstacle, b: Obstacle) -> bool:
    (ax, ay), (bx, by) = a["position"], b["position"]
    return math.hypot(ax - bx, ay - by) - a["radius"] - b["radius"] >= SEPARATION


def _off_walls(obstacle: Obstacle, walls: list[Wall]) -> bool:
    return all(wall_gap(obstacle, w) >= SEPARATION for w in walls)


Draw = Callable[[np.random.Generator], list[Obstacle]]


def _place(
    rng: np.random.Generator,
    draw: Draw,
    placed: list[Obstacle],
    length: float,
    what: str,
    walls: list[Wall] | None = None,
) -> None:
    """Append ``draw(rng)`` to ``placed`` once it is clear of the start, the goal, ``placed`` and
    ``walls``."""
    for _ in range(MAX_ATTEMPTS):
        candidate = draw(rng)
        if (
            all(_clear(o, length) for o in candidate)
            and all(_apart(o, p) for o in candidate for p in placed)
            and all(_off_walls(o, walls or []) for o in candidate)
        ):
            placed.extend(candidate)
            return
    raise ScenarioError(
        f"length: cannot place {what} clear of the start and the goal (and of the other obstacles) "
        f"in {MAX_ATTEMPTS} attempts with length {length:g} m"
    )


DrawWalls = Callable[[np.random.Generator], list[Wall]]


def aisle_spans(x0: float, x1: float, thickness: float,
                openings: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The stretches ``(a, b)`` [m] along x of an aisle's wall from ``x0`` to ``x1`` that are left
    by ``openings`` (centre x, free width) [m], in order; each stretch ends half the wall's
    ``thickness`` short of an opening (the capsule's round end)."""
    edges = [x0]
    for xc, w in openings:
        edges += [xc - 0.5 * (w + thickness), xc + 0.5 * (w + thickness)]
    edges.append(x1)
    return list(zip(edges[0::2], edges[1::2], strict=True))


def aisle_walls(x0: float, x1: float, y_wall: float, thickness: float,
                openings: list[tuple[float, float]]) -> list[Wall]:
    """Both walls of an aisle along x, their centre lines at ``y = +-y_wall`` [m], cut by
    ``openings`` (:func:`aisle_spans`): the left wall's stretches, then the right's."""
    spans = aisle_spans(x0, x1, thickness, openings)
    return [_wall(a, side * y_wall, b, side * y_wall, thickness) for side in (1.0, -1.0) for a, b in spans]


def _place_walls(rng: np.random.Generator, draw: DrawWalls, length: float, what: str) -> list[Wall]:
    """``draw(rng)`` once all its walls are clear of the start and the goal."""
    for _ in range(MAX_ATTEMPTS):
        candidate = draw(rng)
        if all(wall_start_clearance(w) > START_CLEARANCE
               and wall_goal_clearance(w, length) > GOAL_CLEARANCE for w in candidate):
            return candidate
    raise ScenarioError(
        f"length: cannot place {what} clear of the start and the goal in {MAX_ATTEMPTS} attempts "
        f"with length {length:g} m"
    )


# --------------------------------------------------------------------------- the families


def _crossing(rng: np.random.Generator, length: float) -> tuple[list[Obstacle], str]:
    v_c = ROBOT.speed

    def mover(rng: np.random.Generator) -> list[Obstacle]:
        x_cross = _uniform(rng, CROSSING_X) * length
        angle = math.radians(_uniform(rng, CROSSING_ANGLE))
        side = 1.0 if rng.random() < 0.5 else -1.0  # +1: comes from y > 0 (the robot's left)
        speed = _uniform(rng, CROSSING_SPEED)
        t_cross = (x_cross - START[0]) / v_c + _symmetric(rng, CROSSING_TIME_OFFSET)
        vx, vy = speed * math.cos(angle), -side * speed * math.sin(angle)
        radius = _uniform(rng, OBSTACLE_RADIUS)
        return [_obstacle(x_cross - vx * t_cross, -vy * t_cross, vx, vy, radius)]

    placed: list[Obstacle] = []
    n = _integer(rng, CROSSING_MOVERS)
    for _ in range(n):
        _place(rng, mover, placed, length, "a crossing mover")
    return placed, f"{n} mover(s) crossing the straight path, timed to meet the robot there"


def _timed_movers(
    rng: np.random.Generator,
    length: float,
    speed: tuple[float, float],
    base_heading: float,
    heading: float,
    meet_x: tuple[float, float],
    lateral: float,
    movers: tuple[int, int],
    what: str,
) -> list[Obstacle]:
    """Movers placed so that a robot driving straight at ``v_c`` meets each one on its way.

    Each mover has a speed drawn from ``speed`` [m/s] and a heading ``base_heading`` [rad] plus up
    to ``heading`` [deg] either way; it is at ``(x_meet, y_meet)`` (``x_meet`` a fraction of the
    length drawn from ``meet_x``, ``|y_meet| <= lateral`` [m]) when the straight robot reaches
    ``x_meet``.
    """
    v_c = ROBOT.speed

    def mover(rng: np.random.Generator) -> list[Obstacle]:
        sp = _uniform(rng, speed)
        hd = base_heading + math.radians(_symmetric(rng, heading))
        vx, vy = sp * math.cos(hd), sp * math.sin(hd)
        x_meet = _uniform(rng, meet_x) * length
        y_meet = _symmetric(rng, lateral)
        t_meet = (x_meet - START[0]) / v_c
        radius = _uniform(rng, OBSTACLE_RADIUS)
        return [_obstacle(x_meet - vx * t_meet, y_meet - vy * t_meet, vx, vy, radius)]

    placed: list[Obstacle] = []
    for _ in range(_integer(rng, movers)):
        _place(rng, mover, placed, length, what)
    return placed


def _head_on(rng: np.random.Generator, length: float) -> tuple[list[Obstacle], str]:
    placed = _timed_movers(rng, length, HEAD_ON_SPEED, math.pi, HEAD_ON_HEADING, HEAD_ON_MEET_X,
                           HEAD_ON_LATERAL, HEAD_ON_MOVERS, "a head-on mover")
    return placed, f"{len(placed)} mover(s) coming head-on along or near the path"


def _overtaking(rng: np.random.Generator, length: float) -> tuple[list[Obstacle], str]:
    placed = _timed_movers(rng, length, OVERTAKING_SPEED, 0.0, OVERTAKING_HEADING,
                           OVERTAKING_CATCH_X, OVERTAKING_LATERAL, OVERTAKING_MOVERS,
                           "a slow mover ahead")
    return placed, f"{len(placed)} slower mover(s) ahead on or near the path, to be overtaken"


def _gap(rng: np.random.Generator, length: float) -> tuple[list[Obstacle], str]:
    chosen: dict[str, float] = {}

    def wall(rng: np.random.Generator) -> list[Obstacle]:
        width = _uniform(rng, GAP_WIDTH)
        x_wall = _uniform(rng, GAP_X) * length
        offset = _symmetric(rng, GAP_CENTRE_OFFSET)
        tilt = math.radians(_symmetric(rng, GAP_TILT))
        radius = _uniform(rng, STATIC_RADIUS)
        chink = _uniform(rng, GAP_CHINK)
        extents = (_uniform(rng, GAP_WALL_EXTENT), _uniform(rng, GAP_WALL_EXTENT))
        ux, uy = -math.sin(tilt), math.cos(tilt)  # unit vector along the wall (towards +y)
        gx, gy = x_wall + offset * ux, offset * uy  # the gap's centre, on the wall line
        pitch = 2.0 * radius + chink
        # The jambs (the two circles either side of the gap) first, then the rest outwards.
        jambs, rest = [], []
        for sign, extent in zip((1.0, -1.0), extents, strict=True):
            n = max(1, math.ceil((extent - 0.5 * width) / pitch))
            for k in range(n):
                s = sign * (0.5 * width + radius + k * pitch)
                (jambs if k == 0 else rest).append((gx + s * ux, gy + s * uy))
        chosen.update(width=width, x=x_wall, tilt=math.degrees(tilt))
        return [_obstacle(x, y, 0.0, 0.0, radius) for x, y in (*jambs, *rest)]

    placed: list[Obstacle] = []
    _place(rng, wall, placed, length, "the gap wall")
    return placed, (
        f"a wall of {len(placed)} static circles across the path at x = {chosen['x']:.2f} m "
        f"(tilt {chosen['tilt']:.1f} deg) with a gap of free width {chosen['width']:.3f} m "
        "between obstacles[0] and obstacles[1]"
    )


def _static(rng: np.random.Generator, length: float) -> tuple[list[Obstacle], str]:
    def circle(rng: np.random.Generator) -> list[Obstacle]:
        x = _uniform(rng, STATIC_X) * length
        y = _symmetric(rng, STATIC_Y)
        return [_obstacle(x, y, 0.0, 0.0, _uniform(rng, STATIC_RADIUS))]

    placed: list[Obstacle] = []
    n = _integer(rng, STATIC_COUNT)
    for _ in range(n):
        _place(rng, circle, placed, length, "a static circle")
    return placed, f"{n} static circles scattered between start and goal"


def _crowd(rng: np.random.Generator, length: float) -> tuple[list[Obstacle], str]:
    def mover(rng: np.random.Generator) -> list[Obstacle]:
        x = _uniform(rng, CROWD_X) * length
        y = _symmetric(rng, CROWD_Y)
        speed = _uniform(rng, CROWD_SPEED)
        direction = float(rng.uniform(0.0, 2.0 * math.pi))
        radius = _uniform(rng, OBSTACLE_RADIUS)
        return [_obstacle(x, y, speed * math.cos(direction), speed * math.sin(direction), radius)]

    placed: list[Obstacle] = []
    n = _integer(rng, CROWD_COUNT)
    for _ in range(n):
        _place(rng, mover, placed, length, "a crowd mover")
    return placed, f"{n} movers at random positions with random velocities"


def _corridor(rng: np.random.Generator, length: float) -> tuple[list[Obstacle], list[Wall], str]:
    v_c = ROBOT.speed
    thickness = CORRIDOR_WALL_THICKNESS
    chosen: dict[str, Any] = {}

    def aisle(rng: np.random.Generator) -> list[Wall]:
        width = _uniform(rng, CORRIDOR_WIDTH)
        crossing = bool(rng.random() < CORRIDOR_CROSSING)
        x_open = _uniform(rng, CORRIDOR_OPENING_X) * length if crossing else 0.0
        opening = _uniform(rng, CORRIDOR_OPENING) if crossing else 0.0
        y_wall = 0.5 * (width + thickness)  # the walls' centre lines, both sides of the path
        x0, x1 = START[0] - CORRIDOR_OVERHANG, length + CORRIDOR_OVERHANG
        chosen.update(width=width, crossing=crossing, x_open=x_open, opening=opening)
        return aisle_walls(x0, x1, y_wall, thickness, [(x_open, opening)] if crossing else [])

    walls = _place_walls(rng, aisle, length, "the corridor walls")
    half = 0.5 * chosen["width"]

    def walker(rng: np.random.Generator) -> list[Obstacle]:
        sp = _uniform(rng, CORRIDOR_SPEED)
        vx = -sp if rng.random() < CORRIDOR_HEAD_ON else sp
        radius = _uniform(rng, OBSTACLE_RADIUS)
        x_meet = _uniform(rng, CORRIDOR_MEET_X) * length
        y = _symmetric(rng, half - radius - CORRIDOR_WALL_GAP)  # stays in the aisle (vy = 0)
        t_meet = (x_meet - START[0]) / v_c
        return [_obstacle(x_meet - vx * t_meet, y, vx, 0.0, radius)]

    placed: list[Obstacle] = []
    n = _integer(rng, CORRIDOR_MOVERS)
    for _ in range(n):
        _place(rng, walker, placed, length, "a mover in the aisle", walls)
    head_on = sum(o["velocity"][0] < 0.0 for o in placed)
    what = (f"an aisle of free width {chosen['width']:.3f} m between walls at y = +-"
            f"{half + 0.5 * thickness:.3f} m, {n} mover(s) walking along it ({head_on} head-on, "
            f"{n - head_on} the same way)")
    if chosen["crossing"]:
        x_open = chosen["x_open"]

        def crosser(rng: np.random.Generator) -> list[Obstacle]:
            side = 1.0 if rng.random() < 0.5 else -1.0  # +1: comes from y > 0 (the robot's left)
            vy = -side * _uniform(rng, CORRIDOR_SPEED)
            t_cross = (x_open - START[0]) / v_c + _symmetric(rng, CORRIDOR_TIME_OFFSET)
            radius = _uniform(rng, OBSTACLE_RADIUS)
            return [_obstacle(x_open, -vy * t_cross, 0.0, vy, radius)]

        _place(rng, crosser, placed, length, "the mover crossing the aisle", walls)
        what += (f", and obstacles[{n}] crossing it through a cross aisle at x = {x_open:.2f} m "
                 f"(openings {chosen['opening']:.3f} m wide)")
    return placed, walls, what


Builder = Callable[[np.random.Generator, float], tuple[list[Obstacle], str]]
WallsBuilder = Callable[[np.random.Generator, float], tuple[list[Obstacle], list[Wall], str]]

#: Families without walls; the families with walls are in ``_WALL_BUILDERS``.
_BUILDERS: dict[str, Builder] = {
    "crossing": _crossing,
    "head_on": _head_on,
    "overtaking": _overtaking,
    "gap": _gap,
    "static": _static,
    "crowd": _crowd,
}
_WALL_BUILDERS: dict[str, WallsBuilder] = {
    "corridor": _corridor,
}
#: Builders of ``REACTIVE_FAMILIES``, by name. :mod:`fpmpc.scenarios.crowdnav` builds on this module
#: and registers them here when it is imported, which the package does (``fpmpc.scenarios``).
REACTIVE_BUILDERS: dict[str, WallsBuilder] = {}


# --------------------------------------------------------------------------- the API


def _check_family(family: Any) -> str:
    if isinstance(family, str) and (family in FAMILIES or family in REACTIVE_FAMILIES):
        return family
    names = [*FAMILIES, *REACTIVE_FAMILIES]
    close = difflib.get_close_matches(family[:100] if isinstance(family, str) else "", names, n=1, cutoff=0.5)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ScenarioError(f"family: unknown family {brief(family)}{hint} (families: {', '.join(names)})")


def _check_int(name: str, value: Any, low: int, high: int | None) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ScenarioError(f"{name}: expected an integer (got {type(value).__name__} {brief(value)})")
    if value < low or (high is not None and value > high):
        bound = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ScenarioError(f"{name}: must be {bound} (got {brief(int(value))})")
    return int(value)


def _check_length(length: Any) -> float:
    if isinstance(length, bool) or not isinstance(length, int | float | np.integer | np.floating):
        raise ScenarioError(f"length: expected a number (got {type(length).__name__} {brief(length)})")
    if not (MIN_LENGTH <= length <= MAX_LENGTH and math.isfinite(length)):
        raise ScenarioError(f"length: must be in [{MIN_LENGTH:g}, {MAX_LENGTH:g}] m (got {brief(length)})")
    return float(length)


def scenario_name(family: str, seed: int, index: int) -> str:
    """The name (and file stem) of scenario ``index`` of ``(family, seed)``, e.g. ``crossing-s7-003``."""
    return f"{family}-s{seed}-{index:03d}"


def _one(family: str, seed: int, index: int, length: float) -> dict[str, Any]:
    walls: list[Wall] = []
    if family in REACTIVE_FAMILIES:
        rng = np.random.default_rng([seed, REACTIVE_STREAM + list(REACTIVE_FAMILIES).index(family), index])
        obstacles, walls, what = REACTIVE_BUILDERS[family](rng, length)
    else:
        rng = np.random.default_rng([seed, FAMILY_STREAMS[family], index])
        if family in _WALL_BUILDERS:
            obstacles, walls, what = _WALL_BUILDERS[family](rng, length)
        else:
            obstacles, what = _BUILDERS[family](rng, length)
    duration = max(DURATION, DURATION_PER_DRIVE * length / ROBOT.speed)
    return {
        "version": SCHEMA_VERSION,
        "name": scenario_name(family, seed, index),
        "description": f"generated: family {family}, seed {seed}, index {index}: {what}",
        "robot": {"width": ROBOT.width, "depth": ROBOT.depth, "speed": ROBOT.speed},
        "start": {"position": [START[0], START[1]], "theta_r": 0.0, "theta_t": 0.0},
        "goal": {"position": [_num(length), 0.0], "tolerance": GOAL_TOLERANCE},
        "obstacles": obstacles,
        **({"walls": walls} if walls else {}),
        "duration": _num(duration),
        "controller": {},
    }


def generate(family: str, count: int, seed: int, length: float = DEFAULT_LENGTH) -> list[dict[str, Any]]:
    """``count`` schema-v1 scenario mappings of ``family`` for ``seed`` (see :data:`FAMILIES`).

    Scenario ``i`` depends only on ``(family, seed, i, length)``, not on ``count``. ``seed`` is an
    integer in ``[0, MAX_SEED]`` and ``length`` the start-goal distance [m] in ``[MIN_LENGTH, MAX_LENGTH]``.
    Each mapping is validated with :func:`~fpmpc.scenarios.scenario.scenario_from_dict`. Raises
    :class:`~fpmpc.errors.ScenarioError` naming the offending argument.
    """
    family = _check_family(family)
    count = _check_int("count", count, 1, MAX_COUNT)
    seed = _check_int("seed", seed, 0, MAX_SEED)
    length = _check_length(length)
    out = []
    for index in range(count):
        mapping = _one(family, seed, index, length)
        scenario_from_dict(mapping, source=mapping["name"])  # raises on any failure
        out.append(mapping)
    return out


def scenario_yaml(mapping: dict[str, Any]) -> str:
    """The text of a generated scenario's file: a comment line, then the YAML mapping."""
    body = yaml.safe_dump(mapping, sort_keys=False, default_flow_style=None, width=4096)
    return (f"# Generated by fpmpc.scenarios.generator (schema version {SCHEMA_VERSION}); "
            f"see docs/scenarios.md.\n{body}")


def write_scenarios(
    family: str, count: int, seed: int, out: Path, length: float = DEFAULT_LENGTH
) -> list[Path]:
    """Generate ``count`` scenarios (see :func:`generate`) and write ``out/<name>.yaml`` for each.

    ``out`` is created if needed; existing files of the same names are replaced. Everything is
    generated and validated before the first file is written. Returns the paths in index order.
    """
    return write_mappings(generate(family, count, seed, length), out)


def write_mappings(mappings: list[dict[str, Any]], out: Path) -> list[Path]:
    """Write each scenario mapping as ``out/<name>.yaml`` (:func:`scenario_yaml`), creating
    ``out`` if needed; returns the paths in order."""
    out = Path(out)
    paths = []
    try:
        out.mkdir(parents=True, exist_ok=True)
        for mapping in mappings:
            path = out / f"{mapping['name']}.yaml"
            path.write_text(scenario_yaml(mapping), encoding="utf-8")
            paths.append(path)
    except OSError as exc:
        raise ScenarioError(f"out: cannot write to {out}: {exc.strerror or exc}") from None
    return paths

