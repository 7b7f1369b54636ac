"""Command-line interface: ``stickslip-ctrl``."""

from __future__ import annotations

import argparse
import sys

from . import __version__


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stickslip-ctrl",
        description="Analysis and control of torsional stick-slip in rotary drilling "
                    "(after Besselink et al., IEEE TCST 2016).")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    rep = commands.add_parser("reproduce", help="run the paper's analysis and write results to a folder",
                              description="Run the paper's analysis on the default parameters and write "
                                          "summary.json (and what else is available) into --out.")
    rep.add_argument("--out", required=True, help="output folder (created if missing)")
    rep.add_argument("--quick", action="store_true", help="a smaller, faster run")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    if args.command == "reproduce":
        from .reproduce import reproduce

        try:
            reproduce(args.out, quick=args.quick, log=lambda message: print(message, flush=True))
        except Exception as exc:  # report the failing step and exit non-zero
            print(f"stickslip-ctrl reproduce failed: {type(exc).__name__}: {exc}", file=sys.stderr)
            return 1
        return 0
    parser.error(f"unknown command {args.command!r}")
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
