"""Helpers shared by the benchmark scripts."""

from pathlib import Path

from uavlaunch import load_config

ROOT = Path(__file__).resolve().parents[1]
PL40 = ROOT / "examples" / "pl40_class.toml"


def reference_launcher(mass=None):
    """The PL-40-class example, optionally with a single payload of ``mass`` [kg]."""
    launcher = load_config(PL40)
    if mass is not None:
        launcher = launcher.replace(
            "payload.parts", [{"name": "dummy", "mass": mass, "cg": [0.20, 0.25]}]
        )
    return launcher
