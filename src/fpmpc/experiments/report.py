"""Writing a run to disk: ``metrics.json``, ``trajectory.csv`` and the figures."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

from fpmpc.sim.metrics import metrics
from fpmpc.sim.simulate import COLUMNS, Trajectory


def write_run(traj: Trajectory, out: Path, figures: bool = True,
              animation: bool = False) -> dict[str, Any]:
    """Write a run's files into ``out`` (and its animation if asked) and return its metrics."""
    out.mkdir(parents=True, exist_ok=True)
    record = metrics(traj)
    (out / "metrics.json").write_text(json.dumps(record, indent=2) + "\n")
    with (out / "trajectory.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for row in traj.rows:
            w.writerow([f"{v:.9g}" for v in row])
    if figures:
        from fpmpc.viz.figures import plot_inputs, plot_snapshots

        plot_snapshots(traj, out / "snapshots.png")
        plot_inputs(traj, out / "inputs.png")
    if animation:
        from fpmpc.viz.animate import animate

        animate(traj, out)
    return record


def summary_line(record: dict[str, Any]) -> str:
    """One line for the terminal."""
    clear = record["min_clearance"]
    clear_s = "n/a" if clear is None else f"{clear:.3f} m"
    return (f"{record['scenario']} [{record['method']}]: {record['outcome']} at {record['end_time']:.2f} s, "
            f"min clearance {clear_s}, path {record['path_length']:.2f} m, "
            f"max |omega_r| {record['max_abs_omega_r']:.3f} rad/s, "
            f"step {record['step_time_ms']['median']:.2f} ms median")


TABLE_KEYS = ("scenario", "method", "outcome", "end_time", "min_clearance", "path_length",
              "max_abs_omega_r", "max_abs_omega_t")


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table of already formatted cells."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cells) + " |" for cells in rows]
    return "\n".join(lines)


def comparison_table(records: list[dict[str, Any]]) -> str:
    """A Markdown table of several runs."""

    def fmt(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.3f}"
        return str(v)

    return markdown_table(
        [*TABLE_KEYS, "step median [ms]"],
        [[fmt(r[k]) for k in TABLE_KEYS] + [fmt(r["step_time_ms"]["median"])] for r in records],
    )
