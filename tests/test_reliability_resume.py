"""Issue 27, F2-F4: a resume must not mix two setups, and must give the uninterrupted result.

- F2: a sweep stores its base scenario as run (``sweep_setup.json``) and simulates from that
  copy; a resume whose base differs (an edited scenario, a copied sweep file of the same
  name) exits 2 with one line naming the first difference. Main resumed on the new base,
  so one results.csv mixed runs at mu = 0.3 and 0.6 (or reported the first sweep's runs).
- F3: a design stores its spec (kind, knots, box, fixed gains, weights, sampler, seed, the
  training ensemble's cases and draw) and refuses a resume with another one.
- F4: a design resumed or extended evaluates the same trials as an uninterrupted one (main's
  sampler restarted its seeded start-up draws in every process: trial 1 repeated trial 0).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from washsim3d import cli

ROOT = Path(__file__).resolve().parents[1]

BASE = """\
name = "resume_base"
[load]
unbalance_kg = 1.0
[floor]
mu = {mu}
[[program.segment]]
kind = "ramp"
to_rpm = 60.0
duration_s = 0.2
[run]
baseline = false
[outputs]
trajectory = false
recording = false
"""

SWEEP = """\
name = "resume_sweep"
scenario = "{scenario}"
[grid]
"load.unbalance_kg" = [1.0, 2.0]
"""


def _files(folder: Path, mu: float = 0.3, *, scenario: str = "base.toml", sweep: str = "sweep.toml") -> Path:
    (folder / scenario).write_text(BASE.format(mu=mu))
    (folder / sweep).write_text(SWEEP.format(scenario=scenario))
    return folder / sweep


def _sweep(path: Path, out: Path, capsys) -> tuple[int, str]:
    code = cli.main(["sweep", str(path), "--out", str(out), "--workers", "1", "--json"])
    return code, capsys.readouterr().err


def test_f2_a_sweep_resumed_after_its_base_changed_exits_2_naming_the_change(tmp_path, capsys):
    # F2: kill-and-edit, here done in order: the sweep ran at mu = 0.3, its base now says 0.6.
    sweep, out = _files(tmp_path), tmp_path / "out"
    code, err = _sweep(sweep, out, capsys)
    assert code == 0, err
    before = (out / "results.csv").read_text()
    (tmp_path / "base.toml").write_text(BASE.format(mu=0.6))
    code, err = _sweep(sweep, out, capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert "floor.mu: 0.3 then, 0.6 now" in lines[0], lines[0]
    assert (out / "results.csv").read_text() == before  # nothing already written is lost


def test_f2_a_copied_sweep_with_the_same_name_and_another_base_is_refused(tmp_path, capsys):
    # F2: two sweep files with one name (one default --out), another base: main ran nothing and
    # reported the first sweep's results as the second's.
    first = _files(tmp_path)
    second = _files(tmp_path, 0.6, scenario="base06.toml", sweep="sweep06.toml")
    out = tmp_path / "out"
    assert _sweep(first, out, capsys)[0] == 0
    code, err = _sweep(second, out, capsys)
    assert code == 2 and "floor.mu" in err and "base06.toml" in err, err


def test_f2_the_same_sweep_resumes_and_its_runs_come_from_the_stored_base(tmp_path, capsys):
    # F2: the unchanged sweep resumes (exit 0, nothing redone); the runs are simulated from the
    # stored copy, so an edit while the sweep runs cannot reach them.
    sweep, out = _files(tmp_path), tmp_path / "out"
    assert _sweep(sweep, out, capsys)[0] == 0
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")}
    assert len(stamps) == 2
    assert _sweep(sweep, out, capsys)[0] == 0
    assert stamps == {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")}
    assert (out / "sweep_base.toml").is_file()
    assert json.loads((out / "sweep_setup.json").read_text())["base"]["floor"]["mu"] == 0.3
