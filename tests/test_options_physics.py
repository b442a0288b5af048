"""Verification of the physics options of model.md section 11 at the
parameter-vector level: each option against a closed form, a conservation law
or an independent reference (the paper model with an equivalent change).

The options are switched on by writing their parameter entries directly (as
``uavlaunch.physics.packing`` packs them, see the spec table of section 11), so these
tests exercise the compiled physics independently of the config tables; the
tests at the end check through the config that a disabled option is the paper
model. Every comparison states its tolerance and why; the measured errors are
far below them (typically 1e-12 .. 1e-10).
"""

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from conftest import frictionless_level
from uavlaunch.engine.integrators import (
    ACC_T_BREAK,
    ACC_T_SEP,
    METHOD_RODAS4,
    ST_SEPARATED,
    ST_T_END,
    auxiliary_series,
    energy_series,
    integrate,
)
from uavlaunch.engine.rosenbrock import dynamic_size
from uavlaunch.physics import params as P
from uavlaunch.physics.contact import solve_contact_ext
from uavlaunch.physics.dynamics import (
    E_CABLE_DAMPING,
    E_CABLE_SPRING,
    E_WALL_HEAT,
    EV_BREAKAWAY,
    N_ENERGY,
    energy_terms,
    evaluate,
    piston_travel,
    rod_volume,
)
from uavlaunch.physics.packing import pack
from uavlaunch.physics.valve import opening_fraction

INF = math.inf


def smoothstep(s):
    return s * s * (3.0 - 2.0 * s)


# --- option switches at the parameter level (spec table of section 11) ------

def valve_timing(p, law=1.0, opening_time=0.03, delay=0.01, close_at=INF, closing_time=0.02):
    p[P.VALVE_LAW], p[P.T_OPEN], p[P.T_DELAY] = law, opening_time, delay
    p[P.T_CLOSE], p[P.T_CLOSING] = close_at, closing_time


def heat_transfer(p, kind=1.0, h_tank=20.0, h_cyl=50.0, tank_area=None, wall_temperature=None):
    D = (2.0 * p[P.V_T] / math.pi) ** (1.0 / 3.0)  # closed cylinder, length 2 D
    p[P.HEAT], p[P.H_TANK], p[P.H_CYL] = kind, h_tank, h_cyl
    p[P.A_TANK] = 2.5 * math.pi * D * D if tank_area is None else tank_area
    p[P.A_CYL0] = 2.0 * p[P.A_P]
    p[P.PERIM_CYL] = 2.0 * math.sqrt(math.pi * p[P.A_P])  # pi * bore
    p[P.T_WALL] = p[P.T_ATM] if wall_temperature is None else wall_temperature


def piston(p, mass=2.0, coulomb=0.0, breakaway=None, stribeck_velocity=0.02, viscous=0.0):
    p[P.PISTON], p[P.M_PISTON] = 1.0, mass
    p[P.F_COULOMB] = coulomb
    p[P.F_STATIC] = coulomb if breakaway is None else breakaway
    p[P.V_STRIBECK], p[P.C_SEAL], p[P.V_REG] = stribeck_velocity, viscous, 1e-3


def rod_side(p, rod_diameter=0.025, exhaust_area=0.8 * math.pi * 0.006**2 / 4, dead_volume=5e-5):
    p[P.ROD_SIDE], p[P.A_ROD] = 1.0, math.pi * rod_diameter**2 / 4
    p[P.V_R0], p[P.S_EXHAUST] = dead_volume, exhaust_area


def transmission_inertia(p, m_eq=0.8):  # default: 0.5 * 1 kg disc + 0.3 kg cable
    p[P.M_CABLE_EQ] = m_eq


def cable_elasticity(p, stiffness=5e5, damping=200.0):
    p[P.ELASTIC], p[P.K_CABLE], p[P.C_CABLE] = 1.0, stiffness, damping


def cable_geometry(p, distance=2.6, offset=0.1):
    p[P.CABLE_GEOM], p[P.D_PULLEY], p[P.H_PULLEY] = 1.0, distance, offset
    p[P.L_CABLE0] = math.hypot(distance, offset)
    p[P.BETA] = math.atan2(offset, distance)
    p[P.COS_BETA], p[P.SIN_BETA] = math.cos(p[P.BETA]), math.sin(p[P.BETA])


RHO_AIR = 101325.0 / (287.05 * 293.15)


def aero(p, cd=0.05, cl=0.4, area=0.8, headwind=3.0, thrust=40.0, thrust_slope=-0.5):
    p[P.AERO] = 1.0
    p[P.CDA], p[P.CLA] = 0.5 * RHO_AIR * cd * area, 0.5 * RHO_AIR * cl * area
    p[P.V_WIND], p[P.THRUST0], p[P.THRUST1] = headwind, thrust, thrust_slope
    p[P.X_AERO], p[P.Y_AERO] = 0.20, 0.25


def hose(p, volume=math.pi * 0.025**2 / 4 * 2.0):
    p[P.V_0] += volume
    p[P.V_HOSE] = volume


# --- running a launch --------------------------------------------------------

@dataclass
class Launch:
    p: np.ndarray
    T: np.ndarray
    Y: np.ndarray
    stage: np.ndarray
    mode: np.ndarray
    ev_code: np.ndarray
    ev_t: np.ndarray
    ev_y: np.ndarray
    ev_mode: np.ndarray
    status: int
    acc: np.ndarray
    _aux: np.ndarray = field(default=None, repr=False)

    @property
    def v_sep(self):
        return self.Y[-1, P.S_V]

    @property
    def t_sep(self):
        return self.acc[ACC_T_SEP]

    @property
    def t_break(self):
        return self.acc[ACC_T_BREAK]

    @property
    def aux(self):
        if self._aux is None:
            self._aux = auxiliary_series(self.p, self.T, self.Y, self.stage, self.mode)
        return self._aux

    def energy(self):
        return energy_series(self.p, self.Y)

    def energy_error(self):
        """max |E(t) - E(0)| / E(0) over the stored points."""
        E = self.energy()
        return float(np.max(np.abs(E - E[0])) / E[0])


def launch(p, rtol=1e-9, t_max=2.0, allow_t_end=False, h_max=INF):
    out = integrate(p, METHOD_RODAS4, rtol, rtol, 1e-6, t_max, 1_000_000, allow_t_end, True,
                    h_max)
    T, Y, stage, mode, ev_code, ev_t, ev_y, ev_mode, status, _, _, _, acc, _ = out
    return Launch(p, T, Y, stage, mode, ev_code, ev_t, ev_y, ev_mode, int(status), acc)


def aux_at(p, y, t=0.0, stage=P.STAGE_SLIDING, mode=0):
    """aux of dynamics.evaluate at one state."""
    dy, aux = np.empty(P.N_STATES), np.empty(P.N_AUX)
    evaluate(t, y, p, stage, mode, dy, aux)
    return aux


def rel(a, b):
    return abs(a / b - 1.0)


def assert_same_launch(r, ref, rtol):
    """Same outcome to ``rtol``: status, events, separation time, velocity,
    travel and tank state."""
    assert r.status == ref.status == ST_SEPARATED
    assert np.array_equal(r.ev_code, ref.ev_code)
    assert abs(r.t_sep - ref.t_sep) < rtol * ref.t_sep
    for i in (P.S_MT, P.S_PT, P.S_PC, P.S_X, P.S_V):
        assert rel(r.Y[-1, i], ref.Y[-1, i]) < rtol, i


@pytest.fixture(scope="module")
def base(pl40):
    """The reference launcher (10 deg rail with friction) as a parameter vector."""
    return pack(pl40)


@pytest.fixture(scope="module")
def level(pl40):
    """Frictionless level rail (conftest.frictionless_level), 9.6 m of travel."""
    return pack(frictionless_level(pl40))


@pytest.fixture(scope="module")
def paper(base):
    """The paper-model launch of the reference launcher at rtol 1e-9."""
    return launch(base.copy())


# === 11.2 valve timing =======================================================

@pytest.mark.parametrize("law", [0.0, 1.0])
def test_opening_fraction_follows_the_opening_law(base, law):
    p = base.copy()
    valve_timing(p, law=law, opening_time=0.03, delay=0.01, close_at=0.12, closing_time=0.02)
    ramp = smoothstep if law == 1.0 else np.asarray
    s = np.linspace(0.0, 1.0, 41)
    opening = [opening_fraction(0.01 + si * 0.03, p) for si in s]
    closing = [opening_fraction(0.12 + si * 0.02, p) for si in s]
    # t = d + s T and back to s costs a few ulps; the ramps' slopes are <= 1.5
    np.testing.assert_allclose(opening, ramp(s), rtol=0, atol=1e-14)
    np.testing.assert_allclose(closing, 1.0 - ramp(s), rtol=0, atol=1e-14)
    assert [opening_fraction(t, p) for t in (0.0, 0.005, 0.01)] == [0.0, 0.0, 0.0]
    assert opening_fraction(0.08, p) == 1.0 and opening_fraction(0.2, p) == 0.0


@pytest.mark.parametrize("delay", [0.01, 0.0123])
def test_opening_delay_shifts_the_launch_in_time(base, delay):
    """Nothing moves before the valve starts to open, so the launch is the
    undelayed one shifted by the delay. Both runs carry the global error of
    rtol 1e-9 on different step sequences: times agree to 1e-9 t_sep, the
    launch velocity to 1e-9 (measured 2e-13 .. 5e-13)."""
    p0, p1 = base.copy(), base.copy()
    valve_timing(p0, delay=0.0)
    valve_timing(p1, delay=delay)
    r0, r1 = launch(p0), launch(p1)
    assert r0.status == r1.status == ST_SEPARATED
    assert r0.t_break > 1e-3  # the 10 deg rail with friction: a well-defined breakaway
    assert abs(r1.t_break - r0.t_break - delay) < 1e-9 * r0.t_sep
    assert abs(r1.t_sep - r0.t_sep - delay) < 1e-9 * r0.t_sep
    assert rel(r1.v_sep, r0.v_sep) < 1e-9
    held = r1.T <= delay
    assert np.array_equal(r1.Y[held, P.S_MT], np.full(held.sum(), r1.Y[0, P.S_MT]))


def test_tank_gas_mass_is_frozen_once_the_valve_is_shut(base):
    """With the opening fraction 0 the valve flow is exactly 0, so the tank
    mass must not change by a single bit after T_CLOSE + T_CLOSING."""
    p = base.copy()
    valve_timing(p, close_at=0.06, closing_time=0.02)
    r = launch(p)
    assert r.status == ST_SEPARATED
    shut = r.T >= 0.08
    assert shut.sum() > 10
    assert np.all(r.aux[shut, P.AX_AREA] == 0.0) and np.all(r.aux[shut, P.AX_MDOT] == 0.0)
    m_shut = r.Y[shut, P.S_MT]
    assert np.all(m_shut == m_shut[0])
    assert r.Y[0, P.S_MT] - m_shut[0] > 0.01  # air did flow before


def test_closing_the_valve_earlier_uses_less_air(base):
    used, speed = [], []
    for close_at in (0.04, 0.06, 0.10, INF):
        p = base.copy()
        valve_timing(p, close_at=close_at, closing_time=0.02)
        r = launch(p)
        assert r.status == ST_SEPARATED
        used.append(r.Y[0, P.S_MT] - r.Y[-1, P.S_MT])
        speed.append(r.v_sep)
    assert np.all(np.diff(used) > 1e-3) and np.all(np.diff(speed) > 0.1)


# === 11.3 wall heat transfer =================================================

def test_zero_heat_transfer_is_the_adiabatic_launch(base, paper):
    """Constant coefficients h = 0: the wall heat flows are exact zeros, so
    the launch is the adiabatic paper launch. Not bit for bit: the heat line
    is one more state in the RMS error norm (error_control), so
    the step sequence differs; to solver tolerance, rtol 1e-9 (measured 1e-12)."""
    p = base.copy()
    heat_transfer(p, kind=1.0, h_tank=0.0, h_cyl=0.0)
    r = launch(p)
    assert np.all(r.Y[:, P.S_Q] == 0.0) and np.all(r.aux[:, P.AX_QT] == 0.0)
    assert_same_launch(r, paper, 1e-9)


def held_blowdown(base, hA, t_max=0.3):
    """Tank blowdown into a 100 m^3 cylinder head (stays near ambient, flow
    stays choked), shuttle of 1e9 kg that never breaks away, tank wall
    h A = hA [W/K] at the initial tank temperature, cylinder adiabatic."""
    p = base.copy()
    p[P.V_0], p[P.MASS] = 100.0, 1e9
    heat_transfer(p, h_tank=hA, h_cyl=0.0, tank_area=1.0, wall_temperature=base[P.T_T0])
    r = launch(p, rtol=1e-10, t_max=t_max, allow_t_end=True)
    assert r.status == ST_T_END and np.all(r.Y[:, P.S_X] == 0.0)
    return p, r


def test_huge_wall_heat_transfer_gives_the_isothermal_blowdown(base):
    """hA = 1e12 W/K (thermal time constant m c_v / hA = 4e-10 s; Rodas4 is
    L-stable). Isothermal choked blowdown: dP/dt = -R T_w mdot / V_t with
    mdot = S c P / sqrt(T_w), so P = P0 exp(-t/tau), 1/tau = S c R sqrt(T_w) / V_t.
    The finite hA leaves T_w - T = R T_w mdot / hA (quasi-steady first law),
    3.7e-10 relative: P and T are compared with rtol 1e-9 (measured 3.7e-10).
    The heat into the tank gas is then R T_w (m0 - m) = V_t (P0 - P): the
    audit's wall-heat line equals it to 1e-8 at the end (measured 1.7e-9: the
    first-order lag tau_th / t and the O(1/hA) offset)."""
    hA = 1e12
    p, r = held_blowdown(base, hA)
    T_w, V = p[P.T_WALL], p[P.V_T]
    choked = (r.aux[:, P.AX_CHOKED] == 1.0) & (r.T > 0)
    assert choked.sum() > 8
    inv_tau = p[P.S_VALVE] * p[P.C_CHOKED] * p[P.R] * math.sqrt(T_w) / V
    expected = p[P.P_T0] * np.exp(-r.T[choked] * inv_tau)
    np.testing.assert_allclose(r.Y[choked, P.S_PT], expected, rtol=1e-9, atol=0)
    np.testing.assert_allclose(r.aux[:, P.AX_TT], T_w, rtol=1e-9, atol=0)
    assert r.Y[-1, P.S_PT] < 0.6 * p[P.P_T0]  # a real blowdown
    e = np.empty(N_ENERGY)
    energy_terms(r.Y[-1], p, e)
    heat_in = V * (p[P.P_T0] - r.Y[-1, P.S_PT])
    assert rel(-e[E_WALL_HEAT], heat_in) < 1e-8
    assert r.energy_error() < 1e-12  # nothing moves: the audit closes to round-off


@pytest.mark.parametrize("hA", [1e6, 1e7])
def test_large_wall_heat_transfer_approaches_isothermal_quasi_steadily(base, hA):
    """First law of the open tank, m c_v dT/dt = -R T mdot + hA (T_w - T),
    for large hA: T_w - T = theta is quasi-steady, theta ~ R T_w mdot / hA,
    and with the isothermal blowdown mdot = m / tau_b (tau_b = V_t / (S c R
    sqrt(T_w))) dT/dt = -dtheta/dt = R T_w mdot / (hA tau_b), so

        hA (T_w - T) = R T mdot (1 + (m c_v / hA) / tau_b * T_w / T)

    once the thermal transient (m c_v / hA) has died. The correction is
    9e-4 / 9e-5 here; what is left is O((tau_th / tau_b)^2) and the solver's
    error on the small theta: rtol 1e-5 (measured 6e-7, 4e-7)."""
    p, r = held_blowdown(base, hA)
    R, T_w = p[P.R], p[P.T_WALL]
    c_v = R / (p[P.K] - 1.0)
    late = r.T > 50.0 * r.Y[0, P.S_MT] * c_v / hA
    assert late.sum() > 20
    T, m, mdot = r.aux[late, P.AX_TT], r.Y[late, P.S_MT], r.aux[late, P.AX_MDOT]
    tau_b = p[P.V_T] / (p[P.S_VALVE] * p[P.C_CHOKED] * R * math.sqrt(T_w))
    correction = m * c_v / (hA * tau_b) * T_w / T
    ratio = hA * (T_w - T) / (R * T * mdot)
    np.testing.assert_allclose(ratio, 1.0 + correction, rtol=1e-5, atol=0)
    assert correction.min() > 3e-5  # above the tolerance: the correction is tested


def test_natural_convection_coefficient_matches_hand_evaluation(base):
    """h = 0.10 k_air (g beta |dT| rho^2 c_p / (mu k_air))^(1/3) (heat.py, air
    at 300 K: k_air = 0.0263 W/(m K), mu = 1.846e-5 Pa s), evaluated by hand
    at a cold tank (250 K, 8 bar) and a hot cylinder (380 K, 4 bar, piston at
    0.5 m so its wall area has grown). Pure arithmetic: rtol 1e-12."""
    p = base.copy()
    heat_transfer(p, kind=2.0, wall_temperature=300.0)
    R, k, g = p[P.R], p[P.K], p[P.G]
    cp = k * R / (k - 1.0)
    y = np.zeros(P.N_STATES)
    y[P.S_PT], y[P.S_PC], y[P.S_X], y[P.S_V] = 8e5, 4e5, 0.5, 10.0
    V_c = p[P.V_0] + p[P.A_P] * 0.5
    y[P.S_MT] = 8e5 * p[P.V_T] / (R * 250.0)
    y[P.S_MC] = 4e5 * V_c / (R * 380.0)
    aux = aux_at(p, y)

    def h_hand(T, P_):
        rho = P_ / (R * T)
        Ra_per_L3 = g * (2.0 / (300.0 + T)) * abs(300.0 - T) * rho**2 * cp / (1.846e-5 * 0.0263)
        return 0.10 * 0.0263 * Ra_per_L3 ** (1.0 / 3.0)

    A_c = 2.0 * p[P.A_P] + math.pi * 0.080 * 0.5
    assert aux[P.AX_TT] == pytest.approx(250.0, rel=1e-14)
    assert aux[P.AX_QT] == pytest.approx(h_hand(250.0, 8e5) * p[P.A_TANK] * 50.0, rel=1e-12)
    assert aux[P.AX_QC] == pytest.approx(h_hand(380.0, 4e5) * A_c * -80.0, rel=1e-12)
    assert 5.0 < h_hand(250.0, 8e5) < 200.0  # a plausible natural-convection value


# === 11.4 piston, seals and rod side ========================================

@pytest.mark.parametrize("ratio", [1.0, 2.0])
@pytest.mark.parametrize("option", ["piston", "transmission_inertia"])
def test_moving_transmission_mass_is_reflected_inertia(level, option, ratio):
    """Frictionless level rail, eta = 1, beta = 0: a piston of mass m_p moves
    at v / n and reflects m_p / n^2 onto the shuttle; the pulley and cable
    (M_CABLE_EQ) move at the cable speed v and reflect M_CABLE_EQ. The launch
    must equal the paper launch with that much more shuttle mass (the normal
    forces differ, but with mu = 0 they do not act). Solver tolerance: rtol
    1e-9 (measured 5e-13 .. 1.5e-11)."""
    p, q = level.copy(), level.copy()
    p[P.RATIO] = q[P.RATIO] = ratio
    if option == "piston":
        piston(p, mass=2.0)
        q[P.MASS] += 2.0 / ratio**2
    else:
        transmission_inertia(p, 1.3)
        q[P.MASS] += 1.3
    r, ref = launch(p), launch(q)
    assert r.status == ref.status == ST_SEPARATED
    assert rel(r.v_sep, ref.v_sep) < 1e-9
    assert abs(r.t_sep - ref.t_sep) < 1e-9 * ref.t_sep
    assert rel(r.Y[-1, P.S_PT], ref.Y[-1, P.S_PT]) < 1e-9
    unloaded = level.copy()
    unloaded[P.RATIO] = ratio
    assert rel(r.v_sep, launch(unloaded).v_sep) > 1e-3  # the extra mass matters


def test_coulomb_seal_work_is_force_times_piston_travel(base):
    """Pure Coulomb seal (no Stribeck peak, no viscous term): the piston only
    moves forward, so the seal-friction line is F_C x_p at every point and
    F_C x stroke at the stroke-end separation. Both integrands are linear in
    the speed, so they agree to round-off (rtol 1e-10 of F_C stroke; measured
    9e-13); the stroke end is located to 1e-10 of the stroke."""
    F_C = 80.0
    p = base.copy()
    piston(p, mass=2.0, coulomb=F_C)
    r = launch(p)
    assert r.status == ST_SEPARATED and r.aux[-1, P.AX_XP] == pytest.approx(p[P.STROKE])
    x_p = r.Y[:, P.S_X] * p[P.COS_BETA] / p[P.RATIO]
    W = r.Y[:, P.S_WSEAL]
    assert np.max(np.abs(W - F_C * x_p)) < 1e-10 * F_C * p[P.STROKE]
    assert rel(W[-1], F_C * p[P.STROKE]) < 1e-9


def breakaway_piston_force(r):
    """Piston force F_p at the breakaway event (held side)."""
    i = int(np.nonzero(r.ev_code == EV_BREAKAWAY)[0][0])
    return aux_at(r.p, r.ev_y[i], r.ev_t[i], P.STAGE_HELD, int(r.mode[0]))[P.AX_FP]


def test_seal_breakaway_force_adds_to_the_breakaway_pull(base):
    """At rest the seal holds up to F_S, so the shuttle breaks away when
    F_p - F_S reaches the paper's breakaway pull mu_s M g cos(theta) +
    M g sin(theta) (n = eta = 1, beta = 0, both stations on the lower rail).
    The event is located to 1e-10 (g + 1) of the slip acceleration, i.e.
    to ~1e-9 N of ~60 N: rtol 1e-9 (measured 1e-13). A Stribeck peak
    F_S > F_C therefore breaks away later."""
    M, g, th, mu = base[P.MASS], base[P.G], base[P.THETA], base[P.MU_S]
    pull = mu * M * g * math.cos(th) + M * g * math.sin(th)
    t_break = []
    for seal in (None, (80.0, None), (80.0, 200.0)):
        p = base.copy()
        F_S = 0.0
        if seal is not None:
            piston(p, coulomb=seal[0], breakaway=seal[1], viscous=20.0)
            F_S = p[P.F_STATIC]
        r = launch(p)
        assert r.status == ST_SEPARATED and r.mode[0] == 0
        assert rel(breakaway_piston_force(r), pull + F_S) < 1e-9
        t_break.append(r.t_break)
    assert t_break[0] < t_break[1] < t_break[2]


@pytest.mark.parametrize("S", [1.0, 10.0])
def test_large_rod_side_exhaust_reproduces_the_vented_launch(base, paper, S):
    """A huge exhaust orifice keeps the rod side at ambient: the pressure
    excess, and with it the change of the launch, falls as 1/S (linear tail
    of the orifice law). Measured: v within 3.7e-7 / S, P_r within 0.9 Pa / S."""
    def deviation(area):
        p = base.copy()
        rod_side(p, exhaust_area=area)
        r = launch(p)
        assert r.status == ST_SEPARATED
        return rel(r.v_sep, paper.v_sep), np.max(np.abs(r.Y[:, P.S_PR] - p[P.P_ATM]))

    dv, dp = deviation(S)
    dv10, dp10 = deviation(10.0 * S)
    assert dv < 1e-6 / S and dp < 2.0 / S
    assert dv / dv10 == pytest.approx(10.0, rel=0.01)  # first order in 1/S
    assert dp / dp10 == pytest.approx(10.0, rel=0.01)


def test_sealed_rod_side_compresses_adiabatically(base):
    """Exhaust of 1e-12 m^2: the rod side is compressed isentropically,
    P_r (V_r / m_r)^k = P_atm (V_r0 / m_r0)^k at every stored point (this
    holds with the leak too, the gas left behind is isentropic), to 1e-9
    (rtol 1e-10 run; measured 6e-11). Without the mass correction
    P_r V_r^k = P_atm V_r(0)^k within 1e-8 (the leak takes 4e-9 of the gas)."""
    p = base.copy()
    rod_side(p, exhaust_area=1e-12)
    r = launch(p, rtol=1e-10)
    assert r.status == ST_SEPARATED
    k = p[P.K]
    V_r = np.array([rod_volume(piston_travel(y, p), p) for y in r.Y])
    m_r, P_r = r.Y[:, P.S_MR], r.Y[:, P.S_PR]
    assert V_r.min() < 0.3 * V_r[0] and P_r.max() > 5e5  # a real compression
    np.testing.assert_allclose(P_r * (V_r / m_r) ** k, p[P.P_ATM] * (V_r[0] / m_r[0]) ** k,
                               rtol=1e-9, atol=0)
    np.testing.assert_allclose(P_r * V_r**k, p[P.P_ATM] * V_r[0] ** k, rtol=1e-8, atol=0)


# === 11.5 transmission: elasticity and geometry =============================

def test_stiff_elastic_cable_converges_to_the_rigid_launch(base):
    """Piston of 2 kg without seal friction, cable damping 200 N s/m: as the
    stiffness grows the launch tends to the rigid-cable launch with the same
    piston, first order in 1/k (ratios 10.6 and 9.9 measured)."""
    q = base.copy()
    piston(q, mass=2.0)
    rigid = launch(q)
    errors = []
    for k in (1e6, 1e7, 1e8):
        p = base.copy()
        piston(p, mass=2.0)
        cable_elasticity(p, stiffness=k, damping=200.0)
        r = launch(p)
        assert r.status == ST_SEPARATED
        errors.append(rel(r.v_sep, rigid.v_sep))
    assert errors[2] < 1e-5
    assert 8.0 < errors[0] / errors[1] < 12.5 and 8.0 < errors[1] / errors[2] < 12.5


@pytest.mark.parametrize("k, ratio", [(1e6, 1.0), (1e7, 1.0), (1e7, 2.0)])
def test_elastic_cable_oscillates_at_the_two_body_frequency(base, k, ratio):
    """Undamped cable between the piston (own body; with the pulley and cable
    inertia, reflected mass m_r = M_PISTON / n^2 + M_CABLE_EQ) and the shuttle
    M: the stretch q obeys q'' + omega^2 q = n F_p / m_p' + g sin(theta),
    omega^2 = k (1/m_r + 1/M), m_p' = M_PISTON + n^2 M_CABLE_EQ. Frictionless
    10 deg rail (no mu: no T-dependent friction). The period of q minus its
    quasi-static part, from 16 zero crossings over 8 periods after the last
    breakaway, must match 2 pi / omega within 2 %: the gas spring of the
    cylinder (k P A^2 / V_c ~ 1e5 N/m) and the non-constant forcing shift it by
    < 1 % (measured 0.3 .. 0.7 %)."""
    p = base.copy()
    p[P.MU_S] = p[P.MU_K] = 0.0
    p[P.RATIO] = ratio
    piston(p, mass=2.0)
    transmission_inertia(p, 0.3)
    cable_elasticity(p, stiffness=k, damping=0.0)
    m_p = p[P.M_PISTON] + ratio**2 * p[P.M_CABLE_EQ]
    omega = math.sqrt(k * (ratio**2 / m_p + 1.0 / p[P.MASS]))
    period = 2.0 * math.pi / omega
    r = launch(p, h_max=period / 50.0)
    assert r.status == ST_SEPARATED
    t_b = r.ev_t[r.ev_code == EV_BREAKAWAY][-1]
    q = r.aux[:, P.AX_STRETCH]
    q_static = (ratio * r.aux[:, P.AX_FP] / m_p + p[P.G] * p[P.SIN_THETA]) / omega**2
    window = (r.T > t_b) & (r.T < t_b + 8.0 * period)
    t, w = r.T[window], (q - q_static)[window]
    i = np.nonzero(np.sign(w[:-1]) != np.sign(w[1:]))[0]
    crossings = t[i] - w[i] * (t[i + 1] - t[i]) / (w[i + 1] - w[i])
    assert len(crossings) >= 14
    assert 2.0 * np.mean(np.diff(crossings)) == pytest.approx(period, rel=0.02)
    # it stays taut while the piston moves (the linear oscillator holds); once
    # the piston stops at its end of stroke the cable unloads to slack
    moving = (r.T > t_b) & (r.aux[:, P.AX_XP] < p[P.STROKE])
    assert np.min(q[moving]) > 0.0


def test_elastic_cable_energy_closes_with_spring_and_damper_lines(base):
    """Default cable (5e5 N/m, 200 N s/m) with the default seals: the audit
    closes to 1e-7 E(0) while the spring and damper lines are each > 1e-4
    E(0) (measured 4.5e-4 and 1.1e-4; closure 5e-12), so it sees both."""
    p = base.copy()
    piston(p, mass=2.0, coulomb=80.0, breakaway=120.0, viscous=20.0)
    cable_elasticity(p)
    r = launch(p)
    assert r.status == ST_SEPARATED
    E0 = r.energy()[0]
    e = np.empty(N_ENERGY)
    spring = []
    for y in r.Y:
        energy_terms(y, p, e)
        spring.append(e[E_CABLE_SPRING])
    assert max(spring) > 1e-4 * E0 and e[E_CABLE_DAMPING] > 1e-4 * E0
    assert r.energy_error() < 1e-7


@pytest.mark.parametrize("distance", [2.6, 1e3])
def test_pulley_in_line_reproduces_the_constant_angle_launch(base, paper, distance):
    """Pulley on the pull point's path (offset 0): cos(beta) = 1, d cos/dx = 0,
    s = L0 - (D - x) = x up to cancellation round-off (1e-13 m at D = 1 km):
    the paper launch with beta = 0 to solver tolerance, rtol 1e-9 (measured
    1e-12)."""
    p = base.copy()
    cable_geometry(p, distance=distance, offset=0.0)
    r = launch(p)
    assert r.status == ST_SEPARATED
    assert rel(r.v_sep, paper.v_sep) < 1e-9
    assert abs(r.t_sep - paper.t_sep) < 1e-9 * paper.t_sep
    assert abs(r.Y[-1, P.S_X] - paper.Y[-1, P.S_X]) < 1e-9


@pytest.mark.parametrize("offset", [0.1, 0.3])
def test_piston_follows_the_pulley_geometry(base, offset):
    """x_p = (L0 - sqrt((D - x)^2 + H^2)) / n at every stored point (round-off),
    v_p = v cos(beta) / n with cos(beta) = (D - x) / L, and the stroke end at
    x = D - sqrt((L0 - n stroke)^2 - H^2), located to 1e-10 of n stroke."""
    p = base.copy()
    cable_geometry(p, distance=2.6, offset=offset)
    r = launch(p)
    assert r.status == ST_SEPARATED
    D, H, L0, n = p[P.D_PULLEY], p[P.H_PULLEY], p[P.L_CABLE0], p[P.RATIO]
    x, v = r.Y[:, P.S_X], r.Y[:, P.S_V]
    L = np.sqrt((D - x) ** 2 + H**2)
    np.testing.assert_allclose(r.aux[:, P.AX_XP], (L0 - L) / n, rtol=0, atol=1e-13)
    sliding = r.stage == P.STAGE_SLIDING
    np.testing.assert_allclose(r.aux[sliding, P.AX_VP], (v * (D - x) / L / n)[sliding],
                               rtol=1e-13, atol=1e-13)
    x_end = D - math.sqrt((L0 - n * p[P.STROKE]) ** 2 - H**2)
    assert abs(x[-1] - x_end) < 1e-9


def test_cable_geometry_energy_needs_the_angle_derivative_term(base):
    """With piston and pulley inertia (reflected m_e = m_p / n^2 + M_CABLE_EQ)
    the cable speed changes with the angle even at constant v; the tension
    carries -m_e d cos(beta)/dx v^2 for it. Its work (1.4e-3 E(0), by the
    trapezoid rule on the stored points) is 1e4 x the closure tolerance, and
    the audit closes to 1e-7 E(0) (measured 1.3e-10)."""
    p = base.copy()
    cable_geometry(p, distance=2.6, offset=0.3)
    piston(p, mass=2.0)
    transmission_inertia(p, 0.8)
    r = launch(p)
    assert r.status == ST_SEPARATED
    m_e = p[P.M_CABLE_EQ] + p[P.M_PISTON] / p[P.RATIO] ** 2
    x, v = r.Y[:, P.S_X], r.Y[:, P.S_V]
    L = np.sqrt((p[P.D_PULLEY] - x) ** 2 + p[P.H_PULLEY] ** 2)
    work = np.trapezoid(m_e * (-p[P.H_PULLEY] ** 2 / L**3) * v**3 * (p[P.D_PULLEY] - x) / L,
                        r.T)
    E0 = r.energy()[0]
    assert abs(work) > 1e-3 * E0
    assert r.energy_error() < 1e-7


# === 11.6 aerodynamics and thrust ===========================================

def test_constant_thrust_work_is_thrust_times_travel(base):
    """Drag = lift = 0, thrust T_e constant: the thrust line is T_e x at every
    point (both integrals linear in v: rtol 1e-12 of T_e x_sep, measured
    4e-16)."""
    p = base.copy()
    aero(p, cd=0.0, cl=0.0, headwind=3.0, thrust=40.0, thrust_slope=0.0)
    r = launch(p)
    assert r.status == ST_SEPARATED
    x = r.Y[:, P.S_X]
    np.testing.assert_allclose(r.Y[:, P.S_WTHRUST], 40.0 * x, rtol=0, atol=1e-12 * 40 * x[-1])
    assert r.v_sep > launch(base.copy()).v_sep
    assert r.energy_error() < 1e-7


@pytest.mark.parametrize("mu, beta", [(0.0, 0.0), (0.12, 0.0), (0.12, 0.1)])
def test_lift_reduces_the_normal_forces_by_exactly_the_lift(base, mu, beta):
    """Mode 0, no transmission inertia: the y-force row gives N_A + N_B =
    T sin(beta) + M g cos(theta) - L whatever a is, so lift L removes exactly L
    (3x3 Cramer solve: round-off, atol 1e-10 of M g + T)."""
    M, g = base[P.MASS], base[P.G]
    cb, sb, ct, st = math.cos(beta), math.sin(beta), math.cos(0.17), math.sin(0.17)

    def normals(L):
        a, N1, N2, _, _ = solve_contact_ext(0, mu, False, M, base[P.X_CG], base[P.Y_CG],
                                            base[P.X_B], base[P.R_WHEEL], 150.0, 0.0, cb, sb,
                                            base[P.X_F], base[P.Y_F], g, ct, st, 15.0, L,
                                            0.25 * 15.0 - 0.20 * L)
        return N1 + N2

    for L in (30.0, 90.0):
        assert abs(normals(0.0) - normals(L) - L) < 1e-10 * (M * g + 150.0)
    assert normals(0.0) == pytest.approx(150.0 * sb + M * g * ct, rel=1e-12)

    # the same through evaluate: lift 1/2 rho C_L A V^2 at V = v + headwind
    p = base.copy()
    aero(p)
    y = np.zeros(P.N_STATES)
    y[P.S_MT], y[P.S_PT], y[P.S_MC], y[P.S_PC] = 0.4, 8e5, 0.01, 6e5
    y[P.S_X], y[P.S_V] = 1.0, 20.0
    with_lift = aux_at(p, y)
    p[P.CLA] = 0.0
    without = aux_at(p, y)
    lift = 0.5 * RHO_AIR * 0.4 * 0.8 * 23.0**2
    assert with_lift[P.AX_FY] == pytest.approx(lift, rel=1e-14)
    dN = (without[P.AX_N1] + without[P.AX_N2]) - (with_lift[P.AX_N1] + with_lift[P.AX_N2])
    assert dN == pytest.approx(lift, rel=1e-10)


@pytest.mark.parametrize("headwind", [3.0, -30.0])
def test_free_flight_acceleration_is_thrust_minus_drag(base, headwind):
    """a_free = (T_e - D) / m_payload - g sin(theta), D = 1/2 rho C_D A V|V|,
    T_e = T_0 + T_1 V, V = v + headwind (a tailwind faster than the shuttle
    makes the drag push forward). Pure arithmetic: rtol 1e-13."""
    p = base.copy()
    aero(p, headwind=headwind)
    y = np.zeros(P.N_STATES)
    y[P.S_MT], y[P.S_PT], y[P.S_MC], y[P.S_PC] = 0.4, 8e5, 0.01, 6e5
    y[P.S_X], y[P.S_V] = 1.0, 20.0
    aux = aux_at(p, y)
    V = 20.0 + headwind
    D = 0.5 * RHO_AIR * 0.05 * 0.8 * V * abs(V)
    T_e = 40.0 - 0.5 * V
    assert aux[P.AX_AIRSPEED] == V
    assert aux[P.AX_DRAG] == pytest.approx(D, rel=1e-13)
    assert aux[P.AX_THRUST] == pytest.approx(T_e, rel=1e-13)
    expected = (T_e - D) / p[P.M_PAYLOAD] - p[P.G] * math.sin(p[P.THETA])
    assert aux[P.AX_AFREE] == pytest.approx(expected, rel=1e-13)


# === every option: energy audit, and the paper model when off ===============

def _geometry_with_inertia(p):
    cable_geometry(p, offset=0.3)
    piston(p, mass=2.0, coulomb=80.0, viscous=20.0)
    transmission_inertia(p)


def _everything(p):
    hose(p)
    valve_timing(p, close_at=0.12)
    heat_transfer(p)
    piston(p, coulomb=80.0, breakaway=120.0, viscous=20.0)
    rod_side(p)
    transmission_inertia(p)
    cable_elasticity(p)
    cable_geometry(p)
    aero(p)


ENERGY_CASES = {
    "hose_volume": hose,
    "valve_timing_smooth": lambda p: valve_timing(p, close_at=0.12),
    "valve_timing_linear": lambda p: valve_timing(p, law=0.0, close_at=0.12),
    "heat_constant": heat_transfer,
    "heat_natural": lambda p: heat_transfer(p, kind=2.0),
    "piston_stribeck": lambda p: piston(p, coulomb=80.0, breakaway=120.0, viscous=20.0),
    "rod_side": rod_side,
    "transmission_inertia": transmission_inertia,
    "cable_elasticity": lambda p: (piston(p, coulomb=80.0, viscous=20.0), cable_elasticity(p)),
    "cable_geometry": cable_geometry,
    "cable_geometry_inertia": _geometry_with_inertia,
    "aero": aero,
    "everything": _everything,
}


@pytest.mark.parametrize("case", list(ENERGY_CASES))
def test_energy_audit_closes_with_every_option(base, case):
    """E = stores + work and heat out is constant along the exact solution;
    at rtol 1e-9 its drift must stay below 1e-7 E(0) (measured 5e-12 ..
    2.7e-10), and the option must change the launch (>1e-6) to be tested."""
    p = base.copy()
    ENERGY_CASES[case](p)
    r = launch(p, rtol=1e-9)
    assert r.status == ST_SEPARATED
    assert r.energy_error() < 1e-7
    assert rel(r.v_sep, launch(base.copy()).v_sep) > 1e-6


# (set the option's parameters to values that make it vanish, adds states of its own)
NEUTRAL_CASES = {
    "valve_timing": (lambda p: valve_timing(p, law=1.0, opening_time=0.0, delay=0.0,
                                            close_at=INF, closing_time=0.0), False),
    "heat_transfer": (lambda p: heat_transfer(p, h_tank=0.0, h_cyl=0.0), True),
    "piston": (lambda p: piston(p, mass=0.0), True),
    "transmission_inertia": (lambda p: transmission_inertia(p, 0.0), False),
    "aero": (lambda p: aero(p, cd=0.0, cl=0.0, headwind=0.0, thrust=0.0, thrust_slope=0.0),
             True),
}


@pytest.mark.parametrize("case", list(NEUTRAL_CASES))
def test_switched_on_with_neutral_values_is_the_paper_model(base, paper, case):
    """An option switched on with coefficients that make it vanish gives the
    paper launch: its terms are exact zeros. Bit for bit where the switch adds
    no state of its own; an option with its own audit state (heat, seal work,
    drag and thrust work) enters the RMS error norm, so the step sequence
    differs and the launch agrees to solver tolerance, rtol 1e-9 (measured
    <= 3e-12)."""
    set_neutral, adds_states = NEUTRAL_CASES[case]
    p = base.copy()
    set_neutral(p)
    r = launch(p)
    if adds_states:
        assert_same_launch(r, paper, 1e-9)
    else:
        assert np.array_equal(r.T, paper.T) and np.array_equal(r.Y, paper.Y)
        assert np.array_equal(r.ev_code, paper.ev_code)


def test_disabled_options_pack_their_neutral_values(base):
    """Spec of section 11: every switch 0, every coefficient through which an
    option acts 0 (T_CLOSE inf), so the paper's equations come out."""
    zero = [P.VALVE_LAW, P.T_DELAY, P.T_CLOSING, P.HEAT, P.H_TANK, P.H_CYL, P.PISTON,
            P.F_COULOMB, P.F_STATIC, P.C_SEAL, P.ROD_SIDE, P.A_ROD, P.S_EXHAUST,
            P.M_CABLE_EQ, P.ELASTIC, P.CABLE_GEOM, P.AERO, P.CDA, P.CLA, P.V_WIND,
            P.THRUST0, P.THRUST1, P.BRAKE, P.F_BRAKE, P.K_BRAKE, P.C_BRAKE, P.C_HYD,
            P.V_HOSE]
    assert [base[i] for i in zero] == [0.0] * len(zero)
    assert base[P.T_CLOSE] == INF and dynamic_size(base) == 6
    assert base[P.T_OPEN] == 0.0 and base[P.BETA] == 0.0  # the paper's own values


# changed fields of each disabled table; the params packed "as configured"
# even when the option is off (packing._pack_options docstring) may differ
OFF_CHANGES = {
    "hose": {"length": 6.0, "diameter": 0.012},
    "valve_timing": {"law": "linear", "opening_time": 0.2, "delay": 0.05, "close_at": 0.03,
                     "closing_time": 0.001},
    "heat_transfer": {"correlation": "natural", "tank_coefficient": 1e4,
                      "cylinder_coefficient": 1e4, "wall_temperature": 400.0},
    "piston": {"mass": 7.0, "seal_coulomb": 500.0, "seal_breakaway": 900.0,
               "seal_viscous": 100.0},
    "rod_side": {"rod_diameter": 0.05, "exhaust_diameter": 0.001, "dead_volume": 0.001},
    "transmission_inertia": {"pulley_mass": 10.0, "cable_mass": 3.0},
    "cable_elasticity": {"stiffness": 1e3, "damping": 1.0},
    "cable_geometry": {"pulley_distance": 2.4, "pulley_offset": 0.2},
    "aero": {"drag_coefficient": 1.0, "thrust": 500.0, "headwind": 10.0},
    "brake": {"force": 1e4},
}
AS_CONFIGURED = {P.A_TANK, P.A_CYL0, P.PERIM_CYL, P.T_WALL, P.M_PISTON, P.V_STRIBECK, P.V_REG,
                 P.V_R0, P.K_CABLE, P.C_CABLE, P.D_PULLEY, P.H_PULLEY, P.L_CABLE0, P.X_AERO,
                 P.Y_AERO, P.STALL_SPEED}


@pytest.mark.parametrize("table", list(OFF_CHANGES))
def test_disabled_option_is_the_paper_model(pl40, base, paper, table):
    """A table with enabled = false packs the paper's parameters (only the
    documented reference entries may follow its fields) and gives the paper
    launch bit for bit, whatever its other fields say."""
    changes = {f"model.{table}.{key}": value for key, value in OFF_CHANGES[table].items()}
    changes[f"model.{table}.enabled"] = False
    p = pack(pl40.replace_many(changes))
    differ = {i for i in range(P.N_PARAMS)
              if not (p[i] == base[i] or (math.isnan(p[i]) and math.isnan(base[i])))}
    assert differ <= AS_CONFIGURED
    r = launch(p)
    assert np.array_equal(r.T, paper.T) and np.array_equal(r.Y, paper.Y)


# === breakaway from a zero-pull plateau =====================================
# On a frictionless level rail the breakaway function -a_s is exactly 0 while
# the pull is 0 (seal holding, valve ramp start, slack cable, opening delay):
# the event fires from exactly 0, and its location must land where the pull
# starts, not on the plateau (and must not divide 0/0 on a flat bracket).

ZERO_PLATEAU_CASES = {
    "seal": lambda p: piston(p, coulomb=80.0),
    "valve_ramp": lambda p: valve_timing(p, law=0.0, opening_time=0.03, delay=0.0),
    "elastic_cable": lambda p: (piston(p, mass=2.0), cable_elasticity(p, damping=0.0)),
}


@pytest.mark.parametrize("case", list(ZERO_PLATEAU_CASES))
def test_frictionless_level_launch_with_a_pull_ramping_from_zero(level, case):
    """Expected: a normal launch; with a seal the breakaway happens when F_p
    reaches F_S (the frictionless rail needs no pull)."""
    p = level.copy()
    ZERO_PLATEAU_CASES[case](p)
    r = launch(p)
    assert r.status == ST_SEPARATED and r.v_sep > 20.0
    assert r.energy_error() < 1e-7
    if case == "seal":
        assert rel(breakaway_piston_force(r), p[P.F_STATIC]) < 1e-6


def test_frictionless_level_breakaway_not_before_the_valve_opens(level):
    p = level.copy()
    valve_timing(p, law=1.0, opening_time=0.03, delay=0.01)
    r = launch(p)
    assert r.status == ST_SEPARATED
    assert p[P.T_DELAY] <= r.t_break < p[P.T_DELAY] + 1e-6


# === edge cases: what a launch must not do ===================================
# (through the config tables, as a user would switch them on)

def _sim(pl40, **changes):
    from uavlaunch import simulate

    return simulate(pl40.replace_many(changes))


def test_a_rigid_cable_that_would_push_stops_the_run_with_the_reason(pl40):
    """With back pressure (a small rod-side exhaust, no cushion) and drag the
    pull falls to zero before the payload separates; a rigid cable cannot
    push, so the run must fail saying so, not return a launch."""
    from uavlaunch.simulation import SimulationError

    with pytest.raises(SimulationError, match="cable goes slack"):
        _sim(pl40, **{"model.rod_side.enabled": True, "model.rod_side.exhaust_diameter": 0.006,
                      "model.rod_side.cushion_length": 0.0, "model.aero.enabled": True,
                      "model.aero.thrust": 0.0, "model.aero.drag_coefficient": 0.15})


def test_the_elastic_cable_never_pushes(base):
    """Stretched but unloading fast (k stretch + c d(stretch)/dt < 0): the
    damper would push, so the tension is zero, the slack event function is
    the (negative) unclipped pull, and the damper line takes what the spring
    gives back: (T - k stretch) d(stretch)/dt = -k stretch d(stretch)/dt > 0."""
    from uavlaunch.physics.dynamics import EV_SLACK, N_EVENTS, event_functions

    p = base.copy()
    piston(p, mass=2.0)
    cable_elasticity(p, stiffness=5e5, damping=200.0)
    y = integrate(p, METHOD_RODAS4, 1e-8, 1e-8, 1e-6, 1e-3, 10, True, False)[1][-1].copy()
    y[P.S_X], y[P.S_V] = 0.5, 20.0
    y[P.S_XP], y[P.S_VP] = 0.5 + 1e-3, 5.0  # stretch 1 mm, d(stretch)/dt = -15 m/s
    dy = np.empty(P.N_STATES)
    aux = np.empty(P.N_AUX)
    evaluate(0.05, y, p, P.STAGE_SLIDING, 0, dy, aux)
    stretch, rate = 1e-3, 5.0 - 20.0
    assert aux[P.AX_STRETCH] == pytest.approx(stretch, rel=1e-9)
    assert aux[P.AX_TCABLE] == 0.0
    assert aux[P.AX_PULL_RAW] == pytest.approx(5e5 * stretch + 200.0 * rate, rel=1e-9)
    assert dy[P.S_WDAMP] == pytest.approx(-5e5 * stretch * rate, rel=1e-9)
    g = np.empty(N_EVENTS)
    event_functions(0.05, y, p, P.STAGE_SLIDING, aux, g)
    assert g[EV_SLACK] == aux[P.AX_PULL_RAW] < 0.0


def test_seal_friction_is_continuous_at_breakaway(pl40):
    """At the breakaway instant the sliding seal force is the breakaway force
    it held at rest (Stribeck curve at v = 0): the cable pull does not jump."""
    r = _sim(pl40, **{"model.piston.enabled": True, "model.piston.seal_coulomb": 600.0,
                      "model.piston.seal_breakaway": 1000.0})
    ts = r.timeseries
    brk = next(e for e in r.events if e.name == "breakaway")
    at = ts[ts["time"] == brk.time]
    held, sliding = at[at["stage"] == "held"], at[at["stage"] == "sliding"]
    assert len(held) == 1 and len(sliding) == 1
    assert float(held["seal_friction"].iloc[0]) == 1000.0  # held up to its breakaway force
    assert float(sliding["seal_friction"].iloc[0]) == pytest.approx(1000.0, rel=1e-12)
    # the pull differs only by the piston's inertia, m_p a (eta = n = 1, beta = 0):
    # the shuttle's acceleration jumps at breakaway (mu_s -> mu_k), the seal does not
    a = float(sliding["shuttle_acceleration"].iloc[0])
    pull_held = float(held["cable_tension"].iloc[0])
    pull_sliding = float(sliding["cable_tension"].iloc[0])
    assert pull_held - pull_sliding == pytest.approx(2.0 * a, rel=1e-6)


def test_the_cushion_closes_the_port_and_brakes_the_piston(pl40):
    """Past the cushion's start the rod side exhausts through the cushion
    orifice only: an event marks it at x_p = stroke - cushion length, and the
    rod-side pressure then rises well above what the open port allowed."""
    r = _sim(pl40, **{"model.rod_side.enabled": True})
    ts = r.timeseries
    cushion = next(e for e in r.events if e.name == "cushion")
    x_cushion = pl40.cylinder.stroke - pl40.model.rod_side.cushion_length
    at = ts[ts["time"] == cushion.time]
    assert float(at["piston_position"].iloc[0]) == pytest.approx(x_cushion, rel=1e-9)
    before = ts[ts["time"] < cushion.time]["rod_side_pressure_gauge"].max()
    after = ts[ts["time"] > cushion.time]["rod_side_pressure_gauge"].max()
    assert after > 3.0 * before
    assert r.summary.separation_reason == "deceleration"


def test_aero_forces_in_reverse_flow_and_thrust_floor(base):
    """Tailwind faster than the shuttle: the drag pushes forward, no lift;
    the thrust never goes negative."""
    from uavlaunch.physics.dynamics import aero_forces

    p = base.copy()
    aero(p, headwind=-10.0, thrust=5.0, thrust_slope=-1.0)
    fx, lift, drag, thrust, V = aero_forces(4.0, p)
    assert V == -6.0 and lift == 0.0 and drag == pytest.approx(-p[P.CDA] * 36.0)
    assert thrust == pytest.approx(11.0)  # 5 - (-6)
    fx, lift, drag, thrust, V = aero_forces(30.0, p)
    assert thrust == 0.0 and lift == pytest.approx(p[P.CLA] * 400.0)


def test_warnings_for_a_near_sonic_hose_and_lift_above_the_weight(pl40):
    r = _sim(pl40, **{"model.hose.enabled": True, "model.hose.diameter": 0.025})
    assert any("Mach" in w for w in r.summary.warnings)
    r = _sim(pl40, **{"model.aero.enabled": True, "model.aero.lift_coefficient": 0.6})
    assert any("lift" in w for w in r.summary.warnings)
    r = _sim(pl40, **{"model.aero.enabled": True, "model.hose.enabled": True})
    assert r.summary.warnings == ()  # the example's own values: neither


def test_the_piston_stop_is_an_event_of_the_elastic_cable(base):
    """While the piston moves back (v_p < 0) its position is an event
    function, so the stop on the cylinder head is located; the inelastic
    stop keeps its kinetic energy as the audit's piston_stop line."""
    from uavlaunch.physics.dynamics import E_PISTON_STOP, EV_PISTON_HEAD, N_EVENTS, event_functions

    p = base.copy()
    piston(p, mass=2.0)
    cable_elasticity(p)
    y = np.zeros(P.N_STATES)
    y[:] = integrate(p, METHOD_RODAS4, 1e-8, 1e-8, 1e-6, 1e-3, 10, True, False)[1][-1]
    y[P.S_XP], y[P.S_VP], y[P.S_WSTOP] = 0.01, -2.0, 3.0
    aux = aux_at(p, y, stage=P.STAGE_HELD)
    g = np.empty(N_EVENTS)
    event_functions(0.0, y, p, P.STAGE_HELD, aux, g)
    assert g[EV_PISTON_HEAD] == 0.01
    y[P.S_VP] = 2.0
    event_functions(0.0, y, p, P.STAGE_HELD, aux_at(p, y, stage=P.STAGE_HELD), g)
    assert g[EV_PISTON_HEAD] == 1.0  # moving away: inactive
    e = np.empty(N_ENERGY)
    energy_terms(y, p, e)
    assert e[E_PISTON_STOP] == 3.0


def test_a_soft_cable_delivers_its_stretch_after_the_piston_stops(pl40):
    """A very soft undamped cable: the piston reaches its end of stroke long
    before the shuttle and stops there (inelastically, the piston_stop line);
    the stretched cable then pulls the shuttle on, so the spring's energy is
    not left behind at separation (less than 1 % of the payload's)."""
    r = _sim(pl40, **{"model.cable_elasticity.enabled": True,
                      "model.cable_elasticity.stiffness": 2000.0,
                      "model.cable_elasticity.damping": 0.0,
                      "solver.rtol": 1e-9, "solver.atol": 1e-9})
    names = [e.name for e in r.events]
    assert "piston-at-end" in names and names.index("piston-at-end") < names.index("separation")
    assert abs(r.summary.energy_audit_residual) < 1e-7
    assert r.energy.final["piston_stop"] > 0.0
    assert r.energy.final["cable_spring"] < 0.01 * r.energy.final["payload_kinetic"]


def test_thrust_that_would_push_a_rigid_cable_stops_the_run(pl40):
    """600 N of thrust breaks the shuttle away before the (delayed) valve
    opens; the piston's inertia then needs a pushing cable: an error."""
    from uavlaunch.simulation import SimulationError

    with pytest.raises(SimulationError, match="cable goes slack"):
        _sim(pl40, **{"model.aero.enabled": True, "model.aero.thrust": 600.0,
                      "model.piston.enabled": True, "model.valve_timing.enabled": True,
                      "model.valve_timing.delay": 0.05})


def test_a_cushion_wider_than_the_port_is_rejected(pl40):
    from uavlaunch.config import ConfigError

    with pytest.raises(ConfigError, match="cushion_diameter"):
        pl40.replace_many({"model.rod_side.enabled": True,
                           "model.rod_side.cushion_diameter": 0.05})
