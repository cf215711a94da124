"""``nmpc``: a general nonlinear MPC in CasADi/IPOPT, the speed and quality reference "without FPM".

What an engineer would write with a general NLP tool, on the same model and horizon as FPMPC:

* **model**: the exact solution of (1)-(4) under piecewise-constant inputs (the arc formula of
  :func:`fpmpc.model.robot.step`, the map the simulator itself integrates) on ``N = params.steps`` steps of
  ``Ts = params.step_time``; single shooting, so the decision vector is the inputs only,
  ``w = [omega_r_0..omega_r_{N-1}, omega_t_0..omega_t_{N-1}]``;
* **hard constraints**: ``|omega_r| <= omega_r_max``, ``|omega_t| <= omega_t_max`` (and FPMPC's
  optional rate limits ``alpha_*_max``); at every predicted step ``k = 1..N`` the distance from the
  capsule's axis (half-length ``a`` along body y) to each relevant obstacle's predicted centre
  ``p_j + v_j k Ts`` is at least ``r + rho_j + margin``. The clamp of the point-segment distance is
  replaced by a smooth lower bound (:func:`smooth_segment_distance_sq`, the default) or the capsule
  by covering circles (:func:`circle_cover`); both are conservative;
* **cost**: squared distance to the goal at every step (stage and terminal), squared input changes
  (the first against the input applied last period) and a small squared input magnitude.

Walls: at every step, both ends of the capsule's axis keep ``r + rho_w + margin`` inside the
half-plane of the wall's supporting line at its point nearest the robot now, on the robot's side
(linear rows; the half-plane holds the whole wall, so the rows are conservative, most near the
wall's ends).

The NLP is built once with ``max_obstacles`` obstacle slots and ``max_walls`` wall slots; unused
obstacle slots hold far-away dummies of radius 0, and the rows of every unused slot are switched off
(a constant ``1 >= 0``). Each period only the parameter vector
changes; IPOPT starts from the previous solution (inputs and multipliers) shifted by one control
period, and falls back to a few cold guesses if that fails. ``docs/baselines-nmpc.md`` has the
formulation, the weights, the solver settings and the assumptions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.baselines.common import failed, solved
from fpmpc.errors import ParameterError
from fpmpc.method.controller import Command, Observation
from fpmpc.method.params import ControllerParams
from fpmpc.method.qp import SolveStatus
from fpmpc.model.geometry import closest_point_on_segment, point_segment_distance
from fpmpc.model.robot import RobotSpec, rollout

if TYPE_CHECKING:
    from fpmpc.scenarios.scenario import Scenario

F = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: The stage named in ``Command.failed_stage`` when IPOPT does not return a solution.
STAGE = "nmpc"

#: Distance of the dummy obstacles that fill unused slots from the robot [m]: far beyond anything the
#: robot can reach within a horizon (their rows are switched off as well).
DUMMY_DISTANCE = 1.0e3

#: Below this |x| the arc's sinc(x) = sin(x)/x is evaluated by its Taylor series [rad].
_SINC_SERIES = 1.0e-4

#: IPOPT return statuses reported as SOLVED and as INFEASIBLE; every other status (iteration or time
#: limit, restoration failure, numerical trouble) is NOT_CONVERGED.
_SOLVED = frozenset({"Solve_Succeeded", "Solved_To_Acceptable_Level"})
_INFEASIBLE = frozenset({"Infeasible_Problem_Detected"})

CAPSULE_MODELS = ("segment", "circles")


@dataclass(frozen=True, slots=True)
class NMPCSettings:
    """Named parameters of :class:`NMPC`; the horizon, limits and margin are FPMPC's ControllerParams."""

    # --- cost weights (stage terms use the rectangle rule on the Ts grid) ---
    Q_goal: float = 1.0  # [1/(m^2 s)] squared goal distance at steps 1..K-1 (K: see goal_weights)
    S_goal: float = 2.0  # [1/m^2] squared goal distance at step K (N unless the goal is near)
    P_r: float = 0.5  # [s/rad^2] squared change of omega_r between consecutive inputs
    P_t: float = 0.5  # [s/rad^2] squared change of omega_t between consecutive inputs
    R_r: float = 0.05  # [s/rad^2] squared omega_r
    R_t: float = 0.01  # [s/rad^2] squared omega_t
    # --- collision model ---
    capsule_model: str = "segment"  # "segment" (smooth point-segment distance) or "circles" (cover)
    smoothing: float = 0.02  # [m] eps of the smooth point-segment distance (its largest conservatism)
    cover_tolerance: float = 0.03  # [m] largest excess of the covering circles' radius over r
    max_obstacles: int = 8  # [-] obstacle slots in the NLP; the nearest relevant obstacles fill them
    max_walls: int = 4  # [-] wall slots in the NLP; the nearest relevant walls fill them (0: none)
    relevance_buffer: float = 0.5  # [m] added to the reachability distance of an obstacle
    # --- IPOPT ---
    max_iter: int = 200  # [-] iteration limit per solve (-> NOT_CONVERGED)
    max_cpu_time: float = 0.5  # [s] CPU-time limit per solve (-> NOT_CONVERGED)
    tol: float = 1e-6  # [-] IPOPT's overall convergence tolerance
    constr_viol_tol: float = 1e-6  # [m^2] absolute constraint violation accepted (also "acceptable")
    warm_start_duals: bool = True  # start from the previous multipliers too (warm_start_init_point)
    warm_mu_init: float = 1e-3  # [-] initial barrier parameter of a warm-started solve
    warm_push: float = 1e-6  # [-] IPOPT's warm_start_*_bound_push of a warm-started solve
    # [rad] cold initial guesses, tried in this order (the first SOLVED wins) when there is no previous
    # solution or the warm-started solve fails: head for the goal bearing plus each offset
    detour_angles: tuple[float, ...] = (0.0, 0.25 * math.pi, -0.25 * math.pi, 0.5 * math.pi,
                                        -0.5 * math.pi)

    def __post_init__(self) -> None:
        for name in ("Q_goal", "S_goal", "P_r", "P_t", "R_r", "R_t", "relevance_buffer"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"nmpc.{name}: must be a finite number >= 0, got {v!r}")
        for name in ("smoothing", "cover_tolerance", "max_cpu_time", "tol", "constr_viol_tol",
                     "warm_mu_init", "warm_push"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0):
                raise ParameterError(f"nmpc.{name}: must be a finite number > 0, got {v!r}")
        for name, least in (("max_obstacles", 1), ("max_walls", 0), ("max_iter", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < least:
                raise ParameterError(f"nmpc.{name}: must be an integer >= {least}, got {v!r}")
        if self.capsule_model not in CAPSULE_MODELS:
            raise ParameterError(
                f"nmpc.capsule_model: must be one of {CAPSULE_MODELS}, got {self.capsule_model!r}"
            )
        angles = self.detour_angles
        if not angles or not all(not isinstance(x, bool) and isinstance(x, int | float)
                                 and math.isfinite(x) for x in angles):
            raise ParameterError(f"nmpc.detour_angles: must be a non-empty tuple of angles, got {angles!r}")


# --------------------------------------------------------------------------- geometry of the rows


@dataclass(frozen=True, slots=True)
class CircleCover:
    """Equal circles of radius ``radius`` centred at ``offsets`` along the capsule's axis."""

    offsets: F  # [m] (M,) signed positions along body y, from -a to +a
    radius: float  # [m]

    @property
    def count(self) -> int:
        return int(self.offsets.shape[0])


def circle_cover(half_length: float, radius: float, tolerance: float) -> CircleCover:
    """The fewest equal circles, centred on the capsule's axis, that cover the capsule.

    ``M`` circles at spacing ``d = 2a / (M - 1)`` from ``-a`` to ``+a`` with radius
    ``R = sqrt(r^2 + (d/2)^2)`` cover the capsule (half-length ``a``, radius ``r``): a capsule point
    whose nearest axis point is interior lies within ``r`` of it perpendicularly, and that axis
    point is within ``d/2`` of a centre along the axis, so Pythagoras gives ``<= R``; a point of a
    round cap is within ``r <= R`` of an end centre. ``M`` is the least count with
    ``R - r <= tolerance`` (one circle of radius ``r`` when ``a = 0``).
    """
    a, r = float(half_length), float(radius)
    if a <= 0.0:
        return CircleCover(np.zeros(1), r)
    m = 2
    while True:
        big = math.hypot(r, a / (m - 1))
        if big - r <= tolerance:
            return CircleCover(np.linspace(-a, a, m), big)
        m += 1


def smooth_segment_distance_sq(along: Any, across: Any, half_length: float, eps: float) -> Any:
    """Smooth lower bound of the squared distance from a point to the segment ``[-a, a]`` [m^2].

    The point is at ``along`` (axis coordinate) and ``across`` (perpendicular) from the segment's
    centre; the exact squared distance ``across^2 + max(|along| - a, 0)^2`` has two kinks (``|.|`` and
    the clamp). Each is replaced by an analytic function that is never larger:

    * ``|s|`` by ``sqrt(s^2 + eps^2) - eps`` (smaller by at most ``eps``);
    * ``max(z, 0)^2`` by ``psi(z)^2 - eps^2 / 2`` with ``psi(z) = (z + sqrt(z^2 + eps^2)) / 2``:
      ``psi`` is increasing, ``0 < psi(z) - max(z, 0) <= eps / 2`` and
      ``psi(z)^2 - max(z, 0)^2 < eps^2 / 2``.

    The result is therefore at most the true squared distance, so ``result >= D^2`` implies the true
    distance is ``>= D`` (conservative). The distance it implies is short by at most about ``eps``
    beyond the segment's ends and by about ``eps^2 / (4 D)`` beside it. Works on floats, numpy
    arrays and CasADi expressions.
    """
    sq = np.sqrt if isinstance(along, float | int | np.ndarray) else ca.sqrt
    z = sq(along * along + eps * eps) - eps - half_length
    psi = 0.5 * (z + sq(z * z + eps * eps))
    return across * across + psi * psi - 0.5 * eps * eps


def relevance_distance(robot: RobotSpec, params: ControllerParams, body_reach: float,
                       obstacle_speed: ArrayLike, obstacle_radius: ArrayLike, buffer: float) -> F:
    """Centre distance [m] within which an obstacle can make a collision row active in the horizon.

    In the horizon ``T`` the robot's centre moves at most ``v_c T`` and the obstacle's ``|v_j| T``; a
    row can only be active when the centres are closer than that plus the collision model's reach
    from the robot's centre (``body_reach``), the obstacle's radius and the margin; ``buffer`` is
    extra.
    """
    t = params.horizon
    base = robot.speed * t + body_reach + params.margin + buffer
    return base + np.asarray(obstacle_speed, dtype=float) * t + np.asarray(obstacle_radius, dtype=float)


def _gate(active: Any, row: Any) -> Any:
    """``row`` for a slot that holds an obstacle (``active = 1``), the constant 1 for a dummy."""
    return active * row + (1.0 - active)


def _sinc(x: Any) -> Any:
    """``sin(x) / x`` without the removable singularity (both branches finite, so are derivatives)."""
    small = ca.fabs(x) < _SINC_SERIES
    safe = ca.if_else(small, 1.0, x)
    return ca.if_else(small, 1.0 - x * x / 6.0, ca.sin(safe) / safe)


def ipopt_status(return_status: str) -> SolveStatus:
    """fpmpc's status for one of IPOPT's return-status strings."""
    if return_status in _SOLVED:
        return SolveStatus.SOLVED
    if return_status in _INFEASIBLE:
        return SolveStatus.INFEASIBLE
    return SolveStatus.NOT_CONVERGED


# --------------------------------------------------------------------------- the controller


@dataclass(frozen=True, slots=True)
class NMPCResult:
    """What the last :meth:`NMPC.step` solved, for inspection (not part of the Command)."""

    status: SolveStatus
    return_status: str  # IPOPT's status string of the last attempt
    omega_r: F  # [rad/s] (N,) the solution (or the last attempt's final iterate)
    omega_t: F  # [rad/s] (N,)
    predicted: F  # (N+1, 4) states predicted under those inputs
    slots: IntArray  # (max_obstacles,) obstacle index held by each slot, -1 for a dummy
    wall_slots: IntArray  # (max_walls,) wall index held by each wall slot, -1 for none
    solve_time: float  # [s] IPOPT's own wall time (t_wall_total), summed over the attempts
    iterations: int  # IPOPT iterations, summed over the attempts
    objective: float  # [-] cost of the last attempt's final iterate
    attempts: int  # solves run this period (warm start first, then the cold guesses)


class NMPC:
    """Nonlinear MPC on the exact kinematics, solved by IPOPT; a
    :class:`fpmpc.method.controller.Controller`."""

    def __init__(
        self,
        robot: RobotSpec | None = None,
        params: ControllerParams | None = None,
        settings: NMPCSettings | None = None,
    ) -> None:
        self.robot = robot or RobotSpec()
        self.params = params or ControllerParams()
        self.settings = settings or NMPCSettings()
        rb, s = self.robot, self.settings
        self.cover = circle_cover(rb.capsule_half_length, rb.capsule_radius, s.cover_tolerance)
        if s.capsule_model == "segment":
            self.rows_per_slot = 1
            self.body_reach = rb.capsule_half_length + rb.capsule_radius  # [m]
        else:
            self.rows_per_slot = self.cover.count
            self.body_reach = rb.capsule_half_length + self.cover.radius  # [m]
        self.last_result: NMPCResult | None = None
        self.last_stats: dict[str, Any] = {}
        self._build()
        self.reset()

    # ------------------------------------------------------------------ NLP, built once

    def _build(self) -> None:
        """The NLP (inputs as variables; state, goal, last input, slots and goal weights as
        parameters) and its two IPOPT instances, cold and warm-started."""
        p, s, rb = self.params, self.settings, self.robot
        n, ts, j, nw = p.steps, p.step_time, s.max_obstacles, s.max_walls
        w = ca.SX.sym("w", 2 * n)
        wr, wt = w[:n], w[n:]
        x0 = ca.SX.sym("x0", 4)
        goal = ca.SX.sym("goal", 2)
        last = ca.SX.sym("last", 2)  # inputs applied in the previous control period
        opos = ca.SX.sym("opos", j, 2)
        ovel = ca.SX.sym("ovel", j, 2)
        orad = ca.SX.sym("orad", j)
        oact = ca.SX.sym("oact", j)  # 1: the slot holds an obstacle, 0: a dummy
        gw = ca.SX.sym("gw", n)  # goal weights of steps 1..N (see goal_weights)
        wnor = ca.SX.sym("wnor", nw, 2)  # each wall's unit normal, towards the robot
        woff = ca.SX.sym("woff", nw)  # [m] n . (nearest point) + rho_w + r + margin
        wact = ca.SX.sym("wact", nw)  # 1: the slot holds a wall
        par = ca.vertcat(x0, goal, last, ca.vec(opos), ca.vec(ovel), orad, oact, gw, ca.vec(wnor),
                         woff, wact)
        states = _rollout_sx(x0, wr, wt, rb.speed, ts)

        cost = 0
        for k in range(1, n + 1):
            dx, dy = states[k][0] - goal[0], states[k][1] - goal[1]
            cost += gw[k - 1] * (dx * dx + dy * dy)
        prev_r, prev_t = last[0], last[1]
        for k in range(n):
            cost += ts * (s.P_r * (wr[k] - prev_r) ** 2 + s.P_t * (wt[k] - prev_t) ** 2)
            cost += ts * (s.R_r * wr[k] ** 2 + s.R_t * wt[k] ** 2)
            prev_r, prev_t = wr[k], wt[k]

        # Collision rows in the order (k, slot, circle): squared distance minus squared bound >= 0.
        rows = []
        for k in range(1, n + 1):
            xk, yk, th = states[k][0], states[k][1], states[k][2]
            ax, ay = -ca.sin(th), ca.cos(th)  # the capsule's axis: body y, world angle theta_r + pi/2
            for jj in range(j):
                qx = opos[jj, 0] + ovel[jj, 0] * (k * ts) - xk
                qy = opos[jj, 1] + ovel[jj, 1] * (k * ts) - yk
                if s.capsule_model == "segment":
                    need = rb.capsule_radius + orad[jj] + p.margin
                    d2 = smooth_segment_distance_sq(qx * ax + qy * ay, qx * ay - qy * ax,
                                                    rb.capsule_half_length, s.smoothing)
                    rows.append(_gate(oact[jj], d2 - need * need))
                else:
                    need = self.cover.radius + orad[jj] + p.margin
                    for off in self.cover.offsets:
                        ex, ey = qx - off * ax, qy - off * ay
                        rows.append(_gate(oact[jj], ex * ex + ey * ey - need * need))
        # Wall rows in the order (k, wall slot, axis end): signed distance into the half-plane >= 0.
        a = rb.capsule_half_length
        for k in range(1, n + 1):
            xk, yk, th = states[k][0], states[k][1], states[k][2]
            ax, ay = -ca.sin(th), ca.cos(th)
            for ww in range(nw):
                for end in (-a, a):
                    along = wnor[ww, 0] * (xk + end * ax) + wnor[ww, 1] * (yk + end * ay)
                    rows.append(_gate(wact[ww], along - woff[ww]))
        lbg, ubg = [0.0] * len(rows), [math.inf] * len(rows)
        # FPMPC's optional rate limits: |w_0 - w_last| <= alpha period, |w_k - w_{k-1}| <= alpha Ts.
        for idx, (seq, alpha) in enumerate(((wr, p.alpha_r_max), (wt, p.alpha_t_max))):
            if math.isfinite(alpha):
                for k in range(n):
                    rows.append(seq[k] - (last[idx] if k == 0 else seq[k - 1]))
                    reach = alpha * (p.control_period if k == 0 else ts)
                    lbg.append(-reach)
                    ubg.append(reach)

        ipopt = {
            "print_level": 0,
            "sb": "yes",
            "max_iter": s.max_iter,
            "max_cpu_time": s.max_cpu_time,
            "tol": s.tol,
            "constr_viol_tol": s.constr_viol_tol,
            "acceptable_constr_viol_tol": s.constr_viol_tol,
        }
        nlp = {"x": w, "p": par, "f": cost, "g": ca.vertcat(*rows)}
        base = {"print_time": False, "record_time": True}
        self._cold_solver = ca.nlpsol("nmpc_cold", "ipopt", nlp, {**base, "ipopt": ipopt})
        self._warm_solver: ca.Function | None = None
        if s.warm_start_duals:
            warm = {**ipopt, "warm_start_init_point": "yes", "mu_init": s.warm_mu_init,
                    "warm_start_bound_push": s.warm_push, "warm_start_slack_bound_push": s.warm_push,
                    "warm_start_mult_bound_push": s.warm_push}
            self._warm_solver = ca.nlpsol("nmpc_warm", "ipopt", nlp, {**base, "ipopt": warm})
        self._lbg, self._ubg = np.array(lbg), np.array(ubg)
        self._lbx = np.r_[np.full(n, -p.omega_r_max), np.full(n, -p.omega_t_max)]
        self._ubx = -self._lbx
        self.n_collision_rows = n * j * self.rows_per_slot
        self.n_wall_rows = n * nw * 2

    # ------------------------------------------------------------------ per period

    def reset(self) -> None:
        """Forget the previous solution, input and slot assignment (start of a new run)."""
        self._prev: tuple[F, F, F, IntArray, IntArray] | None = None
        self._last = np.zeros(2)
        self._slots: IntArray = np.full(self.settings.max_obstacles, -1, dtype=np.int64)
        self._wall_slots: IntArray = np.full(self.settings.max_walls, -1, dtype=np.int64)

    def select_obstacles(self, obs: Observation) -> IntArray:
        """Indices of the relevant obstacles (within :func:`relevance_distance`), at most
        ``max_obstacles`` of them: the nearest surfaces when there are more. Sorted."""
        ob = obs.obstacles
        if ob.count == 0:
            return np.zeros(0, dtype=np.int64)
        dist = np.linalg.norm(ob.positions - obs.state[:2], axis=1)
        speed = np.linalg.norm(ob.velocities, axis=1)
        return self._nearest_relevant(dist, speed, ob.radii, self.settings.max_obstacles)

    def select_walls(self, obs: Observation) -> IntArray:
        """Indices of the relevant walls (nearest point within :func:`relevance_distance` of the
        robot, as a standing obstacle of the wall's radius), at most ``max_walls`` of them: the
        nearest surfaces when there are more. Sorted."""
        walls = obs.walls
        if walls.count == 0:
            return np.zeros(0, dtype=np.int64)
        dist = point_segment_distance(obs.state[:2], walls.starts, walls.ends)
        return self._nearest_relevant(dist, 0.0, walls.radii, self.settings.max_walls)

    def _nearest_relevant(self, dist: F, speed: ArrayLike, radii: F, limit: int) -> IntArray:
        """Of the obstacles (or walls) at centre (core) distances ``dist`` [m], moving at
        ``speed`` [m/s], those within :func:`relevance_distance`, at most ``limit`` of them: the
        nearest surfaces. Sorted."""
        reach = relevance_distance(self.robot, self.params, self.body_reach, speed, radii,
                                   self.settings.relevance_buffer)
        relevant = np.flatnonzero(dist <= reach)
        surface = dist[relevant] - radii[relevant]
        keep = relevant[np.argsort(surface, kind="stable")[:limit]]
        return np.sort(keep).astype(np.int64)

    @staticmethod
    def _assign_slots(chosen: IntArray, old: IntArray) -> IntArray:
        """Slot -> obstacle (or wall) index (-1: dummy), from the last assignment ``old``: an
        obstacle keeps its slot while it stays chosen, so its multipliers can be carried over;
        newcomers take the lowest free slots."""
        slots = np.where(np.isin(old, chosen), old, -1)
        for idx in chosen:
            if idx not in slots:
                slots[int(np.flatnonzero(slots < 0)[0])] = idx
        return slots

    def wall_half_planes(self, obs: Observation, wall_slots: IntArray) -> tuple[F, F, F]:
        """Per wall slot: the unit normal from the wall's point nearest the robot towards the
        robot, the offset ``n . q + rho_w + r + margin`` the axis ends must keep, and 1 for a slot
        that holds a wall (0, with a harmless normal and offset, for an empty one)."""
        walls, x = obs.walls, obs.state[:2]
        nor = np.tile([1.0, 0.0], (wall_slots.shape[0], 1))
        off = np.zeros(wall_slots.shape[0])
        act = (wall_slots >= 0).astype(float)
        need = self.robot.capsule_radius + self.params.margin
        for i, w in enumerate(wall_slots):
            if w < 0:
                continue
            q = closest_point_on_segment(x, walls.starts[w], walls.ends[w])
            d = x - q
            norm = float(np.hypot(*d))
            if norm > 0.0:  # on the wall's core (a collision already) the +x default stands
                nor[i] = d / norm
            off[i] = float(nor[i] @ q) + float(walls.radii[w]) + need
        return nor, off, act

    def _parameters(self, obs: Observation, slots: IntArray, wall_slots: IntArray) -> F:
        ob, used = obs.obstacles, slots >= 0
        pos = np.tile(obs.state[:2] + np.array([DUMMY_DISTANCE, 0.0]), (slots.shape[0], 1))
        vel = np.zeros_like(pos)
        rad = np.zeros(slots.shape[0])
        pos[used], vel[used], rad[used] = (ob.positions[slots[used]], ob.velocities[slots[used]],
                                           ob.radii[slots[used]])
        # ca.vec stacks matrices column by column: all x, then all y.
        nor, off, act = self.wall_half_planes(obs, wall_slots)
        return np.concatenate([obs.state, obs.goal, self._last, pos.T.ravel(), vel.T.ravel(), rad,
                               used.astype(float), self.goal_weights(obs), nor.T.ravel(), off, act])

    def goal_weights(self, obs: Observation) -> F:
        """Weights of the squared goal distance at steps ``1..N``: ``Q_goal Ts`` before step ``K``,
        ``S_goal`` at ``K`` and 0 after, with ``K = clip(floor(d / (v_c Ts)), 1, N)`` the last step the
        robot cannot pass the goal by (``d`` the goal's distance now). Far from the goal ``K = N``
        (the usual stage + terminal cost); near it the goal cost ends at the earliest arrival, so a
        constant-speed robot is not paid for loitering around the goal after it."""
        p, s = self.params, self.settings
        n, ts = p.steps, p.step_time
        d = float(np.linalg.norm(obs.goal - obs.state[:2]))
        last = min(max(int(d / (self.robot.speed * ts)), 1), n)
        w = np.zeros(n)
        w[: last - 1] = s.Q_goal * ts
        w[last - 1] = s.S_goal
        return w

    def cold_guess(self, obs: Observation, detour: float = 0.0) -> F:
        """Inputs without a previous solution: hold the attitude and turn the direction of motion, as
        fast as ``omega_t_max`` allows, to the goal bearing plus ``detour`` [rad]."""
        p = self.params
        n, ts = p.steps, p.step_time
        x = obs.state.astype(float).copy()
        wt = np.zeros(n)
        for k in range(n):
            d = obs.goal - x[:2]
            psi = x[2] + x[3]
            err = math.remainder(math.atan2(d[1], d[0]) + detour - psi, 2.0 * math.pi)
            wt[k] = min(max(err / ts, -p.omega_t_max), p.omega_t_max)
            x = rollout(x, [0.0], [wt[k]], self.robot.speed, ts)[1]
        return np.r_[np.zeros(n), wt]

    def _shift(self, seq: F) -> F:
        """A per-step sequence advanced by one control period: each new step is the average of the
        old piecewise-constant plan over its interval, the last value held beyond the horizon."""
        f = self.params.control_period / self.params.step_time  # 0 < f <= 1 (ControllerParams)
        nxt = np.concatenate([seq[1:], seq[-1:]], axis=0)
        return (1.0 - f) * seq + f * nxt

    def _warm_start(self, slots: IntArray, wall_slots: IntArray) -> tuple[F, F, F] | None:
        """The previous solution's inputs and multipliers shifted by one period, or None."""
        if self._prev is None:
            return None
        z, lam_x, lam_g, old_slots, old_walls = self._prev
        n, j, m = self.params.steps, self.settings.max_obstacles, self.rows_per_slot
        z0 = np.r_[self._shift(z[:n]), self._shift(z[n:])]
        lx = np.r_[self._shift(lam_x[:n]), self._shift(lam_x[n:])]
        lg = lam_g.copy()
        obstacle_end = n * j * m  # the obstacle rows come first, then the wall rows
        wall_end = obstacle_end + self.n_wall_rows
        lg[:obstacle_end] = self._carried(lam_g[:obstacle_end], slots, old_slots, m)
        lg[obstacle_end:wall_end] = self._carried(lam_g[obstacle_end:wall_end], wall_slots,
                                                  old_walls, 2)
        return z0, lx, lg

    def _carried(self, lam: F, slots: IntArray, old: IntArray, rows: int) -> F:
        """Multipliers of one block of rows in the order (step, slot, row of the slot), shifted by
        one period; an obstacle or wall new to its slot starts without multipliers."""
        block = self._shift(lam.reshape(self.params.steps, slots.shape[0], rows))
        block[:, slots != old, :] = 0.0
        return block.ravel()

    def _solve(self, solver: ca.Function, guess: F, duals: tuple[F, F] | None,
               par: F) -> tuple[dict[str, F], str, float, int]:
        args: dict[str, Any] = {"x0": guess, "p": par, "lbx": self._lbx, "ubx": self._ubx,
                                "lbg": self._lbg, "ubg": self._ubg}
        if duals is not None:
            args["lam_x0"], args["lam_g0"] = duals
        sol = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in solver(**args).items()}
        self.last_stats = solver.stats()
        st = self.last_stats
        return sol, str(st["return_status"]), float(st["t_wall_total"]), int(st["iter_count"])

    def step(self, obs: Observation) -> Command:
        """Solve the NLP for the current observation and return the first inputs."""
        p, n = self.params, self.params.steps
        slots = self._assign_slots(self.select_obstacles(obs), self._slots)
        wall_slots = self._assign_slots(self.select_walls(obs), self._wall_slots)
        par = self._parameters(obs, slots, wall_slots)
        warm = self._warm_start(slots, wall_slots)
        solve_time, iterations, statuses = 0.0, 0, []
        for attempt in range(len(self.settings.detour_angles) + 1):
            if attempt == 0:  # the previous solution, shifted
                if warm is None:
                    continue
                if self._warm_solver is not None:
                    start = (self._warm_solver, warm[0], (warm[1], warm[2]))
                else:
                    start = (self._cold_solver, warm[0], None)
            else:  # the cold guesses, built only when needed
                start = (self._cold_solver,
                         self.cold_guess(obs, self.settings.detour_angles[attempt - 1]), None)
            sol, ret, t, it = self._solve(*start, par)
            solve_time, iterations = solve_time + t, iterations + it
            statuses.append(ipopt_status(ret))
            if statuses[-1] is SolveStatus.SOLVED:
                break
        if statuses[-1] is SolveStatus.SOLVED:
            status = SolveStatus.SOLVED
        elif all(st is SolveStatus.INFEASIBLE for st in statuses):
            status = SolveStatus.INFEASIBLE
        else:
            status = SolveStatus.NOT_CONVERGED

        z = np.clip(sol["x"], self._lbx, self._ubx)  # interior-point iterates may sit 1e-9 outside
        pred = rollout(obs.state, z[:n], z[n:], self.robot.speed, p.step_time)
        self.last_result = NMPCResult(status, ret, z[:n].copy(), z[n:].copy(), pred, slots.copy(),
                                      wall_slots.copy(), solve_time, iterations, float(sol["f"][0]),
                                      len(statuses))
        self._slots, self._wall_slots = slots, wall_slots
        if status is not SolveStatus.SOLVED:
            self._prev = None
            return failed(obs.state, STAGE, self.robot.speed, solve_time, status)
        self._prev = (z, sol["lam_x"], sol["lam_g"], slots, wall_slots)
        self._last = np.array([z[0], z[n]])
        return solved(obs.state, z[0], z[n], self.robot.speed, solve_time)


def _rollout_sx(x0: Any, wr: Any, wt: Any, speed: float, ts: float) -> list[list[Any]]:
    """States ``0..N`` under piecewise-constant inputs: the exact arc map of
    :func:`fpmpc.model.robot.rollout`, as CasADi expressions."""
    X, Y, tr, tt = x0[0], x0[1], x0[2], x0[3]
    out = [[X, Y, tr, tt]]
    for k in range(wr.shape[0]):
        half = 0.5 * (wr[k] + wt[k]) * ts  # half the turn of psi over the step
        chord = speed * ts * _sinc(half)
        mid = tr + tt + half
        X = X + chord * ca.cos(mid)
        Y = Y + chord * ca.sin(mid)
        tr = tr + wr[k] * ts
        tt = tt + wt[k] * ts
        out.append([X, Y, tr, tt])
    return out


def make(scenario: Scenario) -> NMPC:
    """The ``nmpc`` method: a fresh controller with the scenario's robot and controller parameters,
    with wall slots only if the scenario has walls (up to the default ``max_walls``; an NLP
    without walls has no wall rows at all)."""
    walls = min(NMPCSettings().max_walls, scenario.walls.count)
    return NMPC(scenario.robot, scenario.controller, NMPCSettings(max_walls=walls))
