"""``fpmpc bench``: every scenario with every method, in worker processes, records streamed to disk.

A campaign is a list of :class:`Task` (one scenario mapping and one method). Tasks are run by an
executor (local processes by default, or a Dask cluster), in submission order, and each finished
run is appended at once to ``records.csv``; nothing but the current task lives in memory. The
summary is computed afterwards from that file. Every column except the wall-clock step times is a
deterministic function of the task, so results do not depend on the executor or the number of
workers.

A campaign can also sweep *settings* of every scenario (:class:`Setting`): the controller's
fallback, sensing noise (with estimated velocities) and weaving movers, to measure what each costs.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from fpmpc.errors import ParameterError

#: Columns of ``records.csv``: the ``metrics.json`` keys (step times flattened) plus the task's.
RECORD_FIELDS = (
    "family", "seed", "index", "scenario", "method", "fallback", "noise", "motion", "outcome",
    "end_time", "time_to_goal", "failure_time", "collision_while_stopped", "min_clearance",
    "path_length", "max_abs_omega_r", "max_abs_omega_t", "mean_abs_domega_r_dt",
    "mean_abs_domega_t_dt", "fallback_steps", "fallback_time", "max_relaxation", "steps",
    "control_period", "step_time_median_ms", "step_time_p95_ms", "step_time_max_ms",
    "close_time", "stopped_time", "min_separation", "close_share",
)
#: Columns that hold wall-clock measurements (they differ from run to run).
TIMING_FIELDS = ("step_time_median_ms", "step_time_p95_ms", "step_time_max_ms")
OUTCOMES = ("reached_goal", "collision", "collision_while_stopped", "infeasible", "timeout")

#: Reachability reference of a campaign's scenes (fpmpc.experiments.reachability), in the output folder
REACH_FILE = "reachability.csv"

WEAVE_AMPLITUDE = 0.5  # [m] ``motion="weave"``: every mover's sideways swing ...
WEAVE_PERIOD = 4.0  # [s] ... and its period (the controller still predicts constant velocity)
MOTIONS = ("constant", "weave")


@dataclass(frozen=True, slots=True)
class Setting:
    """Changes a campaign applies to every scenario (the defaults change nothing)."""

    fallback: str | None = None  # controller fallback; None: the scenario's own
    noise: float = 0.0  # [m] position noise std; > 0 also switches to estimated velocities
    motion: str = "constant"  # "weave": movers with a constant velocity weave across it

    def __post_init__(self) -> None:
        from fpmpc.method.params import FALLBACKS

        if self.fallback is not None and self.fallback not in FALLBACKS:
            raise ParameterError(f"fallbacks: unknown fallback {self.fallback!r}; use some of "
                                 f"{', '.join(FALLBACKS)}")
        if isinstance(self.noise, bool) or not isinstance(self.noise, int | float) or not (
                math.isfinite(self.noise) and 0.0 <= self.noise <= 1.0):
            raise ParameterError(f"noise: each level must be a number in [0, 1] m, got {self.noise!r}")
        if self.motion not in MOTIONS:
            raise ParameterError(f"motions: unknown motion {self.motion!r}; use some of {', '.join(MOTIONS)}")

    def label(self) -> str:
        parts = [f"fallback {self.fallback}" if self.fallback else "",
                 f"noise {self.noise:g} m" if self.noise else "", "weave" if self.motion == "weave" else ""]
        return ", ".join(p for p in parts if p) or "as given"

    def apply(self, mapping: dict[str, Any], index: int) -> dict[str, Any]:
        """A copy of the schema-v1 ``mapping`` with this setting; noise seeded by ``index``."""
        out = dict(mapping)
        if self.fallback is not None:
            out["controller"] = {**(mapping.get("controller") or {}), "fallback": self.fallback}
        if self.noise > 0.0:
            out["sensing"] = {**(mapping.get("sensing") or {}), "position_noise": float(self.noise),
                              "velocity": "estimated", "seed": int(index)}
        if self.motion == "weave":
            out["obstacles"] = [
                {**o, "motion": {"type": "weave", "amplitude": WEAVE_AMPLITUDE, "period": WEAVE_PERIOD}}
                if "motion" not in o and any(o.get("velocity") or [0.0]) else o
                for o in mapping.get("obstacles") or []
            ]
        return out


@dataclass(frozen=True, slots=True)
class Task:
    """One run of a campaign."""

    family: str  # generator family, or "file" for a scenario given by path
    seed: int | None  # generator seed (None for files)
    index: int  # position within the family (or the file list)
    method: str
    scenario: dict[str, Any]  # schema-v1 mapping
    setting: Setting = Setting()


def run_task(task: Task) -> dict[str, Any]:
    """Simulate one task and return its record (runs in a worker process)."""
    from fpmpc.method.controller import FPMPC
    from fpmpc.methods import make_controller
    from fpmpc.scenarios.scenario import scenario_from_dict
    from fpmpc.sim.metrics import metrics
    from fpmpc.sim.simulate import SimulationSettings, simulate

    mapping = task.setting.apply(task.scenario, task.index)
    scenario = scenario_from_dict(mapping, source=mapping.get("name"))
    ctrl = make_controller(scenario, task.method)
    traj = simulate(scenario, task.method, SimulationSettings(record_diagnostics=False, record_path=False),
                    controller=ctrl)
    m = metrics(traj)
    st = m.pop("step_time_ms")
    record = {"family": task.family, "seed": task.seed, "index": task.index, **m,
              # the fallback is FPMPC's; the baselines have their own behaviour on failure
              "fallback": scenario.controller.fallback if isinstance(ctrl, FPMPC) else None,
              "noise": task.setting.noise,
              "motion": task.setting.motion,
              "step_time_median_ms": st["median"], "step_time_p95_ms": st["p95"],
              "step_time_max_ms": st["max"]}
    return {k: record.get(k) for k in RECORD_FIELDS}


def campaign_tasks(
    families: Sequence[str],
    count: int,
    seed: int,
    methods: Sequence[str],
    scenario_paths: Sequence[Path] = (),
    settings: Sequence[Setting] = (Setting(),),
    controller: Mapping[str, Any] | None = None,
) -> Iterator[Task]:
    """Tasks for ``count`` generated scenarios per family and the given files, times each method
    and each setting; ``controller`` overrides named controller parameters in every scenario (over
    the scenario's own ``controller:`` mapping; a setting's fallback goes over both)."""
    import yaml

    from fpmpc.scenarios.scenario import load_scenario, scenario_to_dict

    def with_overrides(mapping: dict[str, Any]) -> dict[str, Any]:
        if not controller:
            return mapping
        return {**mapping, "controller": {**(mapping.get("controller") or {}), **controller}}

    for family in families:
        for i, mapping in enumerate(family_scenarios(family, count, seed)):
            mapping = with_overrides(mapping)
            for setting in settings:
                for method in methods:
                    yield Task(family, seed, i, method, mapping, setting)
    for i, path in enumerate(scenario_files(scenario_paths)):
        mapping = with_overrides(scenario_to_dict(load_scenario(str(path))))
        yaml.safe_dump(mapping)  # a mapping that cannot be sent to a worker fails here, not there
        for setting in settings:
            for method in methods:
                yield Task("file", None, i, method, mapping, setting)


def family_names() -> list[str]:
    """The families ``--families`` accepts: the generator's, its reactive ones, then the recorded ones."""
    from fpmpc.scenarios.generator import FAMILIES, REACTIVE_FAMILIES
    from fpmpc.scenarios.tracks import RECORDED_FAMILIES

    return [*FAMILIES, *REACTIVE_FAMILIES, *RECORDED_FAMILIES]


def family_scenarios(family: str, count: int, seed: int) -> list[dict[str, Any]]:
    """``count`` scenario mappings of a generator family or a recorded one (``eth``, ...)."""
    from fpmpc.scenarios.generator import generate
    from fpmpc.scenarios.tracks import RECORDED_FAMILIES, recorded_scenarios

    if family in RECORDED_FAMILIES:
        return recorded_scenarios(family, count, seed)
    return generate(family, count, seed)


def scenario_files(paths: Sequence[Path]) -> list[Path]:
    """Files as given, and the ``*.yaml`` / ``*.yml`` files of folders, sorted; a folder without
    any is an error (it was given to be run)."""
    out: list[Path] = []
    for p in paths:
        if p.is_dir():
            found = sorted([*p.glob("*.yaml"), *p.glob("*.yml")])
            if not found:
                raise ParameterError(f"scenarios: no scenario files (*.yaml, *.yml) in folder {p}")
            out.extend(found)
        else:
            out.append(p)
    return out


class Executor(Protocol):
    """Runs tasks and yields their records in the order of the tasks."""

    def map(self, fn: Callable[[Task], dict[str, Any]], tasks: Iterable[Task]) -> Iterator[dict]: ...


class LocalExecutor:
    """Worker processes on this machine (``workers = 1``: in this process)."""

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise ParameterError(f"workers: must be >= 1, got {workers}")
        self.workers = workers

    def map(self, fn: Callable[[Task], dict[str, Any]], tasks: Iterable[Task]) -> Iterator[dict]:
        if self.workers == 1:
            yield from map(fn, tasks)
            return
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(self.workers) as pool:
            yield from pool.imap(fn, tasks, chunksize=1)


class DaskExecutor:
    """A Dask distributed cluster at ``scheduler`` (``tcp://HOST:PORT``).

    Tasks are submitted in bounded batches (``window``) and gathered in order, so the client holds
    only a window of futures whatever the size of the campaign.
    """

    def __init__(self, scheduler: str, window: int = 64) -> None:
        self.scheduler, self.window = scheduler, window

    def map(self, fn: Callable[[Task], dict[str, Any]], tasks: Iterable[Task]) -> Iterator[dict]:
        from distributed import Client

        with Client(self.scheduler) as client:
            batch: list[Task] = []
            for task in tasks:
                batch.append(task)
                if len(batch) == self.window:
                    yield from client.gather(client.map(fn, batch, pure=False))
                    batch = []
            if batch:
                yield from client.gather(client.map(fn, batch, pure=False))


def run_campaign(
    tasks: Iterable[Task], executor: Executor, out: Path, total: int | None = None,
    progress: bool = True,
) -> Path:
    """Run every task and stream its record to ``out/records.csv``; returns that path."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "records.csv"
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, unit="run", desc="bench", dynamic_ncols=True)
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=RECORD_FIELDS)
        writer.writeheader()
        for record in executor.map(run_task, tasks):
            writer.writerow(record)
            fh.flush()
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"{record['family']}/{record['method']}: {record['outcome']}")
    if bar is not None:
        bar.close()
    return path


def campaign_reach(
    families: Sequence[str], count: int, seed: int, executor: Executor, out: Path,
    scenario_paths: Sequence[Path] = (), shapes: Sequence[str] | None = None,
) -> Path:
    """The reachability reference (both shapes by default) of every scenario of ``families`` and of
    the files, as ``out/reachability.csv`` (columns ``family`` and those of
    :data:`fpmpc.experiments.reachability.FIELDS`); the scenes as generated, before any setting."""
    from fpmpc.experiments.reachability import FIELDS, SHAPES, reach_mapping, rows_csv
    from fpmpc.scenarios.scenario import load_scenario, scenario_to_dict

    items = [(m, family, shape) for family in families for m in family_scenarios(family, count, seed)
             for shape in (shapes or SHAPES)]
    items += [(scenario_to_dict(load_scenario(str(p))), "file", shape) for p in scenario_files(scenario_paths)
              for shape in (shapes or SHAPES)]
    rows = list(executor.map(reach_mapping, items))
    out.mkdir(parents=True, exist_ok=True)
    path = out / REACH_FILE
    path.write_text(rows_csv(rows, ("family", *FIELDS)))
    return path


def read_records(path: Path) -> Iterator[dict[str, Any]]:
    """Records of ``records.csv`` with numbers parsed (empty cells are None)."""
    with path.open(newline="") as fh:
        for row in csv.DictReader(fh):
            yield {k: _parse(v) for k, v in row.items()}


def _parse(v: str) -> Any:
    if v == "":
        return None
    try:
        f = float(v)
    except ValueError:
        return v
    return int(f) if f.is_integer() and "." not in v and "e" not in v.lower() else f


def _quantiles(values: list[float], qs: Sequence[float]) -> list[float | None]:
    if not values:
        return [None for _ in qs]
    return [float(np.percentile(values, 100 * q)) for q in qs]


def summarize(path: Path, reach: Path | None = None) -> list[dict[str, Any]]:
    """Per family and method: outcome rates, successes' time and length, inputs, clearance, step time;
    with ``reach`` (a ``reachability.csv``), outcomes among the scenes the reference found reachable
    or contact-free possible (:func:`reach_summary`)."""
    from fpmpc.experiments.reachability import read_reach

    verdicts = read_reach(reach) if reach is not None and Path(reach).is_file() else None
    groups: dict[tuple[str, str, str], dict[str, list]] = {}
    for r in read_records(path):
        setting = setting_label(r)
        g = groups.setdefault((r["family"], r["method"], setting), {k: [] for k in (
            "outcome", "ttg", "length", "wr", "dwr", "dwt", "clear", "st_med", "st_p95", "fbt",
            "close", "stopped", "reach", "share", "sep")})
        g["outcome"].append(r["outcome"])
        g["close"].append(r.get("close_time") or 0.0)
        g["stopped"].append(r.get("stopped_time") or 0.0)
        g["share"].append(r.get("close_share") or 0.0)
        if r.get("min_separation") is not None:
            g["sep"].append(r["min_separation"])
        if verdicts is not None:
            g["reach"].append(verdicts.get((r["family"], r["scenario"]), {}))
        g["fbt"].append(r.get("fallback_time") or 0.0)
        if r["outcome"] == "reached_goal":
            g["ttg"].append(r["time_to_goal"])
            g["length"].append(r["path_length"])
        g["wr"].append(r["max_abs_omega_r"])
        g["dwr"].append(r["mean_abs_domega_r_dt"])
        g["dwt"].append(r["mean_abs_domega_t_dt"])
        if r["min_clearance"] is not None:
            g["clear"].append(r["min_clearance"])
        for key, col in (("st_med", "step_time_median_ms"), ("st_p95", "step_time_p95_ms")):
            if r[col] is not None and math.isfinite(r[col]):
                g[key].append(r[col])
    rows = []
    for (family, method, setting), g in sorted(groups.items()):
        n = len(g["outcome"])
        clear_min, clear_p5, clear_med = (
            [min(g["clear"])] if g["clear"] else [None]
        ) + _quantiles(g["clear"], (0.05, 0.5))
        rows.append({
            "family": family, "method": method, "setting": setting, "runs": n,
            **{f"{o}_rate": g["outcome"].count(o) / n for o in OUTCOMES},
            "time_to_goal_mean": float(np.mean(g["ttg"])) if g["ttg"] else None,
            "path_length_mean": float(np.mean(g["length"])) if g["length"] else None,
            "max_abs_omega_r": max(g["wr"]),
            "mean_abs_domega_r_dt": float(np.mean(g["dwr"])),
            "mean_abs_domega_t_dt": float(np.mean(g["dwt"])),
            "clearance_min": clear_min, "clearance_p5": clear_p5, "clearance_median": clear_med,
            "fallback_time_mean": float(np.mean(g["fbt"])),
            "step_time_median_ms": _quantiles(g["st_med"], (0.5,))[0],
            "step_time_p95_ms": _quantiles(g["st_p95"], (0.5,))[0],
            "close_time_mean": float(np.mean(g["close"])),
            "stopped_time_mean": float(np.mean(g["stopped"])),
            "close_share_mean": float(np.mean(g["share"])),
            "separation_min": min(g["sep"]) if g["sep"] else None,
            "separation_median": _quantiles(g["sep"], (0.5,))[0],
            "collision_any_rate": (g["outcome"].count("collision")
                                   + g["outcome"].count("collision_while_stopped")) / n,
            **reach_summary(g["outcome"], g["reach"] if verdicts is not None else None),
        })
    return rows


def reach_summary(outcomes: Sequence[str], verdicts: Sequence[Mapping[str, str]] | None) -> dict[str, Any]:
    """Outcomes against the reachability reference (fpmpc.experiments.reachability), per run's scene
    verdicts ``{shape: verdict}`` (None: no reference, every value None).

    ``reachable_conservative`` / ``reachable_optimistic``: runs whose scene was reachable for that
    shape; ``reached_of_reachable`` (``_optimistic``): success among them; ``avoidable``: runs whose
    scene was not doomed for the conservative shape (contact-free was possible for the rectangle at
    any attitude), and ``avoidable_collision_rate`` / ``avoidable_collision_while_stopped_rate``
    the outcomes ``collision`` / ``collision_while_stopped`` among them.
    """
    from fpmpc.experiments.reachability import NOT_APPLICABLE

    keys = ("reachable_conservative", "reachable_optimistic", "reached_of_reachable",
            "reached_of_reachable_optimistic", "avoidable", "avoidable_collision_rate",
            "avoidable_collision_while_stopped_rate")
    if verdicts is None:
        return dict.fromkeys(keys)

    def among(shape: str, verdict: str, negate: bool = False) -> list[str]:
        return [o for o, v in zip(outcomes, verdicts, strict=True)
                if shape in v and v[shape] != NOT_APPLICABLE
                and (v[shape] != verdict if negate else v[shape] == verdict)]

    def rate(runs: list[str], outcome: str) -> float | None:
        return runs.count(outcome) / len(runs) if runs else None

    rc, ro = among("conservative", "reachable"), among("optimistic", "reachable")
    ok = among("conservative", "doomed", negate=True)
    return dict(zip(keys, (len(rc), len(ro), rate(rc, "reached_goal"), rate(ro, "reached_goal"), len(ok),
                           rate(ok, "collision"), rate(ok, "collision_while_stopped")), strict=True))


def setting_label(record: dict[str, Any]) -> str:
    """The campaign setting a record ran under, e.g. ``brake, noise 0.05 m, weave``."""
    parts = [str(record.get("fallback") or "")]
    if record.get("noise"):
        parts.append(f"noise {record['noise']:g} m")
    if record.get("motion") == "weave":
        parts.append("weave")
    return ", ".join(p for p in parts if p) or "-"


SUMMARY_COLUMNS = (
    ("family", "family", None), ("method", "method", None), ("setting", "setting", None),
    ("runs", "runs", None),
    ("reached_goal_rate", "success", "{:.0%}"), ("collision_rate", "collision", "{:.0%}"),
    ("collision_while_stopped_rate", "hit while stopped", "{:.0%}"),
    ("infeasible_rate", "infeasible", "{:.0%}"), ("timeout_rate", "timeout", "{:.0%}"),
    ("time_to_goal_mean", "time to goal [s]", "{:.1f}"),
    ("path_length_mean", "path [m]", "{:.2f}"),
    ("max_abs_omega_r", "max abs omega_r [rad/s]", "{:.2f}"),
    ("mean_abs_domega_r_dt", "mean abs d omega_r/dt [rad/s^2]", "{:.2f}"),
    ("clearance_min", "clearance min [m]", "{:.3f}"),
    ("clearance_p5", "clearance p5 [m]", "{:.3f}"),
    ("clearance_median", "clearance median [m]", "{:.3f}"),
    ("fallback_time_mean", "fallback [s]", "{:.1f}"),
    ("step_time_median_ms", "step median [ms]", "{:.2f}"),
    ("step_time_p95_ms", "step p95 [ms]", "{:.2f}"),
    ("close_time_mean", "close [s]", "{:.1f}"),
    ("stopped_time_mean", "stopped [s]", "{:.1f}"),
    ("close_share_mean", "share within 0.2 m", "{:.1%}"),
    ("separation_min", "least separation [m]", "{:.3f}"),
    ("separation_median", "separation median [m]", "{:.3f}"),
    ("reachable_conservative", "reachable (conservative)", None),
    ("reached_of_reachable", "success of reachable", "{:.0%}"),
    ("reachable_optimistic", "reachable (optimistic)", None),
    ("reached_of_reachable_optimistic", "success of reachable (optimistic)", "{:.0%}"),
    ("avoidable", "contact avoidable", None),
    ("avoidable_collision_rate", "collision where avoidable", "{:.0%}"),
    ("avoidable_collision_while_stopped_rate", "hit while stopped where avoidable", "{:.0%}"),
)


def summary_markdown(rows: list[dict[str, Any]]) -> str:
    """The summary as a Markdown table (rates in percent, successes' means)."""
    from fpmpc.experiments.report import markdown_table

    def cell(v: Any, fmt: str | None) -> str:
        return "-" if v is None else (fmt.format(v) if fmt else str(v))

    return markdown_table([c[1] for c in SUMMARY_COLUMNS],
                          [[cell(r[key], fmt) for key, _, fmt in SUMMARY_COLUMNS] for r in rows])


def write_summary(path: Path, out: Path, plots: bool = True) -> list[dict[str, Any]]:
    """``summary.json``, ``summary.md`` and (optionally) the plots, from ``records.csv``."""
    rows = summarize(path, out / REACH_FILE)
    (out / "summary.json").write_text(json.dumps(rows, indent=2) + "\n")
    (out / "summary.md").write_text(summary_markdown(rows) + "\n")
    if plots:
        from fpmpc.viz.campaign import plot_rates, plot_step_times

        plot_rates(rows, out / "rates.png")
        plot_step_times(median_step_times(path), out / "step_times.png")
    return rows


def median_step_times(records: Path) -> dict[str, list[float]]:
    """The per-run median step times [ms] of each method in ``records.csv`` (finite ones)."""
    per: dict[str, list[float]] = {}
    for r in read_records(records):
        v = r["step_time_median_ms"]
        if v is not None and math.isfinite(v):
            per.setdefault(r["method"], []).append(v)
    return per
