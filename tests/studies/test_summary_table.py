"""The printed run summary ends with a per-segment table, and says which segment walked most
by net walk (and which slid most by path, where that is another)."""

from __future__ import annotations

from washsim3d.studies.experiment import segment_table


def _row(index, kind, walk_m, path_m, strikes):
    return {
        "segment": index, "kind": kind, "start_s": 10.0 * index, "end_s": 10.0 * index + 10.0,
        "speed_rpm_min": 90.0, "speed_rpm_max": 110.0, "walk_m": walk_m, "path_m": path_m,
        "yaw_rad": -0.5, "strikes": strikes, "max_f_ver_n": 205.9,
    }  # fmt: skip


def test_walked_most_is_by_net_walk_and_slid_most_is_said_beside_it():
    plateau, ramp = _row(2, "hold", 0.304, 0.402, 160), _row(3, "ramp", 0.292, 0.630, 99)
    summary = {"walk_by_segment": [plateau, ramp], "walked_most_in": plateau, "slid_most_in": ramp}
    lines = segment_table(summary)
    assert (
        "walk [mm]" in lines[1] and "path [mm]" in lines[1] and "strikes" in lines[1] and "F_ver" in lines[1]
    )
    assert lines[2].split()[:2] == ["2", "hold"] and "304.000" in lines[2] and "160" in lines[2]
    assert lines[-1] == (
        "walked most in segment 2 (hold, drum 90-110 rpm): 304 mm net;"
        " slid most in segment 3 (ramp): 630 mm of path"
    )


def test_one_segment_that_walked_and_slid_most_is_named_once():
    ramp = _row(3, "ramp", 0.292, 0.630, 99)
    lines = segment_table({"walk_by_segment": [ramp], "walked_most_in": ramp, "slid_most_in": ramp})
    assert "slid most" not in lines[-1]
