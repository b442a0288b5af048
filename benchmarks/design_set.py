"""The fixed random design set of the accuracy contract (docs/engine.md).

Two groups of seeded random designs of the reference launcher
(examples/pl40_class.toml, paper model, every option off), one per valve
law:

* ``isentropic``: the example's nozzle law, effective area log-uniform in
  1..10 cm^2;
* ``iso6358``: the same launcher with an ISO 6358 valve, sonic conductance
  log-uniform in 2e-9..2e-8 m^3/(s Pa) (about the same flow range) and
  critical ratio uniform in 0.2..0.5.

Both vary the payload mass (5..45 kg), the tank gauge pressure (4..12 bar),
the tank volume (15..80 l), the rail length (1.8..3.5 m: a rail shorter than
the stroke's travel ends the launch at the rail end) and the valve's opening
time (half the designs open instantly as in the paper, half over 0..30 ms).
The three separation causes (deceleration, end of stroke, end of rail) all
occur; :func:`separation_causes` counts them.

Used by benchmarks/accuracy.py (the full measurement, 1,000+ designs) and
by tests/test_accuracy_contract.py (a small subset in CI).
"""

import numpy as np
from _common import default_accuracy_launcher

SEED = 20261215


def base_launchers():
    """{valve law: base launcher at the default method and accuracy (the
    example's pinned method and tolerances removed)}."""
    base = default_accuracy_launcher().replace(
        "payload.parts", [{"name": "dummy", "mass": 10.0, "cg": [0.20, 0.25]}])
    iso = base.replace_many({"valve.sonic_conductance": 8e-9, "valve.critical_ratio": 0.3})
    return {"isentropic": base, "iso6358": iso}


def design_set(n=1000, seed=SEED):
    """{valve law: (base launcher, changes)} with n designs in all (half each):
    ``changes`` maps config paths to arrays of SI values, as
    uavlaunch.engine.batch.simulate_designs takes them."""
    rng = np.random.default_rng(seed)
    bases = base_launchers()
    sizes = {"isentropic": n - n // 2, "iso6358": n // 2}
    out = {}
    for law, base in bases.items():
        m = sizes[law]
        opening = np.where(rng.random(m) < 0.5, 0.0, rng.uniform(0.0, 0.03, m))
        changes = {
            "payload.mass": rng.uniform(5.0, 45.0, m),
            "tank.pressure_gauge": rng.uniform(4e5, 12e5, m),
            "tank.volume": rng.uniform(0.015, 0.08, m),
            "rail.length": rng.uniform(1.8, 3.5, m),
            "valve.opening_time": opening,
        }
        if law == "isentropic":
            changes["valve.effective_area"] = np.exp(rng.uniform(np.log(1e-4), np.log(1e-3), m))
        else:
            changes["valve.sonic_conductance"] = np.exp(
                rng.uniform(np.log(2e-9), np.log(2e-8), m))
            changes["valve.critical_ratio"] = rng.uniform(0.2, 0.5, m)
        out[law] = (base, changes)
    return out


def separation_causes(frame):
    """Counts of the separation causes in a simulate_designs frame."""
    ok = frame[frame["status"] == "ok"]
    return ok["separation_reason"].value_counts().to_dict()
