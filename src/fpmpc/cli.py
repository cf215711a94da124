"""Command line: ``fpmpc simulate``, ``fpmpc reproduce``, ``fpmpc scenarios``.

Parsing only; the work is done by the library. Bad input exits with status 2 and one line.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn

from fpmpc.errors import FpmpcError
from fpmpc.methods import method_names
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
    r = sub.add_parser("reproduce", help="the paper's Case 1 and Case 2 with both methods")
    r.add_argument("--out", type=Path, default=Path("out/reproduce"))
    sub.add_parser("scenarios", help="list the built-in scenarios")
    return p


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

            return reproduce(args.out)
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
    out = args.out or Path("out") / f"{scenario.name}-{args.method}"
    traj = simulate(scenario, args.method)
    record = write_run(traj, out, figures=not args.no_figures)
    print(f"{summary_line(record)} -> {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
