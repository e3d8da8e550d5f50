"""The ``railhunt`` command line: a thin layer over the Python API.

Every sub-command lives in :mod:`stability.commands` as a module with ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> CommandResult``. Common options (``--json``, ``--out``)
are added here, so that every command has them.
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

# Sub-command modules in the order ``railhunt --help`` lists them.
COMMAND_MODULES = [
    "contact",
    "conicity",
    "equilibrium",
    "critical-speed",
    "amplitude",
    "root-locus",
    "mode",
    "sweep",
    "doe",
    "compare",
    "render",
    "reproduce",
]


@dataclass
class CommandResult:
    """What a command produced: ``data`` goes to stdout as JSON with ``--json``, ``text`` otherwise."""

    data: dict
    text: str
    files: list[Path] = field(default_factory=list)


def _json_default(value):
    """Make numpy scalars/arrays and paths JSON-serialisable; refuse NaN silently slipping through."""
    import numpy as np

    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def to_json(data: dict) -> str:
    """JSON text of a result; NaN or infinity anywhere is an error (they must be null or absent)."""
    return json.dumps(data, default=_json_default, indent=2, allow_nan=False)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser; with ``only`` (a command name) just that command's module is imported, so that a
    run does not pay for the imports of every other command."""
    parser = argparse.ArgumentParser(
        prog="railhunt",
        description="Hunting stability of railway vehicles on curved, canted track under steady wind.",
    )
    parser.add_argument("--debug", action="store_true", help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES if only is None else [only]:
        module = importlib.import_module(f"stability.commands.{name.replace('-', '_')}")
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.add_argument("--json", action="store_true", help="print machine-readable JSON to stdout")
        p.add_argument("--out", type=Path, default=None, metavar="DIR", help="directory for output files")
        p.set_defaults(run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command if command in COMMAND_MODULES else None)
    args = parser.parse_args(argv)
    try:
        result = args.run(args)
    except (ValueError, RuntimeError, FileNotFoundError) as exc:
        if args.debug:
            raise
        print(f"railhunt {args.command}: error: {exc}", file=sys.stderr)
        return 2
    print(to_json(result.data) if args.json else result.text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
