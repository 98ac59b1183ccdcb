"""The ``hapticgym`` command line: one entry point, one module per subcommand.

Each subcommand module in :data:`COMMANDS` defines ``add_parser(subparsers)`` and
``run(args) -> int``. Bad input raises :class:`hapticgym.envs.errors.ConfigError` (or
``UsageError``): the CLI prints one line ``hapticgym <cmd>: error: ...`` and exits with code 2.
Heavy imports (torch, SB3, matplotlib) happen inside ``run``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from hapticgym.envs.errors import ConfigError, UsageError

# subcommand name -> module (relative to hapticgym.agents)
COMMANDS: dict[str, str] = {
    "demo": ".cmd_demo",
    "calibrate": ".cmd_calibrate",
    "excitation": ".cmd_excitation",
    "train": ".cmd_train",
    "sweep": ".cmd_sweep",
    "evaluate": ".cmd_evaluate",
    "zwidth": ".cmd_zwidth",
    "leaderboard": ".cmd_leaderboard",
    "cam-curve": ".cmd_cam_curve",
    "export": ".cmd_export",
    "zoo": ".cmd_zoo",
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's own errors: one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hapticgym", description="hapticgym: simulate, evaluate, train and "
                     "calibrate hybrid (brake + motor) haptic torque partitioners.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, modname in COMMANDS.items():
        mod = importlib.import_module(modname, __package__)
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run, _name=name)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except (ConfigError, UsageError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"hapticgym {args._name}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hapticgym {args._name}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
