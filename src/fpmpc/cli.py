"""Command line: ``fpmpc simulate``, ``fpmpc reproduce``, ``fpmpc scenarios``, ``fpmpc irsim``, ...

Parsing only; the work is done by the library. Bad input exits with status 2 and one line.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from fpmpc.errors import FpmpcError, ParameterError
from fpmpc.experiments.report import summary_line, write_run
from fpmpc.method.params import FALLBACKS, brief, parameter_table
from fpmpc.methods import factory, method_names
from fpmpc.model.obstacles import MAX_OBSTACLES
from fpmpc.scenarios.scenario import builtin_scenarios, load_scenario
from fpmpc.sim.metrics import metrics
from fpmpc.sim.simulate import simulate

if TYPE_CHECKING:
    from fpmpc.sim.simulate import Trajectory

#: Bounds of the numeric flags (a bad value fails before any work starts).
MAX_WORKERS = 256  # [-] bench --workers
DEFAULT_COUNT = 10  # [-] bench: generated scenarios per family unless --count says otherwise
MAX_SAMPLES = 100_000  # [-] perf --samples
STEPS_RANGE = (2, 200)  # [-] perf --steps (ControllerParams.steps)


class _OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"fpmpc: error: {_one_line(message)} (see '{self.prog} --help')\n")


def _one_line(text: str) -> str:
    return " ".join(text.split())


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
    s.add_argument("--mcap", action="store_true",
                   help="also write run.mcap for Foxglove (needs: pip install 'fpmpc[foxglove]')")
    s.add_argument("--fallback", choices=FALLBACKS, default=None,
                   help="what to do when a QP has no solution (default: the scenario's, else none)")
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
                   help="crossing, head_on, overtaking, gap, static, crowd, corridor; reactive: "
                        "circle_crossing_N_V, square_crossing_N_V (N 5, 10, 20; V visible, invisible), "
                        "factory_aisle")
    g.add_argument("--count", type=int, required=True)
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--out", type=Path, required=True)
    ft = sc_sub.add_parser("from-tracks", help="write scenarios cut out of a recorded pedestrian file")
    ft.add_argument("file", type=Path, help="a track file of rows 'frame person_id x y' (ETH/UCY format)")
    ft.add_argument("--count", type=int, required=True)
    ft.add_argument("--seed", type=int, default=0)
    ft.add_argument("--out", type=Path, required=True)
    ft.add_argument("--window", type=float, default=None,
                    help="seconds of recording per scenario (default 60)")
    ft.add_argument("--frame-period", type=float, default=None,
                    help="seconds between a person's consecutive rows, 10 frames (default 0.4)")
    b = sub.add_parser("bench", help="every scenario with every method; records, summary, plots")
    b.add_argument("--families", type=_csv, default=None,
                   help="comma-separated families: generated ones (default: all of those) or "
                        "recorded ones (eth, zara01, students)")
    b.add_argument("--count", type=int, default=None,
                   help=f"scenarios per family (default: {DEFAULT_COUNT}; with --scenarios and no "
                        "--families: 0, only the files)")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--scenarios", type=Path, nargs="*", default=[],
                   help="scenario files or folders to run (with generated scenarios too when "
                        "--families or --count is given)")
    b.add_argument("--methods", type=_csv, default=["proposed", "conventional"])
    b.add_argument("--fallbacks", type=_csv, default=None,
                   help="comma-separated fallbacks to sweep: none, brake, relax (default: each scenario's)")
    b.add_argument("--noise", type=_floats, default=[0.0],
                   help="comma-separated position noise levels [m] to sweep; > 0 estimates velocities")
    b.add_argument("--motions", type=_csv, default=["constant"],
                   help="comma-separated mover motions to sweep: constant, weave")
    b.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a controller parameter in every scenario (repeatable), e.g. "
                        "--set attitude_ref_rate=inf")
    b.add_argument("--reachability", choices=["recorded", "all", "none"], default="recorded",
                   help="also judge which scenes were reachable (fpmpc reachability), for the recorded "
                        "families (default), every scene, or none; joined into the summary")
    b.add_argument("--workers", type=int, default=2)
    b.add_argument("--executor", choices=["local", "dask"], default="local")
    b.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://HOST:PORT")
    b.add_argument("--out", type=Path, default=Path("out/bench"))
    b.add_argument("--no-progress", action="store_true")
    rc = sub.add_parser("reachability", help="what was achievable in scenarios, knowing the future")
    rc.add_argument("scenarios", type=Path, nargs="+", help="scenario files or folders of them")
    rc.add_argument("--shapes", type=_csv, default=["conservative", "optimistic"],
                    help="comma-separated robot shapes: conservative (covering disc), optimistic "
                         "(inscribed disc)")
    rc.add_argument("--cell", type=float, default=None, help="grid cell [m] (default 0.05)")
    rc.add_argument("--time-step", type=float, default=None, help="time step [s] (default 0.1)")
    rc.add_argument("--workers", type=int, default=1)
    rc.add_argument("--out", type=Path, default=None, help="CSV file to write (default: print it)")
    pf = sub.add_parser("perf", help="time Controller.step on a fixed scene")
    pf.add_argument("--obstacles", type=_ints, default=[0, 1, 2, 5, 10, 20, 50])
    pf.add_argument("--steps", type=_ints, default=[10, 20, 40])
    pf.add_argument("--samples", type=int, default=400, help="timed steps per configuration")
    pf.add_argument("--reference", default="nmpc", help="method timed beside it ('' for none)")
    pf.add_argument("--out", type=Path, default=Path("out/perf"))
    pf.add_argument("--recorded", default=None,
                    help="a recorded family (eth, zara01, students): step time against the number "
                         "of people, instead of the perf scene")
    pf.add_argument("--count", type=int, default=5, help="--recorded: scenes")
    pf.add_argument("--seed", type=int, default=1, help="--recorded: seed of the scenes")
    pf.add_argument("--methods", type=_csv, default=["proposed", "crowd"], help="--recorded: methods")
    sub.add_parser("params", help="the controller parameters as Markdown (docs/parameters.md)")
    ir = sub.add_parser("irsim", help="drive the first robot of an ir-sim world (fpmpc[irsim]); "
                                      "'fpmpc irsim convert IN OUT' converts worlds and scenarios",
                        usage="%(prog)s [options] WORLD\n"
                              "       %(prog)s convert [options] IN OUT",
                        epilog="'fpmpc irsim convert IN OUT' converts an ir-sim world to an fpmpc "
                               "scenario, and back (see 'fpmpc irsim convert --help')")
    ir.add_argument("world", type=Path, metavar="WORLD", help="an ir-sim world file (.yaml)")
    ir.add_argument("--method", choices=method_names(), default="proposed")
    ir.add_argument("--out", type=Path, default=None, help="output folder (default out/irsim-NAME-METHOD)")
    ir.add_argument("--no-figures", action="store_true", help="write metrics and trajectory only")
    ir.add_argument("--html", action="store_true", help="also write replay.html (interactive replay)")
    ir.add_argument("--mcap", action="store_true",
                    help="also write run.mcap for Foxglove (needs: pip install 'fpmpc[foxglove]')")
    ir.add_argument("--fallback", choices=FALLBACKS, default=None,
                    help="what to do when a QP has no solution (default: the world's, else none)")
    _irsim_options(ir)
    return p


def _irsim_convert_parser() -> argparse.ArgumentParser:
    """``fpmpc irsim convert IN OUT``: its own parser, as ``fpmpc irsim`` takes a world as its
    first argument (argparse cannot give one command both a positional and sub-commands)."""
    p = _OneLineParser(prog="fpmpc irsim convert",
                       description="Convert an ir-sim world to an fpmpc scenario, and back "
                                   "(fpmpc[irsim]).")
    p.set_defaults(command="irsim convert")
    p.add_argument("source", type=Path, metavar="IN",
                   help="an ir-sim world (.yaml), or an fpmpc scenario (a file or a built-in name)")
    p.add_argument("target", type=Path, metavar="OUT",
                   help="the file to write: a scenario for a world, a world for a scenario")
    _irsim_options(p)
    return p


def _irsim_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, help="ir-sim's random generator (default 0)")
    p.add_argument("--width", type=float, default=None,
                   help="robot width [m] (default: the world robot's rectangle, else 1.0)")
    p.add_argument("--depth", type=float, default=None,
                   help="robot depth [m] (default: the world robot's rectangle, else 0.4)")
    p.add_argument("--speed", type=float, default=None,
                   help="robot speed [m/s] (default: an omni robot's vel_max, else 0.5)")
    p.add_argument("--duration", type=float, default=None,
                   help="run length [s] (default: the world's custom.fpmpc.duration, else 60)")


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
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:2] == ["irsim", "convert"]:
        parser, argv = _irsim_convert_parser(), argv[2:]
    else:
        parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed one usage line
        return int(exc.code or 0)
    try:
        if args.command == "simulate":
            return _simulate(args)
        if args.command == "reproduce":
            from fpmpc.experiments.reproduce import reproduce

            return reproduce(_check_out(args.out), animate=args.animate)
        if args.command == "compare":
            return _compare(args)
        if args.command == "bench":
            return _bench(args)
        if args.command == "perf":
            return _perf(args)
        if args.command == "reachability":
            return _reachability(args)
        if args.command == "irsim":
            return _irsim(args)
        if args.command == "irsim convert":
            return _irsim_convert(args)
        if args.command == "params":
            print(parameter_table(), end="")
            return 0
        if args.action == "generate":
            from fpmpc.scenarios.generator import MAX_SEED, write_scenarios

            _check_range("seed", args.seed, 0, MAX_SEED)
            paths = write_scenarios(args.family, args.count, args.seed, args.out)
            print(f"wrote {len(paths)} {args.family} scenarios to {args.out}/")
            return 0
        if args.action == "from-tracks":
            return _from_tracks(args)
        for name, desc in builtin_scenarios().items():
            print(f"{name}\t{desc}")
        return 0
    except FpmpcError as exc:
        print(f"fpmpc: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into a command that stopped reading
        sys.stderr.close()
        return 0
    except OSError as exc:  # e.g. --out names an existing file, or a folder that cannot be written
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"fpmpc: error: {_one_line(f'{where}{exc.strerror or exc}')}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fpmpc: interrupted", file=sys.stderr)
        return 130


def _check_range(name: str, value: int, low: int, high: int) -> int:
    if not low <= value <= high:
        raise ParameterError(f"{name}: must be in [{low}, {high}], got {brief(value)}")
    return value


def _check_names(name: str, values: list[str], allowed: list[str] | tuple[str, ...]) -> list[str]:
    """``values`` when non-empty and each one of ``allowed``."""
    if not values:
        raise ParameterError(f"{name}: expected at least one of {', '.join(allowed)}")
    for v in values:
        if v not in allowed:
            raise ParameterError(f"{name}: unknown value {brief(v)}; use some of {', '.join(allowed)}")
    return values


def _controller_overrides(items: list[str]) -> dict[str, Any]:
    """``KEY=VALUE`` items as controller overrides, checked as a scenario's ``controller:`` mapping
    would be (unknown names get the closest known one suggested)."""
    import yaml

    from fpmpc.scenarios.scenario import scenario_from_dict

    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParameterError(f"set: expected KEY=VALUE, got {brief(item)}")
        if key == "fallback":
            raise ParameterError("set: give the fallback with --fallbacks")
        text = text.strip()
        value = float(text) if text.lower() in ("inf", "+inf", "-inf") else yaml.safe_load(text)
        out[key] = value
    if out:  # the same checks as a scenario file's, before any work starts
        scenario_from_dict({"name": "set", "start": {"position": [0.0, 0.0]},
                            "goal": {"position": [1.0, 0.0]}, "controller": out}, source="--set")
    return out


def _check_out(out: Path) -> Path:
    """Refuse an output folder that is an existing file before any work starts."""
    if out.exists() and not out.is_dir():
        raise ParameterError(f"out: {out} exists and is not a folder")
    return out


def _folder_name(name: str) -> str:
    """A scenario name as one safe path component (names come from files)."""
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip(".")
    return safe[:100] or "scenario"


def _simulate(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.fallback is not None:
        params = scenario.controller.replace(fallback=args.fallback)
        scenario = dataclasses.replace(scenario, controller=params)
    out = _check_out(args.out or Path("out") / f"{_folder_name(scenario.name)}-{args.method}")
    traj = simulate(scenario, args.method)
    return _write_outputs(traj, out, args, animation=args.animate)


def _write_outputs(traj: Trajectory, out: Path, args: argparse.Namespace,
                   animation: bool = False) -> int:
    """A run's files in ``out``: metrics, trajectory and figures, and the replay and MCAP file
    where ``args`` asks for them; its summary line on stdout."""
    record = write_run(traj, out, figures=not args.no_figures, animation=animation)
    if args.html:
        from fpmpc.viz.replay import write_replay

        write_replay([traj], out / "replay.html")
    if args.mcap:
        from fpmpc.viz.foxglove import write_mcap

        write_mcap(traj, out / "run.mcap")
    print(f"{summary_line(record)} -> {out}/")
    return 0


def _irsim(args: argparse.Namespace) -> int:
    from fpmpc.integrations.irsim.run import IrsimSettings, run_world

    _check_range("seed", args.seed, 0, 2**32 - 1)
    settings = IrsimSettings(seed=args.seed, width=args.width, depth=args.depth, speed=args.speed,
                             duration=args.duration, fallback=args.fallback)
    if args.out is not None:
        _check_out(args.out)
    run = run_world(args.world, args.method, settings)
    traj = run.trajectory
    for note in run.notes:
        print(f"note: {note}")
    out = _check_out(args.out or Path("out") / f"irsim-{_folder_name(traj.scenario.name)}-{args.method}")
    return _write_outputs(traj, out, args)


def _irsim_convert(args: argparse.Namespace) -> int:
    from fpmpc.integrations.irsim.convert import convert_file

    _check_range("seed", args.seed, 0, 2**32 - 1)
    if args.target.exists() and args.target.is_dir():
        raise ParameterError(f"target: {args.target} is a folder; give a file")
    kind, notes = convert_file(args.source, args.target, seed=args.seed, width=args.width,
                               depth=args.depth, speed=args.speed, duration=args.duration)
    for note in notes:
        print(f"note: {note}")
    print(f"wrote the {'fpmpc scenario' if kind == 'scenario' else 'ir-sim world'} {args.target}")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from fpmpc.viz.replay import write_replay

    runs = []
    for spec in args.runs:
        name, sep, method = spec.rpartition(":")
        if not sep or not name:
            raise ParameterError(f"run: expected SCENARIO:METHOD, got {brief(spec)}")
        if method not in method_names():
            raise ParameterError(f"run: unknown method {brief(method)} in {brief(spec)}; "
                                 f"use {method_names()}")
        runs.append((load_scenario(name), method))
    if runs[0][0].name != runs[1][0].name:  # checked before anything is simulated
        raise ParameterError("runs: the two runs must be of one scenario")
    out = _check_out(args.out or Path("out") / f"compare-{_folder_name(runs[0][0].name)}")
    trajs = [simulate(scenario, method) for scenario, method in runs]
    out.mkdir(parents=True, exist_ok=True)
    for traj in trajs:
        print(summary_line(metrics(traj)))
    path = write_replay(trajs, out / "compare.html")
    print(f"wrote {path}")
    return 0


def _from_tracks(args: argparse.Namespace) -> int:
    from fpmpc.scenarios import tracks
    from fpmpc.scenarios.generator import write_mappings

    window = tracks.WINDOW if args.window is None else args.window
    period = tracks.FRAME_PERIOD if args.frame_period is None else args.frame_period
    _check_out(args.out)
    mappings = tracks.scenarios_from_tracks(tracks.read_tracks(args.file, period), args.count, args.seed,
                                            window=window)
    paths = write_mappings(mappings, args.out)
    print(f"wrote {len(paths)} scenarios from {args.file} to {args.out}/")
    return 0


def _reachability(args: argparse.Namespace) -> int:
    import time

    from fpmpc.experiments import reachability as reach
    from fpmpc.experiments.bench import LocalExecutor, scenario_files

    _check_names("shapes", args.shapes, list(reach.SHAPES))
    _check_range("workers", args.workers, 1, MAX_WORKERS)
    cell = reach.CELL if args.cell is None else reach._check("cell", args.cell, "m")
    step = reach.TIME_STEP if args.time_step is None else reach._check("time_step", args.time_step, "s")
    if args.out is not None and args.out.is_dir():
        raise ParameterError(f"out: {args.out} is a folder; give a CSV file")
    scenarios = [load_scenario(str(p)) for p in scenario_files(args.scenarios)]
    t0 = time.perf_counter()
    items = [(s, shape, cell, step) for s in scenarios for shape in args.shapes]
    rows = list(LocalExecutor(args.workers).map(reach.reach_item, items))
    text = reach.rows_csv(rows)
    if args.out is None:
        print(text, end="")
    else:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)
        counts = {(r["shape"], r["verdict"]): 0 for r in rows}
        for r in rows:
            counts[(r["shape"], r["verdict"])] += 1
        parts = [f"{shape}: " + ", ".join(f"{counts.get((shape, v), 0)} {v}" for v in reach.VERDICTS)
                 for shape in args.shapes]
        print(f"{len(scenarios)} scenarios in {time.perf_counter() - t0:.1f} s; " + "; ".join(parts)
              + f" -> {args.out}")
    return 0


def _perf(args: argparse.Namespace) -> int:
    from fpmpc.experiments.perf import run_perf, run_recorded

    if args.recorded is not None:
        from fpmpc.scenarios.tracks import RECORDED_FAMILIES

        if args.recorded not in RECORDED_FAMILIES:
            raise ParameterError(f"recorded: unknown recorded family {brief(args.recorded)}; use one of "
                                 f"{', '.join(RECORDED_FAMILIES)}")
        _check_range("count", args.count, 1, 1000)
        for m in args.methods:
            factory(m)  # an unknown method, or a baseline's missing package, is refused here
        _check_out(args.out)
        run_recorded(args.recorded, args.count, args.seed, args.methods, args.out)
        print(f"wrote {args.out}/perf_recorded.json")
        return 0
    if not args.obstacles:
        raise ParameterError("obstacles: expected at least one count")
    for n in args.obstacles:
        _check_range("obstacles", n, 0, MAX_OBSTACLES)
    if not args.steps:
        raise ParameterError("steps: expected at least one count")
    for n in args.steps:
        _check_range("steps", n, *STEPS_RANGE)
    _check_range("samples", args.samples, 1, MAX_SAMPLES)
    if args.reference and args.reference not in method_names():
        raise ParameterError(f"reference: unknown method {brief(args.reference)}; use one of "
                             f"{', '.join(method_names())} or ''")
    _check_out(args.out)
    run_perf(args.obstacles, args.steps, args.out, samples=args.samples, reference=args.reference or None)
    print(f"wrote {args.out}/perf.json and {args.out}/perf.png")
    return 0


def _bench(args: argparse.Namespace) -> int:
    from fpmpc.experiments.bench import (
        DaskExecutor,
        LocalExecutor,
        Setting,
        campaign_tasks,
        family_names,
        run_campaign,
        scenario_files,
        write_summary,
    )
    from fpmpc.methods import METHODS
    from fpmpc.scenarios.generator import FAMILIES, MAX_COUNT, MAX_SEED

    # Every flag is checked before the first scenario is generated or anything is written.
    families = list(FAMILIES) if args.families is None else _check_names("families", args.families,
                                                                          family_names())
    _check_names("methods", args.methods, list(METHODS))
    if args.fallbacks is not None:
        _check_names("fallbacks", args.fallbacks, FALLBACKS)
    if not args.noise:
        raise ParameterError("noise: expected at least one level")
    if not args.motions:
        raise ParameterError("motions: expected at least one motion")
    count = args.count  # files alone run alone; families (asked for or by default) generate
    if count is None:
        count = 0 if args.scenarios and args.families is None else DEFAULT_COUNT
    _check_range("count", count, 0, MAX_COUNT)
    _check_range("seed", args.seed, 0, MAX_SEED)
    _check_range("workers", args.workers, 1, MAX_WORKERS)
    overrides = _controller_overrides(args.overrides)
    files = scenario_files(args.scenarios)
    for path in files:
        load_scenario(str(path))  # a bad file fails now, not in the middle of the campaign
    if not files and count == 0:
        raise ParameterError("count: 0 and no --scenarios: nothing to run")
    _check_out(args.out)
    if args.executor == "dask":
        if not args.scheduler:
            raise ParameterError("scheduler: --executor dask needs --scheduler tcp://HOST:PORT")
        executor = DaskExecutor(args.scheduler)
    else:
        executor = LocalExecutor(args.workers)
    settings = [Setting(fallback, noise, motion) for fallback in (args.fallbacks or [None])
                for noise in args.noise for motion in args.motions]
    tasks = campaign_tasks(families if count else [], count, args.seed, args.methods,
                           files, settings, overrides)  # lazy: generated as workers take them
    total = (len(families) * count + len(files)) * len(args.methods) * len(settings)
    records = run_campaign(tasks, executor, args.out, total=total, progress=not args.no_progress)
    from fpmpc.experiments.bench import REACH_FILE, campaign_reach
    from fpmpc.scenarios.tracks import RECORDED_FAMILIES

    (args.out / REACH_FILE).unlink(missing_ok=True)  # never join a previous campaign's reference
    judged = [f for f in (families if count else []) if args.reachability == "all" or f in RECORDED_FAMILIES]
    if args.reachability != "none" and (judged or (files and args.reachability == "all")):
        campaign_reach(judged, count, args.seed, executor, args.out,
                       files if args.reachability == "all" else ())
    from fpmpc.experiments.bench import summary_markdown

    rows = write_summary(records, args.out)
    print(summary_markdown(rows))
    print(f"wrote {records}, {args.out}/summary.json, summary.md, rates.png, step_times.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
