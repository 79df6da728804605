"""The main job: the default scenario flown by the reference autopilot through demo.fly (the
same model, autopilot and set-points `make demo` and the ROS stack fly), to its end."""

import pytest

from shroudfan_sim.scenarios import demo


def test_default_scenario_is_flown_to_its_end(params):
    lines = []
    f = demo.fly(params, real_time_factor=0.0, out=lines.append)
    assert f.exit_code == 0 and f.duration_s == pytest.approx(40.0)
    # the last set-point: 30 m north, hovering at h/R = 1 over the ground
    assert f.final_position_error_m < 0.05
    assert f.final_h_over_r == pytest.approx(1.0, abs=0.05)
    assert f.max_tilt_deg < 25.0
    assert lines[0].startswith("shroudfan_sim demo") and lines[-1].startswith("done: 40 s flown")
    assert len(lines) > 80  # a status line every half second
