"""The gripper's jaw (paperfold.gripper): its tip's height and the planner's limit on it."""

import numpy as np
import pytest

from paperfold.gripper import jaw_ok, jaw_tip_height, jaw_tip_heights


def test_the_jaw_touches_at_the_grasp_and_the_landing_and_keeps_clear_pointing_down():
    d, c = 0.4, 0.05
    assert jaw_ok(0.0, 0.0, d, c) and jaw_ok(0.0, np.pi, d, c)  # flat grasp, landing at alpha = pi: touching
    assert jaw_tip_height(0.3, 0.5 * np.pi, d) == pytest.approx(0.7)
    assert not jaw_ok(0.3, 1.5 * np.pi, d, c)  # pointing straight down from 0.3: tip 0.1 below the table
    assert not jaw_ok(0.42, 1.5 * np.pi, d, c)  # tip 0.02 above, less than the clearance
    assert jaw_ok(0.46, 1.5 * np.pi, d, c)
    assert not jaw_ok(0.0, -0.1, d, c)  # a grip turned below the flat state digs the jaw in


def test_the_tip_heights_of_gripper_states_are_the_tip_heights_of_their_heights_and_angles():
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(0, 0.3, 50), rng.uniform(0, 0.1, 50), rng.uniform(-0.5, 4.0, 50)])
    assert np.array_equal(jaw_tip_heights(poses, 0.02), jaw_tip_height(poses[:, 1], poses[:, 2], 0.02))
    assert jaw_tip_heights(np.array([0.1, 0.01, np.pi / 2]), 0.02)[0] == pytest.approx(0.03)
