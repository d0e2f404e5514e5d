"""Wall time of a scenario's run without and with a live recording (docs/topics/performance.md, "Live view").

    python -m washsim3d.studies.live_timing SCENARIO [--duration-s 20] [--out DIR]

Runs the scenario (its program cut to ``--duration-s``, no baseline) twice, one after the
other in this process: plain, as ``washsim3d run`` does, then streaming its recording
while it goes into ``DIR/streamed.rrd`` (viz.live, the file sink standing in for the viewer
that ``run --view`` spawns; the default throttle). Prints both wall times, the streaming's
sends and their own time, and checks that both runs' summaries are equal. One run each:
on a shared machine the difference is within the noise unless it is large.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from washsim3d.files import read_toml
from washsim3d.inputs.scenario import scenario_from_dict
from washsim3d.studies.experiment import run_scenario
from washsim3d.viz.live import LiveRecording


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m washsim3d.studies.live_timing", description=__doc__.splitlines()[0]
    )
    parser.add_argument("scenario")
    parser.add_argument("--duration-s", type=float, default=20.0)
    parser.add_argument("--out", help="directory for the runs and streamed.rrd (default: a temporary one)")
    args = parser.parse_args(argv)
    path = Path(args.scenario)
    raw = read_toml(path, what="scenario")
    raw.setdefault("run", {}).update({"duration_s": args.duration_s, "baseline": False})
    raw.setdefault("outputs", {}).update({"recording": True, "trajectory": True})
    scenario = scenario_from_dict(raw, where=str(path), base_dir=path.parent, path=path)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out) if args.out else Path(tmp)
        started = time.perf_counter()
        plain = run_scenario(scenario, out / "plain", force=True)
        plain_s = time.perf_counter() - started
        live = LiveRecording.to_file(out / "streamed.rrd", f"washsim3d_{scenario.name}", scenario.params)
        started = time.perf_counter()
        try:
            streamed = run_scenario(scenario, out / "live", force=True, live=live)
        finally:
            live.close()
        live_s = time.perf_counter() - started
    same = {k: v for k, v in plain.items() if k != "recording"} == {
        k: v for k, v in streamed.items() if k != "recording"
    }
    row = {
        "scenario": scenario.name,
        "duration_s": scenario.duration_s,
        "plain_wall_s": round(plain_s, 2),
        "live_wall_s": round(live_s, 2),
        "live_sends": live.sends,
        "live_send_s": round(live.send_s, 2),
        "live_observer_s": round(live.observe_s, 2),
        "summaries_equal": same,
    }
    print(json.dumps(row, indent=2))


if __name__ == "__main__":
    main()
