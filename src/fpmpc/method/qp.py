"""The horizon QP shared by the rotation (7)-(12) and translation (13)-(18) problems.

Both problems have the same shape: an angle ``theta`` integrates an input ``omega`` over ``N`` steps
of width ``Ts`` (``theta_k = theta_0 + Ts * sum_{i<k} omega_i``), and the cost is

    S |theta_N - ref_N| + Ts * sum_{k=1}^{N-1} Q |theta_k - ref_k|
      + Ts * sum_{k=0}^{N-1} R omega_k^2 + Ts * sum_{k=0}^{N-1} P (omega_k - omega_{k-1})^2

with ``omega_{-1}`` the input applied in the previous control period (the rectangle rule for the
paper's integrals; the ``k = 0`` error term is a constant and is dropped). Absolute values become
slack variables ``s_k >= +-(theta_k - ref_k)``. Constraints: ``lo_k <= theta_k <= hi_k`` ((12) and
(18)) and ``|omega_k| <= omega_max``.

Decision vector ``z = [omega_0 .. omega_{N-1}, s_1 .. s_N]``. The matrices are built once; each
period only the bound vectors and one entry of the linear cost change, and the solver is
warm-started from its previous active set.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import types
from numpy.typing import NDArray

from fpmpc.compiled import R1, R2, W1, b1, compiled, f8, i8, monotonic_ns
from fpmpc.method.daqp import DaqpWorkspace, solve_in_place

F = NDArray[np.float64]

# Bound magnitude that the solver treats as "no bound" [rad].
INFINITE_BOUND = 1e30
#: [-] DAQP's proximal-point regularisation (``eps_prox``): the slack variables have no quadratic
#: cost, so the Hessian is only positive semi-definite
DAQP_EPS_PROX = 1e-6


class SolveStatus(enum.Enum):
    SOLVED = "solved"
    INFEASIBLE = "infeasible"
    NOT_CONVERGED = "not_converged"


@dataclass(frozen=True, slots=True)
class SolveResult:
    """Outcome of one horizon QP."""

    status: SolveStatus
    omega: F  # [rad/s] (N,) optimal inputs (zeros unless solved)
    theta: F  # [rad] (N,) predicted angles theta_1..theta_N
    objective: float  # [-] optimal cost (nan unless solved)
    solve_time: float  # [s] time reported by the solver itself
    #: [s] wall time of the solver call, data update and check included: inside compiled code for
    #: DAQP (:func:`solve_native`), from Python for a backend given by the caller
    call_time: float
    iterations: int
    max_violation: float  # [rad] largest violation of lo <= theta <= hi and of the input limits
    #: [rad] soft QPs only: how far the solution lies outside ``lo <= theta <= hi`` (0: inside)
    relaxation: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status is SolveStatus.SOLVED


class QPBackend(Protocol):
    """A small dense QP solver: ``min 1/2 z'Hz + f'z  s.t.  lower <= [z; A z] <= upper``.

    ``setup`` receives the fixed matrices once; ``solve`` receives the vectors of one period and
    returns ``(z, status, solve_time [s], iterations)``; it warm-starts from the previous call.
    """

    def setup(self, H: F, f: F, A: F, lower: F, upper: F) -> None: ...

    def solve(self, f: F, lower: F, upper: F) -> tuple[F, SolveStatus, float, int]: ...


class DaqpBackend:
    """DAQP dual active-set solver (``daqp.Model``), chosen by measurement (``benchmarks/qp_solvers.py``).

    The slack variables have no quadratic cost, so the Hessian is only positive semi-definite; DAQP's
    proximal-point iterations (``eps_prox``) handle that and converge to the exact optimum.
    """

    def __init__(self, tolerance: float = 1e-9, iter_limit: int = 1000,
                 eps_prox: float = DAQP_EPS_PROX) -> None:
        import daqp

        self._model = daqp.Model()
        self._settings = {"primal_tol": tolerance, "iter_limit": iter_limit, "eps_prox": eps_prox}

    def setup(self, H: F, f: F, A: F, lower: F, upper: F) -> None:
        self._model.settings = self._settings
        flag, _ = self._model.setup(H, f, A, upper, lower)
        if flag < 0:
            raise RuntimeError(f"DAQP setup failed with exit flag {flag}")

    def solve(self, f: F, lower: F, upper: F) -> tuple[F, SolveStatus, float, int]:
        self._model.update(f=f, bupper=upper, blower=lower)
        z, _, flag, info = self._model.solve()
        if flag >= 1:
            status = SolveStatus.SOLVED
        elif flag == -1:
            status = SolveStatus.INFEASIBLE
        else:
            status = SolveStatus.NOT_CONVERGED
        return np.asarray(z, dtype=float), status, float(info["solve_time"]), int(info["iterations"])


@dataclass(frozen=True, slots=True)
class HorizonWeights:
    """Weights of one horizon QP (Table I)."""

    S: float  # terminal error weight
    Q: float  # stage error weight
    R: float  # input magnitude weight
    P: float  # input change weight


def horizon_matrices(n: int, dt: float, w: HorizonWeights) -> tuple[F, F, F]:
    """``(H, f_slack, A)`` of the horizon QP with ``n`` steps of width ``dt`` [s].

    Rows of ``A``: ``s_k - (L omega)_k``, ``s_k + (L omega)_k``, ``(L omega)_k`` for ``k = 1..n``, with
    ``L`` the lower-triangular integration matrix (``theta = theta_0 + L omega``).
    """
    L = np.tril(np.ones((n, n))) * dt
    D = np.eye(n) - np.eye(n, k=-1)
    H = np.zeros((2 * n, 2 * n))
    H[:n, :n] = 2.0 * dt * (w.R * np.eye(n) + w.P * D.T @ D)
    f_slack = np.full(n, dt * w.Q)
    f_slack[-1] = w.S
    eye = np.eye(n)
    A = np.block([[-L, eye], [L, eye], [L, np.zeros((n, n))]])
    return H, f_slack, A


class HorizonQP:
    """One horizon QP, built once and re-solved each control period."""

    def __init__(
        self,
        n: int,
        dt: float,
        weights: HorizonWeights,
        omega_max: float,
        backend: QPBackend | None = None,
        tolerance: float = 1e-9,
        iter_limit: int = 1000,
        violation_limit: float = 1e-6,
        accel_max: float = np.inf,
        period: float | None = None,
        soft_penalty: float | None = None,
    ) -> None:
        self.n, self.dt, self.weights, self.omega_max = n, dt, weights, omega_max
        self.violation_limit = violation_limit  # [rad] largest accepted constraint violation
        self.accel_max = accel_max  # [rad/s^2] limit on the input's rate of change
        self.period = dt if period is None else period  # [s] time between this solve and the last
        #: [1/rad] soft bounds: ``lo - sigma <= theta <= hi + sigma``, ``sigma >= 0`` costing
        #: ``soft_penalty * sum(sigma)`` (an exact penalty); None: hard bounds
        self.soft_penalty = soft_penalty
        H, f_slack, A = horizon_matrices(n, dt, weights)
        self._L = A[2 * n :, :n]
        soft = soft_penalty is not None
        width = 3 * n if soft else 2 * n  # decision variables
        zeros, eye = np.zeros((n, n)), np.eye(n)
        blocks = [np.hstack([A, np.zeros((3 * n, n))]) if soft else A]
        if soft:  # replace the bound rows (L omega) by (L omega + sigma) and (L omega - sigma)
            blocks = [blocks[0][: 2 * n], np.hstack([self._L, zeros, eye]),
                      np.hstack([self._L, zeros, -eye])]
        if np.isfinite(accel_max):
            # |omega_0 - omega_last| <= accel_max * period, |omega_k - omega_{k-1}| <= accel_max * dt
            D = eye - np.eye(n, k=-1)
            blocks.append(np.hstack([D, np.zeros((n, width - n))]))
        self._A = np.vstack(blocks)
        rows = self._A.shape[0]
        self._H = np.zeros((width, width))
        self._H[: 2 * n, : 2 * n] = H
        self._f = np.concatenate([np.zeros(n), f_slack, np.full(n, soft_penalty)] if soft
                                 else [np.zeros(n), f_slack])
        sigma_bounds = ([np.zeros(n)], [np.full(n, INFINITE_BOUND)]) if soft else ([], [])
        self._lower = np.concatenate([np.full(n, -omega_max), np.full(n, -INFINITE_BOUND),
                                      *sigma_bounds[0], np.zeros(rows)])
        self._upper = np.concatenate([np.full(n, omega_max), np.full(n, INFINITE_BOUND),
                                      *sigma_bounds[1], np.full(rows, INFINITE_BOUND)])
        if np.isfinite(accel_max):
            step = np.r_[self.period, np.full(n - 1, dt)] * accel_max
            self._lower[-n:], self._upper[-n:] = -step, step
        #: A backend given by the caller is called from Python; by default DAQP is called from
        #: compiled code on the vectors above (:mod:`fpmpc.method.daqp`), the same solver, faster.
        self._backend: QPBackend | None = backend
        self._native: DaqpWorkspace | None = None
        if backend is None:
            self._native = DaqpWorkspace(self._H, self._f, self._A, self._lower, self._upper,
                                         tolerance, iter_limit, DAQP_EPS_PROX)
            w = self._native
            #: the arguments of :func:`solve_native` that stay the same from period to period,
            #: before and after the period's own
            self._native_head = (*w.handles, w.result_words, w.result_ints, w.x, self._f,
                                 self._lower, self._upper, n)
            self._native_tail = (dt, weights.P, soft, accel_max * self.period, omega_max,
                                 violation_limit, self._H)
        else:
            backend.setup(self._H, self._f, self._A, self._lower, self._upper)

    def solve(self, theta0: float, ref: F, lo: F, hi: F, omega_last: float) -> SolveResult:
        """Solve for the inputs given ``theta_0``, references and bounds for ``theta_1..theta_N``."""
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        ref = np.asarray(ref, dtype=float)
        if self._native is not None:
            return self.finish(*solve_native(*self._native_head, float(theta0), ref, lo, hi,
                                             float(omega_last), *self._native_tail))
        t0 = time.perf_counter()
        status, omega, theta, violation, relaxation, objective, solve_time, iters = (
            self._solve_with_backend(float(theta0), ref, lo, hi, float(omega_last)))
        return self._result(status, omega, theta, violation, relaxation, objective, solve_time,
                            iters, time.perf_counter() - t0)

    @property
    def native_arguments(self) -> tuple[tuple[object, ...], tuple[object, ...]]:
        """The arguments of :func:`solve_native` that stay the same from period to period, before
        and after the period's own ``(theta0, ref, lo, hi, omega_last)``, for compiled code that
        solves this QP itself (:func:`fpmpc.method.period.period`); only without a backend. The first
        three are the addresses of DAQP's workspace, which this object owns: they are valid only
        as long as it is alive (a call through them after it is gone reads freed memory)."""
        if self._native is None:
            raise ValueError("native_arguments: this QP solves through a backend from Python")
        return self._native_head, self._native_tail

    def finish(self, code: int, omega: F, theta: F, violation: float, relaxation: float,
               objective: float, solve_time: float, iters: int, call: float) -> SolveResult:
        """The result of a solve through :func:`solve_native`, from what it returned."""
        return self._result(_STATUS[code], omega, theta, violation, relaxation, objective,
                            solve_time, iters, call)

    def _result(self, status: SolveStatus, omega: F, theta: F, violation: float,
                relaxation: float, objective: float, solve_time: float, iters: int,
                call: float) -> SolveResult:
        if status is not SolveStatus.SOLVED:
            return self._failed(status, solve_time, iters, call)
        return SolveResult(status, omega, theta, objective, solve_time, call, iters, violation,
                           relaxation)

    def _solve_with_backend(self, theta0: float, ref: F, lo: F, hi: F, omega_last: float
                            ) -> tuple[SolveStatus, F, F, float, float, float, float, int]:
        """What :func:`solve_native` returns (but its wall time), through the backend given by
        the caller."""
        assert self._backend is not None
        soft = self.soft_penalty is not None
        unsolved = (np.zeros(self.n), np.full(self.n, np.nan), math.nan, 0.0, math.nan)
        if not _fill_vectors(self._f, self._lower, self._upper, self.n, theta0, ref, lo, hi,
                             omega_last, 2.0 * self.dt * self.weights.P, soft,
                             self.accel_max * self.period):
            return SolveStatus.INFEASIBLE, *unsolved, 0.0, 0
        z, status, solve_time, iters = self._backend.solve(self._f, self._lower, self._upper)
        if status is not SolveStatus.SOLVED:
            return status, *unsolved, solve_time, iters
        checked = _check_solution(np.ascontiguousarray(z, dtype=float), self.n, theta0, self.dt, lo,
                                  hi, self.omega_max, soft, self._f, self._H,
                                  self.dt * self.weights.P * omega_last**2)
        if checked[2] > self.violation_limit:
            # The solver's tolerances are far tighter; a larger violation means a numerical failure.
            status = SolveStatus.NOT_CONVERGED
        return status, *checked, solve_time, iters

    def _failed(self, status: SolveStatus, solve_time: float = 0.0, iters: int = 0,
                call: float = 0.0) -> SolveResult:
        n = self.n
        return SolveResult(status, np.zeros(n), np.full(n, np.nan), float("nan"), solve_time, call,
                           iters, float("nan"))


#: Status by the code :func:`solve_native` returns.
_STATUS = (SolveStatus.SOLVED, SolveStatus.INFEASIBLE, SolveStatus.NOT_CONVERGED)


@compiled(W1, W1, W1, i8, f8, R1, R1, R1, f8, f8, b1, f8)
def _fill_vectors(f: F, lower: F, upper: F, n: int, theta0: float, ref: F, lo: F, hi: F,
                  omega_last: float, rate_weight: float, soft: bool, reach: float) -> bool:
    """Write one period's data into the QP's vectors; False if some ``lo_k > hi_k`` (hard QP).

    Rows after the variable bounds: ``s - (theta - theta_0) >= theta_0 - ref``, ``s + (theta -
    theta_0) >= ref - theta_0``, then the bounds on ``theta - theta_0`` (soft QPs: ``+ sigma >= lo``
    and ``- sigma <= hi``, a step with nothing admissible left unbounded), then, if the input's
    rate is limited, ``|omega_0 - omega_last| <= reach``.
    """
    for k in range(n):
        if lo[k] > hi[k] and not soft:
            return False
    f[0] = -rate_weight * omega_last
    b = 3 * n if soft else 2 * n  # offset of the general rows in the bound vectors
    for k in range(n):
        lower[b + k] = theta0 - ref[k]
        lower[b + n + k] = ref[k] - theta0
        low, high = lo[k], hi[k]
        if soft and low > high:
            low, high = -np.inf, np.inf
        lower[b + 2 * n + k] = max(low - theta0, -INFINITE_BOUND)
        if soft:
            upper[b + 2 * n + k] = INFINITE_BOUND
            lower[b + 3 * n + k] = -INFINITE_BOUND
            upper[b + 3 * n + k] = min(high - theta0, INFINITE_BOUND)
        else:
            upper[b + 2 * n + k] = min(high - theta0, INFINITE_BOUND)
    if np.isfinite(reach):
        last = b + (4 * n if soft else 3 * n)
        lower[last], upper[last] = omega_last - reach, omega_last + reach
    return True


@compiled(R1, i8, f8, f8, R1, R1, f8, b1, R1, R2, f8)
def _check_solution(z: F, n: int, theta0: float, dt: float, lo: F, hi: F, omega_max: float,
                    soft: bool, f: F, H: F, constant: float) -> tuple[F, F, float, float, float]:
    """``(omega, theta, violation, relaxation, objective)`` of a returned solution ``z``.

    ``violation`` is the largest violation of the (softened, for soft QPs) angle bounds and of the
    input limits [rad]; ``relaxation`` how far a soft QP's angles lie outside the hard bounds [rad];
    ``objective`` the cost of the returned inputs (``constant``: the part fixed by ``omega_last``).
    """
    omega = z[:n].copy()
    theta = np.empty(n)
    acc = theta0
    outside, relaxation, objective = 0.0, 0.0, constant
    for k in range(n):
        acc += dt * omega[k]
        theta[k] = acc
        low, high = lo[k], hi[k]
        if soft:
            if low > high:
                low, high = -np.inf, np.inf
            relaxation = max(relaxation, low - acc, acc - high)
            sigma = z[2 * n + k]
            low, high = low - sigma, high + sigma
        outside = max(outside, low - acc, acc - high)
        outside = max(outside, abs(omega[k]) - omega_max)
    for i in range(n, 2 * n):
        objective += f[i] * z[i]
    if soft:
        for i in range(2 * n, 3 * n):
            objective += f[i] * z[i]
    for i in range(n):
        row = 0.0
        for j in range(n):
            row += H[i, j] * omega[j]
        objective += 0.5 * omega[i] * row
    objective += f[0] * omega[0]
    return omega, theta, outside, relaxation, objective


@compiled(i8, i8, i8, W1, types.Array(types.int32, 1, "A"), R1, W1, W1, W1, i8, f8, R1, R1, R1,
          f8, f8, f8, b1, f8, f8, f8, R2)
def solve_native(work: int, problem: int, result: int, words: F, ints: NDArray[np.int32], x: F,
                 f: F, lower: F, upper: F, n: int, theta0: float, ref: F, lo: F, hi: F,
                 omega_last: float, dt: float, P: float, soft: bool, reach: float,
                 omega_max: float, violation_limit: float, H: F
                 ) -> tuple[int, F, F, float, float, float, float, int, float]:
    """:meth:`HorizonQP.solve` on a :class:`~fpmpc.method.daqp.DaqpWorkspace` over ``f``,
    ``lower`` and ``upper``, in one compiled call (from Python or from compiled code):
    ``(status code, omega, theta, violation, relaxation, objective, solve time [s], iterations,
    wall time [s])``, the code indexing :data:`_STATUS`. A solution that violates the bounds or the
    input limits by more than ``violation_limit`` [rad] is not converged: the solver's tolerances
    are far tighter, so it is a numerical failure. The wall time covers writing the vectors,
    solving and checking (:func:`fpmpc.compiled.monotonic_ns`)."""
    start = monotonic_ns()
    omega, theta = np.zeros(n), np.full(n, np.nan)
    code, violation, relaxation, objective, solve_time, iters = 1, np.nan, 0.0, np.nan, 0.0, 0
    if _fill_vectors(f, lower, upper, n, theta0, ref, lo, hi, omega_last, 2.0 * dt * P, soft,
                     reach):
        flag, iters, solve_time = solve_in_place(work, problem, result, words, ints)
        if flag < 1:
            code = 1 if flag == -1 else 2
        else:
            omega, theta, violation, relaxation, objective = _check_solution(
                x, n, theta0, dt, lo, hi, omega_max, soft, f, H, dt * P * omega_last**2)
            code = 0 if violation <= violation_limit else 2
    call = 1e-9 * (monotonic_ns() - start)
    return code, omega, theta, violation, relaxation, objective, solve_time, iters, call
