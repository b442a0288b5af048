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


def default_accuracy_launcher():
    """The PL-40-class example without its pinned method and tolerances, so
    the default method ("auto") and solver.accuracy = "default" apply."""
    from uavlaunch.config.launcher import launcher_from_dict

    data = load_config(PL40).model_dump(exclude_none=True)
    for key in ("method", "rtol", "atol"):
        data["solver"].pop(key, None)
    return launcher_from_dict(data)
