"""Human-readable summaries of a launch (text for the terminal, HTML for
notebooks) and the launcher described in words. Units appear here, at the
edge: bar gauge, g, kJ."""

from __future__ import annotations

import html
from math import degrees

BAR = 1e5


def _fmt(x, scale=1.0, digits=4, unit=""):
    if x is None:
        return "none"
    return f"{x / scale:.{digits}g}{(' ' + unit) if unit else ''}"


def summary_rows(result) -> list[tuple[str, str]]:
    """(label, value with unit) pairs of the launch summary."""
    s = result.summary
    cfg = result.config
    rows = [
        ("launcher", cfg.name or "(unnamed)"),
        ("payload mass", _fmt(cfg.payload.total_mass, unit="kg")),
        ("tank pressure (initial)", f"{cfg.tank_pressure_gauge / BAR:.4g} bar gauge"),
        ("friction model", cfg.model.friction),
        ("launch velocity", _fmt(s.launch_velocity, unit="m/s")),
        ("separation", f"t = {_fmt(s.separation_time, unit='s')}, x = "
         f"{_fmt(s.separation_position, unit='m')}, reason: {s.separation_reason}"),
        ("breakaway time", _fmt(s.breakaway_time, unit="s")),
        ("front-wheel-lift time", _fmt(s.wheel_lift_time, unit="s")),
        ("peak acceleration", f"{s.peak_acceleration_g:.4g} g ({s.peak_acceleration:.4g} m/s^2)"),
        ("peak pull force", _fmt(s.peak_pull_force, unit="N")),
        ("max rail friction", _fmt(s.max_friction_force, unit="N")),
        ("peak cylinder pressure",
         f"{(s.peak_cylinder_pressure - cfg.environment.pressure) / BAR:.4g} bar gauge"),
        ("final tank pressure", f"{s.tank_pressure_final_gauge / BAR:.4g} bar gauge"),
        ("final cylinder pressure", f"{s.cylinder_pressure_final_gauge / BAR:.4g} bar gauge"),
        ("air used", _fmt(s.air_mass_used * 1e3, unit="g")),
        ("mean payload acceleration", _fmt(s.payload_mean_acceleration_g, unit="g")),
    ]
    options = cfg.options_enabled() if hasattr(cfg, "options_enabled") else []
    if options:
        rows.insert(4, ("physics options (section 11)", ", ".join(options)))
    if s.launch_airspeed is not None and cfg.model.aero.enabled:
        rows.append(("launch airspeed", _fmt(s.launch_airspeed, unit="m/s")
                     + f" (headwind {cfg.model.aero.headwind:.3g} m/s)"))
    if s.stall_margin is not None:
        rows.append(("stall margin", f"{s.stall_margin:.3f} (airspeed / stall speed)"))
    if s.brake_stopping_distance is not None:
        rows.append(("brake: stopping distance", _fmt(s.brake_stopping_distance, unit="m")))
        rows.append(("brake: peak deceleration", _fmt(s.brake_peak_deceleration_g, unit="g")))
        rows.append(("brake: rail left after stop", _fmt(s.brake_rail_margin, unit="m")))
    for w in s.warnings:
        rows.append(("WARNING", w))
    return rows


def energy_rows(result) -> list[tuple[str, str]]:
    E = result.energy
    E0 = E.initial_total
    rows = [("initial (gas internal energy)", f"{E0 / 1e3:.5g} kJ")]
    for k, v in E.final.items():
        if k == "inlet_jet_work" and v == 0.0:
            continue  # option off
        if k in ("wall_heat", "thrust_work", "inlet_jet_work"):
            k += " (- = energy in)"
        rows.append((k.replace("_", " "), f"{v / 1e3:.5g} kJ ({100 * v / E0:.3g} %)"))
    rows.append(("audit residual", f"{E.residual:.3g} J ({E.relative_residual:.2e} of E0)"))
    return rows


def summary_text(result) -> str:
    rows = summary_rows(result)
    width = max(len(k) for k, _ in rows + energy_rows(result))
    lines = ["Launch summary"] + [f"  {k:<{width}}  {v}" for k, v in rows]
    lines.append("Events")
    for e in result.events:
        lines.append(
            f"  {e.time:9.5f} s  x = {e.position:7.4f} m  v = {e.velocity:7.3f} m/s  "
            f"{e.name}: {e.cause}"
        )
    lines.append("Energy audit (docs/model.md sections 8, 11)")
    lines += [f"  {k:<{width}}  {v}" for k, v in energy_rows(result)]
    st = result.solver
    lines.append(
        f"Solver: {st['method']}, {st['steps']} steps ({st['rejected_steps']} rejected), "
        f"{st['wall_time'] * 1e3:.3g} ms"
    )
    fast = st.get("fast_pass")
    if fast is not None:
        lines.append(
            f"Fast pass: its answer stood (rtol {st['rtol']:.3g})" if fast else
            f"Fast pass: not for this launch, solved again at rtol {st['rtol']:.3g}")
    elif st.get("fill_ratio") is not None and st["fill_ratio"] > st["fill_ratio_limit"]:
        lines.append(
            f"Fast pass: not tried, a valve-limited launch (fill / run time "
            f"{st['fill_ratio']:.3g} > {st['fill_ratio_limit']:g}); solved at rtol "
            f"{st['rtol']:.3g}")
    check = st.get("accuracy_check")
    if check and check["estimate"] is not None:
        lines.append(
            f"Accuracy check: answers change by {check['estimate']:.2g} at rtol "
            f"{check['check_rtol']:.3g} (promise {check['target']:.3g}"
            + (", tolerances tightened to meet it)" if check["tightened"] else ")")
        )
    return "\n".join(lines)


def summary_html(result) -> str:
    def table(title, rows):
        body = "".join(
            f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>" for k, v in rows
        )
        return f"<h4>{html.escape(title)}</h4><table>{body}</table>"

    ev_rows = [(f"{e.time:.5f} s", f"{e.name}: {e.cause} (x = {e.position:.4f} m, "
                f"v = {e.velocity:.3f} m/s)") for e in result.events]
    return (
        "<div class='uavlaunch-result'>"
        + table("Launch summary", summary_rows(result))
        + table("Events", ev_rows)
        + table("Energy audit", energy_rows(result))
        + "</div>"
    )


def launcher_description(cfg) -> list[str]:
    """The launcher in words and units, one paragraph per part: the air
    supply, the drive, the shuttle and payload, the model."""
    v = cfg.valve
    if v.kind == "iso6358":
        valve = (f"an ISO 6358 valve (sonic conductance {v.sonic_conductance * 1e8:.4g} "
                 f"dm³/(s·bar), critical ratio {v.critical_ratio:.3g}, subsonic index "
                 f"{v.subsonic_index:.3g})")
    else:
        if v.way == "diameter":
            way = f"a {v.diameter * 1e3:.4g} mm orifice with Cd {v.discharge_coefficient:.3g}"
        elif v.way == "kv":
            way = f"from Kv {v.kv:.4g} m³/h"
        elif v.way == "cv":
            way = f"from Cv {v.cv:.4g} US gal/min"
        else:
            way = "as given"
        valve = f"a valve of effective flow area {v.flow_area() * 1e4:.4g} cm² ({way})"
    opening = ("opens instantly" if v.opening_time == 0
               else f"opens over {v.opening_time * 1e3:.4g} ms")
    env = cfg.environment
    supply = (f"Air supply: a {cfg.tank.volume * 1e3:.4g} L tank at "
              f"{cfg.tank_pressure_gauge / BAR:.4g} bar gauge "
              f"({cfg.tank_pressure_abs / BAR:.4g} bar absolute) and "
              f"{cfg.tank_temperature - 273.15:.4g} °C feeds the cylinder through {valve}, "
              f"which {opening}. Ambient air: {env.pressure / BAR:.4g} bar absolute, "
              f"{env.temperature - 273.15:.4g} °C.")
    c, t = cfg.cylinder, cfg.transmission
    drive = (f"Drive: a {c.bore * 1e3:.4g} mm bore cylinder of {c.stroke:.4g} m stroke "
             f"({c.dead_volume * 1e3:.4g} L dead volume) pulls the shuttle by a cable with "
             f"tackle ratio {t.ratio:.4g} (shuttle travel per piston travel) and efficiency "
             f"{t.efficiency:.3g}, at {degrees(t.cable_angle):.3g}° below the rail.")
    s, r, p = cfg.shuttle, cfg.rail, cfg.payload
    shuttle = (f"Shuttle and payload: a {s.mass:.4g} kg shuttle (wheelbase {s.wheelbase:.3g} m, "
               f"friction coefficients static {s.static_friction:.3g}, kinetic "
               f"{s.kinetic_friction:.3g}) carries a {p.total_mass:.4g} kg payload along a "
               f"{r.length:.4g} m rail inclined {degrees(r.angle):.3g}° above horizontal "
               f"({cfg.rail_travel:.3g} m of travel).")
    options = cfg.options_enabled()
    model = (f"Model: {cfg.model.friction} rail friction; physics options beyond the paper: "
             + (", ".join(options) if options else "none (the paper's model)") + ".")
    return [supply, drive, shuttle, model]
