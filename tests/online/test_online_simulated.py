"""The simulated robot behind the online interfaces, and perception against the simulator's own truth."""

import numpy as np
import pytest

from paperfold.online.camera import SimulatedCamera
from paperfold.online.camera_model import CameraModel
from paperfold.online.interfaces import Robot
from paperfold.online.perception import measure
from paperfold.online.simulated import SimulatedRobot
from paperfold.referee.core import Perturbation


def test_perception_measures_the_simulated_sheets_sliding():
    # halves with different friction slide differently; a lift that drags the sheet towards the gripper
    robot = SimulatedRobot(0.297, 0.21, 0.048, perturbation=Perturbation(mu_s=(0.10, 0.14), mu_k=(0.10, 0.14)))
    assert isinstance(robot, Robot)
    camera = SimulatedCamera(robot.halves, CameraModel(position_m=(0.2, 0.0)), seed=3)
    first = measure(camera.capture(), CameraModel.of(camera))
    robot.execute(np.array([[0.002, 0.02, 0.3], [0.01, 0.06, 0.8], [0.02, 0.08, 1.0]]))
    assert robot.pose() == pytest.approx((0.02, 0.08, 1.0))
    left, right = robot.true_sliding_m()
    assert left < -0.001 and right < -0.001 and abs(left - right) > 1e-4  # it slid, the halves differently
    m = measure(camera.capture(), CameraModel.of(camera), reference=first)
    assert m.dx_m == pytest.approx(0.5 * (left + right), abs=3e-4)
