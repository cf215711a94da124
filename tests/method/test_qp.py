"""Tests of fpmpc.method.qp.HorizonQP against an independent formulation solved by OSQP.

The reference formulation keeps the angles ``theta_1..theta_N`` as decision variables tied to the
inputs by equality constraints, and splits each error as ``theta_k - ref_k = p_k - n_k`` with
``p, n >= 0`` (HorizonQP instead eliminates the states and uses epigraph slacks).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import osqp
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from fpmpc.method import daqp as daqp_c
from fpmpc.method.daqp import DaqpWorkspace
from fpmpc.method.qp import DaqpBackend, HorizonQP, HorizonWeights, SolveStatus, horizon_matrices

N = 10
DT = 0.35


def _log_uniform(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _random_instance(rng):
    w = HorizonWeights(S=_log_uniform(rng, 0.01, 10.0), Q=_log_uniform(rng, 0.1, 200.0),
                       R=_log_uniform(rng, 0.005, 1.0), P=_log_uniform(rng, 0.1, 20.0))
    omega_max = float(rng.uniform(0.3, 4.0))
    theta0 = float(rng.uniform(-5.0, 5.0))
    omega_last = float(rng.uniform(-omega_max, omega_max))
    # bounds around a feasible trajectory, some of them infinite, some tight
    omega_f = rng.uniform(-0.9, 0.9, N) * omega_max
    theta_f = theta0 + DT * np.cumsum(omega_f)
    lo = theta_f - rng.uniform(0.0, 1.5, N)
    hi = theta_f + rng.uniform(0.0, 1.5, N)
    lo[rng.random(N) < 0.3] = -np.inf
    hi[rng.random(N) < 0.3] = np.inf
    tight = rng.random(N) < 0.05
    lo[tight] = theta_f[tight]
    hi[tight] = theta_f[tight]
    ref = theta0 + rng.uniform(-3.0, 3.0) + rng.uniform(-1.0, 1.0, N)
    return w, omega_max, theta0, ref, lo, hi, omega_last


def _cost(omega, theta0, ref, w, omega_last):
    """The cost of qp.py's docstring, written out term by term."""
    theta = theta0
    total = 0.0
    prev = omega_last
    for k in range(N):
        total += DT * w.R * omega[k] ** 2 + DT * w.P * (omega[k] - prev) ** 2
        prev = omega[k]
        theta = theta + DT * omega[k]  # theta_{k+1}
        err = abs(theta - ref[k])
        total += w.S * err if k == N - 1 else DT * w.Q * err
    return total


def _solve_reference(w, omega_max, theta0, ref, lo, hi, omega_last, accel=None):
    """Independent formulation: x = [theta_1..N, omega_0..N-1, p_1..N, n_1..N].

    ``accel = (alpha, period)`` adds the input-change limits.
    """
    it, io, ip, ine = 0, N, 2 * N, 3 * N
    nx = 4 * N
    Pm = np.zeros((nx, nx))
    q = np.zeros(nx)
    for k in range(N):  # input magnitude and input change (omega_{-1} = omega_last)
        Pm[io + k, io + k] += 2.0 * DT * w.R
        Pm[io + k, io + k] += 2.0 * DT * w.P
        if k == 0:
            q[io] += -2.0 * DT * w.P * omega_last
        else:
            Pm[io + k - 1, io + k - 1] += 2.0 * DT * w.P
            Pm[io + k, io + k - 1] -= 2.0 * DT * w.P
            Pm[io + k - 1, io + k] -= 2.0 * DT * w.P
    weights = np.full(N, DT * w.Q)
    weights[-1] = w.S
    q[ip:ip + N] = weights
    q[ine:ine + N] = weights
    rows, lower, upper = [], [], []

    def row(entries, lb, ub):
        r = np.zeros(nx)
        for i, v in entries:
            r[i] = v
        rows.append(r)
        lower.append(lb)
        upper.append(ub)

    for k in range(N):
        # dynamics theta_{k+1} = theta_k + DT * omega_k
        if k == 0:
            row([(it, 1.0), (io, -DT)], theta0, theta0)
        else:
            row([(it + k, 1.0), (it + k - 1, -1.0), (io + k, -DT)], 0.0, 0.0)
        # error split theta - ref = p - n
        row([(it + k, 1.0), (ip + k, -1.0), (ine + k, 1.0)], ref[k], ref[k])
        row([(it + k, 1.0)], lo[k], hi[k])
        row([(io + k, 1.0)], -omega_max, omega_max)
        row([(ip + k, 1.0)], 0.0, np.inf)
        row([(ine + k, 1.0)], 0.0, np.inf)
        if accel is not None:
            alpha, period = accel
            if k == 0:
                row([(io, 1.0)], omega_last - alpha * period, omega_last + alpha * period)
            else:
                row([(io + k, 1.0), (io + k - 1, -1.0)], -alpha * DT, alpha * DT)
    solver = osqp.OSQP()
    solver.setup(sp.csc_matrix(np.triu(Pm)), q, sp.csc_matrix(np.array(rows)), np.array(lower),
                 np.array(upper), eps_abs=1e-10, eps_rel=1e-10, polishing=True, max_iter=2_000_000,
                 verbose=False)
    res = solver.solve(raise_error=True)
    assert res.info.status == "solved", res.info.status
    omega = res.x[io:io + N]
    const = DT * w.P * omega_last**2
    return omega, float(res.info.obj_val) + const


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_horizon_qp_matches_independent_formulation(seed):
    rng = np.random.default_rng(seed)
    w, omega_max, theta0, ref, lo, hi, omega_last = _random_instance(rng)
    qp = HorizonQP(N, DT, w, omega_max)
    res = qp.solve(theta0, ref, lo, hi, omega_last)
    assert res.status is SolveStatus.SOLVED and res.ok
    assert res.omega.shape == (N,) and res.theta.shape == (N,)
    # constraints, recomputed from the inputs
    theta = theta0 + DT * np.cumsum(res.omega)
    np.testing.assert_allclose(res.theta, theta, atol=1e-12)
    assert np.all(theta >= lo - 1e-6) and np.all(theta <= hi + 1e-6)
    assert np.all(np.abs(res.omega) <= omega_max + 1e-6)
    assert 0.0 <= res.max_violation < 1e-6
    # the reported objective is the cost of the reported inputs
    own = _cost(res.omega, theta0, ref, w, omega_last)
    assert res.objective == pytest.approx(own, rel=1e-6, abs=1e-9)
    # and it is the optimum of the independent formulation
    omega_ref, obj_ref = _solve_reference(w, omega_max, theta0, ref, lo, hi, omega_last)
    assert _cost(omega_ref, theta0, ref, w, omega_last) == pytest.approx(obj_ref, rel=1e-6, abs=1e-9)
    assert own == pytest.approx(obj_ref, rel=1e-5, abs=1e-8)
    assert res.objective == pytest.approx(obj_ref, rel=1e-5, abs=1e-8)
    # the inputs are unique (R > 0 makes the cost strictly convex in omega)
    np.testing.assert_allclose(res.omega, omega_ref, atol=1e-4)


def test_horizon_qp_unconstrained_tracks_reference():
    # the reference is reachable: theta_k = theta0 + k * DT * 0.5
    w = HorizonWeights(S=1.0, Q=100.0, R=1e-6, P=1e-6)
    qp = HorizonQP(N, DT, w, 2.0)
    ref = 1.0 + DT * 0.5 * np.arange(1, N + 1)
    res = qp.solve(1.0, ref, np.full(N, -np.inf), np.full(N, np.inf), 0.5)
    assert res.ok
    np.testing.assert_allclose(res.omega, 0.5, atol=1e-6)
    np.testing.assert_allclose(res.theta, ref, atol=1e-6)
    assert res.objective == pytest.approx(DT * 1e-6 * 0.25 * N, abs=1e-8)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, N - 1), st.floats(0.01, 2.0), st.booleans())
def test_horizon_qp_infeasible_bounds(seed, k, excess, above):
    rng = np.random.default_rng(seed)
    w, omega_max, theta0, ref, lo, hi, omega_last = _random_instance(rng)
    lo = np.full(N, -np.inf)
    hi = np.full(N, np.inf)
    reach = (k + 1) * DT * omega_max  # the farthest theta_{k+1} can get from theta0
    if above:
        lo[k], hi[k] = theta0 + reach + excess, theta0 + reach + excess + 1.0
    else:
        lo[k], hi[k] = theta0 - reach - excess - 1.0, theta0 - reach - excess
    qp = HorizonQP(N, DT, w, omega_max)
    res = qp.solve(theta0, ref, lo, hi, omega_last)
    assert res.status is SolveStatus.INFEASIBLE
    assert not res.ok
    assert math.isnan(res.objective)
    np.testing.assert_array_equal(res.omega, np.zeros(N))
    # the same object still solves a feasible instance afterwards
    ok = qp.solve(theta0, ref, np.full(N, -np.inf), np.full(N, np.inf), omega_last)
    assert ok.ok
    fresh = HorizonQP(N, DT, w, omega_max).solve(theta0, ref, np.full(N, -np.inf),
                                                 np.full(N, np.inf), omega_last)
    # (DAQP's proximal iterations stop early along flat directions of the cost: after an infeasible
    # solve omega was seen to differ by up to 2e-5 while the costs agree to ~1e-11)
    np.testing.assert_allclose(ok.omega, fresh.omega, atol=1e-4)
    assert ok.objective == pytest.approx(fresh.objective, rel=1e-7, abs=1e-9)


def test_horizon_qp_crossed_bounds_are_infeasible():
    qp = HorizonQP(N, DT, HorizonWeights(1.0, 1.0, 1.0, 1.0), 1.0)
    lo = np.zeros(N)
    hi = np.ones(N)
    lo[3], hi[3] = 0.5, 0.4
    res = qp.solve(0.0, np.zeros(N), lo, hi, 0.0)
    assert res.status is SolveStatus.INFEASIBLE


@settings(max_examples=5, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_warm_start_gives_the_same_results_as_fresh_solvers(seed):
    rng = np.random.default_rng(seed)
    w, omega_max, theta0, ref, _, _, omega_last = _random_instance(rng)
    warm = HorizonQP(N, DT, w, omega_max)
    omega_f = rng.uniform(-0.8, 0.8, N) * omega_max
    width_lo = rng.uniform(0.05, 1.0, N)
    width_hi = rng.uniform(0.05, 1.0, N)
    for step in range(50):
        # a slowly changing instance
        theta0 += 0.02 * rng.standard_normal()
        ref = ref + 0.05 * rng.standard_normal(N)
        omega_f = np.clip(omega_f + 0.05 * omega_max * rng.standard_normal(N), -0.9 * omega_max,
                          0.9 * omega_max)
        theta_f = theta0 + DT * np.cumsum(omega_f)
        lo, hi = theta_f - width_lo, theta_f + width_hi
        if step % 7 == 3:
            lo[2:5] = -np.inf
        if step == 25:  # one unreachable instance in the middle of the sequence
            lo[5] = theta0 + 6 * DT * omega_max + 0.5
            hi[5] = lo[5] + 1.0
        a = warm.solve(theta0, ref, lo, hi, omega_last)
        b = HorizonQP(N, DT, w, omega_max).solve(theta0, ref, lo, hi, omega_last)
        assert a.status is b.status
        if step == 25:
            assert a.status is SolveStatus.INFEASIBLE
            continue
        assert a.ok
        np.testing.assert_allclose(a.omega, b.omega, atol=1e-4)
        assert a.objective == pytest.approx(b.objective, rel=1e-7, abs=1e-9)
        assert a.max_violation < 1e-6
        omega_last = float(a.omega[0])


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_acceleration_limited_qp_matches_independent_formulation(seed):
    rng = np.random.default_rng(seed)
    w, omega_max, theta0, ref, _, _, omega_last = _random_instance(rng)
    alpha, period = float(rng.uniform(0.5, 10.0)), 0.05
    lo, hi = np.full(N, -np.inf), np.full(N, np.inf)  # rate limits alone are always feasible
    qp = HorizonQP(N, DT, w, omega_max, accel_max=alpha, period=period)
    res = qp.solve(theta0, ref, lo, hi, omega_last)
    assert res.ok
    steps = np.diff(np.r_[omega_last, res.omega])
    assert abs(steps[0]) <= alpha * period + 1e-7
    assert np.all(np.abs(steps[1:]) <= alpha * DT + 1e-7)
    _, obj = _solve_reference(w, omega_max, theta0, ref, lo, hi, omega_last, (alpha, period))
    assert res.objective == pytest.approx(obj, rel=1e-5, abs=1e-6)


@settings(max_examples=5, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans(), st.booleans())
def test_daqp_from_compiled_code_gives_what_daqp_model_gives(seed, soft, rate_limited):
    """The default path calls DAQP's C functions from compiled code; ``daqp.Model`` from Python is
    the reference. Same solver, data, settings and warm start: the same numbers, bit for bit, over a
    sequence of warm-started solves that includes infeasible ones."""
    rng = np.random.default_rng(seed)
    w, omega_max, theta0, ref, lo, hi, omega_last = _random_instance(rng)
    options = {"soft_penalty": 5.0 if soft else None,
               "accel_max": 2.0 if rate_limited else math.inf, "period": 0.1}
    native = HorizonQP(N, DT, w, omega_max, **options)
    model = HorizonQP(N, DT, w, omega_max, backend=DaqpBackend(), **options)
    assert native._native is not None and model._native is None
    statuses = set()
    for step in range(30):
        theta0 += 0.05 * rng.standard_normal()
        lo, hi = lo + 0.05 * rng.standard_normal(N), hi + 0.05 * rng.standard_normal(N)
        if step % 10 == 4:  # beyond what the inputs reach, or crossed
            lo[6] = theta0 + 7 * DT * omega_max + 0.5
        a = native.solve(theta0, ref, lo, hi, omega_last)
        b = model.solve(theta0, ref, lo, hi, omega_last)
        statuses.add(a.status)
        assert (a.status, a.iterations) == (b.status, b.iterations)
        np.testing.assert_array_equal(a.omega, b.omega)
        np.testing.assert_array_equal(a.theta, b.theta)
        assert a.objective == b.objective or (math.isnan(a.objective) and math.isnan(b.objective))
        assert a.solve_time > 0.0 or not a.ok
        if a.ok:
            omega_last = float(a.omega[0])
    assert SolveStatus.SOLVED in statuses


def test_the_compiled_daqp_path_refuses_vectors_it_cannot_read_in_place():
    H, f, A = horizon_matrices(N, DT, HorizonWeights(1.0, 1.0, 0.1, 1.0))
    m = 2 * N + A.shape[0]
    lower, upper = np.zeros(2 * m)[::2], np.ones(m)
    with pytest.raises(ValueError, match="lower: DAQP reads it in place"):
        DaqpWorkspace(H, np.r_[np.zeros(N), f], A, lower, upper, 1e-9, 1000, 1e-6)


def test_an_unsupported_daqp_release_is_refused_by_name(monkeypatch):
    monkeypatch.setattr(daqp_c.importlib.metadata, "version", lambda name: "0.12.0")
    with pytest.raises(ImportError, match=r"daqp: fpmpc needs DAQP 0\.11\.x, found 0\.12\.0"):
        daqp_c.check_layout()
    monkeypatch.undo()
    daqp_c.check_layout()  # the installed release passes


def test_without_compilation_the_controller_runs_the_same_numbers(tmp_path):
    """``NUMBA_DISABLE_JIT=1`` (for stepping through the kernels in a debugger) runs every compiled
    function as Python and calls DAQP through ctypes: the first seconds of Case 1 give the same
    trajectory as the compiled controller. The process imports a copy of the package that has no
    cache at all, as after a fresh installation (numba would otherwise load cached code)."""
    import dataclasses
    import os
    import shutil
    import subprocess
    import sys

    import fpmpc
    from fpmpc.scenarios.scenario import load_scenario
    from fpmpc.sim.simulate import SimulationSettings, simulate

    copy = tmp_path / "src" / "fpmpc"
    shutil.copytree(Path(fpmpc.__file__).parent, copy, ignore=shutil.ignore_patterns("__pycache__"))
    script = (
        "import dataclasses, sys, numpy as np, fpmpc\n"
        "assert fpmpc.__file__.startswith(sys.argv[2]), fpmpc.__file__\n"
        "from fpmpc.scenarios.scenario import load_scenario\n"
        "from fpmpc.sim.simulate import SimulationSettings, simulate\n"
        "sc = dataclasses.replace(load_scenario('case1'), duration=2.0)\n"
        "t = simulate(sc, 'proposed', SimulationSettings(record_diagnostics=False))\n"
        "np.save(sys.argv[1], np.column_stack([t.column(c) for c in ('X', 'Y', 'theta_r', 'theta_t')]))\n"
    )
    out = tmp_path / "nojit.npy"
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
           "PYTHONPATH": os.pathsep.join([str(copy.parent), os.environ.get("PYTHONPATH", "")])}
    subprocess.run([sys.executable, "-c", script, str(out), str(copy)], check=True, env=env,
                   timeout=600)
    t = simulate(dataclasses.replace(load_scenario("case1"), duration=2.0), "proposed",
                 SimulationSettings(record_diagnostics=False))
    compiled = np.column_stack([t.column(c) for c in ("X", "Y", "theta_r", "theta_t")])
    np.testing.assert_allclose(np.load(out), compiled, atol=1e-9)


def test_only_a_qp_solved_by_compiled_code_hands_out_its_native_arguments():
    w = HorizonWeights(1.0, 1.0, 0.1, 0.1)
    native = HorizonQP(N, DT, w, 0.5)
    head, tail = native.native_arguments
    assert len(head) == 10 and len(tail) == 7 and head[-1] == N
    with pytest.raises(ValueError, match="native_arguments: this QP solves through a backend"):
        _ = HorizonQP(N, DT, w, 0.5, backend=DaqpBackend()).native_arguments


@pytest.mark.parametrize("backend", [None, DaqpBackend()], ids=["native", "backend"])
def test_a_solution_beyond_the_violation_limit_is_not_converged(backend):
    """The acceptance rule of both solve paths: with a limit no solution can meet (a negative
    violation), a solved instance is reported NOT_CONVERGED, with zero inputs; with the default
    limit the same instance is solved."""
    w, omega_max, theta0, ref, lo, hi, omega_last = _random_instance(np.random.default_rng(3))
    plain = HorizonQP(N, DT, w, omega_max).solve(theta0, ref, lo, hi, omega_last)
    assert plain.status is SolveStatus.SOLVED
    strict = HorizonQP(N, DT, w, omega_max, backend=backend, violation_limit=-1.0)
    got = strict.solve(theta0, ref, lo, hi, omega_last)
    assert got.status is SolveStatus.NOT_CONVERGED
    assert np.all(got.omega == 0.0) and np.all(np.isnan(got.theta))
