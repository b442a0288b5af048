"""The immutable result of one launch: summary, events, time series and the
energy audit (docs/model.md section 8), with CSV / Parquet / JSON export.

Every exported file records the package version and the full resolved
configuration, so a result can always be traced back to its inputs.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import __version__
from ..engine.integrators import ACC_E0, ACC_E_END
from ..engine.methods import STAGE_NAMES
from ..engine.summary import (
    PAPER_ENERGY_KEYS,
    SEPARATION_REASONS,
    STALL_MARGIN_WARNING,
    STANDARD_GRAVITY,
    SUMMARY_KEYS,
    summary_columns,
)
from ..physics import params as P
from ..physics.contact import MODE_NAMES

if TYPE_CHECKING:  # pandas is imported when a time series is first used (start-up time)
    import pandas as pd
from ..physics.dynamics import (
    EV_BREAKAWAY,
    EV_CONTACT_A,
    EV_CONTACT_B,
    EV_CUSHION,
    EV_DECELERATION,
    EV_FLOW_REGIME,
    EV_MODE_RESELECT,
    EV_PISTON_END,
    EV_PISTON_HEAD,
    EV_RAIL_END,
    EV_SLACK,
    EV_STICK,
    EV_STROKE_END,
    EV_TAUT,
    EV_VALVE_CLOSE,
    EV_VALVE_OPEN,
    EV_VALVE_SHUT,
    EV_VALVE_START,
)
from .outputs import csv_header, jsonable

# units of the time-series columns (SI)
UNITS = {
    "time": "s", "stage": "-", "contact_mode": "-",
    "tank_pressure_abs": "Pa", "tank_pressure_gauge": "Pa", "tank_temperature": "K",
    "tank_gas_mass": "kg",
    "cylinder_pressure_abs": "Pa", "cylinder_pressure_gauge": "Pa",
    "cylinder_temperature": "K", "cylinder_gas_mass": "kg", "cylinder_volume": "m^3",
    "mass_flow": "kg/s", "choked": "-", "valve_opening": "-",
    "piston_position": "m", "piston_speed": "m/s", "piston_force": "N",
    "shuttle_position": "m", "shuttle_velocity": "m/s", "shuttle_acceleration": "m/s^2",
    "shuttle_acceleration_g": "g", "cable_tension": "N",
    "normal_force_A": "N", "normal_force_B": "N", "friction_A": "N", "friction_B": "N",
    "friction_total": "N", "inlet_jet_force": "N", "energy_residual": "J",
    # columns of the options of model.md section 11 (present only when used)
    "rod_side_pressure_abs": "Pa", "rod_side_pressure_gauge": "Pa", "exhaust_mass_flow": "kg/s",
    "seal_friction": "N", "tank_wall_heat_flow": "W", "cylinder_wall_heat_flow": "W",
    "cable_stretch": "m", "cable_angle": "rad", "aero_drag": "N", "thrust": "N",
    "airspeed": "m/s", "lift": "N",
}

# option columns of the time series: (column, params flag index, values)
_OPTION_COLUMNS = (
    ("rod_side_pressure_abs", P.ROD_SIDE, lambda Y, aux, p: aux[:, P.AX_PR]),
    ("rod_side_pressure_gauge", P.ROD_SIDE, lambda Y, aux, p: aux[:, P.AX_PR] - p[P.P_ATM]),
    ("exhaust_mass_flow", P.ROD_SIDE, lambda Y, aux, p: aux[:, P.AX_MDOT_EX]),
    ("seal_friction", P.PISTON, lambda Y, aux, p: aux[:, P.AX_FSEAL]),
    ("tank_wall_heat_flow", P.HEAT, lambda Y, aux, p: aux[:, P.AX_QT]),
    ("cylinder_wall_heat_flow", P.HEAT, lambda Y, aux, p: aux[:, P.AX_QC]),
    ("cable_stretch", P.ELASTIC, lambda Y, aux, p: aux[:, P.AX_STRETCH]),
    ("cable_angle", P.CABLE_GEOM, lambda Y, aux, p: np.arctan2(aux[:, P.AX_SB], aux[:, P.AX_CB])),
    ("aero_drag", P.AERO, lambda Y, aux, p: aux[:, P.AX_DRAG]),
    ("lift", P.AERO, lambda Y, aux, p: aux[:, P.AX_FY]),
    ("thrust", P.AERO, lambda Y, aux, p: aux[:, P.AX_THRUST]),
    ("airspeed", P.AERO, lambda Y, aux, p: aux[:, P.AX_AIRSPEED]),
)


@dataclass(frozen=True)
class Event:
    """One stage change: ``name``, ``time`` [s], shuttle ``position`` [m] and
    ``velocity`` [m/s], and the ``cause`` in words."""

    name: str
    time: float
    position: float
    velocity: float
    cause: str


@dataclass(frozen=True)
class EnergyAudit:
    """Where the air's energy went (docs/model.md section 8), all in J.

    ``initial`` and ``final`` map each store or sink to its energy; the
    residual E(end) - E(0) is the integration error (the model conserves E
    exactly), ``relative_residual`` is it divided by E(0)."""

    initial: dict[str, float]
    final: dict[str, float]
    residual: float
    relative_residual: float

    @property
    def initial_total(self) -> float:
        return sum(self.initial.values())

    def split(self) -> dict[str, float]:
        """The final split with the residual, as fractions of E(0)."""
        E0 = self.initial_total
        out = {k: v / E0 for k, v in self.final.items()}
        out["residual"] = self.relative_residual
        return out


@dataclass(frozen=True)
class Summary:
    """The headline figures of a launch (SI units)."""

    launch_velocity: float | None
    separation_time: float | None
    separation_position: float | None
    separation_reason: str | None
    breakaway_time: float | None
    wheel_lift_time: float | None
    peak_acceleration_g: float
    peak_pull_force: float
    max_friction_force: float
    tank_pressure_final: float
    cylinder_pressure_final: float
    air_mass_used: float
    energy_audit_residual: float
    launch_airspeed: float | None
    stall_margin: float | None
    payload_mean_acceleration_g: float | None
    brake_stopping_distance: float | None
    brake_peak_deceleration_g: float | None
    brake_rail_margin: float | None
    energy: dict[str, float]
    tank_pressure_final_gauge: float
    cylinder_pressure_final_gauge: float
    peak_acceleration: float
    peak_cylinder_pressure: float
    payload_kinetic_energy: float
    steps: int
    method: str
    warnings: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class LaunchResult:
    """Everything one launch produced. Immutable: the time series is handed
    out as a copy."""

    config: Any  # uavlaunch.config.Launcher
    summary: Summary
    events: tuple[Event, ...]
    energy: EnergyAudit
    solver: dict[str, Any]
    separated: bool
    # the time series: a DataFrame, or the function that builds it on first
    # use (so that a run that only prints its summary never imports pandas)
    _timeseries: Any = field(repr=False)
    version: str = __version__

    def _table(self) -> pd.DataFrame:
        if callable(self._timeseries):
            object.__setattr__(self, "_timeseries", self._timeseries())
        return self._timeseries

    @property
    def timeseries(self) -> pd.DataFrame:
        """Time series, one row per stored step (both sides of each event);
        columns and units in :data:`UNITS` (also ``df.attrs["units"]``)."""
        return self._table().copy()

    @property
    def units(self) -> dict[str, str]:
        """Units of the time-series columns present in this result."""
        return {c: UNITS[c] for c in self._table().columns}

    # -- export ---------------------------------------------------------
    def metadata(self) -> dict[str, Any]:
        """Version, full resolved config and solver statistics."""
        return {
            "uavlaunch_version": self.version,
            "config": self.config.to_dict(),
            "solver": self.solver,
        }

    def to_dict(self, timeseries: bool = True) -> dict[str, Any]:
        d = self.metadata()
        d["summary"] = self.summary.to_dict()
        d["events"] = [asdict(e) for e in self.events]
        d["energy"] = asdict(self.energy)
        if timeseries:
            df = self._table()
            d["units"] = self.units
            d["timeseries"] = {c: df[c].tolist() for c in df.columns}
        return d

    def to_json(self, path: str | Path | None = None, timeseries: bool = True) -> str:
        text = json.dumps(jsonable(self.to_dict(timeseries)), indent=1)
        if path is not None:
            Path(path).write_text(text)
        return text

    def to_csv(self, path: str | Path) -> None:
        """Time series as CSV; '#' header lines carry the version, config,
        summary and units (read back with ``pd.read_csv(path, comment="#")``)."""
        header = csv_header(self.version, {"config": self.metadata()["config"],
                                           "summary": self.summary.to_dict(),
                                           "units": self.units})
        with open(path, "w", newline="") as f:
            f.write(header)
            self._table().to_csv(f, index=False)

    def to_parquet(self, path: str | Path) -> None:
        """Time series as Parquet with the metadata in the file's schema."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pandas(self._table(), preserve_index=False)
        meta = dict(table.schema.metadata or {})
        meta[b"uavlaunch"] = json.dumps(
            jsonable({**self.metadata(), "summary": self.summary.to_dict(), "units": self.units})
        ).encode()
        pq.write_table(table.replace_schema_metadata(meta), path)

    def save(self, path: str | Path) -> Path:
        """Write by extension: .csv, .parquet or .json."""
        path = Path(path)
        ext = path.suffix.lower()
        if ext == ".csv":
            self.to_csv(path)
        elif ext in (".parquet", ".pq"):
            self.to_parquet(path)
        elif ext == ".json":
            self.to_json(path)
        else:
            raise ValueError(f"unknown output format {ext!r}: use .csv, .parquet or .json")
        return path

    # -- display --------------------------------------------------------
    def info(self) -> str:
        """A readable text summary."""
        from .report import summary_text

        return summary_text(self)

    def __str__(self) -> str:
        return self.info()

    def _repr_html_(self) -> str:
        from .report import summary_html

        return summary_html(self)


def _event_log(p, ev_code, ev_t, ev_y, ev_mode, modes_before):
    if p[P.T_DELAY] > 0.0:
        first = f"valve commanded open (t = 0); it starts to open after {p[P.T_DELAY]:.4g} s"
    else:
        first = "valve starts to open (t = 0)"
    events = [Event("valve-opens", 0.0, 0.0, 0.0, first)]
    timing = {
        EV_VALVE_START: ("valve-start", "valve starts to open (end of the opening delay)"),
        EV_VALVE_CLOSE: ("valve-closing", "valve starts to close (closing command)"),
        EV_VALVE_SHUT: ("valve-shut", "valve fully closed"),
        EV_SLACK: ("cable-slack", "elastic cable goes slack (its tension reaches zero)"),
        EV_TAUT: ("cable-taut", "elastic cable is taut again"),
        EV_PISTON_HEAD: ("piston-at-head", "the piston came back to the cylinder head and stops"),
        EV_PISTON_END: ("piston-at-end", "the piston reached the end of its stroke and stops; "
                                         "the stretched cable pulls the shuttle on"),
        EV_CUSHION: ("cushion", "the piston enters the end-of-stroke cushion: the rod side "
                                "exhausts through the cushion orifice only"),
    }
    for code, t, y, mode, before in zip(ev_code, ev_t, ev_y, ev_mode, modes_before, strict=True):
        t, x, v = float(t), float(y[P.S_X]), float(y[P.S_V])
        code = int(code)
        if code in timing:
            events.append(Event(timing[code][0], t, x, v, timing[code][1]))
        elif code == EV_VALVE_OPEN:
            events.append(Event("valve-open", t, x, v, "valve fully open (end of opening ramp)"))
        elif code == EV_BREAKAWAY:
            cause = "driving force exceeds maximum static friction"
            events.append(Event("breakaway", t, x, v, cause))
        elif code in (EV_CONTACT_A, EV_CONTACT_B, EV_MODE_RESELECT):
            station = "A" if code == EV_CONTACT_A else "B"
            name = "contact-change"
            if (int(before) & 2) == 0 and (int(mode) & 2) == 2:
                name = "wheel-lift"
            cause = (
                f"normal force at station {station} reached zero: "
                f"{MODE_NAMES[int(before)]} -> {MODE_NAMES[int(mode)]}"
            )
            events.append(Event(name, t, x, v, cause))
        elif code in (EV_FLOW_REGIME, EV_FLOW_REGIME + 1):
            # g = q - q_crit falls through zero: the ratio drops below critical
            unchoked = code == EV_FLOW_REGIME + 1
            events.append(Event(
                "valve-unchoked" if unchoked else "valve-choked", t, x, v,
                "valve flow becomes subsonic" if unchoked else "valve flow becomes choked",
            ))
        elif code in (EV_FLOW_REGIME + 4, EV_FLOW_REGIME + 5):
            events.append(Event(
                "flow-reversal", t, x, v,
                "cylinder pressure " + ("falls below" if code == EV_FLOW_REGIME + 4 else "exceeds")
                + " tank pressure: the valve flow reverses",
            ))
        elif code == EV_STICK:
            events.append(Event("stick", t, x, v, "shuttle came to rest and static friction holds"))
        elif code in SEPARATION_REASONS:
            cause = {
                EV_STROKE_END: "piston reached the end of its stroke",
                EV_RAIL_END: "front wheel station reached the end of the rail",
                EV_DECELERATION: "shuttle decelerates faster than the free payload",
            }[code]
            events.append(Event("separation", t, x, v, f"{SEPARATION_REASONS[code]}: {cause}"))
    return tuple(events)


def _accuracy_warning(stats) -> tuple[str, ...]:
    """A warning when the accuracy check (simulation._accuracy_check) found
    the answer less accurate than promised, or could not check it."""
    check = stats.get("accuracy_check")
    if not check or check["met"]:
        return ()
    if check["estimate"] is None:
        return (f"the accuracy check could not run (the solve at rtol {check['check_rtol']:.3g} "
                "failed or is below round-off): the error of this launch is not known",)
    return (f"estimated error {check['estimate']:.2g} of launch velocity or separation time "
            f"(the change in a solve at rtol {check['check_rtol']:.3g}) exceeds "
            f"{check['limit']:.3g} (the accuracy {check['target']:.3g} with the contract's "
            "factor 2 of margin): solver.rtol and solver.atol are too loose for this "
            "launcher; leave them unset to let solver.accuracy choose and check them",)


def _warnings(launcher, p, aux, cols) -> tuple[str, ...]:
    """Engineering warnings about a completed launch (docs/model.md section 11)."""
    from ..physics.dynamics import travel_limits
    from ..physics.variant import variant_of

    out = []
    x_sep, x_stroke = float(cols["separation_position"]), float(travel_limits(p, variant_of(p))[0])
    if str(cols["separation_reason"]) == "deceleration" and x_sep < 0.5 * x_stroke:
        out.append(
            f"the payload separated early, by deceleration at x = {x_sep:.4g} m of the "
            f"{x_stroke:.4g} m to the end of stroke: the shuttle fell behind the free payload "
            "(thrust, drag, a soft cable or back pressure); the launch velocity is that of "
            "this early separation")
    if launcher.model.hose.enabled:
        from ..physics.lines import MACH_LIMIT, line_report

        mach = line_report(launcher)["mach"]
        if mach > MACH_LIMIT:
            out.append(
                f"the hose runs at about Mach {mach:.2f} at the valve's choked flow: its "
                f"incompressible loss model is approximate above Mach {MACH_LIMIT} (the real "
                "loss is larger); a wider model.hose.diameter keeps it valid")
    if p[P.AERO] != 0.0:
        weight = p[P.M_PAYLOAD] * p[P.G] * p[P.COS_THETA]
        lift = float(np.max(aux[:, P.AX_FY]))  # the lift at every stored point
        if lift > weight:
            out.append(
                f"the payload's lift ({lift:.4g} N) exceeds its weight normal to the rail "
                f"({weight:.4g} N) before separation: the UAV would lift off its cradle unless "
                "it is latched to the shuttle (the model keeps it attached)")
    margin = float(cols["stall_margin"])
    if math.isfinite(margin) and margin < STALL_MARGIN_WARNING:
        out.append(
            f"stall margin {margin:.3f} is below {STALL_MARGIN_WARNING}: launch airspeed "
            f"{float(cols['launch_airspeed']):.3g} m/s against a stall speed of "
            f"{p[P.STALL_SPEED]:.3g} m/s (model.aero.stall_speed)")
    rail = float(cols["brake_rail_margin"])
    stop = float(cols["brake_stopping_distance"])
    if stop == math.inf:
        out.append("the brake cannot stop the shuttle: brake, friction and slope do not "
                   "resist its motion (model.brake)")
    elif math.isfinite(rail) and rail < 0.0:
        out.append(
            f"the rail is too short for the brake: the shuttle needs {stop:.3g} m to stop but "
            f"has {stop + rail:.3g} m of rail left (model.brake)")
    return tuple(out)


def build_result(launcher, p, T, Y, stage, mode, aux, energy, ev_code, ev_t, ev_y, ev_mode,
                 acc, *, separated, stats, series=None):
    """Assemble a LaunchResult from the integrator's arrays. ``series``:
    (T, Y, stage, mode, aux, energy) of a resampled time series to tabulate
    instead (the summary still comes from the steps' own arrays)."""
    Y_steps, aux_steps = Y, aux
    if series is not None:
        T, Y, stage, mode, aux, energy = series

    def timeseries():
        import pandas as pd
        P_atm = p[P.P_ATM]
        df = pd.DataFrame(
            {
                "time": T,
                "stage": pd.Categorical([STAGE_NAMES[int(s)] for s in stage],
                                        categories=STAGE_NAMES),
                "contact_mode": pd.Categorical(
                    [MODE_NAMES[int(m)] for m in mode], categories=MODE_NAMES
                ),
                "tank_pressure_abs": Y[:, P.S_PT],
                "tank_pressure_gauge": Y[:, P.S_PT] - P_atm,
                "tank_temperature": aux[:, P.AX_TT],
                "tank_gas_mass": Y[:, P.S_MT],
                "cylinder_pressure_abs": Y[:, P.S_PC],
                "cylinder_pressure_gauge": Y[:, P.S_PC] - P_atm,
                "cylinder_temperature": aux[:, P.AX_TC],
                "cylinder_gas_mass": Y[:, P.S_MC],
                "cylinder_volume": p[P.V_0] + p[P.A_P] * aux[:, P.AX_XP],
                "mass_flow": aux[:, P.AX_MDOT],
                "choked": aux[:, P.AX_CHOKED] > 0.5,
                "valve_opening": aux[:, P.AX_AREA],
                "piston_position": aux[:, P.AX_XP],
                "piston_speed": aux[:, P.AX_VP],
                "piston_force": aux[:, P.AX_FP],
                "shuttle_position": Y[:, P.S_X],
                "shuttle_velocity": Y[:, P.S_V],
                "shuttle_acceleration": aux[:, P.AX_A],
                "shuttle_acceleration_g": aux[:, P.AX_A] / STANDARD_GRAVITY,
                "cable_tension": aux[:, P.AX_TCABLE],
                "normal_force_A": aux[:, P.AX_N1],
                "normal_force_B": aux[:, P.AX_N2],
                "friction_A": aux[:, P.AX_F1],
                "friction_B": aux[:, P.AX_F2],
                "friction_total": aux[:, P.AX_F1] + aux[:, P.AX_F2],
                "inlet_jet_force": aux[:, P.AX_FJET],
                "energy_residual": energy - energy[0],
            }
        )
        for name, flag, values in _OPTION_COLUMNS:
            if p[flag] != 0.0:
                df[name] = values(Y, aux, p)
        df.attrs["units"] = {c: UNITS[c] for c in df.columns}
        return df

    modes_before = []
    prev = int(mode[0])
    for m in ev_mode:
        modes_before.append(prev)
        prev = int(m)
    events = _event_log(p, ev_code, ev_t, ev_y, ev_mode, modes_before)
    cols, initial, final = summary_columns(p, Y_steps[0], Y_steps[-1], acc)
    E0 = float(acc[ACC_E0])
    residual = float(acc[ACC_E_END] - acc[ACC_E0])
    # the paper's lines always; an option's line when it holds energy
    used = {k for k, v in final.items() if k in PAPER_ENERGY_KEYS or float(v) != 0.0}
    audit = EnergyAudit(
        {k: float(v) for k, v in initial.items() if k in used or float(v) != 0.0},
        {k: float(v) for k, v in final.items() if k in used},
        residual, residual / E0,
    )

    def value(key):
        x = float(cols[key])
        return None if math.isnan(x) else x

    summary = Summary(
        **{key: value(key) for key in SUMMARY_KEYS if key != "separation_reason"},
        separation_reason=str(cols["separation_reason"]) or None,
        energy=audit.split(),
        tank_pressure_final_gauge=value("tank_pressure_final_gauge"),
        cylinder_pressure_final_gauge=value("cylinder_pressure_final_gauge"),
        peak_acceleration=value("peak_acceleration"),
        peak_cylinder_pressure=value("peak_cylinder_pressure"),
        payload_kinetic_energy=value("payload_kinetic_energy"),
        steps=stats["steps"],
        method=stats["method"],
        warnings=_warnings(launcher, p, aux_steps, cols) + _accuracy_warning(stats),
    )
    return LaunchResult(
        config=launcher, summary=summary, events=events, energy=audit, solver=stats,
        separated=bool(separated), _timeseries=timeseries,
    )
