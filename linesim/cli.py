"""The ``linesim`` command.

Subcommands are added as the layers they drive land; ``linesim --help`` lists what
this installation has.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from linesim import __version__

#: Subcommands planned but not yet part of this version, shown in ``--help`` so that
#: users know where the tool is going rather than guessing.
PLANNED = {
    "run": "simulate a plant layout (YAML) for a shift",
    "sweep": "run a what-if study on Dask",
    "report": "regenerate the report of a results store",
}


def _cmd_figures(args: argparse.Namespace) -> int:
    from linesim.figures import available, generate

    if args.list:
        for name, fig in available().items():
            print(f"{name:12s} {fig.title}")
        return 0
    names = args.names or None
    try:
        written = generate(Path(args.out), names=names, progress=not args.quiet)
    except KeyError as exc:
        print(f"linesim figures: {exc.args[0]}", file=sys.stderr)
        return 2
    for path in written:
        print(path)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="linesim",
        description="Discrete-event simulator of wood-patching lines for shuttering panels.",
        epilog="planned: " + "; ".join(f"{k} ({v})" for k, v in PLANNED.items()),
    )
    parser.add_argument("--version", action="version", version=f"linesim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p_fig = sub.add_parser("figures", help="regenerate the thesis figures as PNG")
    p_fig.add_argument("names", nargs="*", help="figure names (default: all); see --list")
    p_fig.add_argument("--out", default="figures", help="output folder (default: ./figures)")
    p_fig.add_argument("--list", action="store_true", help="list the figures and exit")
    p_fig.add_argument("--quiet", action="store_true", help="no progress output")
    p_fig.set_defaults(func=_cmd_figures)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    return int(args.func(args))


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
