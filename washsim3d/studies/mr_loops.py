"""``washsim3d mr-loop``: force loops of the Spencer MR damper under sinusoidal motion (Fig. 4.7).

:func:`mr_loops` simulates one loop per voltage (:func:`washsim3d.machine.dampers.mr_loop`),
saves them to ``<out>/mr_loops.npz`` (atomically) and returns a plain dict;
:func:`table` formats it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from washsim3d.errors import InputError
from washsim3d.files import atomic_write
from washsim3d.machine.dampers import mr_loop, mr_parameter_set
from washsim3d.studies.rundir import check_directory

LOOPS = "mr_loops.npz"


def mr_loops(
    params: str,
    *,
    volts: Sequence[float],
    freq_hz: float,
    amplitude_m: float,
    out: Path,
    force: bool = False,
) -> dict[str, Any]:
    """Loops of the MR parameter set ``params`` at each voltage (V), under x = X sin(2 pi f t)
    (``amplitude_m`` X in m, ``freq_hz`` f in Hz), written to ``out/mr_loops.npz``.

    Returns ``rows`` (per voltage: ``f_max_n``, ``f_min_n`` over the last cycle, N, and
    ``energy_j`` dissipated per cycle, J) with the inputs and the file's path (``loops``).
    An existing file is replaced only with ``force``.
    """
    p = mr_parameter_set(params)
    check_directory(out)
    target = out / LOOPS
    if target.exists() and not force:
        raise InputError("--out", str(out), "a directory without mr_loops.npz, or --force to overwrite")
    loops = [mr_loop(p, volts=v, freq_hz=freq_hz, amplitude_m=amplitude_m) for v in volts]
    rows = []
    for loop in loops:
        last = loop.time >= loop.time[-1] - 1.0 / freq_hz
        rows.append(
            {
                "volts": loop.volts,
                "f_max_n": float(loop.force[last].max()),
                "f_min_n": float(loop.force[last].min()),
                "energy_j": loop.energy_per_cycle(freq_hz),
            }
        )
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(
        target,
        lambda tmp: np.savez_compressed(
            tmp,
            volts=np.array(volts),
            time=np.array([lp.time for lp in loops]),
            x=np.array([lp.x for lp in loops]),
            v=np.array([lp.v for lp in loops]),
            force=np.array([lp.force for lp in loops]),
            freq_hz=freq_hz,
            amplitude_m=amplitude_m,
            params_name=params,
        ),
    )
    return {
        "params": params,
        "freq_hz": freq_hz,
        "amplitude_m": amplitude_m,
        "rows": rows,
        "loops": str(target),
    }


FREQ_HZ = (0.1, 100.0)
"""Hz: the frequencies ``mr-loop`` samples (0.1 ms steps, a few cycles)."""
MAX_AMPLITUDE_M = 0.1
"""m: the largest ``mr-loop`` stroke amplitude (a washer damper's stroke is a few cm)."""


def check_stroke(*, freq_hz: float, amplitude_m: float) -> None:
    """The loops are sampled at 0.1 ms for a few cycles: a cycle must span samples, and the
    run must stay short (the damper's sub-steps grow with the stroke's speed)."""
    if not (freq_hz > 0 and FREQ_HZ[0] <= freq_hz <= FREQ_HZ[1]):
        raise InputError(
            "--freq-hz", freq_hz, f"a frequency > 0 Hz, from {FREQ_HZ[0]:g} to {FREQ_HZ[1]:g} Hz"
        )
    if not (amplitude_m > 0 and amplitude_m <= MAX_AMPLITUDE_M):
        raise InputError("--amplitude-m", amplitude_m, f"an amplitude > 0 m, at most {MAX_AMPLITUDE_M:g} m")


def table(result: dict[str, Any], *, figure: str) -> list[str]:
    """The lines ``washsim3d mr-loop`` prints (N, J), ending with the files written."""
    lines = [
        f"MR damper {result['params']}: x = {result['amplitude_m']:g} m sin(2 pi {result['freq_hz']:g} t)"
    ]
    lines += [f"{'V':>5} {'F_max [N]':>10} {'F_min [N]':>10} {'E/cycle [J]':>12}"]
    lines += [
        f"{r['volts']:5.2f} {r['f_max_n']:10.1f} {r['f_min_n']:10.1f} {r['energy_j']:12.3f}"
        for r in result["rows"]
    ]
    return lines + [f"loops: {result['loops']}", f"figure: {figure}"]
