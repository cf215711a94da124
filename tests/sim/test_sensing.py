"""Tests of fpmpc.sim.sensing: perfect and noisy perception, latency compensation, the Kalman filter."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fpmpc.errors import ObservationError, ParameterError
from fpmpc.sim.sensing import MAX_LATENCY, ConstantVelocityKF, Perception, SensingSpec, Sensor

DT = 0.05  # [s] default control period


def _constant_velocity(p0, v):
    p0, v = np.asarray(p0, dtype=float), np.asarray(v, dtype=float)
    return (lambda t: p0 + v * t), (lambda t: v.copy())


def _circling(count: int):
    """Tracks on circles (accelerating): positions and velocities as functions of time."""
    centres = np.arange(2.0 * count).reshape(count, 2)
    rate = 0.3 + 0.1 * np.arange(count)  # [rad/s]
    radius = 1.0 + 0.5 * np.arange(count)  # [m]

    def positions(t):
        a = rate * t
        return centres + radius[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1)

    def velocities(t):
        a = rate * t
        return (radius * rate)[:, None] * np.stack([-np.sin(a), np.cos(a)], axis=1)

    return positions, velocities


def _run(sensor: Sensor, times) -> list[Perception]:
    return [sensor.observe(t) for t in times]


def _assert_spd(p: np.ndarray) -> None:
    assert np.array_equal(p, np.swapaxes(p, -1, -2))
    assert np.all(np.linalg.eigvalsh(p) > 0.0)


# --- perfect sensing ----------------------------------------------------------------------------


def test_perfect_sensing_returns_the_truth():
    pos, vel = _circling(3)
    sensor = Sensor(SensingSpec(), pos, vel, 3)
    assert sensor.spec.is_perfect
    for t in (0.0, 0.05, 1.3, 7.77):
        out = sensor.observe(t)
        assert np.array_equal(out.positions, pos(t))
        assert np.array_equal(out.velocities, vel(t))
        assert out.covariance is None
        assert out.measured_at == t
        assert out.count == 3
        assert not out.positions.flags.writeable


@pytest.mark.parametrize(
    "spec", [SensingSpec(position_noise=0.01), SensingSpec(latency=0.1), SensingSpec(velocity="estimated")]
)
def test_imperfect_specs_are_not_perfect(spec):
    assert not spec.is_perfect


def test_no_obstacles():
    for spec in (SensingSpec(), SensingSpec(position_noise=0.1, velocity="estimated", latency=0.1)):
        sensor = Sensor(spec, lambda t: np.zeros((0, 2)), lambda t: np.zeros((0, 2)), 0)
        for t in (0.0, 0.05, 0.1):
            out = sensor.observe(t)
            assert out.positions.shape == (0, 2) and out.velocities.shape == (0, 2)


def test_truth_of_the_wrong_shape_is_rejected():
    sensor = Sensor(SensingSpec(), lambda t: np.zeros((2, 2)), lambda t: np.zeros((2, 2)), 3)
    with pytest.raises(ObservationError, match=r"sensor\.positions"):
        sensor.observe(0.0)


# --- determinism and noise ----------------------------------------------------------------------


@pytest.mark.parametrize("velocity", ["known", "estimated"])
def test_same_seed_same_outputs_different_seed_different_outputs(velocity):
    pos, vel = _circling(4)
    times = DT * np.arange(30)

    def perceptions(seed):
        spec = SensingSpec(position_noise=0.05, velocity=velocity, latency=0.1, seed=seed)
        return _run(Sensor(spec, pos, vel, 4), times)

    a, b, c = perceptions(7), perceptions(7), perceptions(8)
    for x, y, w in zip(a, b, c, strict=True):
        assert np.array_equal(x.positions, y.positions)
        assert np.array_equal(x.velocities, y.velocities)
        assert x.measured_at == y.measured_at == w.measured_at
        if velocity == "estimated":
            assert np.array_equal(x.covariance, y.covariance)
        assert not np.array_equal(x.positions, w.positions)
    if velocity == "estimated":
        assert not np.array_equal(a[-1].velocities, c[-1].velocities)


def test_noise_has_the_requested_standard_deviation():
    sigma, count, calls = 0.2, 400, 50
    truth = np.random.default_rng(3).uniform(-5.0, 5.0, (count, 2))
    still = np.zeros((count, 2))
    sensor = Sensor(SensingSpec(position_noise=sigma, seed=11), lambda t: truth, lambda t: still, count)
    err = np.stack([sensor.observe(DT * k).positions - truth for k in range(calls)])  # (calls, J, 2)
    n = err.size
    # Sample std of n normal draws: standard error sigma / sqrt(2 n); sample mean: sigma / sqrt(n).
    assert abs(err.std() - sigma) < 5.0 * sigma / math.sqrt(2.0 * n)
    assert abs(err.mean()) < 5.0 * sigma / math.sqrt(n)
    for axis in (0, 1):
        e = err[..., axis].ravel()
        assert abs(e.std() - sigma) < 5.0 * sigma / math.sqrt(2.0 * e.size)
    # Independent across coordinates and across calls.
    r_xy = np.corrcoef(err[..., 0].ravel(), err[..., 1].ravel())[0, 1]
    r_lag = np.corrcoef(err[1:].ravel(), err[:-1].ravel())[0, 1]
    assert abs(r_xy) < 5.0 / math.sqrt(n / 2) and abs(r_lag) < 5.0 / math.sqrt(n)


# --- latency ------------------------------------------------------------------------------------


@settings(max_examples=50, deadline=None)
@given(
    st.tuples(st.floats(-10.0, 10.0), st.floats(-10.0, 10.0)),
    st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)),
    st.floats(0.0, MAX_LATENCY),
    st.floats(0.0, 20.0),
)
def test_latency_compensation_is_exact_for_constant_velocity(p0, v, latency, t):
    pos, vel = _constant_velocity([p0, (1.0, 2.0)], [v, (0.5, -0.25)])
    out = Sensor(SensingSpec(latency=latency), pos, vel, 2).observe(t)
    assert out.measured_at == max(0.0, t - latency)
    np.testing.assert_allclose(out.positions, pos(t), rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(out.velocities, vel(t))
    assert out.covariance is None


def test_known_velocity_is_the_velocity_at_the_measurement_time():
    pos, vel = _circling(3)
    latency, t = 0.3, 2.0
    out = Sensor(SensingSpec(latency=latency), pos, vel, 3).observe(t)
    t_m = t - latency
    assert out.measured_at == pytest.approx(t_m)
    np.testing.assert_array_equal(out.velocities, vel(t_m))
    np.testing.assert_allclose(out.positions, pos(t_m) + vel(t_m) * latency, atol=1e-12)
    # The truth accelerates, so the extrapolation is not exact (but it is better than no compensation).
    miss = np.linalg.norm(out.positions - pos(t), axis=1)
    stale = np.linalg.norm(pos(t_m) - pos(t), axis=1)
    assert np.all(miss > 1e-6) and np.all(miss < stale)


# --- the Kalman filter --------------------------------------------------------------------------


def _reference_kf(spec: SensingSpec, times, zs):
    """One track, straight from the textbook equations (standard covariance update)."""
    r2 = spec.measurement_std**2
    h = np.hstack([np.eye(2), np.zeros((2, 2))])
    x = np.array([*zs[0], 0.0, 0.0])
    p = np.diag([r2, r2, spec.initial_velocity_std**2, spec.initial_velocity_std**2])
    for k in range(1, len(times)):
        dt = times[k] - times[k - 1]
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        q = spec.process_noise * np.kron([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]], np.eye(2))
        x, p = f @ x, f @ p @ f.T + q
        k_gain = p @ h.T @ np.linalg.inv(h @ p @ h.T + r2 * np.eye(2))
        x = x + k_gain @ (zs[k] - h @ x)
        p = (np.eye(4) - k_gain @ h) @ p
    return x, p


def test_filter_matches_the_textbook_equations_track_by_track():
    spec = SensingSpec(position_noise=0.05, velocity="estimated", process_noise=0.8, initial_velocity_std=2.0)
    rng = np.random.default_rng(5)
    count = 6
    times = np.cumsum(np.r_[0.0, rng.uniform(0.01, 0.2, 40)])  # irregular sampling
    zs = rng.normal(0.0, 1.0, (count, 2)) + np.cumsum(rng.normal(0.0, 0.1, (len(times), count, 2)), axis=0)
    kf = ConstantVelocityKF(count, spec)
    for n, (t, z) in enumerate(zip(times, zs, strict=True), start=1):
        kf.update(t, z)
        if n not in (1, 2, 3, 10, len(times)):
            continue
        for j in range(count):
            x, p = _reference_kf(spec, times[:n], zs[:n, j])
            np.testing.assert_allclose(kf.mean[j], x, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(kf.covariance[j], p, rtol=1e-7, atol=1e-14)


def test_noiseless_filter_converges_to_the_true_velocity():
    count = 8
    rng = np.random.default_rng(2)
    p0, v = rng.uniform(-5.0, 5.0, (count, 2)), rng.uniform(-1.5, 1.5, (count, 2))
    kf = ConstantVelocityKF(count, SensingSpec(velocity="estimated"))
    for k in range(40):
        kf.update(k * DT, p0 + v * k * DT)
    assert np.max(np.abs(kf.mean[:, 2:] - v)) < 1e-3
    # Its prediction is then the constant-velocity truth.
    mean, _ = kf.predict(39 * DT + 0.5)
    np.testing.assert_allclose(mean[:, :2], p0 + v * (39 * DT + 0.5), atol=1e-3)


def test_estimated_sensor_with_latency_converges_and_compensates():
    count, latency = 5, 0.2
    rng = np.random.default_rng(4)
    pos, vel = _constant_velocity(rng.uniform(-5.0, 5.0, (count, 2)), rng.uniform(-1.0, 1.0, (count, 2)))
    sensor = Sensor(SensingSpec(velocity="estimated", latency=latency), pos, vel, count)
    outs = _run(sensor, DT * np.arange(60))
    last = outs[-1]
    t = DT * 59
    assert last.measured_at == pytest.approx(t - latency)
    assert last.covariance is not None and last.covariance.shape == (count, 4, 4)
    np.testing.assert_allclose(last.velocities, vel(t), atol=1e-3)
    np.testing.assert_allclose(last.positions, pos(t), atol=1e-3)
    # The prediction over the latency widens the position uncertainty beyond the filtered one.
    assert np.all(last.covariance[:, 0, 0] > sensor.filter.covariance[:, 0, 0])


def test_filter_velocity_beats_finite_differences():
    sigma, count, updates = 0.05, 300, 200
    rng = np.random.default_rng(9)
    p0, v = rng.uniform(-5.0, 5.0, (count, 2)), rng.uniform(-1.0, 1.0, (count, 2))
    kf = ConstantVelocityKF(count, SensingSpec(position_noise=sigma, velocity="estimated"))
    z_prev = z = None
    for k in range(updates):
        z_prev, z = z, p0 + v * k * DT + sigma * rng.standard_normal((count, 2))
        kf.update(k * DT, z)
    kf_rms = np.sqrt(np.mean((kf.mean[:, 2:] - v) ** 2))
    fd_rms = np.sqrt(np.mean(((z - z_prev) / DT - v) ** 2))
    assert fd_rms == pytest.approx(sigma * math.sqrt(2.0) / DT, rel=0.1)  # the predicted 1.41 m/s
    assert kf_rms < 0.2 * sigma * math.sqrt(2.0) / DT
    # The filter's own velocity std is an honest (here conservative) bound on its error.
    assert kf_rms < 1.5 * np.sqrt(np.mean(kf.covariance[:, 2, 2]))


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(0.0, 2.0), min_size=1, max_size=30),
    st.floats(0.0, 1.0),
    st.floats(0.0, 5.0),
    st.floats(1e-3, 10.0),
    st.integers(0, 2**32 - 1),
)
def test_covariances_stay_symmetric_positive_definite(gaps, sigma, q, v0, seed):
    spec = SensingSpec(position_noise=sigma, velocity="estimated", process_noise=q, initial_velocity_std=v0)
    rng = np.random.default_rng(seed)
    kf = ConstantVelocityKF(3, spec)
    t = 0.0
    for gap in [0.0, *gaps]:
        t += gap
        kf.update(t, rng.normal(0.0, 10.0, (3, 2)))
        _assert_spd(kf.covariance)
        _, cov = kf.predict(t + 0.3)
        _assert_spd(cov)


@pytest.mark.slow
@pytest.mark.parametrize("latency", [0.0, 0.1])
def test_nees_is_consistent_with_chi_square_4(latency):
    """Truth drawn from the filter's own model: the NEES of the reported state is chi-square(4)."""
    sigma, q, v0 = 0.05, 0.5, 1.0
    seeds, count, steps = 25, 20, 120
    lag = round(latency / DT)
    eye = np.eye(2)
    q_cov = q * np.block([[DT**3 / 3 * eye, DT**2 / 2 * eye], [DT**2 / 2 * eye, DT * eye]])
    chol = np.linalg.cholesky(q_cov)
    trans = np.eye(4)
    trans[:2, 2:] = DT * eye
    nees = []
    for seed in range(seeds):
        rng = np.random.default_rng(1000 + seed)
        state = np.concatenate([rng.uniform(-5.0, 5.0, (count, 2)), v0 * rng.standard_normal((count, 2))], 1)
        traj = [state]
        for _ in range(steps + lag):
            traj.append(traj[-1] @ trans.T + rng.standard_normal((count, 4)) @ chol.T)
        traj = np.array(traj)  # (steps + lag + 1, J, 4), at times DT * index
        spec = SensingSpec(position_noise=sigma, velocity="estimated", latency=latency, seed=seed,
                           process_noise=q, initial_velocity_std=v0)
        sensor = Sensor(spec, lambda t, tr=traj: tr[round(t / DT), :, :2],
                        lambda t, tr=traj: tr[round(t / DT), :, 2:], count)
        for k in range(lag, steps + lag + 1):
            out = sensor.observe(k * DT)
        err = np.concatenate([out.positions, out.velocities], axis=1) - traj[steps + lag]
        nees.append(np.einsum("ja,jab,jb->j", err, np.linalg.inv(out.covariance), err))
    nees = np.concatenate(nees)
    n = nees.size
    # chi-square(4): mean 4, variance 8; P(NEES <= 9.488) = 0.95.
    assert abs(nees.mean() - 4.0) < 5.0 * math.sqrt(8.0 / n)
    inside = np.mean(nees <= 9.488)
    assert abs(inside - 0.95) < 5.0 * math.sqrt(0.95 * 0.05 / n)


# --- validation ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("position_noise", -0.1),
        ("position_noise", math.nan),
        ("position_noise", math.inf),
        ("position_noise", True),
        ("position_noise", "0.1"),
        ("velocity", "measured"),
        ("velocity", 1),
        ("latency", -0.01),
        ("latency", MAX_LATENCY + 0.01),
        ("latency", math.nan),
        ("latency", False),
        ("seed", -1),
        ("seed", 1.5),
        ("seed", True),
        ("process_noise", -1.0),
        ("process_noise", math.inf),
        ("initial_velocity_std", 0.0),
        ("initial_velocity_std", -1.0),
        ("initial_velocity_std", math.nan),
        ("min_measurement_std", 0.0),
        ("min_measurement_std", math.inf),
        ("min_measurement_std", True),
    ],
)
def test_invalid_spec_raises_naming_the_field(field, value):
    with pytest.raises(ParameterError, match=rf"^sensing\.{field}:"):
        SensingSpec(**{field: value})


def test_boundary_specs_are_accepted():
    spec = SensingSpec(position_noise=0.0, latency=MAX_LATENCY, process_noise=0.0, velocity="estimated")
    assert spec.measurement_std == spec.min_measurement_std
    assert SensingSpec(position_noise=0.3).measurement_std == 0.3


def test_time_going_backwards_raises():
    kf = ConstantVelocityKF(2, SensingSpec(velocity="estimated"))
    with pytest.raises(ParameterError, match=r"kf\.predict"):
        kf.predict(0.0)  # no measurement yet
    kf.update(1.0, np.zeros((2, 2)))
    kf.update(1.0, np.zeros((2, 2)))  # the same time again is allowed
    with pytest.raises(ParameterError, match="backwards"):
        kf.update(0.99, np.zeros((2, 2)))
    with pytest.raises(ParameterError, match=r"kf\.predict"):
        kf.predict(0.5)
    with pytest.raises(ParameterError, match="time must be a finite number"):
        kf.update(math.nan, np.zeros((2, 2)))
    with pytest.raises(ObservationError, match=r"kf\.update"):
        kf.update(2.0, np.zeros((3, 2)))
    assert kf.time == 1.0  # the rejected calls changed nothing

    pos, vel = _constant_velocity(np.zeros((2, 2)), np.ones((2, 2)))
    sensor = Sensor(SensingSpec(velocity="estimated", position_noise=0.01), pos, vel, 2)
    sensor.observe(1.0)
    with pytest.raises(ParameterError, match="backwards"):
        sensor.observe(0.5)
