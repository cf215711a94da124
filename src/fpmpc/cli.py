"""Command line: ``fpmpc simulate``, ``fpmpc reproduce``, ``fpmpc scenarios``.

Parsing only; the work is done by the library. Bad input exits with status 2 and one line.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import NoReturn

from fpmpc.errors import FpmpcError, ParameterError
from fpmpc.methods import method_names
from fpmpc.metrics import metrics
from fpmpc.params import FALLBACKS
from fpmpc.report import summary_line, write_run
from fpmpc.scenario import builtin_scenarios, load_scenario
from fpmpc.simulate import simulate


class _OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _parser() -> argparse.ArgumentParser:
    p = _OneLineParser(prog="fpmpc", description="Moving-obstacle avoidance by FPM + MPC.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_OneLineParser)
    s = sub.add_parser("simulate", help="run one scenario in closed loop")
    s.add_argument("scenario", help="a scenario file (.yaml) or a built-in name (see 'fpmpc scenarios')")
    s.add_argument("--method", choices=method_names(), default="proposed")
    s.add_argument("--out", type=Path, default=None, help="output folder (default out/NAME-METHOD)")
    s.add_argument("--no-figures", action="store_true", help="write metrics and trajectory only")
    s.add_argument("--animate", action="store_true", help="also write animation.mp4 and .gif")
    s.add_argument("--html", action="store_true", help="also write replay.html (interactive replay)")
    s.add_argument("--fallback", choices=FALLBACKS, default=None,
                   help="what to do when a QP has no solution (default: the scenario's, else brake)")
    cmp = sub.add_parser("compare", help="two runs of one scenario side by side")
    cmp.add_argument("runs", nargs=2, metavar="RUN",
                     help="SCENARIO:METHOD, e.g. case1:proposed (SCENARIO a file or built-in name)")
    cmp.add_argument("--html", action="store_true", help="write compare.html (the only output so far)")
    cmp.add_argument("--out", type=Path, default=None, help="output folder (default out/compare-NAME)")
    r = sub.add_parser("reproduce", help="the paper's Case 1 and Case 2 with both methods")
    r.add_argument("--out", type=Path, default=Path("out/reproduce"))
    r.add_argument("--animate", action="store_true", help="also write each run's animation")
    sc = sub.add_parser("scenarios", help="list the built-in scenarios, or generate families")
    sc_sub = sc.add_subparsers(dest="action", parser_class=_OneLineParser)
    g = sc_sub.add_parser("generate", help="write generated scenario files of one family")
    g.add_argument("--family", required=True,
                   help="crossing, head_on, overtaking, gap, static, crowd, corridor")
    g.add_argument("--count", type=int, required=True)
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--out", type=Path, required=True)
    b = sub.add_parser("bench", help="every scenario with every method; records, summary, plots")
    b.add_argument("--families", type=_csv, default=None,
                   help="comma-separated generator families (default: all)")
    b.add_argument("--count", type=int, default=10, help="scenarios per family")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--scenarios", type=Path, nargs="*", default=[],
                   help="scenario files or folders to run as well")
    b.add_argument("--methods", type=_csv, default=["proposed", "conventional"])
    b.add_argument("--fallbacks", type=_csv, default=None,
                   help="comma-separated fallbacks to sweep: none, brake, relax (default: each scenario's)")
    b.add_argument("--noise", type=_floats, default=[0.0],
                   help="comma-separated position noise levels [m] to sweep; > 0 estimates velocities")
    b.add_argument("--motions", type=_csv, default=["constant"],
                   help="comma-separated mover motions to sweep: constant, weave")
    b.add_argument("--workers", type=int, default=2)
    b.add_argument("--executor", choices=["local", "dask"], default="local")
    b.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://HOST:PORT")
    b.add_argument("--out", type=Path, default=Path("out/bench"))
    b.add_argument("--no-progress", action="store_true")
    pf = sub.add_parser("perf", help="time Controller.step on a fixed scene")
    pf.add_argument("--obstacles", type=_ints, default=[0, 1, 2, 5, 10, 20, 50])
    pf.add_argument("--steps", type=_ints, default=[10, 20, 40])
    pf.add_argument("--samples", type=int, default=400, help="timed steps per configuration")
    pf.add_argument("--reference", default="nmpc", help="method timed beside it ('' for none)")
    pf.add_argument("--out", type=Path, default=Path("out/perf"))
    return p


def _csv(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def _ints(text: str) -> list[int]:
    try:
        return [int(t) for t in _csv(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}") from None


def _floats(text: str) -> list[float]:
    try:
        return [float(t) for t in _csv(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed one usage line
        return int(exc.code or 0)
    try:
        if args.command == "simulate":
            return _simulate(args)
        if args.command == "reproduce":
            from fpmpc.reproduce import reproduce

            return reproduce(args.out, animate=args.animate)
        if args.command == "compare":
            return _compare(args)
        if args.command == "bench":
            return _bench(args)
        if args.command == "perf":
            from fpmpc.perf import run_perf

            run_perf(args.obstacles, args.steps, args.out, samples=args.samples,
                     reference=args.reference or None)
            print(f"wrote {args.out}/perf.json and {args.out}/perf.png")
            return 0
        if args.action == "generate":
            from fpmpc.generator import write_scenarios

            paths = write_scenarios(args.family, args.count, args.seed, args.out)
            print(f"wrote {len(paths)} {args.family} scenarios to {args.out}/")
            return 0
        for name, desc in builtin_scenarios().items():
            print(f"{name}\t{desc}")
        return 0
    except FpmpcError as exc:
        print(f"fpmpc: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into a command that stopped reading
        sys.stderr.close()
        return 0


def _simulate(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.fallback is not None:
        params = scenario.controller.replace(fallback=args.fallback)
        scenario = dataclasses.replace(scenario, controller=params)
    out = args.out or Path("out") / f"{scenario.name}-{args.method}"
    traj = simulate(scenario, args.method)
    record = write_run(traj, out, figures=not args.no_figures, animation=args.animate)
    if args.html:
        from fpmpc.replay import write_replay

        write_replay([traj], out / "replay.html")
    print(f"{summary_line(record)} -> {out}/")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from fpmpc.replay import write_replay

    trajs = []
    for spec in args.runs:
        name, sep, method = spec.rpartition(":")
        if not sep or not name:
            raise ParameterError(f"run: expected SCENARIO:METHOD, got {spec!r}")
        if method not in method_names():
            raise ParameterError(f"run: unknown method {method!r} in {spec!r}; use {method_names()}")
        trajs.append(simulate(load_scenario(name), method))
    if trajs[0].scenario.name != trajs[1].scenario.name:
        raise ParameterError("runs: the two runs must be of one scenario")
    out = args.out or Path("out") / f"compare-{trajs[0].scenario.name}"
    out.mkdir(parents=True, exist_ok=True)
    for traj in trajs:
        print(summary_line(metrics(traj)))
    path = write_replay(trajs, out / "compare.html")
    print(f"wrote {path}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    from fpmpc.bench import (
        DaskExecutor,
        LocalExecutor,
        Setting,
        campaign_tasks,
        run_campaign,
        scenario_files,
        write_summary,
    )
    from fpmpc.generator import FAMILIES
    from fpmpc.methods import METHODS

    families = list(FAMILIES) if args.families is None else args.families
    for m in args.methods:
        if m not in METHODS:
            raise ParameterError(f"methods: unknown method {m!r}; use some of {method_names()}")
    if args.count < 0:
        raise ParameterError(f"count: must be >= 0, got {args.count}")
    if args.executor == "dask":
        if not args.scheduler:
            raise ParameterError("scheduler: --executor dask needs --scheduler tcp://HOST:PORT")
        executor = DaskExecutor(args.scheduler)
    else:
        executor = LocalExecutor(args.workers)
    settings = [Setting(fallback, noise, motion) for fallback in (args.fallbacks or [None])
                for noise in args.noise for motion in args.motions]
    if args.workers < 1:
        raise ParameterError(f"workers: must be >= 1, got {args.workers}")
    tasks = campaign_tasks(families if args.count else [], args.count, args.seed, args.methods,
                           args.scenarios, settings)  # lazy: scenarios are generated as workers take them
    total = ((len(families) * args.count + len(scenario_files(args.scenarios))) * len(args.methods)
             * len(settings))
    records = run_campaign(tasks, executor, args.out, total=total, progress=not args.no_progress)
    from fpmpc.bench import summary_markdown

    rows = write_summary(records, args.out)
    print(summary_markdown(rows))
    print(f"wrote {records}, {args.out}/summary.json, summary.md, rates.png, step_times.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
