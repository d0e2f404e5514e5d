"""Where a run came from: the package and library versions, the git commit, the CPU.

Recorded in ``summary.json`` (``provenance``) so that a result names what produced it. The
git commit is that of the source checkout the package runs from, when it runs from one
(an editable install); an installed wheel has none (None).
"""

from __future__ import annotations

import functools
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

from washsim3d import __version__


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def _git_commit(where: Path) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(where), "rev-parse", "HEAD"],
            capture_output=True, text=True, timeout=10, check=False,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    text = done.stdout.strip()
    return text if done.returncode == 0 and len(text) == 40 else None


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


@functools.cache  # once a process: a sweep's runs share it
def provenance() -> dict[str, Any]:
    """{washsim3d, git_commit, python, mujoco, numpy, numba, cpu}: versions (str), the source
    checkout's commit (40 hex digits, or None outside a git checkout) and the CPU model."""
    package_dir = Path(__file__).resolve().parents[1]
    checkout = package_dir.parent
    return {
        "washsim3d": __version__,
        "git_commit": _git_commit(checkout) if (checkout / ".git").exists() else None,
        "python": platform.python_version(),
        "mujoco": _version("mujoco"),
        "numpy": _version("numpy"),
        "numba": _version("numba"),
        "cpu": _cpu_model(),
    }
