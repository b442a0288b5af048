"""Gravity-only vs pull-coupled friction on the reference launcher."""

import pytest

from conftest import with_payload
from uavlaunch import simulate


@pytest.mark.parametrize("mass", [10.0, 45.0])
def test_gravity_only_friction_gives_higher_launch_velocity(pl40, mass):
    base = with_payload(pl40, mass)
    coupled = simulate(base).summary
    gravity = simulate(base.replace("model.friction", "gravity-only")).summary
    assert gravity.launch_velocity > coupled.launch_velocity
    # because its friction is far smaller: mu_k M g cos(theta) vs mu_k * (pull-driven normals)
    assert gravity.max_friction_force < 0.2 * coupled.max_friction_force


def test_heavier_payload_launches_slower(pl40):
    light = simulate(with_payload(pl40, 10.0)).summary
    heavy = simulate(with_payload(pl40, 45.0)).summary
    assert heavy.launch_velocity < light.launch_velocity
    assert heavy.peak_acceleration_g < light.peak_acceleration_g
