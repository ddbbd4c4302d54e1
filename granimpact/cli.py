"""The ``granimpact`` command line: a thin shell over the public functions.

Every verb (:mod:`granimpact._verbs`) calls one public function a script can
call too, with the same keywords and defaults, through the one vocabulary of
options (:mod:`granimpact.options`). Bad input
(:class:`granimpact.errors.InputError`) is printed as one line naming the
value and the fix, and exits with status 2; so does a mistyped flag, with
the nearest spelling.
"""

from __future__ import annotations

import sys
import warnings

from granimpact import __version__
from granimpact.errors import InputError, Note
from granimpact.options import Parser


def build_parser(only=None) -> Parser:
    """The ``granimpact`` parser with every verb.

    Parameters
    ----------
    only : collection of str, optional
        Verbs whose arguments to add (each imports what it calls); the others
        are there by name and help alone. Default: every verb's.
    """
    from granimpact._verbs import VERBS

    parser = Parser(
        prog="granimpact",
        description="Granular impact: track footage, simulate the paper's model, compare.",
    )
    parser.add_argument("--version", action="version", version=f"granimpact {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for verb in VERBS:
        p = sub.add_parser(verb.name, help=verb.help, description=verb.description,
                           allow_abbrev=False)
        if only is None or verb.name in only:
            verb.populate(p)
    return parser


def main(argv=None) -> int:
    """Run ``granimpact ARGV``; return the exit status (2 for bad input)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    # the verb is the first word that is not a flag (the top level's flags take no value):
    # only its arguments are built, so only what it calls is imported
    verb = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(only=(verb,))
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a bad flag (one line already printed)
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    warnings.showwarning = _one_line_warning(args.command)
    try:
        rc = args.func(args)
    except InputError as exc:
        print(f"granimpact {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"granimpact {args.command}: interrupted", file=sys.stderr)
        return 130
    return int(rc or 0)


def _one_line_warning(command: str):
    """Warnings as one ``granimpact VERB: warning: ...`` (or ``note:``) line on stderr."""
    def show(message, category, filename, lineno, file=None, line=None):
        kind = "note" if issubclass(category, Note) else "warning"
        print(f"granimpact {command}: {kind}: {message}", file=file or sys.stderr)
    return show


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
