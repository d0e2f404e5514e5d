"""The recording of a laundry load (issue 24): the lumps in the 3D view, the measured unbalance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader
from test_recording import _chunks, _values

from washsim3d.machine.parameter_sets import thesis_2002
from washsim3d.quantities import override
from washsim3d.sim.simulation import Simulation
from washsim3d.viz import blueprint as bp
from washsim3d.viz.recording import decimation_indices, write_recording

PARAMS = override(thesis_2002(), {"load.model": "laundry", "load.lump_count": 6})


@pytest.fixture(scope="module")
def laundry_run(tmp_path_factory):
    sim = Simulation(PARAMS, hold_rpm=30.0)
    trajectory = sim.run(0.3)  # the heap turned over by its lifters
    path = tmp_path_factory.mktemp("rrd") / "laundry.rrd"
    write_recording(path, trajectory, sim.model, application_id="washsim3d_test_laundry", params=PARAMS)
    return trajectory, path


def test_the_lumps_are_drawn_where_they_are(laundry_run):
    # each 3D row holds every lump's centre, as recorded (float32 in the file: 1e-6 m)
    trajectory, path = laundry_run
    rows = _chunks(path, bp.LAUNDRY)
    centres = _values(rows, "Ellipsoids3D:centers", 3)
    idx = decimation_indices(trajectory["time"], 30.0)
    assert centres.shape == (len(idx), 6, 3)
    np.testing.assert_allclose(centres, trajectory["laundry_pos_m"][idx], atol=1e-6)


def test_the_unbalance_is_plotted_and_the_drums_collision_boxes_are_not_drawn(laundry_run):
    trajectory, path = laundry_run
    unbalance = _values(_chunks(path, bp.UNBALANCE.path), "Scalars:scalars", 1)[:, 0, 0]
    idx = decimation_indices(trajectory["time"], 100.0)
    np.testing.assert_allclose(unbalance, trajectory["unbalance_kg_m"][idx], rtol=1e-12)
    paths = {c.entity_path for c in RrdReader(Path(path)).stream().to_chunks()}
    assert "/world/drum/drum_lifter_0_fore" in paths  # the lifters are seen
    assert not any("drum_wall_" in p or "laundry_lump_" in p or "laundry_shell" in p for p in paths)
