"""The ``washsim3d`` command line. Stable: users' scripts call it; ``--json`` for machines.

Every command parses its options, runs its study and prints the result. Bad input exits
with code 2 and one line that names the field, the value and what is allowed (another
process writing the same directory included); a diverging simulation exits with code 3 and
says when and why; Ctrl-C or SIGTERM exits with code 130 and one line saying what was kept
(``run`` and ``sweep`` mark the run in progress interrupted; the same command again
resumes); ``view`` without a display exits with code 1 and one line naming the headless alternatives;
anything else exits with code 1 and one line naming the crash log that holds the
traceback. No traceback reaches the terminal.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import traceback
import warnings
from collections.abc import Sequence
from pathlib import Path

from washsim3d.cli_parser import EXIT_INPUT, attributed, build_parser
from washsim3d.commands import COMMANDS, _CheckFailed, _Interrupted, _NoViewer
from washsim3d.errors import InputError, SimulationDiverged, SimulationInterrupted
from washsim3d.studies import interrupts

__all__ = ["EXIT_CRASH", "EXIT_DIVERGED", "EXIT_INPUT", "EXIT_INTERRUPTED", "build_parser", "main"]

EXIT_CRASH = 1
EXIT_CHECK_FAILED = 1  # washsim3d check: a design rule fails (the table says which)
EXIT_NO_VIEWER = 1  # washsim3d view: no display to open the viewer on (the line names the alternatives)
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report Ctrl-C


def _crash(args: argparse.Namespace, err: Exception) -> str:
    """Write the traceback to ``crash-<time>.log`` (in the command's directory if it has one,
    else the working directory); the line to print."""
    text = "".join(traceback.format_exception(err))
    name = f"crash-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
    places = [Path.cwd()]
    crash_dir = getattr(args, "crash_dir", None)
    if crash_dir is not None and Path(crash_dir).is_dir():
        places.insert(0, Path(crash_dir).absolute())
    what = f"{args.command} failed: {type(err).__name__}: {' '.join(str(err).split())}"  # one line
    for place in places:
        try:
            (place / name).write_text(text)
        except OSError:
            continue
        return f"{what} (full traceback in {place / name}; please attach it to a bug report)"
    return f"{what} (the traceback could not be written to {' or '.join(map(str, places))})"


MAX_WARNINGS = 20
"""The most distinct warnings a command prints after its result (the rest are counted)."""


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except InputError as err:  # a name outside a closed set (choices): the one line of any bad input
        print(f"washsim3d: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    # warnings (MuJoCo's on an absurd model, a live viewer that went away) are recorded while
    # the command runs and shown once each after it, outside the recording context (shown
    # inside it, each one would be recorded again: an endless loop), with the command's own
    # exit code; not beside the one line of a refused input: that line says what is wrong
    with warnings.catch_warnings(record=True) as caught:
        code = _dispatch(args)
    if code != EXIT_INPUT:
        show_warnings(caught)
    return code


def show_warnings(caught: Sequence[warnings.WarningMessage], *, limit: int = MAX_WARNINGS) -> None:
    """Each distinct warning once, one line each (``washsim3d: warning: ...``), at most ``limit``."""
    seen: dict[tuple[str, str], None] = {}
    for w in caught:
        seen.setdefault((w.category.__name__, " ".join(str(w.message).split())), None)
    lines = list(seen)
    for category, message in lines[:limit]:
        print(f"washsim3d: warning: {message} ({category})", file=sys.stderr)
    if len(lines) > limit:
        print(f"washsim3d: warning: {len(lines) - limit} more distinct warnings not shown", file=sys.stderr)


def _dispatch(args: argparse.Namespace) -> int:
    """Run the command; its exit code (every error becomes one line)."""
    with interrupts.installed():
        try:
            COMMANDS[args.run](args)
        except InputError as err:
            print(f"washsim3d: error: {attributed(err, args)}", file=sys.stderr)
            return EXIT_INPUT
        except _CheckFailed:
            return EXIT_CHECK_FAILED
        except _NoViewer as err:
            print(f"washsim3d: error: {err}", file=sys.stderr)
            return EXIT_NO_VIEWER
        except SimulationDiverged as err:
            print(f"washsim3d: {err}", file=sys.stderr)
            return EXIT_DIVERGED
        except (SimulationInterrupted, _Interrupted) as err:
            print(f"washsim3d: {err}", file=sys.stderr)
            return EXIT_INTERRUPTED
        except KeyboardInterrupt:
            print("washsim3d: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        except BrokenPipeError:  # the reader went away (washsim3d params | head): not a crash
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
            return 0
        except Exception as err:  # a bug or the system (a full disk): one line, the rest in a file
            print(f"washsim3d: error: {_crash(args, err)}", file=sys.stderr)
            return EXIT_CRASH
    return 0


if __name__ == "__main__":
    sys.exit(main())
