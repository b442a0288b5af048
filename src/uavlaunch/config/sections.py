"""The launcher's parts, one configuration table each (docs/model.md sections
2-6): environment, tank, valve, cylinder, transmission, rail, shuttle,
payload; and the solver (section 7)."""

import math
from collections.abc import Mapping
from typing import Annotated, Any, ClassVar, Literal

from pydantic import (
    Field,
    StrictInt,
    model_validator,
)

from .accuracy import FINEST, tolerances
from .errors import NO_VALUE, _FieldProblems
from .fields import _Section, point, quantity

HALF_PI = math.pi / 2
MAX_TEMPERATURE = 2000.0
"""Highest gas temperature accepted [K]: the ideal-gas air model is far
outside its range there already (and a huge value overflows the state scaling)."""


class Environment(_Section):
    """Ambient air and the gas model (docs/model.md section 2)."""

    pressure: quantity("Pa", "ambient pressure, absolute", gt=0, usual="kPa") = 101325.0
    temperature: quantity("K", "ambient temperature", gt=0, le=MAX_TEMPERATURE) = 293.15
    gravity: quantity("m/s^2", "gravitational acceleration", ge=0) = 9.80665
    heat_capacity_ratio: quantity("", "heat capacity ratio k = cp/cv of the gas", gt=1) = 1.4
    gas_constant: quantity("J/(kg*K)", "specific gas constant R", gt=0) = 287.05


class Tank(_Section):
    """Compressed-air tank of fixed volume (docs/model.md section 3).

    Give the initial pressure either as gauge (above ambient) or absolute.
    """

    exclusive_groups = (("pressure_gauge",), ("pressure_abs",))

    volume: quantity("m^3", "tank volume", gt=0)
    pressure_gauge: quantity(
        "Pa", "initial tank pressure above ambient (gauge)", optional=True
    ) = None
    pressure_abs: quantity("Pa", "initial tank pressure, absolute", gt=0, optional=True) = None
    temperature: quantity(
        "K", "initial tank temperature (unset: the ambient temperature)", gt=0,
        le=MAX_TEMPERATURE, optional=True,
    ) = None

    @model_validator(mode="after")
    def _one_pressure(self) -> "Tank":
        self._require_one_way("pressure_gauge (gauge) | pressure_abs (absolute)")
        return self

    def absolute_pressure(self, ambient: float) -> float:
        """Initial absolute tank pressure [Pa], given the ambient pressure [Pa]."""
        return self.pressure_abs if self.pressure_abs is not None else ambient + self.pressure_gauge


_VALVE_WAYS = (
    "effective_area | diameter (+ discharge_coefficient) | "
    "sonic_conductance (+ critical_ratio, subsonic_index) | kv/cv"
)


class Valve(_Section):
    """The fast valve between tank and cylinder (docs/model.md section 2).

    Give exactly one of: an effective area S = Cd A; an orifice diameter
    (with a discharge coefficient, 0.8 by default); ISO 6358 data (sonic
    conductance, critical ratio b = 0.5 and subsonic index m = 0.5 by
    default); or a Kv (or US Cv) flow coefficient. ``opening_time`` is the
    duration of the opening ramp (0: opens instantly, as in the paper).
    """

    exclusive_groups = (
        ("effective_area",),
        ("diameter", "discharge_coefficient"),
        ("sonic_conductance", "critical_ratio", "subsonic_index"),
        ("kv",),
        ("cv",),
    )
    _companion_defaults: ClassVar[dict[str, dict[str, float]]] = {
        "diameter": {"discharge_coefficient": 0.8},
        "sonic_conductance": {"critical_ratio": 0.5, "subsonic_index": 0.5},
    }

    effective_area: quantity("m^2", "effective flow area S = Cd A", gt=0, optional=True) = None
    diameter: quantity("m", "orifice diameter", gt=0, optional=True) = None
    discharge_coefficient: quantity(
        "", "discharge coefficient Cd of the orifice (default 0.8)", gt=0, le=1, optional=True
    ) = None
    sonic_conductance: quantity(
        "m^3/(s*Pa)", "ISO 6358 sonic conductance C", gt=0, optional=True
    ) = None
    critical_ratio: quantity(
        "", "ISO 6358 critical pressure ratio b (default 0.5)", ge=0, lt=1, optional=True
    ) = None
    subsonic_index: quantity(
        "", "ISO 6358 subsonic index m (default 0.5)", gt=0, optional=True
    ) = None
    kv: quantity(
        "m^3/h", "Kv flow coefficient: water flow at 1 bar pressure drop", gt=0, optional=True
    ) = None
    cv: quantity(
        "gal/min", "Cv flow coefficient: US gal/min of water at 1 psi drop", gt=0, optional=True
    ) = None
    opening_time: quantity("s", "valve opening time (0: instantaneous)", ge=0) = 0.0

    @model_validator(mode="before")
    @classmethod
    def _fill_companion_defaults(cls, data: Any) -> Any:
        if isinstance(data, Mapping):
            data = dict(data)
            for primary, defaults in cls._companion_defaults.items():
                if data.get(primary) is not None:
                    for key, default in defaults.items():
                        if data.get(key) is None:
                            data[key] = default
        return data

    @model_validator(mode="after")
    def _one_way(self) -> "Valve":
        self._require_one_way(_VALVE_WAYS)
        return self

    @property
    def way(self) -> str:
        """The key the valve was given by: effective_area, diameter, sonic_conductance, kv or cv."""
        return self._ways_given()[0]

    @property
    def kind(self) -> Literal["isentropic", "iso6358"]:
        """Flow law: "isentropic" nozzle with area :meth:`flow_area`, or "iso6358"."""
        return "iso6358" if self.sonic_conductance is not None else "isentropic"

    def flow_area(self) -> float:
        """Effective flow area S [m^2] for the isentropic nozzle law.

        - ``effective_area``: S as given;
        - ``diameter``: S = Cd pi d^2 / 4;
        - ``kv`` (or ``cv``, converted with ``fluids.fittings.Cv_to_Kv``): the
          orifice that passes the same incompressible flow. Kv [m^3/h] is the
          water flow at dp = 1 bar, so Q = Kv sqrt(dp / (rho / rho_water))
          (dp in bar); an orifice passes Q = S sqrt(2 dp / rho). Equating the
          two gives S = (pi D^2 / 4) / sqrt(K) with the loss coefficient
          K = ``fluids.fittings.Kv_to_K(Kv, D)``, independent of D
          (Kv = 1 m^3/h gives S = 1.9635e-5 m^2). That S is then used with the
          compressible nozzle law, the usual engineering approximation.

        Raises ValueError for an ISO 6358 valve, which has no single area.
        """
        if self.effective_area is not None:
            return self.effective_area
        if self.diameter is not None:
            return self.discharge_coefficient * math.pi * self.diameter**2 / 4
        if self.kind == "iso6358":
            raise ValueError("an ISO 6358 valve (sonic_conductance) has no flow area")
        from fluids.fittings import Cv_to_Kv, Kv_to_K

        kv = self.kv if self.kv is not None else Cv_to_Kv(self.cv)
        bore = 0.05  # any reference diameter [m]; it cancels out
        return (math.pi * bore**2 / 4) / math.sqrt(Kv_to_K(kv, bore))


class Cylinder(_Section):
    """Single-acting cylinder, rod side vented (docs/model.md section 4).

    The chamber volume is dead_volume + area * x_p, so the dead volume must be
    positive: it is the chamber at x_p = 0 (cylinder head, hose after the valve).
    """

    bore: quantity("m", "piston diameter", gt=0)
    stroke: quantity("m", "piston stroke", gt=0, usual="m")
    dead_volume: quantity("m^3", "chamber volume at zero stroke", gt=0) = 1e-4

    @property
    def area(self) -> float:
        """Piston area A_p = pi bore^2 / 4 [m^2]."""
        return math.pi * self.bore**2 / 4


class Transmission(_Section):
    """Cable, pulley and tackle (docs/model.md section 5): v_p = v cos(beta) / ratio."""

    ratio: quantity("", "tackle ratio: shuttle travel / piston travel", gt=0) = 1.0
    efficiency: quantity("", "tackle efficiency eta", gt=0, le=1) = 1.0
    cable_angle: quantity(
        "rad", "cable angle beta below the rail direction", ge=0, lt=HALF_PI
    ) = 0.0


class Rail(_Section):
    """The inclined rail (docs/model.md section 6).

    The shuttle starts with wheel A at the rail start; the rail end is reached
    when wheel station B reaches the rail's end, so the shuttle can travel
    ``length - shuttle.wheelbase`` (:attr:`Launcher.rail_travel`).
    """

    angle: quantity("rad", "rail inclination above horizontal", gt=-HALF_PI, lt=HALF_PI)
    length: quantity("m", "rail length", gt=0, usual="m")


class Shuttle(_Section):
    """The shuttle on its wheels (docs/model.md section 6).

    Points are ``[x, y]`` from the centre of wheel A (rear), x along the rail
    toward launch, y up from the rail; wheel station B is at x = wheelbase.
    """

    mass: quantity("kg", "shuttle mass", gt=0)
    cg: point("shuttle centre of gravity")
    wheelbase: quantity("m", "distance from wheel station A to B", gt=0, usual="m")
    wheel_radius: quantity("m", "wheel radius", gt=0) = 0.015
    pull_point: point("where the cable is attached")
    static_friction: quantity("", "static friction coefficient mu_s", ge=0) = 0.15
    kinetic_friction: quantity("", "kinetic friction coefficient mu_d", ge=0) = 0.12

    @model_validator(mode="after")
    def _kinetic_not_above_static(self) -> "Shuttle":
        if self.kinetic_friction > self.static_friction:
            message = f"must be <= static_friction ({self.static_friction:.6g})"
            raise _FieldProblems([(("kinetic_friction",), self.kinetic_friction, message)])
        return self


class Part(_Section):
    """One rigid body of the payload, such as a dummy frame or a dummy mass."""

    name: str = Field(min_length=1, description="name of the part")
    mass: quantity("kg", "mass of the part", gt=0)
    cg: point("centre of gravity of the part")


class Payload(_Section):
    """What is launched: ``mass`` + ``cg``, or a non-empty list of ``parts``."""

    exclusive_groups = (("mass", "cg"), ("parts",))

    mass: quantity("kg", "payload mass", gt=0, optional=True) = None
    cg: point("payload centre of gravity", optional=True) = None
    parts: tuple[Part, ...] | None = Field(
        default=None, description="the payload's parts (instead of mass and cg)"
    )

    @model_validator(mode="after")
    def _one_way(self) -> "Payload":
        if self.mass is not None and self.cg is None:
            raise _FieldProblems([(("cg",), NO_VALUE, "required with payload.mass")])
        if self.cg is not None and self.mass is None:
            raise _FieldProblems([(("mass",), NO_VALUE, "required with payload.cg")])
        self._require_one_way("mass + cg | parts")
        if self.parts is not None and not self.parts:
            raise _FieldProblems([(("parts",), [], "must list at least one part")])
        return self

    def as_parts(self) -> list[Part]:
        """The payload as parts (one part named "payload" for the mass + cg form)."""
        if self.parts is not None:
            return list(self.parts)
        return [Part(name="payload", mass=self.mass, cg=self.cg)]

    @property
    def total_mass(self) -> float:
        """Payload mass [kg]."""
        return sum(p.mass for p in self.as_parts())

    @property
    def total_cg(self) -> tuple[float, float]:
        """Mass-weighted centre of gravity [m]."""
        parts = self.as_parts()
        if len(parts) == 1:
            return parts[0].cg
        m = self.total_mass
        return (sum(p.mass * p.cg[0] for p in parts) / m, sum(p.mass * p.cg[1] for p in parts) / m)




MAX_STEPS = 1_000_000_000
"""Largest solver.max_steps (a billion steps is hours of computing)."""


class Solver(_Section):
    """Time integration (docs/model.md section 7)."""

    method: Literal["auto", "adaptive", "rodas4", "dopri5", "rk4"] = Field(
        default="auto",
        description="auto: the default engine ('adaptive' is the same), explicit "
        "Dormand-Prince 5(4) that switches to Rosenbrock Rodas4 once the launch turns stiff; "
        "rodas4: adaptive Rosenbrock throughout; dopri5: explicit Dormand-Prince 5(4) "
        "throughout, the reference path for cross-checking; rk4: fixed-step classical "
        "Runge-Kutta (the paper's method)",
    )
    accuracy: Literal["default", "tight"] | Annotated[float, Field(ge=FINEST, le=1e-3)] = Field(
        default="default",
        description="answer-level accuracy of the adaptive methods: the largest relative "
        "error of launch velocity and separation time against a tight reference, measured "
        "over a fixed random design set (docs/engine.md): 'default' 1e-6, 'tight' 1e-8, or "
        f"a number from {FINEST:g} to 1e-3; it sets rtol and atol unless those are given",
    )
    rtol: quantity(
        "", "relative tolerance (adaptive); unset: from solver.accuracy", ge=1e-14, le=1e-2,
        optional=True,
    ) = None
    atol: quantity(
        "", "absolute tolerance (adaptive), dimensionless: states are scaled; unset: rtol, "
        "or from solver.accuracy", gt=0, optional=True,
    ) = None
    dt: quantity("s", "time step (rk4)", ge=1e-9) = 1e-5
    t_max: quantity("s", "end time if no separation happens before", ge=1e-6) = 5.0
    max_steps: StrictInt = Field(default=2_000_000, gt=0, le=MAX_STEPS, description="step limit")
    max_step: quantity(
        "s", "longest step the adaptive methods may take (none: no limit); set it to get "
        "a finer time series, e.g. to compare with measured samples", gt=0, optional=True,
    ) = None
    max_energy_residual: quantity(
        "", "a run whose energy audit residual |E(end) - E(0)| / E(0) exceeds this "
        "is reported as failed (docs/model.md section 8): the integration was too coarse",
        gt=0, le=1,
    ) = 1e-4

    def tolerances(self) -> tuple[float, float]:
        """(rtol, atol) of this run: those given, else from ``accuracy``
        (config/accuracy.py); an atol left unset follows rtol."""
        rtol, atol = tolerances(self.method, self.accuracy)
        if self.rtol is not None:
            rtol = atol = self.rtol
        if self.atol is not None:
            atol = self.atol
        return rtol, atol

    @property
    def tolerances_given(self) -> bool:
        """True when rtol or atol is given by hand: the run is then used as
        given, outside the measured accuracy contract (no fast pass; the
        accuracy check reports its estimate but does not tighten)."""
        return self.rtol is not None or self.atol is not None
