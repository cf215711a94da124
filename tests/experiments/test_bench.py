"""The benchmark: records, executors, summary."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from fpmpc.errors import ParameterError
from fpmpc.experiments.bench import (
    OUTCOMES,
    RECORD_FIELDS,
    TIMING_FIELDS,
    LocalExecutor,
    Task,
    read_records,
    run_campaign,
    summarize,
    summary_markdown,
)
from fpmpc.scenarios.scenario import load_scenario, scenario_to_dict


def _tasks(methods=("proposed", "conventional")) -> list[Task]:
    short = []
    for i, name in enumerate(("case1", "case2")):
        mapping = scenario_to_dict(load_scenario(name))
        mapping["duration"] = 6.0  # keep the test quick
        short.extend(Task("file", None, i, m, mapping) for m in methods)
    return short


def _without_timings(path: Path) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMING_FIELDS} for r in read_records(path)]


@pytest.mark.slow
def test_records_stream_in_task_order_and_do_not_depend_on_workers(tmp_path):
    tasks = _tasks()
    one = run_campaign(tasks, LocalExecutor(1), tmp_path / "w1", progress=False)
    two = run_campaign(tasks, LocalExecutor(2), tmp_path / "w2", progress=False)
    with one.open() as fh:
        header = next(csv.reader(fh))
    assert tuple(header) == RECORD_FIELDS
    rows = _without_timings(one)
    assert [(r["index"], r["method"]) for r in rows] == [(t.index, t.method) for t in tasks]
    assert rows == _without_timings(two)
    assert all(r["outcome"] in OUTCOMES for r in rows)


@pytest.mark.slow
def test_dask_executor_gives_the_local_records(tmp_path):
    distributed = pytest.importorskip("distributed")
    from fpmpc.experiments.bench import DaskExecutor

    tasks = _tasks(("proposed",))
    local = run_campaign(tasks, LocalExecutor(1), tmp_path / "local", progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask = run_campaign(tasks, DaskExecutor(cluster.scheduler_address, window=3),
                            tmp_path / "dask", progress=False)
    assert _without_timings(dask) == _without_timings(local)


def test_summary_rates_and_means(tmp_path):
    path = tmp_path / "records.csv"
    base = {k: "" for k in RECORD_FIELDS}
    rows = [
        {**base, "family": "f", "method": "m", "outcome": "reached_goal", "time_to_goal": 10.0,
         "path_length": 5.0, "min_clearance": 0.5, "max_abs_omega_r": 1.0,
         "mean_abs_domega_r_dt": 2.0, "mean_abs_domega_t_dt": 1.0, "step_time_median_ms": 1.0,
         "step_time_p95_ms": 2.0},
        {**base, "family": "f", "method": "m", "outcome": "reached_goal", "time_to_goal": 20.0,
         "path_length": 7.0, "min_clearance": 0.3, "max_abs_omega_r": 0.5,
         "mean_abs_domega_r_dt": 4.0, "mean_abs_domega_t_dt": 1.0, "step_time_median_ms": 3.0,
         "step_time_p95_ms": 4.0},
        {**base, "family": "f", "method": "m", "outcome": "collision", "time_to_goal": "",
         "path_length": 3.0, "min_clearance": -0.01, "max_abs_omega_r": 1.5,
         "mean_abs_domega_r_dt": 0.0, "mean_abs_domega_t_dt": 1.0, "step_time_median_ms": 2.0,
         "step_time_p95_ms": 3.0},
    ]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=RECORD_FIELDS)
        w.writeheader()
        w.writerows(rows)
    (s,) = summarize(path)
    assert s["runs"] == 3
    assert s["reached_goal_rate"] == pytest.approx(2 / 3)
    assert s["collision_rate"] == pytest.approx(1 / 3)
    assert s["infeasible_rate"] == 0.0 and s["timeout_rate"] == 0.0
    assert s["time_to_goal_mean"] == pytest.approx(15.0)  # successes only
    assert s["path_length_mean"] == pytest.approx(6.0)
    assert s["max_abs_omega_r"] == 1.5
    assert s["mean_abs_domega_r_dt"] == pytest.approx(2.0)
    assert s["clearance_min"] == pytest.approx(-0.01)
    assert s["step_time_median_ms"] == pytest.approx(2.0)
    table = summary_markdown([s])
    assert "| f | m | - | 3 | 67% | 33% | 0% | 0% | 0% |" in table


def test_settings_are_applied_and_recorded():
    from fpmpc.experiments.bench import Setting, run_task

    mapping = {"name": "s", "start": {"position": [0.0, 0.0]}, "goal": {"position": [3.0, 0.0]},
               "obstacles": [{"position": [1.5, 2.0], "velocity": [0.0, -0.2], "radius": 0.2}],
               "duration": 2.0}
    setting = Setting("relax", 0.05, "weave")
    applied = setting.apply(mapping, 7)
    assert applied["controller"] == {"fallback": "relax"}
    assert applied["sensing"] == {"position_noise": 0.05, "velocity": "estimated", "seed": 7}
    assert applied["obstacles"][0]["motion"]["type"] == "weave"
    assert "motion" not in mapping["obstacles"][0]  # the mapping itself is unchanged
    fpmpc_record = run_task(Task("file", None, 7, "proposed", mapping, setting))
    got = (fpmpc_record["fallback"], fpmpc_record["noise"], fpmpc_record["motion"])
    assert got == ("relax", 0.05, "weave")
    baseline = run_task(Task("file", None, 7, "fpm", mapping, setting))
    assert baseline["fallback"] is None  # the baselines have no fallback setting
    with pytest.raises(ParameterError, match=r"^noise"):
        Setting(noise=-0.1)
