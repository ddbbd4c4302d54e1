"""The ``granimpact`` command line: a thin shell over the public functions.

Each package contributes its subcommands from a private ``_cli`` module with a
``register(subparsers)`` function; every subcommand calls a public function a
script can call too, with the same names and defaults. Bad input
(:class:`granimpact.errors.InputError`) is printed as one line and exits with
status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from granimpact import __version__
from granimpact.errors import InputError

# Modules whose ``register(subparsers)`` adds subcommands, in help order.
_COMMAND_MODULES = (
    "simulate._cli",
    "tracking._cli",
    "compare._cli",
    "granimpact._demo",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="granimpact",
        description="Granular impact: track footage, simulate the paper's model, compare.",
    )
    parser.add_argument("--version", action="version", version=f"granimpact {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        rc = args.func(args)
    except InputError as exc:
        print(f"granimpact {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"granimpact {args.command}: interrupted", file=sys.stderr)
        return 130
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
