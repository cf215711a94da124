"""Measure candidate QP solvers on fpmpc's horizon QP (the measurement behind choosing DAQP).

Run: ``python benchmarks/qp_solvers.py [--instances 300]`` (needs ``pip install quadprog osqp``).
A sequence of slowly changing instances of the rotation QP (N = 10: 20 variables, 20 simple
bounds, 30 general rows) is solved warm-started, as the controller does every period; each solver's
wall time per call from Python and the largest constraint violation are reported (medians in one
run). quadprog needs a strictly positive-definite Hessian, so it gets 1e-9 on the slack block.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fpmpc.method.qp import INFINITE_BOUND, HorizonQP, HorizonWeights, horizon_matrices

N, DT, OMEGA_MAX = 10, 0.35, 1.5
W = HorizonWeights(S=1.0, Q=100.0, R=0.01, P=1.0)


def instances(count: int, seed: int = 0) -> list[tuple[float, np.ndarray, np.ndarray, np.ndarray, float]]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        ref = 0.8 * np.sin(0.05 * i + np.linspace(0, 1, N)) + 0.05 * rng.standard_normal(N)
        lo = np.full(N, -np.inf)
        hi = 0.5 + 0.3 * np.sin(0.03 * i) + np.zeros(N)
        out.append((0.0, ref, lo, hi, 0.1 * np.sin(0.1 * i)))
    return out


def general_rows(theta0, ref, lo, hi):
    lower = np.concatenate([theta0 - ref, ref - theta0, np.maximum(lo - theta0, -INFINITE_BOUND)])
    upper = np.concatenate([np.full(2 * N, INFINITE_BOUND), np.minimum(hi - theta0, INFINITE_BOUND)])
    return lower, upper


def bench_daqp(data):
    qp = HorizonQP(N, DT, W, OMEGA_MAX)
    times, viol = [], []
    for theta0, ref, lo, hi, last in data:
        t0 = time.perf_counter()
        res = qp.solve(theta0, ref, lo, hi, last)
        times.append(time.perf_counter() - t0)
        viol.append(res.max_violation)
    return times, viol


def bench_quadprog(data):
    import quadprog

    H, f_slack, A = horizon_matrices(N, DT, W)
    H = H + np.diag(np.r_[np.zeros(N), np.full(N, 1e-9)])
    eye = np.eye(2 * N)[:N]
    times, viol = [], []
    for theta0, ref, lo, hi, last in data:
        t0 = time.perf_counter()
        lower, upper = general_rows(theta0, ref, lo, hi)
        f = np.r_[-2 * DT * W.P * last, np.zeros(N - 1), f_slack]
        keep_u = upper < INFINITE_BOUND
        keep_l = lower > -INFINITE_BOUND
        C = np.vstack([eye, -eye, A[keep_l], -A[keep_u]]).T
        b = np.r_[np.full(N, -OMEGA_MAX), np.full(N, -OMEGA_MAX), lower[keep_l], -upper[keep_u]]
        z = quadprog.solve_qp(H, -f, C, b)[0]
        times.append(time.perf_counter() - t0)
        theta = theta0 + A[2 * N :, :N] @ z[:N]
        viol.append(max(0.0, float(np.max(theta - hi))))
    return times, viol


def bench_osqp(data):
    import osqp
    from scipy import sparse

    H, f_slack, A = horizon_matrices(N, DT, W)
    Afull = sparse.csc_matrix(np.vstack([np.eye(2 * N)[:N], A]))
    solver = osqp.OSQP()
    theta0, ref, lo, hi, last = data[0]
    lower, upper = general_rows(theta0, ref, lo, hi)
    f = np.r_[-2 * DT * W.P * last, np.zeros(N - 1), f_slack]
    solver.setup(sparse.csc_matrix(H), f, Afull, np.r_[np.full(N, -OMEGA_MAX), lower],
                 np.r_[np.full(N, OMEGA_MAX), upper], eps_abs=1e-7, eps_rel=1e-7, polishing=True,
                 verbose=False, warm_starting=True)
    times, viol = [], []
    for theta0, ref, lo, hi, last in data:
        t0 = time.perf_counter()
        lower, upper = general_rows(theta0, ref, lo, hi)
        f = np.r_[-2 * DT * W.P * last, np.zeros(N - 1), f_slack]
        solver.update(q=f, l=np.r_[np.full(N, -OMEGA_MAX), lower], u=np.r_[np.full(N, OMEGA_MAX), upper])
        z = solver.solve().x
        times.append(time.perf_counter() - t0)
        theta = theta0 + A[2 * N :, :N] @ z[:N]
        viol.append(max(0.0, float(np.max(theta - hi))))
    return times, viol


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", type=int, default=300)
    args = ap.parse_args()
    data = instances(args.instances)
    print(f"{'solver':<10} {'median [us]':>12} {'p95 [us]':>10} {'max violation [rad]':>20}")
    for name, fn in (("daqp", bench_daqp), ("quadprog", bench_quadprog), ("osqp", bench_osqp)):
        try:
            t, v = fn(data)
        except ImportError as exc:
            print(f"{name:<10} not installed ({exc})")
            continue
        t_us = np.array(t) * 1e6
        print(f"{name:<10} {np.median(t_us):12.1f} {np.percentile(t_us, 95):10.1f} {max(v):20.2e}")


if __name__ == "__main__":
    main()
