"""The fixed random design set of the accuracy contract (docs/engine.md).

Groups of seeded random designs of the reference launcher
(examples/pl40_class.toml, paper model, every option off), by valve law
and size:

* ``isentropic``: the example's nozzle law, effective area log-uniform in
  1..10 cm^2;
* ``iso6358``: the same launcher with a small ISO 6358 valve, sonic
  conductance log-uniform in 2e-9..2e-8 m^3/(s Pa) (0.2..2 dm^3/(s bar), a
  small solenoid valve on this cylinder: weak launches, most of which
  separate by deceleration, the hardest designs for the accuracy) and
  critical ratio uniform in 0.2..0.5;
* ``iso6358-large`` (only when ``large`` > 0): ISO 6358 valves of
  2e-8..2e-6 m^3/(s Pa) (2..200 dm^3/(s bar), up to the flow of the
  nozzle group: a nozzle of 1 cm^2 passes what C = 2e-7 m^3/(s Pa) does,
  from C rho_0 sqrt(T_0) = S sqrt(k/R) (2/(k+1))^((k+1)/(2(k-1)))),
  drawn from their own seed so that the two groups above stay the same.

All vary the payload mass (5..45 kg), the tank gauge pressure (4..12 bar),
the tank volume (15..80 l), the rail length (1.8..3.5 m: a rail shorter than
the stroke's travel ends the launch at the rail end) and the valve's opening
time (half the designs open instantly as in the paper, half over 0..30 ms).
The three separation causes (deceleration, end of stroke, end of rail) all
occur; :func:`separation_causes` counts them.

Used by benchmarks/accuracy.py and benchmarks/design_set_speed.py (the full
set, :data:`FULL`: 1,500 designs) and by tests/test_accuracy_contract.py (a
small subset in CI).
"""

import numpy as np
from _common import default_accuracy_launcher

SEED = 20261215
FULL = {"n": 1000, "large": 500}  # the contract's full set: 1,500 designs


def base_launchers():
    """{valve law: base launcher at the default method and accuracy (the
    example's pinned method and tolerances removed)}."""
    base = default_accuracy_launcher().replace(
        "payload.parts", [{"name": "dummy", "mass": 10.0, "cg": [0.20, 0.25]}])
    iso = base.replace_many({"valve.sonic_conductance": 8e-9, "valve.critical_ratio": 0.3})
    return {"isentropic": base, "iso6358": iso}


def design_set(n=1000, seed=SEED, large=0):
    """{group: (base launcher, changes)}: n designs of the nozzle and the
    small ISO 6358 groups (half each), then ``large`` designs of the
    ``iso6358-large`` group (the contract's full set: n = 1000, large =
    500). ``changes`` maps config paths to arrays of SI values, as
    uavlaunch.engine.batch.simulate_designs takes them."""
    rng = np.random.default_rng(seed)
    bases = base_launchers()
    sizes = {"isentropic": n - n // 2, "iso6358": n // 2}
    if large > 0:
        bases["iso6358-large"] = bases["iso6358"]
        sizes["iso6358-large"] = large
    out = {}
    for law, base in bases.items():
        m = sizes[law]
        if law == "iso6358-large":
            rng = np.random.default_rng(seed + 1)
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
            low, high = (2e-8, 2e-6) if law == "iso6358-large" else (2e-9, 2e-8)
            changes["valve.sonic_conductance"] = np.exp(
                rng.uniform(np.log(low), np.log(high), m))
            changes["valve.critical_ratio"] = rng.uniform(0.2, 0.5, m)
        out[law] = (base, changes)
    return out


def separation_causes(frame):
    """Counts of the separation causes in a simulate_designs frame."""
    ok = frame[frame["status"] == "ok"]
    return ok["separation_reason"].value_counts().to_dict()
