"""The reference launcher's summary for payloads of 10 kg and 45 kg under
both friction models, with the energy-audit residuals, compared with the
published PL-40 capability (10 kg to 26.1 m/s, 45 kg to 15.9 m/s; quoted in
the reference paper, DOI 10.1177/16878132241303440).

    python benchmarks/reference_summary.py
"""

from _common import reference_launcher

from uavlaunch import simulate

PUBLISHED = {10.0: 26.1, 45.0: 15.9}


def main():
    head = (f"{'payload':>8} {'friction':>13} {'v_launch':>9} {'published':>9} {'error':>7} "
            f"{'reason':>10} {'t_sep':>7} {'t_break':>9} {'t_lift':>9} {'peak g':>7} "
            f"{'pull':>7} {'friction':>8} {'P_tank':>7} {'P_cyl':>7} {'air':>6} {'residual':>9}")
    print(head)
    print(f"{'kg':>8} {'':>13} {'m/s':>9} {'m/s':>9} {'%':>7} {'':>10} {'s':>7} {'ms':>9} "
          f"{'ms':>9} {'g':>7} {'kN':>7} {'N':>8} {'bar g':>7} {'bar g':>7} {'g':>6} "
          f"{'of E0':>9}")
    for mass in (10.0, 45.0):
        for friction in ("pull-coupled", "gravity-only"):
            launcher = reference_launcher(mass).replace_many(
                {"model.friction": friction, "solver.rtol": 1e-9, "solver.atol": 1e-9})
            s = simulate(launcher).summary
            err = 100 * (s.launch_velocity / PUBLISHED[mass] - 1)
            lift = "none" if s.wheel_lift_time is None else f"{s.wheel_lift_time * 1e3:.4f}"
            print(f"{mass:8.0f} {friction:>13} {s.launch_velocity:9.3f} {PUBLISHED[mass]:9.1f} "
                  f"{err:7.2f} {s.separation_reason:>10} {s.separation_time:7.4f} "
                  f"{s.breakaway_time * 1e3:9.4f} {lift:>9} {s.peak_acceleration_g:7.2f} "
                  f"{s.peak_pull_force / 1e3:7.3f} {s.max_friction_force:8.1f} "
                  f"{s.tank_pressure_final_gauge / 1e5:7.3f} "
                  f"{s.cylinder_pressure_final_gauge / 1e5:7.3f} {s.air_mass_used * 1e3:6.1f} "
                  f"{s.energy_audit_residual:9.2e}")
    print("(the launcher's parameters are estimates, not calibrated; see examples/pl40_class.toml)")


if __name__ == "__main__":
    main()
