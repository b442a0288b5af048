"""Event log: names, order and consistency with the time series."""

from uavlaunch import simulate


def test_event_log_of_reference_launcher(pl40):
    r = simulate(pl40)
    names = [e.name for e in r.events]
    assert names[0] == "valve-opens" and names[-1] == "separation"
    assert names.index("breakaway") < names.index("wheel-lift") < names.index("separation")
    times = [e.time for e in r.events]
    assert times == sorted(times)
    sep = r.events[-1]
    assert sep.cause.startswith("stroke-end")
    df = r.timeseries
    assert df["time"].iloc[-1] == sep.time and df["shuttle_velocity"].iloc[-1] == sep.velocity


def test_choke_events_match_the_choked_flag(pl40):
    """A slow ISO 6358 valve: the flow unchokes as the cylinder fills; the
    event must sit where the time series' choked flag changes."""
    launcher = pl40.replace_many({"valve.sonic_conductance": 1e-7, "valve.critical_ratio": 0.3,
                                  "valve.opening_time": 0.02})
    r = simulate(launcher)
    df = r.timeseries
    unchoked = [e for e in r.events if e.name == "valve-unchoked"]
    assert unchoked, [e.name for e in r.events]
    t = unchoked[0].time
    before = df[df["time"] < t]
    after = df[df["time"] > t]
    assert before["choked"].iloc[-1] and not after["choked"].iloc[0]
    assert any(e.name == "valve-open" and abs(e.time - 0.02) < 1e-12 for e in r.events)
