"""``fpmpc reproduce``: the paper's two simulations, both methods, with the comparison table and figures."""

from __future__ import annotations

import json
from pathlib import Path

from fpmpc.experiments.report import comparison_table, summary_line, write_run
from fpmpc.scenarios.scenario import load_scenario
from fpmpc.sim.simulate import Trajectory, simulate

#: The built-in cases and the instants of their extra figures [s].
CASES: dict[str, dict[str, list[float]]] = {
    "case1": {"prohibited_at": [6.0]},  # Fig. 4: ranges per predictive step, both methods
    "case2": {"panels_at": [5.0, 8.0, 12.0, 15.0]},  # Fig. 9 instants
}
METHOD_ORDER = ("conventional", "proposed")


def run_case(name: str, out: Path, animate: bool = False) -> tuple[dict[str, Trajectory], list[dict]]:
    """Simulate one built-in case with both methods and write its files."""
    from fpmpc.viz import figures

    scenario = load_scenario(name)
    trajs: dict[str, Trajectory] = {}
    records = []
    for method in METHOD_ORDER:
        traj = simulate(scenario, method)
        records.append(write_run(traj, out / name / method, animation=animate))
        trajs[method] = traj
        print(summary_line(records[-1]))
    figures.plot_comparison(trajs, out / name / "comparison.png")
    extra = CASES[name]
    for t in extra.get("prohibited_at", []):
        figures.plot_prohibited_ranges(trajs, t, out / name / f"prohibited_ranges_t{t:g}.png")
    if "panels_at" in extra:
        figures.plot_snapshot_panels(trajs["proposed"], out / name / "proposed" / "panels.png",
                                     extra["panels_at"])
    return trajs, records


def reproduce(out: Path, animate: bool = False) -> int:
    """Run every case; print and write the comparison table."""
    records: list[dict] = []
    for name in CASES:
        records.extend(run_case(name, out, animate)[1])
    table = comparison_table(records)
    print()
    print(table)
    (out / "summary.md").write_text(table + "\n")
    (out / "summary.json").write_text(json.dumps(records, indent=2) + "\n")
    print(f"\nfigures and records in {out}/")
    return 0
