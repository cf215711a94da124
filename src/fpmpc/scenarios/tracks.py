"""Scenarios from recorded pedestrian tracks (ETH/UCY format): real people as obstacles.

A track file has one row per person and frame, ``frame person_id x y`` (whitespace-separated;
blank lines and ``#`` comments are skipped), positions in metres. Consecutive rows of one person
are :data:`FRAME_STEP` frame numbers apart, and that step lasts ``frame_period`` seconds (0.4 s by
default). :func:`read_tracks` parses a file into :class:`Tracks`; :func:`scenarios_from_tracks`
cuts scenarios out of them:

- a time window of ``window`` seconds (:data:`WINDOW`), its start uniform over the recording;
- every person seen in the window becomes a ``waypoints`` obstacle of radius :data:`PERSON_RADIUS`
  through their rows. The schema's waypoint motion starts at t = 0 and stands still after its last
  point, so the points are extended: a person first seen after the window's start walks there at
  their first velocity (back-extrapolated to t = 0), and a person last seen before the scenario's
  end walks on at their last velocity until then. A person with one row stands still;
- the robot crosses the busy part of the scene: its path of :data:`PATH_LENGTH` metres is centred on
  the densest :data:`DENSITY_CELL` cell of the window's rows (counts smoothed over the 3 x 3 cells
  around it) and points in a random direction; the start pose faces the goal;
- the start is clear: every person's surface stays more than :data:`START_CLEARANCE` from the
  circle covering the robot (half its diagonal) from t = 0 to :data:`START_GRACE`; the goal circle
  is not inside anyone at t = 0. A draw that breaks these is drawn again (direction, then window);
- at most ``max_obstacles`` people (an observation's limit, ``MAX_OBSTACLES``): when more are seen,
  the ones whose path comes nearest the robot's start-goal segment are kept, and the description
  says how many were left out.

Scenario ``i`` of a recording and seed is drawn from ``numpy.random.default_rng([seed, stream, i])``
with the recording's own stream, so the same file and seed give the same scenarios byte for byte.
The recorded families (:data:`RECORDED_FAMILIES`) read the files shipped in ``data/pedestrians/``.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fpmpc.errors import ScenarioError
from fpmpc.method.params import brief
from fpmpc.model.geometry import point_segment_distance
from fpmpc.model.obstacles import MAX_OBSTACLES
from fpmpc.model.robot import RobotSpec
from fpmpc.scenarios.scenario import MAX_FILE_BYTES, SCHEMA_VERSION, scenario_from_dict

F = NDArray[np.float64]

FRAME_STEP = 10  # [frames] frame numbers between consecutive rows of one person
FRAME_PERIOD = 0.4  # [s] duration of FRAME_STEP frames (ETH/UCY: 10 frames = 0.4 s)
WINDOW = 60.0  # [s] length of the recording a scenario replays
PERSON_RADIUS = 0.25  # [m] radius of the disc standing for one person
PATH_LENGTH = 10.0  # [m] start-goal distance
GOAL_TOLERANCE = 0.3  # [m] goal reached within this distance
START_CLEARANCE = 1.0  # [m] least surface gap between anyone and the robot's covering circle ...
START_GRACE = 2.0  # [s] ... from t = 0 to this time
GRACE_STEP = 0.1  # [s] time step of the start-clearance check
GOAL_CLEARANCE = 0.0  # [m] least surface gap between anyone and the goal circle at t = 0
DENSITY_CELL = 1.0  # [m] cell of the histogram that finds the busiest place of a window
DIRECTION_ATTEMPTS = 50  # [-] directions drawn per window before another window is drawn
WINDOW_ATTEMPTS = 50  # [-] windows drawn before giving up
MAX_COUNT = 100_000  # [-] most scenarios per call
MAX_SEED = 2**63 - 1  # [-] largest seed
MAX_ROWS = 1_000_000  # [-] most rows read from one file
DECIMALS = 4  # [-] decimal places of every number written
MIN_FRAME_PERIOD = 1e-3  # [s] shortest frame period accepted ...
MAX_FRAME_PERIOD = 100.0  # [s] ... and longest
MIN_WINDOW = 5.0  # [s] shortest window accepted
ROBOT = RobotSpec()  # the schema's default robot: 1.0 m x 0.4 m, 0.5 m/s

#: Recorded family -> (file in data/pedestrians/, one-line description).
RECORDED_FAMILIES: dict[str, tuple[str, str]] = {
    "eth": ("biwi_eth.txt", "ETH entrance, recorded people (plays at about twice walking speed)"),
    "zara01": ("crowds_zara01.txt", "UCY Zara shopping street, recorded people"),
    "students": ("students001.txt", "UCY Students campus square, a dense recorded crowd"),
}
#: Random streams of the recorded families: far from the generator's (0, 1, 2, ...).
RECORDED_STREAMS: dict[str, int] = {name: 1000 + k for k, name in enumerate(RECORDED_FAMILIES)}


@dataclass(frozen=True)
class Tracks:
    """Parsed tracks: per person, rows ``[t, x, y]`` sorted by time ([s], [m], [m])."""

    source: str  # file the tracks came from
    people: dict[int, F]  # person id -> (n, 3) rows, n >= 1
    frame_period: float  # [s] per FRAME_STEP frames

    @property
    def start_time(self) -> float:
        """Time of the earliest row [s]."""
        return min(float(p[0, 0]) for p in self.people.values())

    @property
    def end_time(self) -> float:
        """Time of the latest row [s]."""
        return max(float(p[-1, 0]) for p in self.people.values())


def _check_number(name: str, value: Any, low: float, high: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ScenarioError(f"{name}: expected a number (got {type(value).__name__} {brief(value)})")
    if not (math.isfinite(value) and low <= value <= high):
        raise ScenarioError(f"{name}: must be in [{low:g}, {high:g}] {unit} (got {brief(value)})")
    return float(value)


def _check_int(name: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ScenarioError(f"{name}: expected an integer (got {type(value).__name__} {brief(value)})")
    if not low <= value <= high:
        raise ScenarioError(f"{name}: must be in [{low}, {high}] (got {brief(int(value))})")
    return int(value)


def parse_tracks(text: str, source: str, frame_period: float = FRAME_PERIOD) -> Tracks:
    """Tracks from the text of a track file; errors name ``source`` and the line."""
    frame_period = _check_number("frame_period", frame_period, MIN_FRAME_PERIOD, MAX_FRAME_PERIOD, "s")
    rows: dict[int, list[tuple[float, float, float, int]]] = {}
    seen: dict[tuple[float, int], int] = {}
    count = 0
    for number, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        fields = body.split()
        where = f"{source}, line {number}"
        if len(fields) != 4:
            raise ScenarioError(f"{where}: expected 4 numbers 'frame person_id x y' (got {len(fields)} "
                                f"fields: {brief(body)})")
        try:
            frame, pid, x, y = (float(f) for f in fields)
        except ValueError:
            raise ScenarioError(f"{where}: not a number in {brief(body)}") from None
        if not all(math.isfinite(v) for v in (frame, pid, x, y)):
            raise ScenarioError(f"{where}: numbers must be finite (got {brief(body)})")
        if frame < 0 or not pid.is_integer():
            raise ScenarioError(f"{where}: frame must be >= 0 and person_id an integer (got {brief(body)})")
        key = (frame, int(pid))
        if key in seen:
            raise ScenarioError(f"{where}: person {int(pid)} already has a row for frame {frame:g} "
                                f"(line {seen[key]})")
        seen[key] = number
        count += 1
        if count > MAX_ROWS:
            raise ScenarioError(f"{source}: more than {MAX_ROWS} rows")
        rows.setdefault(int(pid), []).append((frame * frame_period / FRAME_STEP, x, y, number))
    if not rows:
        raise ScenarioError(f"{source}: no rows (expected lines 'frame person_id x y')")
    people = {}
    for pid, rs in rows.items():
        arr = np.array(sorted(rs), dtype=float)
        people[pid] = arr[:, :3]
    return Tracks(source, people, frame_period)


def read_tracks(path: str | Path, frame_period: float = FRAME_PERIOD) -> Tracks:
    """Tracks from a file (see :func:`parse_tracks`); a file that cannot be read names itself."""
    p = Path(path)
    try:
        if p.stat().st_size > MAX_FILE_BYTES * 10:
            raise ScenarioError(f"{p}: larger than {MAX_FILE_BYTES * 10 // 1_000_000} MB")
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{p}: cannot read: {exc}") from None
    return parse_tracks(text, str(p), frame_period)


def data_dir() -> Path:
    """The folder of the shipped recordings (``data/pedestrians/`` of the source tree)."""
    return Path(__file__).resolve().parents[3] / "data" / "pedestrians"


def recorded_file(family: str) -> Path:
    """The track file of a recorded family; a ScenarioError if it is unknown or missing."""
    if family not in RECORDED_FAMILIES:
        raise ScenarioError(f"family: unknown recorded family {brief(family)} "
                            f"(recorded families: {', '.join(RECORDED_FAMILIES)})")
    path = data_dir() / RECORDED_FAMILIES[family][0]
    if not path.is_file():
        raise ScenarioError(f"family {family}: recording {path} not found (it ships in the source "
                            "tree's data/pedestrians/)")
    return path


# --------------------------------------------------------------------------- motion in a window


def person_points(rows: F, t0: float, duration: float) -> F:
    """Waypoints ``[t, x, y]`` over ``[0, duration]`` of a person whose recorded rows are ``rows``
    (recording times), with the window starting at recording time ``t0`` [s].

    Inside the recorded span the person follows the rows; before the first row they walk at their
    first velocity, after the last at their last velocity (a person with one row stands). The
    result starts at t = 0 and ends at ``duration``, so the schema's waypoint motion (which stands
    still after its last point) walks on until the end of the run.
    """
    t = rows[:, 0] - t0
    xy = rows[:, 1:]
    if len(t) == 1:
        v_first = v_last = np.zeros(2)
    else:
        v_first = (xy[1] - xy[0]) / (t[1] - t[0])
        v_last = (xy[-1] - xy[-2]) / (t[-1] - t[-2])

    def at(s: float) -> F:
        if s <= t[0]:
            return xy[0] + v_first * (s - t[0])
        if s >= t[-1]:
            return xy[-1] + v_last * (s - t[-1])
        return np.array([np.interp(s, t, xy[:, 0]), np.interp(s, t, xy[:, 1])])

    inner = (t > 0.0) & (t < duration)
    pts = [[0.0, *at(0.0)], *([ti, *p] for ti, p in zip(t[inner], xy[inner], strict=True)),
           [duration, *at(duration)]]
    out = np.round(np.array(pts, dtype=float), DECIMALS)
    keep = np.concatenate([[True], np.diff(out[:, 0]) > 0.0])  # rounding must not repeat a time
    return out[keep]


def _positions(points: F, times: F) -> F:
    return np.stack([np.interp(times, points[:, 0], points[:, 1]),
                     np.interp(times, points[:, 0], points[:, 2])], axis=-1)


def _busiest(rows: F) -> F:
    """Centre [m] of the densest DENSITY_CELL cell of ``rows[:, 1:]`` (3 x 3 smoothed counts)."""
    lo = np.floor(rows[:, 1:].min(axis=0) / DENSITY_CELL) - 1
    idx = (np.floor(rows[:, 1:] / DENSITY_CELL) - lo).astype(int)
    grid = np.zeros(idx.max(axis=0) + 2)
    np.add.at(grid, (idx[:, 0], idx[:, 1]), 1.0)
    smooth = sum(np.roll(np.roll(grid, dx, 0), dy, 1) for dx in (-1, 0, 1) for dy in (-1, 0, 1))
    i, j = np.unravel_index(int(np.argmax(smooth)), smooth.shape)
    return (np.array([i, j]) + lo + 0.5) * DENSITY_CELL


def _one(tracks: Tracks, rng: np.random.Generator, name: str, window: float, duration: float,
         max_obstacles: int) -> dict[str, Any]:
    h = math.hypot(ROBOT.half_width, ROBOT.half_depth)
    grace = np.arange(0.0, START_GRACE + 1e-9, GRACE_STEP)
    first, last = tracks.start_time, tracks.end_time
    for _ in range(WINDOW_ATTEMPTS):
        t0 = float(rng.uniform(first, last - window)) if last - window > first else first
        seen = {pid: r for pid, r in tracks.people.items()
                if r[-1, 0] >= t0 and r[0, 0] <= t0 + window}
        if not seen:
            continue
        in_window = np.concatenate([r[(r[:, 0] >= t0) & (r[:, 0] <= t0 + window)] for r in seen.values()])
        if not in_window.size:
            continue
        centre = _busiest(in_window)
        points = {pid: person_points(r, t0, duration) for pid, r in seen.items()}
        at_grace = np.stack([_positions(p, grace) for p in points.values()], axis=1)  # (G, J, 2)
        for _ in range(DIRECTION_ATTEMPTS):
            heading = float(rng.uniform(-math.pi, math.pi))
            u = np.array([math.cos(heading), math.sin(heading)])
            start = np.round(centre - 0.5 * PATH_LENGTH * u, DECIMALS)
            goal = np.round(centre + 0.5 * PATH_LENGTH * u, DECIMALS)
            if np.min(np.linalg.norm(at_grace - start, axis=-1)) <= h + PERSON_RADIUS + START_CLEARANCE:
                continue
            if np.min(np.linalg.norm(at_grace[0] - goal, axis=-1)) <= (PERSON_RADIUS + GOAL_TOLERANCE
                                                                      + GOAL_CLEARANCE):
                continue
            return _mapping(tracks, name, t0, window, duration, heading, start, goal, points,
                            max_obstacles)
    raise ScenarioError(f"{tracks.source}: no window of {window:g} s with a clear start found in "
                        f"{WINDOW_ATTEMPTS} windows of {DIRECTION_ATTEMPTS} directions each")


def _mapping(tracks: Tracks, name: str, t0: float, window: float, duration: float, heading: float,
             start: F, goal: F, points: dict[int, F], max_obstacles: int) -> dict[str, Any]:
    ids = sorted(points)
    dropped = 0
    if len(ids) > max_obstacles:  # keep the people who come nearest the robot's path
        times = np.arange(0.0, duration + 1e-9, GRACE_STEP)
        near = {pid: float(np.min(point_segment_distance(_positions(points[pid], times), start, goal)))
                for pid in ids}
        ids = sorted(sorted(ids, key=lambda pid: (near[pid], pid))[:max_obstacles])
        dropped = len(points) - len(ids)
    note = f"; {dropped} farther people left out (at most {max_obstacles} obstacles)" if dropped else ""
    heading_deg = round(math.degrees(heading), 1)
    return {
        "version": SCHEMA_VERSION,
        "name": name,
        "description": (f"recorded: {Path(tracks.source).name}, window from {t0:.1f} s for {window:g} s "
                        f"(frame period {tracks.frame_period:g} s), {len(ids)} people of radius "
                        f"{PERSON_RADIUS:g} m, path heading {heading_deg:g} deg{note}"),
        "robot": {"width": ROBOT.width, "depth": ROBOT.depth, "speed": ROBOT.speed},
        "start": {"position": start.tolist(), "theta_r": round(heading, DECIMALS),
                  "theta_t": round(heading, DECIMALS)},
        "goal": {"position": goal.tolist(), "tolerance": GOAL_TOLERANCE},
        "obstacles": [{"radius": PERSON_RADIUS, "motion": {"type": "waypoints",
                                                           "points": points[pid].tolist()}}
                      for pid in ids],
        "duration": duration,
        "controller": {},
    }


def scenarios_from_tracks(
    tracks: Tracks, count: int, seed: int, name: str | None = None, window: float = WINDOW,
    duration: float | None = None, max_obstacles: int = MAX_OBSTACLES,
) -> list[dict[str, Any]]:
    """``count`` schema-v1 mappings cut out of ``tracks``, named ``<name>-s<seed>-<index>``.

    ``name`` defaults to the file's stem (and chooses the random stream with it); ``duration`` [s]
    of each run defaults to ``window``. Each mapping is validated.
    """
    count = _check_int("count", count, 1, MAX_COUNT)
    seed = _check_int("seed", seed, 0, MAX_SEED)
    max_obstacles = _check_int("max_obstacles", max_obstacles, 1, MAX_OBSTACLES)
    span = tracks.end_time - tracks.start_time
    window = _check_number("window", window, MIN_WINDOW, max(MIN_WINDOW, span), "s (the recording's span)")
    duration = window if duration is None else _check_number("duration", duration, MIN_WINDOW, 86_400.0, "s")
    family = name or Path(tracks.source).stem
    stream = RECORDED_STREAMS.get(family, zlib.crc32(family.encode("utf-8")))
    out = []
    for index in range(count):
        rng = np.random.default_rng([seed, stream, index])
        mapping = _one(tracks, rng, f"{family}-s{seed}-{index:03d}", window, duration, max_obstacles)
        scenario_from_dict(mapping, source=mapping["name"])  # raises on any failure
        out.append(mapping)
    return out


def recorded_scenarios(family: str, count: int, seed: int) -> list[dict[str, Any]]:
    """``count`` scenarios of a recorded family (:data:`RECORDED_FAMILIES`) with the defaults."""
    return scenarios_from_tracks(read_tracks(recorded_file(family)), count, seed, name=family)
