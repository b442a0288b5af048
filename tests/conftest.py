"""Shared fixtures: the reference launcher and variants of it."""

from pathlib import Path

import pytest

from uavlaunch import load_config

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="session")
def pl40():
    """The estimated PL-40-class reference launcher (10 kg payload)."""
    return load_config(EXAMPLES / "pl40_class.toml")


def with_payload(launcher, mass):
    """The launcher with a single payload of ``mass`` [kg] at the example's CG."""
    return launcher.replace("payload.parts", [{"name": "dummy", "mass": mass, "cg": [0.20, 0.25]}])


def frictionless_level(launcher, **changes):
    """Horizontal, frictionless variant used by the closed-form cases."""
    base = {
        "rail.angle": 0.0,
        "rail.length": 10.0,
        "shuttle.static_friction": 0.0,
        "shuttle.kinetic_friction": 0.0,
        "solver.rtol": 1e-10,
        "solver.atol": 1e-10,
        "solver.t_max": 10.0,
    }
    base.update(changes)
    return launcher.replace_many(base)
