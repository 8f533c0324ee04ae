"""The stepper on its own: one client, a clock in whole steps, one motion at a time, stop
requests, and joint commands held by every step."""

from __future__ import annotations

import threading

import pytest

from sati.sim import DUAL_PANDA_URDF, RobotModel, SimParams
from sati.sim.stepper import Stepper


@pytest.fixture
def dut():
    s = Stepper(SimParams(), headless=True)
    yield s
    s.close()


def test_the_clock_counts_whole_steps(dut):
    dt = dut.params.time_step
    dut.step()
    dut.run(0.5)
    assert dut.time == pytest.approx(dt + round(0.5 / dt) * dt, abs=1e-12)


def test_one_motion_at_a_time_and_an_interrupt_applies_to_the_running_one(dut):
    dut.interrupt()
    with dut.motion():  # a new motion clears an interrupt asked for before it
        assert dut.moving and not dut.should_stop()
        with pytest.raises(RuntimeError, match="another trajectory or gripper motion"), dut.motion():
            pass
        dut.interrupt()
        assert dut.should_stop()
    assert not dut.moving
    event = threading.Event()
    event.set()
    assert dut.should_stop(event) and dut.should_stop(None, lambda: False)


def test_commands_hold_a_driven_joint_and_need_a_robot(dut):
    with pytest.raises(RuntimeError, match="drives no robot"):
        dut.hold_measured(["left_panda_joint1"])
    robot = RobotModel(dut.client, DUAL_PANDA_URDF)
    dut.drive(robot)
    dut.hold_measured(robot.movable_joints)
    dut.command({"left_panda_joint1": 0.4})
    dut.run(2.0)
    assert robot.positions(["left_panda_joint1"])[0] == pytest.approx(0.4, abs=0.01)  # rad
    assert dut.commanded()["left_panda_joint1"] == 0.4


def test_close_is_idempotent(dut):
    dut.close()
    dut.close()
    assert dut.client == -1
