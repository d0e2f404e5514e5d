"""Held-out ensemble cases an hour of several checkouts and ensembles, measured side by side in
interleaved rounds (issue 23, item 3; docs/topics/performance.md): what ``bench``'s
``ensemble_cases_per_hour`` measures for one checkout, for comparing checkouts on a shared,
noisy machine.

    .venv/bin/python docs/results/throughput_side_by_side.py [--cases 8] [--rounds 2] LABEL=TREE:ENSEMBLE ...

Each item runs ``washsim3d evaluate --controllers passive --ensemble TREE/experiments/ensembles/
ENSEMBLE --cases N --workers 2`` with TREE's own code (a ``git worktree`` of another commit, say:
its directory is the child's working directory and first on its path, so its package is the
one imported) and is timed from start to exit, wall and CPU (the children's user + system).
The first item is the baseline: every other item's ratio is taken against it in the same
round, so a slower machine in one round slows both sides. Each item first runs one case
that is not counted: a fresh checkout's first run was seen to take twice its wall time on the
same CPU time (one core idle), a warm-up artefact and not the code's speed. Beside the wall
rate it prints the CPU seconds a case, which a busy second core disturbs less.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CHILD = (
    "import sys, washsim3d; from pathlib import Path; "
    "tree = Path(sys.argv[1]).resolve(); "
    "assert Path(washsim3d.__file__).resolve().is_relative_to(tree), washsim3d.__file__; "
    "from washsim3d.cli import main; sys.exit(main(sys.argv[2:]))"
)
"""The child's entry: ``washsim3d``'s CLI of the given tree, after checking that tree's package is
the one imported (an editable install of another checkout would otherwise win)."""


def measure(tree: Path, ensemble: str, cases: int, out: Path) -> tuple[float, float]:
    """(wall s, CPU s) of one ``evaluate`` of ``cases`` passive cases with ``tree``'s code."""
    shutil.rmtree(out, ignore_errors=True)
    command = [sys.executable, "-c", CHILD, str(tree), "evaluate", "--controllers", "passive"]
    command += ["--ensemble", str(tree / "experiments" / "ensembles" / ensemble), "--cases", str(cases)]
    command += ["--workers", "2", "--out", str(out), "--json"]
    before, start = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    child = subprocess.run(command, env=dict(os.environ, PYTHONPATH=str(tree)), cwd=tree, capture_output=True)
    wall, after = time.perf_counter() - start, resource.getrusage(resource.RUSAGE_CHILDREN)
    if child.returncode != 0:
        sys.exit(f"{tree} {ensemble}: evaluate failed:\n{child.stderr.decode()[-2000:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("items", nargs="+", help="LABEL=TREE:ENSEMBLE, the first the baseline")
    parser.add_argument("--cases", type=int, default=8)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--warmup", type=int, default=1, help="uncounted cases each item runs first")
    args = parser.parse_args()
    items = []
    for item in args.items:
        label, _, rest = item.partition("=")
        tree, _, ensemble = rest.partition(":")
        items.append((label, Path(tree).resolve(), ensemble or "held_out.toml"))
    rates: dict[str, list[float]] = {label: [] for label, _, _ in items}
    cpu_per_case: dict[str, list[float]] = {label: [] for label, _, _ in items}
    with tempfile.TemporaryDirectory() as tmp:
        if args.warmup:
            for label, tree, ensemble in items:
                measure(tree, ensemble, args.warmup, Path(tmp) / label)
        for round_ in range(1, args.rounds + 1):
            for label, tree, ensemble in items:
                wall, cpu = measure(tree, ensemble, args.cases, Path(tmp) / label)
                rates[label].append(args.cases / wall * 3600.0)
                cpu_per_case[label].append(cpu / args.cases)
                rate = rates[label][-1]
                print(f"round {round_} {label}: {wall:.1f} s wall, {cpu:.1f} s CPU, {rate:.0f} cases/h")
    base = items[0][0]
    head = f"{args.cases} held-out cases, passive, 2 workers"
    print(f"\n| {head} | cases an hour, by round | × {base} | CPU s a case | × {base} (CPU) |")
    print("| --- | --- | --- | --- | --- |")

    def joined(values: np.ndarray, digits: int) -> str:
        return ", ".join(f"{v:.{digits}f}" for v in values)

    for label, _, ensemble in items:
        rate, cpu = np.array(rates[label]), np.array(cpu_per_case[label])
        cells = [joined(rate, 0), joined(rate / np.array(rates[base]), 2)]
        cells += [joined(cpu, 2), joined(np.array(cpu_per_case[base]) / cpu, 2)]
        print(f"| {label} (`{ensemble}`) | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
