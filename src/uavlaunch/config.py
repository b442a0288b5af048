"""The launcher configuration: validated, immutable, SI inside.

A launcher is described by a TOML (or YAML) file with one table per part of
the machine (see ``examples/pl40_class.toml`` and :func:`example_toml`).
Quantities may be written as plain numbers, which are SI, or as strings with
units (``"40 L"``, ``"10 bar"``, ``"20 degC"``); after validation every
quantity is a float in the SI unit named in its field's description.

Every loading function raises :class:`ConfigError`, one line per problem,
naming the dotted field path, the offending value and what is allowed.
Physics context: ``shared/design/model.md`` sections 2-6 and 10; the option
tables of ``[model]`` (:data:`OPTION_TABLES`) are section 11.
"""

import copy
import importlib.resources
import math
import re
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, NamedTuple, get_args

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    WithJsonSchema,
    model_validator,
)
from pydantic.fields import FieldInfo

from .units import QuantityError, format_si, parse_quantity

__all__ = [
    "OPTION_TABLES",
    "Aero",
    "Brake",
    "CableElasticity",
    "CableGeometry",
    "ConfigError",
    "Cylinder",
    "Environment",
    "HeatTransfer",
    "Hose",
    "Launcher",
    "ModelOptions",
    "Part",
    "Payload",
    "PistonSeals",
    "Problem",
    "Rail",
    "RodSide",
    "Shuttle",
    "Solver",
    "Tank",
    "Transmission",
    "TransmissionInertia",
    "Valve",
    "ValveTiming",
    "apply_overrides",
    "example_toml",
    "field_info",
    "json_schema",
    "launcher_from_dict",
    "load_config",
    "quantity",
]

HALF_PI = math.pi / 2


# --------------------------------------------------------------------------
# errors


class _NoValue:
    def __repr__(self) -> str:
        return "NO_VALUE"


NO_VALUE: Any = _NoValue()
"""Marks a :class:`Problem` that concerns a whole section, not one value."""


class Problem(NamedTuple):
    """One configuration problem: dotted field path, offending value, message."""

    path: str
    value: Any
    message: str

    def __str__(self) -> str:
        where = self.path or "configuration"
        if self.value is not NO_VALUE:
            where += f" = {self.value!r}"
        return f"{where}: {self.message}"


class ConfigError(ValueError):
    """An invalid launcher configuration.

    ``problems`` lists :class:`Problem` items ``(path, value, message)``;
    ``str()`` gives one line per problem, preceded by the source (file) if known.
    """

    def __init__(self, problems: Iterable[tuple[str, Any, str]], source: str | None = None):
        self.problems = [Problem(*p) for p in problems]
        self.source = source
        lines = [str(p) for p in self.problems]
        if source:
            count = len(lines)
            lines = [f"{source}: {count} problem{'s' * (count != 1)}"] + ["  " + s for s in lines]
        super().__init__("\n".join(lines))


class _FieldProblems(ValueError):
    """Raised by model validators for problems that belong to particular fields.

    ``items`` are ``(path relative to the model, SI value, message)``; the
    loading functions turn them into :class:`Problem` lines with the value as
    the user wrote it.
    """

    def __init__(self, items: list[tuple[tuple[str, ...], Any, str]]):
        self.items = items
        super().__init__("; ".join(f"{'.'.join(p)}: {m}" for p, _, m in items))


# --------------------------------------------------------------------------
# the quantity field factory


def quantity(
    unit: str,
    description: str,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    optional: bool = False,
) -> Any:
    """Annotated float type for a quantity stored in ``unit`` (``""``: a pure number).

    Input may be a number (already in ``unit``) or a string with units, read
    by :func:`uavlaunch.units.parse_quantity`; the bounds are checked on the
    converted value. ``optional`` also admits None. The unit goes into the
    description (``"tank volume [m^3]"``) and the JSON schema (``"unit"``).
    """
    bounds = [(">", gt), (">=", ge), ("<", lt), ("<=", le)]
    bounds = [(op, b) for op, b in bounds if b is not None]
    passes = {">": float.__gt__, ">=": float.__ge__, "<": float.__lt__, "<=": float.__le__}

    def validate(value: Any) -> float | None:
        if value is None and optional:
            return None
        si = parse_quantity(value, unit)
        if not all(passes[op](si, b) for op, b in bounds):
            rule = " and ".join(f"{op} {b:.6g}" for op, b in bounds)
            reason = f"must be {rule}{' ' + unit if unit else ''} (got {format_si(si, unit)})"
            if unit == "rad" and _is_bare_number(value):
                reason += f"; a bare number is in rad, write '{value} deg' for degrees"
            raise QuantityError(value, reason)
        return si

    shown_unit = unit or "1"
    accepted = [{"type": "number"}, {"type": "string"}] + ([{"type": "null"}] if optional else [])
    schema: dict[str, Any] = {"anyOf": accepted, "unit": shown_unit}
    keywords = {">": "exclusiveMinimum", ">=": "minimum", "<": "exclusiveMaximum", "<=": "maximum"}
    schema.update({keywords[op]: b for op, b in bounds})
    return Annotated[
        float | None if optional else float,
        BeforeValidator(validate),
        WithJsonSchema(schema),
        Field(description=f"{description} [{unit or '-'}]", json_schema_extra={"unit": shown_unit}),
    ]


def _is_bare_number(value: Any) -> bool:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return True
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True


def point(description: str, optional: bool = False) -> Any:
    """Annotated type for a point ``[x, y]`` [m] in the shuttle frame."""
    coordinate = quantity("m", "coordinate")
    pair = tuple[coordinate, coordinate]
    return Annotated[
        pair | None if optional else pair,
        Field(description=f"{description} [m]", json_schema_extra={"unit": "m"}),
    ]


# --------------------------------------------------------------------------
# sections


class _Section(BaseModel):
    """Base of every configuration model: strict keys, immutable, finite numbers.

    ``exclusive_groups`` lists alternative ways of giving the same thing, each
    a tuple whose first key selects the way (the rest are its companions).
    """

    model_config = ConfigDict(
        extra="forbid",
        frozen=True,
        allow_inf_nan=False,
        validate_default=True,
        protected_namespaces=(),
    )
    exclusive_groups: ClassVar[tuple[tuple[str, ...], ...]] = ()

    def _ways_given(self) -> list[str]:
        return [g[0] for g in self.exclusive_groups if getattr(self, g[0]) is not None]

    def _require_one_way(self, ways: str) -> str:
        """Check exactly one way is given and no stray companion; return its key."""
        given = self._ways_given()
        if len(given) != 1:
            got = ", ".join(given) if given else "none"
            raise ValueError(f"give exactly one of {ways} (got {got})")
        for primary, *companions in self.exclusive_groups:
            for key in companions:
                value = getattr(self, key)
                if primary not in given and value is not None:
                    raise _FieldProblems([((key,), value, f"only applies with {primary}")])
        return given[0]


class Environment(_Section):
    """Ambient air and the gas model (model.md section 2)."""

    pressure: quantity("Pa", "ambient pressure, absolute", gt=0) = 101325.0
    temperature: quantity("K", "ambient temperature", gt=0) = 293.15
    gravity: quantity("m/s^2", "gravitational acceleration", ge=0) = 9.80665
    heat_capacity_ratio: quantity("", "heat capacity ratio k = cp/cv of the gas", gt=1) = 1.4
    gas_constant: quantity("J/(kg*K)", "specific gas constant R", gt=0) = 287.05


class Tank(_Section):
    """Compressed-air tank of fixed volume (model.md section 3).

    Give the initial pressure either as gauge (above ambient) or absolute.
    """

    exclusive_groups = (("pressure_gauge",), ("pressure_abs",))

    volume: quantity("m^3", "tank volume", gt=0)
    pressure_gauge: quantity(
        "Pa", "initial tank pressure above ambient (gauge)", optional=True
    ) = None
    pressure_abs: quantity("Pa", "initial tank pressure, absolute", gt=0, optional=True) = None
    temperature: quantity(
        "K", "initial tank temperature (unset: the ambient temperature)", gt=0, optional=True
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
    """The fast valve between tank and cylinder (model.md section 2).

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
    """Single-acting cylinder, rod side vented (model.md section 4).

    The chamber volume is dead_volume + area * x_p, so the dead volume must be
    positive: it is the chamber at x_p = 0 (cylinder head, hose after the valve).
    """

    bore: quantity("m", "piston diameter", gt=0)
    stroke: quantity("m", "piston stroke", gt=0)
    dead_volume: quantity("m^3", "chamber volume at zero stroke", gt=0) = 1e-4

    @property
    def area(self) -> float:
        """Piston area A_p = pi bore^2 / 4 [m^2]."""
        return math.pi * self.bore**2 / 4


class Transmission(_Section):
    """Cable, pulley and tackle (model.md section 5): v_p = v cos(beta) / ratio."""

    ratio: quantity("", "tackle ratio: shuttle travel / piston travel", gt=0) = 1.0
    efficiency: quantity("", "tackle efficiency eta", gt=0, le=1) = 1.0
    cable_angle: quantity(
        "rad", "cable angle beta below the rail direction", ge=0, lt=HALF_PI
    ) = 0.0


class Rail(_Section):
    """The inclined rail (model.md section 6).

    The shuttle starts with wheel A at the rail start; the rail end is reached
    when wheel station B reaches the rail's end, so the shuttle can travel
    ``length - shuttle.wheelbase`` (:attr:`Launcher.rail_travel`).
    """

    angle: quantity("rad", "rail inclination above horizontal", gt=-HALF_PI, lt=HALF_PI)
    length: quantity("m", "rail length", gt=0)


class Shuttle(_Section):
    """The shuttle on its wheels (model.md section 6).

    Points are ``[x, y]`` from the centre of wheel A (rear), x along the rail
    toward launch, y up from the rail; wheel station B is at x = wheelbase.
    """

    mass: quantity("kg", "shuttle mass", gt=0)
    cg: point("shuttle centre of gravity")
    wheelbase: quantity("m", "distance from wheel station A to B", gt=0)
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


# --------------------------------------------------------------------------
# physics options beyond the paper (model.md section 11), each off by default


def _enabled_field(what: str, section: str) -> Any:
    return Field(
        default=False,
        description=f"switch on {what} (model.md section {section}); off: the paper's model",
    )


class _Option(_Section):
    """Base of the option tables: an ``enabled`` switch, off by default.

    The defaults of every option are plausible for the PL-40-class reference
    launcher, so flipping ``enabled`` alone gives a meaningful run. A disabled
    option is checked only for the ranges of its fields; its cross-field
    checks (:meth:`Launcher._consistent`) apply when it is enabled.
    """

    enabled: bool = False

    def _problems_when_enabled(self) -> list[tuple[tuple[str, ...], Any, str]]:
        """Problems among this table's own fields (checked only when enabled)."""
        return []

    @model_validator(mode="after")
    def _own_fields_consistent(self) -> "_Option":
        if self.enabled:
            problems = self._problems_when_enabled()
            if problems:
                raise _FieldProblems(problems)
        return self


class Hose(_Option):
    """Hose between valve and cylinder (model.md section 11.1, line losses).

    The hose's friction f L/D and minor losses sum K are combined with the
    valve into one flow resistance (:mod:`uavlaunch.lines`); its volume joins
    the cylinder's dead volume.
    """

    enabled: bool = _enabled_field("the hose's flow losses and volume", "11.1")
    length: quantity("m", "hose length (model.md section 11.1)", gt=0) = 2.0
    diameter: quantity("m", "hose inner diameter (model.md section 11.1)", gt=0) = 0.05
    roughness: quantity(
        "m", "absolute roughness of the hose's inner wall (model.md section 11.1)", ge=0
    ) = 1e-5
    minor_loss: quantity(
        "", "sum of the minor-loss coefficients K on the hose velocity (unset: a sharp "
        "entrance, a normal exit and two 90-degree bends of radius 4 diameters, from "
        "fluids.fittings; model.md section 11.1)", ge=0, optional=True,
    ) = None

    @property
    def volume(self) -> float:
        """Inner volume pi D^2 L / 4 [m^3]."""
        return math.pi * self.diameter**2 / 4 * self.length


class ValveTiming(_Option):
    """Valve opening law, opening delay and closing (model.md section 11.2)."""

    enabled: bool = _enabled_field("the valve timing (law, delay, closing)", "11.2")
    law: Literal["linear", "smooth"] = Field(
        default="smooth",
        description="opening law of the valve area: linear ramp, or smooth "
        "(smoothstep 3s^2 - 2s^3) (model.md section 11.2)",
    )
    opening_time: quantity(
        "s", "opening duration (unset: valve.opening_time; model.md section 11.2)",
        ge=0, optional=True,
    ) = None
    delay: quantity(
        "s", "delay from the start to the valve starting to open (model.md section 11.2)", ge=0
    ) = 0.010
    close_at: quantity(
        "s", "time at which the valve starts to close (unset: never; model.md section 11.2)",
        gt=0, optional=True,
    ) = None
    closing_time: quantity(
        "s", "closing duration (0: instantaneous; model.md section 11.2)", ge=0
    ) = 0.020

    def _problems_when_enabled(self):
        if self.close_at is not None and self.close_at < self.delay:
            got = format_si(self.close_at, "s")
            return [(("close_at",), self.close_at,
                     f"must be >= delay ({format_si(self.delay, 's')}): the valve cannot "
                     f"start to close before it starts to open (got {got})")]
        return []


class HeatTransfer(_Option):
    """Heat transfer between the gas and walls at constant temperature
    (model.md section 11.3)."""

    enabled: bool = _enabled_field("wall heat transfer in the tank and cylinder", "11.3")
    correlation: Literal["constant", "natural"] = Field(
        default="constant",
        description="heat-transfer coefficients: constant (the values below) or natural "
        "convection (model.md section 11.3)",
    )
    tank_coefficient: quantity(
        "W/(m^2*K)", "tank wall heat-transfer coefficient (correlation constant; "
        "model.md section 11.3)", ge=0,
    ) = 20.0
    cylinder_coefficient: quantity(
        "W/(m^2*K)", "cylinder wall heat-transfer coefficient (correlation constant; "
        "model.md section 11.3)", ge=0,
    ) = 50.0
    tank_area: quantity(
        "m^2", "tank inner wall area (unset: a closed cylinder of length 2 diameters "
        "holding tank.volume, A = 2.5 pi D^2 with D = (2 V / pi)^(1/3); "
        "model.md section 11.3)", gt=0, optional=True,
    ) = None
    wall_temperature: quantity(
        "K", "wall temperature (unset: environment.temperature; model.md section 11.3)",
        gt=0, optional=True,
    ) = None


class PistonSeals(_Option):
    """Piston and rod inertia and seal friction (model.md section 11.4)."""

    enabled: bool = _enabled_field("the piston's inertia and seal friction", "11.4")
    mass: quantity(
        "kg", "piston + rod mass (used by the elastic cable even when this table is "
        "disabled; model.md section 11.4)", ge=0,
    ) = 2.0
    seal_coulomb: quantity("N", "seal Coulomb friction force (model.md section 11.4)", ge=0) = 80.0
    seal_breakaway: quantity(
        "N", "seal breakaway force, the Stribeck peak (unset: seal_coulomb, no Stribeck "
        "effect; model.md section 11.4)", ge=0, optional=True,
    ) = None
    stribeck_velocity: quantity(
        "m/s", "Stribeck velocity of the seal friction (model.md section 11.4)", gt=0
    ) = 0.02
    seal_viscous: quantity(
        "N*s/m", "seal viscous friction coefficient (model.md section 11.4)", ge=0
    ) = 2.0

    def _problems_when_enabled(self):
        if self.seal_breakaway is not None and self.seal_breakaway < self.seal_coulomb:
            return [(("seal_breakaway",), self.seal_breakaway,
                     f"must be >= seal_coulomb ({format_si(self.seal_coulomb, 'N')}): the "
                     f"Stribeck peak is above the sliding friction "
                     f"(got {format_si(self.seal_breakaway, 'N')})")]
        return []


class RodSide(_Option):
    """Rod-side chamber of the cylinder, exhausting through its port
    (model.md section 11.4); disabled, the rod side is vented. Over the
    last ``cushion_length`` of the stroke a cushion spear closes the port and
    the air leaves only through the cushion orifice: the end-of-stroke
    cushion (0: none)."""

    enabled: bool = _enabled_field("the rod-side chamber and its exhaust orifice", "11.4")
    rod_diameter: quantity(
        "m", "piston rod diameter, < cylinder.bore (model.md section 11.4)", ge=0
    ) = 0.025
    exhaust_diameter: quantity(
        "m", "rod-side exhaust port diameter (model.md section 11.4)", gt=0
    ) = 0.025
    exhaust_discharge_coefficient: quantity(
        "", "discharge coefficient Cd of the exhaust orifice (model.md section 11.4)", gt=0, le=1
    ) = 0.8
    dead_volume: quantity(
        "m^3", "rod-side volume at the end of stroke (model.md section 11.4)", gt=0
    ) = 5e-5
    cushion_length: quantity(
        "m", "length of the end-of-stroke cushion, < cylinder.stroke (0: no cushion; "
        "model.md section 11.4)", ge=0,
    ) = 0.05
    cushion_diameter: quantity(
        "m", "cushion orifice diameter (Cd as the exhaust's; model.md section 11.4)", gt=0
    ) = 0.004


class TransmissionInertia(_Option):
    """Inertia of the pulley and the cable (model.md section 11.5)."""

    enabled: bool = _enabled_field("the pulley's and cable's inertia", "11.5")
    pulley_mass: quantity("kg", "pulley mass (model.md section 11.5)", ge=0) = 1.0
    pulley_radius: quantity("m", "pulley radius (model.md section 11.5)", gt=0) = 0.05
    pulley_inertia: quantity(
        "kg*m^2", "pulley moment of inertia (unset: a solid disc, 0.5 m r^2; "
        "model.md section 11.5)", ge=0, optional=True,
    ) = None
    cable_mass: quantity("kg", "cable mass (model.md section 11.5)", ge=0) = 0.3

    @property
    def inertia(self) -> float:
        """Pulley moment of inertia J [kg m^2] (a solid disc unless given)."""
        if self.pulley_inertia is not None:
            return self.pulley_inertia
        return 0.5 * self.pulley_mass * self.pulley_radius**2

    @property
    def equivalent_mass(self) -> float:
        """Mass moving at cable speed, J / r^2 + cable mass [kg]."""
        return self.inertia / self.pulley_radius**2 + self.cable_mass


class CableElasticity(_Option):
    """The cable as a spring-damper; the piston becomes its own body
    (model.md section 11.5). Requires model.piston.mass > 0."""

    enabled: bool = _enabled_field("the cable's elasticity", "11.5")
    stiffness: quantity("N/m", "cable stiffness (model.md section 11.5)", gt=0) = 5e5
    damping: quantity("N*s/m", "cable damping coefficient (model.md section 11.5)", ge=0) = 200.0


class CableGeometry(_Option):
    """Cable angle from the pulley's position (model.md section 11.5); replaces
    the constant transmission.cable_angle when enabled."""

    enabled: bool = _enabled_field("the cable angle from the pulley position", "11.5")
    pulley_distance: quantity(
        "m", "distance along the rail from the pull point at x = 0 to the pulley "
        "(model.md section 11.5)", gt=0,
    ) = 2.6
    pulley_offset: quantity(
        "m", "pulley offset below the pull point's path (model.md section 11.5)", ge=0
    ) = 0.1

    @property
    def initial_length(self) -> float:
        """Cable length from the pull point at x = 0 to the pulley, hypot(D, H) [m]."""
        return math.hypot(self.pulley_distance, self.pulley_offset)

    @property
    def initial_angle(self) -> float:
        """Cable angle below the rail at x = 0, atan2(H, D) [rad]."""
        return math.atan2(self.pulley_offset, self.pulley_distance)


class Aero(_Option):
    """Aerodynamic forces and propeller thrust on the aircraft, acting at the
    payload's centre of gravity (model.md section 11.6)."""

    enabled: bool = _enabled_field("the aircraft's drag, lift and thrust", "11.6")
    drag_coefficient: quantity(
        "", "drag coefficient C_D on the reference area (model.md section 11.6)", ge=0
    ) = 0.05
    lift_coefficient: quantity(
        "", "lift coefficient C_L on the reference area, at the launch attitude "
        "(model.md section 11.6)",
    ) = 0.2
    reference_area: quantity(
        "m^2", "aerodynamic reference (wing) area (model.md section 11.6)", gt=0
    ) = 0.8
    air_density: quantity(
        "kg/m^3", "air density (unset: environment.pressure / (gas_constant * "
        "environment.temperature); model.md section 11.6)", gt=0, optional=True,
    ) = None
    headwind: quantity(
        "m/s", "headwind along the rail, negative for a tailwind (model.md section 11.6)"
    ) = 0.0
    thrust: quantity(
        "N", "propeller thrust at zero airspeed (model.md section 11.6)", ge=0
    ) = 0.0
    thrust_slope: quantity(
        "N*s/m", "change of thrust with airspeed dT/dV, usually <= 0 (model.md section 11.6)"
    ) = 0.0
    stall_speed: quantity(
        "m/s", "aircraft stall speed, compared with the launch airspeed (unset: not "
        "checked; model.md section 11.6)", gt=0, optional=True,
    ) = None


_BRAKE_NEEDS = {
    "constant": ("force", "N"),
    "spring-damper": ("stiffness", "N/m"),
    "hydraulic": ("coefficient", "N*s^2/m^2"),
}


class Brake(_Option):
    """Shuttle brake after separation (model.md section 11.7, post-processed)."""

    enabled: bool = _enabled_field("the shuttle's brake phase after separation", "11.7")
    kind: Literal["constant", "spring-damper", "hydraulic"] = Field(
        default="constant",
        description="brake law: constant force; spring-damper F = force + stiffness s + "
        "damping v; hydraulic F = force + coefficient v^2 (model.md section 11.7)",
    )
    force: quantity(
        "N", "constant brake force; the preload of the other kinds (model.md section 11.7)",
        ge=0,
    ) = 6000.0
    stiffness: quantity(
        "N/m", "brake spring stiffness (kind spring-damper; model.md section 11.7)", ge=0
    ) = 2e4
    damping: quantity(
        "N*s/m", "brake linear damping (kind spring-damper; model.md section 11.7)", ge=0
    ) = 500.0
    coefficient: quantity(
        "N*s^2/m^2", "hydraulic damper coefficient, F = coefficient v^2 + force "
        "(kind hydraulic; model.md section 11.7)", ge=0,
    ) = 20.0

    def _problems_when_enabled(self):
        key, unit = _BRAKE_NEEDS[self.kind]
        value = getattr(self, key)
        if value <= 0:
            return [((key,), value, f"must be > 0 {unit} for a {self.kind} brake "
                     f"(got {format_si(value, unit)})")]
        return []


OPTION_TABLES: tuple[str, ...] = (
    "hose",
    "valve_timing",
    "heat_transfer",
    "piston",
    "rod_side",
    "transmission_inertia",
    "cable_elasticity",
    "cable_geometry",
    "aero",
    "brake",
)
"""The option tables of ``[model]`` (model.md section 11), each with ``enabled``."""


class ModelOptions(_Section):
    """Physics options (config table ``[model]``): the paper's friction and
    inlet-momentum choices, and one table per option beyond the paper
    (:data:`OPTION_TABLES`, model.md section 11), each off by default."""

    friction: Literal["pull-coupled", "gravity-only"] = Field(
        default="pull-coupled",
        description="rail friction from the contact forces (pull-coupled, model.md section 6) "
        "or mu M g cos(theta) (gravity-only)",
    )
    inlet_momentum: bool = Field(
        default=False, description="add the inlet jet momentum to the piston force (paper option)"
    )
    inlet_angle: quantity("rad", "inlet jet angle phi to the cylinder axis", ge=0, le=HALF_PI) = 0.0
    hose: Hose = Field(
        default_factory=Hose, description="hose line losses (model.md section 11.1)"
    )
    valve_timing: ValveTiming = Field(
        default_factory=ValveTiming,
        description="valve opening law, delay, closing (model.md section 11.2)",
    )
    heat_transfer: HeatTransfer = Field(
        default_factory=HeatTransfer, description="wall heat transfer (model.md section 11.3)"
    )
    piston: PistonSeals = Field(
        default_factory=PistonSeals,
        description="piston inertia and seal friction (model.md section 11.4)",
    )
    rod_side: RodSide = Field(
        default_factory=RodSide, description="rod-side chamber (model.md section 11.4)"
    )
    transmission_inertia: TransmissionInertia = Field(
        default_factory=TransmissionInertia,
        description="pulley and cable inertia (model.md section 11.5)",
    )
    cable_elasticity: CableElasticity = Field(
        default_factory=CableElasticity, description="elastic cable (model.md section 11.5)"
    )
    cable_geometry: CableGeometry = Field(
        default_factory=CableGeometry,
        description="cable angle from the pulley position (model.md section 11.5)",
    )
    aero: Aero = Field(
        default_factory=Aero, description="aircraft drag, lift, thrust (model.md section 11.6)"
    )
    brake: Brake = Field(
        default_factory=Brake, description="shuttle brake phase (model.md section 11.7)"
    )


class Solver(_Section):
    """Time integration (model.md section 7)."""

    method: Literal["rodas4", "adaptive", "dopri5", "rk4"] = Field(
        default="rodas4",
        description="rodas4: adaptive Rosenbrock, stiff, the default engine ('adaptive' is "
        "the same); dopri5: adaptive explicit Dormand-Prince 5(4), the reference path for "
        "cross-checking; rk4: fixed-step classical Runge-Kutta (the paper's method)",
    )
    rtol: quantity("", "relative tolerance (adaptive)", ge=1e-14, le=1e-2) = 1e-8
    atol: quantity(
        "", "absolute tolerance (adaptive), dimensionless: states are scaled", gt=0
    ) = 1e-8
    dt: quantity("s", "time step (rk4)", gt=0) = 1e-5
    t_max: quantity("s", "end time if no separation happens before", gt=0) = 5.0
    max_steps: int = Field(default=2_000_000, gt=0, description="step limit")
    max_step: quantity(
        "s", "longest step the adaptive methods may take (none: no limit); set it to get "
        "a finer time series, e.g. to compare with measured samples", gt=0, optional=True,
    ) = None
    max_energy_residual: quantity(
        "", "a run whose energy audit residual |E(end) - E(0)| / E(0) exceeds this "
        "is reported as failed (model.md section 8): the integration was too coarse",
        gt=0, le=1,
    ) = 1e-4


class Launcher(_Section):
    """A complete launcher: one attribute per configuration table.

    ``environment``, ``tank``, ``valve``, ``cylinder``, ``transmission``,
    ``rail``, ``shuttle``, ``payload``, ``model`` (:class:`ModelOptions`) and
    ``solver``; plus a free-text ``name`` and ``description``.
    """

    name: str = Field(default="", description="name of the launcher")
    description: str = Field(default="", description="free text")
    environment: Environment = Field(default_factory=Environment, description="ambient air, gas")
    tank: Tank = Field(description="compressed-air tank")
    valve: Valve = Field(description="valve between tank and cylinder")
    cylinder: Cylinder = Field(description="pneumatic cylinder")
    transmission: Transmission = Field(default_factory=Transmission, description="cable, tackle")
    rail: Rail = Field(description="inclined rail")
    shuttle: Shuttle = Field(description="shuttle (carriage) on the rail")
    payload: Payload = Field(description="payload (UAV or dummy parts)")
    model: ModelOptions = Field(default_factory=ModelOptions, description="physics options")
    solver: Solver = Field(default_factory=Solver, description="time integration")

    @model_validator(mode="after")
    def _consistent(self) -> "Launcher":
        problems = []
        ambient = self.environment.pressure
        if self.tank_pressure_abs <= ambient:
            key = "pressure_gauge" if self.tank.pressure_gauge is not None else "pressure_abs"
            problems.append((
                ("tank", key),
                getattr(self.tank, key),
                f"the tank must start above ambient pressure: absolute "
                f"{format_si(self.tank_pressure_abs, 'Pa')} <= ambient "
                f"{format_si(ambient, 'Pa')} (environment.pressure)",
            ))
        if self.rail.length <= self.shuttle.wheelbase:
            problems.append((
                ("rail", "length"),
                self.rail.length,
                f"must be > shuttle.wheelbase ({format_si(self.shuttle.wheelbase, 'm')}); "
                f"the shuttle can travel length - wheelbase",
            ))
        problems += self._option_problems()
        if problems:
            raise _FieldProblems(problems)
        return self

    def _option_problems(self) -> list[tuple[tuple[str, ...], Any, str]]:
        """Cross-section checks of the enabled options (model.md section 11)."""
        problems = []
        opt, bore = self.model, self.cylinder.bore
        if opt.rod_side.enabled and opt.rod_side.rod_diameter >= bore:
            problems.append((
                ("model", "rod_side", "rod_diameter"),
                opt.rod_side.rod_diameter,
                f"must be < cylinder.bore ({format_si(bore, 'm')}) (got "
                f"{format_si(opt.rod_side.rod_diameter, 'm')})",
            ))
        if opt.rod_side.enabled and opt.rod_side.cushion_diameter >= opt.rod_side.exhaust_diameter:
            problems.append((
                ("model", "rod_side", "cushion_diameter"),
                opt.rod_side.cushion_diameter,
                f"must be < model.rod_side.exhaust_diameter "
                f"({format_si(opt.rod_side.exhaust_diameter, 'm')}): the cushion restricts "
                f"the exhaust (got {format_si(opt.rod_side.cushion_diameter, 'm')})",
            ))
        if opt.rod_side.enabled and opt.rod_side.cushion_length >= self.cylinder.stroke:
            problems.append((
                ("model", "rod_side", "cushion_length"),
                opt.rod_side.cushion_length,
                f"must be < cylinder.stroke ({format_si(self.cylinder.stroke, 'm')}) (got "
                f"{format_si(opt.rod_side.cushion_length, 'm')})",
            ))
        if opt.cable_elasticity.enabled and opt.piston.mass <= 0:
            problems.append((
                ("model", "piston", "mass"),
                opt.piston.mass,
                "must be > 0 kg when model.cable_elasticity is enabled: the piston "
                f"becomes its own body (got {format_si(opt.piston.mass, 'kg')})",
            ))
        geometry = opt.cable_geometry
        if geometry.enabled:
            pulled = self.transmission.ratio * self.cylinder.stroke
            left = geometry.initial_length - pulled
            if left <= geometry.pulley_offset:
                # L0 - ratio stroke > H  <=>  D > sqrt((H + ratio stroke)^2 - H^2)
                h = geometry.pulley_offset
                least = math.sqrt((h + pulled) ** 2 - h**2)
                problems.append((
                    ("model", "cable_geometry", "pulley_distance"),
                    geometry.pulley_distance,
                    f"must be > {format_si(least, 'm')}: the piston's end of stroke must come "
                    f"before the shuttle reaches the pulley, i.e. the cable length at x = 0, "
                    f"hypot(pulley_distance, pulley_offset) = "
                    f"{format_si(geometry.initial_length, 'm')}, minus transmission.ratio * "
                    f"cylinder.stroke = {format_si(pulled, 'm')} must exceed pulley_offset "
                    f"({format_si(h, 'm')})",
                ))
        return problems

    def options_enabled(self) -> list[str]:
        """Dotted names of the enabled options, in :data:`OPTION_TABLES` order
        (e.g. ``["model.hose", "model.aero"]``; empty for the paper's model)."""
        return [f"model.{name}" for name in OPTION_TABLES if getattr(self.model, name).enabled]

    @property
    def tank_pressure_abs(self) -> float:
        """Initial absolute tank pressure [Pa]."""
        return self.tank.absolute_pressure(self.environment.pressure)

    @property
    def tank_pressure_gauge(self) -> float:
        """Initial tank pressure above ambient [Pa]."""
        return self.tank_pressure_abs - self.environment.pressure

    @property
    def tank_temperature(self) -> float:
        """Initial tank temperature [K] (the ambient one unless given)."""
        t = self.tank.temperature
        return self.environment.temperature if t is None else t

    @property
    def rail_travel(self) -> float:
        """Shuttle travel from the start to the rail end, length - wheelbase [m]."""
        return self.rail.length - self.shuttle.wheelbase

    def to_dict(self) -> dict[str, Any]:
        """All settings as SI numbers, JSON-able (tuples as lists, unset keys left out).

        Defaults are filled in and the tank temperature is resolved; the result
        loads again with :func:`launcher_from_dict`.
        """
        data = self.model_dump(mode="json", exclude_none=True)
        data["tank"]["temperature"] = self.tank_temperature
        return data

    def replace(self, path: str, value: Any) -> "Launcher":
        """A new, validated launcher with one setting changed.

        ``path`` is dotted (``"tank.pressure_gauge"``, ``"payload.parts.1.mass"``)
        and ``value`` is read like a value in a file (``"12 bar"`` or SI).
        Setting one way of an alternative clears the others: setting
        ``tank.pressure_abs`` drops ``tank.pressure_gauge``, setting
        ``valve.kv`` drops ``valve.effective_area``, and so on.
        """
        return self.replace_many({path: value})

    def replace_many(self, changes: Mapping[str, Any]) -> "Launcher":
        """Like :meth:`replace` for several ``{path: value}`` changes, validated once."""
        data = self.model_dump(exclude_none=True)
        for path, value in changes.items():
            _set_path(data, path, value)
        return launcher_from_dict(data)


# --------------------------------------------------------------------------
# loading


def load_config(path: str | Path, overrides: Iterable[str] = ()) -> Launcher:
    """Read and validate a launcher file (``.toml``, ``.yaml`` or ``.yml``),
    with ``--set``-style ``section.key=value`` overrides applied first."""
    path = Path(path)
    data = _read_file(path)
    overrides = list(overrides)
    if overrides and isinstance(data, Mapping):
        data = apply_overrides(data, overrides)
    return launcher_from_dict(data, source=str(path))


def launcher_from_dict(data: Mapping[str, Any], *, source: str | None = None) -> Launcher:
    """Validate a nested dict (as read from TOML/YAML) into a :class:`Launcher`."""
    if not isinstance(data, Mapping):
        raise ConfigError([("", data, "expected a table of sections")], source)
    try:
        return Launcher.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(_problems(exc, data), source) from None


def apply_overrides(data: Mapping[str, Any], sets: Iterable[str]) -> dict[str, Any]:
    """Return a copy of ``data`` with command-line ``section.key=value`` settings applied.

    The value is read as a TOML value if it is one (``8e5``, ``"8 bar"``,
    ``true``), else kept as the raw string (``8 bar``, ``gravity-only``).
    Alternatives clear each other as in :meth:`Launcher.replace`.
    """
    data = copy.deepcopy(dict(data))
    for item in sets:
        path, sep, raw = item.partition("=")
        path = path.strip()
        if not sep or not path:
            raise ConfigError([(item, NO_VALUE, "expected section.key=value")])
        value = _toml_value(raw.strip())
        section = path.split(".")[0]
        if section not in Launcher.model_fields:
            allowed = ", ".join(Launcher.model_fields)
            raise ConfigError([(path, value, f"unknown section {section!r} (allowed: {allowed})")])
        _set_path(data, path, value)
    return data


def json_schema() -> dict[str, Any]:
    """JSON schema of a launcher file."""
    return Launcher.model_json_schema()


def example_toml() -> str:
    """Text of the commented example launcher file (``templates/example.toml``)."""
    files = importlib.resources.files("uavlaunch")
    return (files / "templates" / "example.toml").read_text(encoding="utf-8")


def _read_file(path: Path) -> Any:
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".yaml", ".yml"):
        raise ConfigError([(str(path), NO_VALUE, "unknown file type: use .toml, .yaml or .yml")])
    if not path.is_file():
        raise ConfigError([(str(path), NO_VALUE, "file not found")])
    try:
        if suffix == ".toml":
            with path.open("rb") as f:
                return tomllib.load(f)
        import yaml

        with path.open(encoding="utf-8") as f:
            return yaml.safe_load(f) or {}
    except tomllib.TOMLDecodeError as exc:
        message = f"TOML syntax error: {exc}"
    except OSError as exc:
        message = f"cannot read the file: {exc.strerror}"
    except Exception as exc:  # yaml.YAMLError, imported lazily
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or " ".join(str(exc).split())
        message = f"YAML syntax error{where}: {problem}"
    raise ConfigError([(str(path), NO_VALUE, message)])


def _toml_value(raw: str) -> Any:
    try:
        return tomllib.loads("v = " + raw)["v"]
    except tomllib.TOMLDecodeError:
        return raw


# --------------------------------------------------------------------------
# paths into the nested data and the models


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The configuration model inside a field annotation (Tank, tuple[Part, ...]...)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in get_args(annotation):
        found = _model_in(arg)
        if found is not None:
            return found
    return None


def _model_at(keys: Iterable[Any]) -> type[BaseModel] | None:
    """The model that holds the keys below ``keys`` (list indices are skipped)."""
    model: type[BaseModel] | None = Launcher
    for key in keys:
        if isinstance(key, int) or str(key).isdigit():
            continue
        field = model.model_fields.get(key) if model else None
        if field is None:
            return None
        model = _model_in(field.annotation)
    return model


def field_info(path: str) -> FieldInfo | None:
    """The pydantic field at a dotted config path, or None if there is none.

    Works at any depth (``"tank.volume"``, ``"model.hose.length"``,
    ``"payload.parts.1.mass"``); a trailing list index names the item of a
    point (``"shuttle.cg.0"`` gives the field ``cg``). The unit of a
    quantity is ``field_info(path).json_schema_extra["unit"]``.
    """
    keys = path.split(".")
    while len(keys) > 1 and keys[-1].isdigit():
        keys.pop()
    model = _model_at(keys[:-1])
    return model.model_fields.get(keys[-1]) if model is not None else None


def quantity_unit(path: str) -> str | None:
    """The SI unit of the quantity at a dotted config path ("" for a pure
    number), or None if the path names no single quantity. A point
    (``shuttle.cg``) needs an item index (``shuttle.cg.0``); other fields
    must not have one. Works at any depth (``model.hose.length``)."""
    keys = path.split(".")
    indexed = len(keys) > 1 and keys[-1] in ("0", "1")
    info = field_info(path)
    if info is None or (indexed and len(keys) < 3):
        return None
    extra = info.json_schema_extra
    unit = extra.get("unit") if isinstance(extra, Mapping) else None
    if unit is None or indexed != ("tuple" in str(info.annotation)):
        return None
    return "" if unit == "1" else str(unit)


def _set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Set ``value`` at dotted ``path`` in nested ``data`` (in place).

    Missing tables are created (validation then names unknown keys); setting
    one key of an exclusive group removes the keys of the other groups.
    """
    keys = path.split(".")
    if not all(keys):
        raise ConfigError([(path, value, "not a dotted path such as tank.volume")])
    node: Any = data
    for i, key in enumerate(keys):
        last = i == len(keys) - 1
        if isinstance(node, list):
            if not key.isdigit() or int(key) >= len(node):
                raise ConfigError([(path, value, f"no item {key!r} (there are {len(node)})")])
            key = int(key)
        elif not isinstance(node, dict):
            raise ConfigError([(path, value, f"{'.'.join(keys[:i])} is not a table")])
        if last:
            node[key] = value
        else:
            child = node.setdefault(key, {}) if isinstance(node, dict) else node[key]
            if isinstance(child, tuple):  # dumped tuples (points, parts) become editable lists
                child = node[key] = list(child)
            node = child
    model = _model_at(keys[:-1])
    groups = model.exclusive_groups if model is not None and issubclass(model, _Section) else ()
    if isinstance(node, dict) and any(keys[-1] in g for g in groups):
        for group in groups:
            if keys[-1] not in group:
                for key in group:
                    node.pop(key, None)


_MISSING = object()


def _lookup(data: Any, path: tuple[Any, ...], default: Any) -> Any:
    """The value at ``path`` in the user's nested data, or ``default``."""
    node = data
    for key in path:
        if isinstance(node, Mapping):
            node = node.get(key, _MISSING)
        elif isinstance(node, list | tuple) and isinstance(key, int) and key < len(node):
            node = node[key]
        else:
            node = getattr(node, str(key), _MISSING)
        if node is _MISSING:
            return default
    return node


def _problems(exc: ValidationError, data: Mapping[str, Any]) -> list[Problem]:
    """Readable problems from a pydantic error, with the values as the user wrote them."""
    problems = []
    for err in exc.errors(include_url=False):
        loc = tuple(err["loc"])
        cause = err.get("ctx", {}).get("error")
        if isinstance(cause, _FieldProblems):
            for rel, si, message in cause.items:
                full = loc + rel
                problems.append(Problem(_dotted(full), _lookup(data, full, si), message))
            continue
        value = err.get("input", NO_VALUE)
        if isinstance(value, Mapping | BaseModel) or err["type"] == "missing":
            value = NO_VALUE
        if isinstance(cause, QuantityError):
            message = cause.reason
        elif err["type"] == "extra_forbidden":
            model = _model_at(loc[:-1])
            allowed = ", ".join(model.model_fields) if model else "?"
            message = f"unknown key (allowed: {allowed})"
        elif err["type"] == "missing":
            model = _model_at(loc[:-1])
            field = model.model_fields.get(loc[-1]) if model else None
            message = "required key missing" + (f": {field.description}" if field else "")
        elif err["type"] in ("model_type", "model_attributes_type", "dict_type"):
            message = "must be a table of keys (a section)"
        else:
            message = re.sub(r"^(Value error, |Input should be )", "", err["msg"])
            if err["msg"].startswith("Input should be"):
                message = "must be " + message
        problems.append(Problem(_dotted(loc), value, message))
    return problems


def _dotted(loc: tuple[Any, ...]) -> str:
    return ".".join(str(k) for k in loc)
