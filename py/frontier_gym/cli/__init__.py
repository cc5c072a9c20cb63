"""The ``frontier-gym`` command line: ``demo``, ``bench``, ``eval``, ``benchmark``, ``train`` and ``maps``.

Every argument is checked before anything runs. Errors are one line on stderr,
``frontier-gym[ COMMAND]: error: ...``, never a traceback; exit codes: 0 success, 2 a usage
error (an argument, scenario, configuration, map or model file was rejected), 1 a failure while
running (an output that could not be written, a missing optional package, an unexpected
error). ``FRONTIER_GYM_TRACEBACK=1`` shows the traceback of an error as well.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys

from frontier_gym.cli import bench, benchmark, demo, evaluate, maps, train
from frontier_gym.cli.args import RUNTIME_ERROR, USAGE_ERROR, Parser, one_line, scenario_folders
from frontier_gym.cli.bench import BENCH_COMMANDS

DESCRIPTION = """Multi-robot frontier exploration environments: run one baseline episode (demo), measure speed
(bench), compare baselines and trained models (eval), run the benchmark protocol (benchmark), train
PPO (train), or write a dataset of generated maps (maps). "frontier-gym COMMAND --help" describes a command's options."""

EPILOG = """exit status:
  0  success
  1  the command was valid but failed while running (an output could not be written,
     a missing optional package, an unexpected error)
  2  usage error: an argument, scenario, configuration, map or model file was rejected
Errors are one line on stderr; FRONTIER_GYM_TRACEBACK=1 also prints the traceback.
Model files: eval loads what "frontier-gym train" wrote without unpickling anything; any
other model file needs --trust-model (see README, Safety)."""

__all__ = ["build_parser", "main", "scenario_folders"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``frontier-gym`` (every subcommand and option)."""
    from frontier_gym import __version__

    parser = Parser(
        prog="frontier-gym", description=DESCRIPTION, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"frontier-gym {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in (demo, bench, evaluate, benchmark, train, maps):
        command.add_parser(sub)
    return parser


def _error_exit(e: BaseException, usage: bool = False) -> int:
    """Print ``e`` as one line; the exit code of its kind (2 rejected input, 1 runtime), or 2
    whatever its kind with ``usage`` (an error while the arguments were checked)."""
    from frontier_gym import ConfigError, MapFileError

    usage = usage or isinstance(
        e, (ValueError, FileNotFoundError, IsADirectoryError, NotADirectoryError, ConfigError, MapFileError)
    )
    message = one_line(str(e))
    if not usage and not isinstance(e, (OSError, RuntimeError, ImportError)):
        message = f"{type(e).__name__}: {message}" if message else type(e).__name__
    print(f"frontier-gym: error: {message or type(e).__name__}", file=sys.stderr)
    if os.environ.get("FRONTIER_GYM_TRACEBACK"):
        import traceback

        traceback.print_exception(e)
    return USAGE_ERROR if usage else RUNTIME_ERROR


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``frontier-gym``; returns the exit code (see the module docstring)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    # `bench` without a subcommand is `bench step` (its options follow `bench` directly).
    if argv[:1] == ["bench"] and (len(argv) == 1 or argv[1] not in (*BENCH_COMMANDS, "-h", "--help")):
        argv.insert(1, "step")
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except SystemExit as e:  # usage errors, --help, --version: argparse has printed them
        return e.code if isinstance(e.code, int) else USAGE_ERROR
    except KeyboardInterrupt:
        print("frontier-gym: interrupted", file=sys.stderr)
        return 130
    except BaseException as e:  # noqa: BLE001 - an argument's check failed (a path too long for the OS, ...)
        return _error_exit(e, usage=True)
    _notices_to_stderr()
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("frontier-gym: interrupted", file=sys.stderr)
        return 130
    except SystemExit:
        raise
    except BaseException as e:  # noqa: BLE001 - nothing reaches the user as a traceback, a Rust panic included
        return _error_exit(e)


def _notices_to_stderr() -> None:
    """The package's notices (``logging``) as ``frontier-gym: note: ...`` lines on stderr,
    unless the caller configured the ``frontier_gym`` logger itself."""
    logger = logging.getLogger("frontier_gym")
    if not logger.handlers:
        handler = _Stderr()
        handler.setFormatter(logging.Formatter("frontier-gym: note: %(message)s"))
        logger.addHandler(handler)


class _Stderr(logging.Handler):
    """Writes to whatever ``sys.stderr`` is when a record comes (a handler holding the stream
    of its first call would write past a later redirection)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            sys.stderr.write(self.format(record) + "\n")
        except Exception:  # noqa: BLE001 - logging's own contract: report, never raise
            self.handleError(record)


if __name__ == "__main__":
    sys.exit(main())
