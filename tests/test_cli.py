"""The command line: files written, exit statuses, one-line errors."""

from __future__ import annotations

import csv
import json
import math
from importlib.resources import files

import pytest

from fpmpc.cli import main

CASE2 = files("fpmpc") / "scenarios" / "case2.yaml"
METRIC_KEYS = {"scenario", "method", "outcome", "end_time", "time_to_goal", "failure_time",
               "min_clearance", "path_length", "max_abs_omega_r", "max_abs_omega_t", "steps",
               "control_period", "step_time_ms"}


def test_simulate_writes_metrics_and_trajectory(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "case1", "--method", "conventional", "--out", str(out), "--no-figures"]) == 0
    line = capsys.readouterr().out.splitlines()[0]
    assert "case1 [conventional]" in line
    record = json.loads((out / "metrics.json").read_text())
    assert set(record) >= METRIC_KEYS
    assert set(record["step_time_ms"]) == {"median", "p95", "max"}
    with (out / "trajectory.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == record["steps"]
    for col in ("t", "X", "Y", "theta_r", "theta_t", "omega_r", "omega_t", "u_x", "u_y", "clearance"):
        assert col in rows[0]


def test_bad_scenario_exits_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nstart: {position: [0, 0]}\ngoal: {position: [5, 0]}\n"
                   "obstacles:\n  - {position: [3, 0], radius: -1}\n")
    assert main(["simulate", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "obstacles[0].radius" in err[0]


def test_scenarios_lists_builtins(capsys):
    assert main(["scenarios"]) == 0
    names = [line.split("\t")[0] for line in capsys.readouterr().out.splitlines()]
    assert {"case1", "case2"} <= set(names)


def test_bad_flag_exits_2_with_one_line(capsys):
    assert main(["simulate", "case1", "--method", "bogus"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--method" in err[0]


def test_unknown_scenario_exits_2_and_suggests(capsys):
    assert main(["simulate", "case3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "case1" in err[0]


def test_irsim_convert_is_one_command_under_irsim(capsys):
    assert main(["--help"]) == 0
    top = capsys.readouterr().out
    assert "irsim" in top and "irsim-convert" not in top
    assert main(["irsim", "--help"]) == 0
    assert "fpmpc irsim convert [options] IN OUT" in capsys.readouterr().out
    assert main(["irsim", "convert", "--help"]) == 0
    assert capsys.readouterr().out.startswith("usage: fpmpc irsim convert")
    assert main(["irsim", "convert", "only_one.yaml"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "OUT" in err[0] and "fpmpc irsim convert --help" in err[0]
    assert main(["irsim-convert", "a.yaml", "b.yaml"]) == 2


@pytest.mark.slow
def test_generate_and_bench_from_the_command_line(tmp_path, capsys):
    scen = tmp_path / "scen"
    assert main(["scenarios", "generate", "--family", "static", "--count", "2", "--seed", "3",
                 "--out", str(scen)]) == 0
    files = sorted(scen.glob("*.yaml"))
    assert len(files) == 2
    out = tmp_path / "bench"
    # files alone: no generated scenarios are added (no --families, no --count)
    assert main(["bench", "--scenarios", str(scen), "--methods", "fpm,proposed",
                 "--workers", "1", "--out", str(out), "--no-progress"]) == 0
    with (out / "records.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["index"], r["method"]) for r in rows] == [
        ("0", "fpm"), ("0", "proposed"), ("1", "fpm"), ("1", "proposed")]
    summary = json.loads((out / "summary.json").read_text())
    assert {s["method"] for s in summary} == {"fpm", "proposed"}
    assert all(s["runs"] == 2 for s in summary)
    for name in ("summary.md", "rates.png", "step_times.png"):
        assert (out / name).exists()


def test_bench_rejects_an_unknown_method(capsys):
    assert main(["bench", "--count", "1", "--methods", "proposd", "--no-progress"]) == 2
    assert "methods" in capsys.readouterr().err


@pytest.mark.slow
def test_bench_set_overrides_a_controller_parameter_in_every_run(tmp_path):
    """The Case 2 scene with the paper's unshaped attitude reference turns at the input limit."""
    out = {}
    for name, extra in (("shaped", []), ("paper", ["--set", "attitude_ref_rate=inf"])):
        out[name] = tmp_path / name
        assert main(["bench", "--count", "0", "--scenarios", str(CASE2), "--methods",
                     "proposed", "--workers", "1", "--out", str(out[name]), "--no-progress", *extra]) == 0
    w = {n: float(next(csv.DictReader(d.joinpath("records.csv").open()))["max_abs_omega_r"])
         for n, d in out.items()}
    assert w["shaped"] == pytest.approx(0.45, abs=1e-6)
    assert w["paper"] == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("item, field", [
    ("attitude_ref_rat=inf", "did you mean 'attitude_ref_rate'"),
    ("margin=-1", "controller.margin"),
    ("fallback=none", "--fallbacks"),
    ("margin", "KEY=VALUE"),
])
def test_bench_set_rejects_bad_overrides_before_running(item, field, tmp_path, capsys):
    assert main(["bench", "--count", "1", "--set", item, "--out", str(tmp_path / "b"), "--no-progress"]) == 2
    assert field in capsys.readouterr().err
    assert not (tmp_path / "b").exists()


@pytest.mark.slow
def test_simulate_html_and_compare(tmp_path, capsys):
    out = tmp_path / "one"
    assert main(["simulate", "case1", "--no-figures", "--html", "--out", str(out)]) == 0
    html = (out / "replay.html").read_text()
    assert html.startswith("<!DOCTYPE html>")
    assert "replay-data" in html
    cmp = tmp_path / "cmp"
    assert main(["compare", "case1:proposed", "case1:conventional", "--html", "--out", str(cmp)]) == 0
    assert (cmp / "compare.html").stat().st_size > (out / "replay.html").stat().st_size
    assert main(["compare", "case1", "case1:proposed", "--html"]) == 2
    assert "SCENARIO:METHOD" in capsys.readouterr().err
