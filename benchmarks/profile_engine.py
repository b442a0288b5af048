"""Where one launch of the compiled engine spends its time: Rodas4 at rtol
1e-8 in detail, then the default path (method auto at the default
accuracy's fast pass, DOPRI5 throughout on the reference launcher).

Times numba-compiled loops over the engine's parts (dynamics.evaluate,
dynamics.event_functions, rosenbrock.jacobian, one rosenbrock.rodas4_step and
the event location of integrators) at states taken from a real launch of the
reference launcher on the lean compiled path (PAPER, every option off, as
simulate() runs it), counts what ``integrate`` does (steps, rejections,
Jacobians, events, f-evals), and prints the estimated breakdown against the
measured total. All times are best-of-N (minimum) wall times measured in
this process: the machine is shared and noisy.

    python benchmarks/profile_engine.py [--rodas4-only]
"""

import sys

import numpy as np
from _common import reference_launcher
from _timing import best_of
from numba import njit

from uavlaunch.config.accuracy import fast_tolerances
from uavlaunch.engine.error_control import state_count, state_ok
from uavlaunch.engine.integrators import (
    METHOD_AUTO,
    METHOD_DOPRI5,
    METHOD_RODAS4,
    N_ACC,
    _accumulate,
    _dense_guess,
    _locate,
    _location_tolerance,
    integrate,
)
from uavlaunch.engine.rosenbrock import N_WORK, _factor, _solve, dynamic_size, jacobian, rodas4_step
from uavlaunch.engine.runge_kutta import dopri5_step, dopri5_stiffness
from uavlaunch.physics import params as P
from uavlaunch.physics.dynamics import N_EVENTS, evaluate, event_functions
from uavlaunch.physics.variant import variant_of

RTOL = ATOL = 1e-8
H0 = 1e-6


@njit
def _loop_evaluate(n, t, y, p, stage, mode, paper):
    dy, aux = np.empty(P.N_STATES), np.empty(P.N_AUX)
    acc = 0.0
    for _ in range(n):
        evaluate(t, y, p, stage, mode, dy, aux, paper)
        acc += dy[P.S_V]
    return acc


@njit
def _loop_events(n, t, y, p, stage, mode, paper):
    dy, aux, g = np.empty(P.N_STATES), np.empty(P.N_AUX), np.empty(N_EVENTS)
    evaluate(t, y, p, stage, mode, dy, aux, paper)
    acc = 0.0
    for _ in range(n):
        event_functions(t, y, p, stage, aux, g, paper)
        acc += g[0]
    return acc


@njit
def _loop_jacobian(n, t, y, p, stage, mode, paper):
    f0, aux = np.empty(P.N_STATES), np.empty(P.N_AUX)
    K, J = np.empty((N_WORK, P.N_STATES)), np.zeros((P.N_STATES, P.N_STATES))
    evaluate(t, y, p, stage, mode, f0, aux, paper)
    acc = 0.0
    for _ in range(n):
        jacobian(t, y, f0, p, stage, mode, J, K, aux, paper)
        acc += J[0, 0]
    return acc


@njit
def _setup_step(t, y, p, stage, mode, paper):
    f0, aux = np.empty(P.N_STATES), np.empty(P.N_AUX)
    K, J = np.empty((N_WORK, P.N_STATES)), np.zeros((P.N_STATES, P.N_STATES))
    evaluate(t, y, p, stage, mode, f0, aux, paper)
    jacobian(t, y, f0, p, stage, mode, J, K, aux, paper)
    return f0, K, J, np.empty((P.N_STATES, P.N_STATES)), aux


@njit
def _loop_step(n, method, t, y, h, p, stage, mode, paper):
    """n steps of one method from the same state: Rodas4 (five evaluations,
    one LU, six solves) at RTOL, or DOPRI5 (six evaluations, the stage sums
    and the error norm) at the default accuracy's fast pass."""
    f0, K, J, LU, aux = _setup_step(t, y, p, stage, mode, paper)
    y1 = np.empty(P.N_STATES)
    acc = 0.0
    for _ in range(n):
        if method == METHOD_RODAS4:
            acc += rodas4_step(t, y, f0, h, p, stage, mode, J, LU, K, y1, aux, RTOL, ATOL, paper)
        else:
            acc += dopri5_step(t, y, f0, h, p, stage, mode, K, y1, aux, 1e-6, 1e-8, paper)
    return acc


@njit
def _loop_linear_algebra(n, t, y, h, p, stage, mode, paper):
    """One step's linear algebra alone: one LU factorisation and six solves."""
    f0, K, J, LU, aux = _setup_step(t, y, p, stage, mode, paper)
    x = np.empty(P.N_STATES)
    fac = 1.0 / (0.25 * h)
    acc = 0.0
    nd, ns = dynamic_size(p, paper), state_count(p, paper)
    for _ in range(n):
        _factor(J, fac, LU, K, p, nd)
        for _k in range(6):
            _solve(LU, J, fac, K, f0, x, p, ns, nd)
        acc += x[0]
    return acc


@njit
def _event_bracket(ev, t, y, h, p, stage, mode, paper):
    """g of event ev before and after one Rodas4 step of size h from (t, y)."""
    f0, K, J, LU, aux = _setup_step(t, y, p, stage, mode, paper)
    g0, g1 = np.empty(N_EVENTS), np.empty(N_EVENTS)
    event_functions(t, y, p, stage, aux, g0, paper)
    y1, f1 = np.empty(P.N_STATES), np.empty(P.N_STATES)
    rodas4_step(t, y, f0, h, p, stage, mode, J, LU, K, y1, aux, RTOL, ATOL, paper)
    evaluate(t + h, y1, p, stage, mode, f1, aux, paper)
    event_functions(t + h, y1, p, stage, aux, g1, paper)
    return g0[ev], g1[ev]


@njit
def _loop_locate(n, ev, t, y, h, p, stage, mode, paper):
    """Event location as the engine does it after a step that crossed event ev:
    the guess on the dense output, then the Illinois iteration on real steps.
    Returns (trial steps of the last location, dummy)."""
    f0, K, J, LU, aux = _setup_step(t, y, p, stage, mode, paper)
    g0, g1 = np.empty(N_EVENTS), np.empty(N_EVENTS)
    event_functions(t, y, p, stage, aux, g0, paper)
    y1, f1, ys = np.empty(P.N_STATES), np.empty(P.N_STATES), np.zeros(P.N_STATES)
    fs, gs = np.zeros(P.N_STATES), np.empty(N_EVENTS)  # the location's scratch
    trials, acc = 0, 0.0
    for _ in range(n):
        rodas4_step(t, y, f0, h, p, stage, mode, J, LU, K, y1, aux, RTOL, ATOL, paper)
        evaluate(t + h, y1, p, stage, mode, f1, aux, paper)
        event_functions(t + h, y1, p, stage, aux, g1, paper)
        s, _ = _dense_guess(METHOD_RODAS4, ev, t, y, y1, h, g0[ev], g1[ev], p, stage, mode, K,
                            K[6], K[7], aux, gs,
                            _location_tolerance(METHOD_RODAS4, ev, p, RTOL), paper)
        s, trials, _ = _locate(METHOD_RODAS4, ev, t, y, f0, h, g0[ev], g1[ev], s, p, stage,
                               mode, K, J, LU, aux, RTOL, ATOL, ys, fs, gs, paper)
        acc += s
    return trials, acc


@njit
def _loop_accepted(n, t, y, h, p, stage, mode, paper):
    """What the driver does after an accepted DOPRI5 step besides the step:
    the state check, the event functions, the stiffness test and the
    summary accumulators."""
    f0, K, _, _, aux = _setup_step(t, y, p, stage, mode, paper)
    y1, g = np.empty(P.N_STATES), np.empty(N_EVENTS)
    acc_sum, inv_size = np.zeros(N_ACC), np.ones(P.N_STATES)
    dopri5_step(t, y, f0, h, p, stage, mode, K, y1, aux, 1e-6, 1e-8, paper)
    acc = 0.0
    for _ in range(n):
        ok = state_ok(y1, p, paper)
        event_functions(t + h, y1, p, stage, aux, g, paper)
        acc += dopri5_stiffness(K, inv_size, state_count(p, paper)) + g[0] + ok
        _accumulate(acc_sum, y1, aux, stage, p, paper)
    return acc


def measure(p, paper, s, method, rtol, atol):
    """(best time of a launch, of its call and set-up alone (no step), its
    output without and with the stored series) for one method and tolerances."""

    def run(record, max_steps=s.max_steps):
        return integrate(p, method, rtol, atol, H0, s.t_max, max_steps, False, record,
                         np.inf, paper)

    run(False)
    t_total, out = best_of(lambda: run(False), 200)
    t_setup, _ = best_of(lambda: run(False, 0), 200)
    return t_total, t_setup, out, run(True)


def default_path(p, paper, s):
    """The breakdown of the reference launch as the default accuracy solves it."""
    rtol, atol = fast_tolerances(s.method, s.accuracy)
    t_total, t_setup, out, rec = measure(p, paper, s, METHOD_AUTO, rtol, atol)
    n_acc, n_rej, nfev = out[9], out[10], out[11]
    T, Y, stage, mode = rec[:4]
    j = int(np.searchsorted(T, 0.5 * T[-1]))
    args = (T[j], Y[j].copy(), T[j + 1] - T[j], p, int(stage[j]), int(mode[j]), paper)
    c_eval = per_call(_loop_evaluate, T[j], Y[j].copy(), p, int(stage[j]), int(mode[j]), paper)
    c_step = per_call(_loop_step, METHOD_DOPRI5, *args)
    c_after = per_call(_loop_accepted, *args)
    print(f"\nthe default path: method auto, the default accuracy's fast pass (rtol {rtol:g}, "
          f"atol {atol:g}): {n_acc} accepted + {n_rej} rejected steps, {nfev} f-evals, "
          f"{out[13]} switches to Rodas4")
    print(f"measured total (best of 200): {t_total * 1e6:.1f} us")
    print(f"evaluate {c_eval * 1e9:.0f} ns; dopri5_step {c_step * 1e9:.0f} ns "
          f"({c_step / c_eval:.1f} evaluates); after an accepted step {c_after * 1e9:.0f} ns")
    parts = [
        ("step attempts x dopri5_step", (n_acc + n_rej) * c_step,
         f"{n_acc + n_rej} x {c_step * 1e9:.0f} ns"),
        ("  of which 6 evaluates", (n_acc + n_rej) * 6 * c_eval, ""),
        ("accepted steps: checks, events, stiffness, summary", n_acc * c_after,
         f"{n_acc} x {c_after * 1e9:.0f} ns"),
        ("call + setup (integrate with max_steps=0)", t_setup, ""),
    ]
    est = sum(v for name, v, _ in parts if not name.startswith("  "))
    parts.append(("the rest: event location, rejections, the driver", t_total - est,
                  f"{nfev - 6 * (n_acc + n_rej)} f-evals outside the steps"))
    print(f"\n{'estimated breakdown of one launch':52s} {'us':>8} {'share':>6}")
    for name, v, how in parts:
        print(f"{name:52s} {v * 1e6:8.1f} {v / t_total:6.1%}  {how}")
    print(f"{'measured total':52s} {t_total * 1e6:8.1f} {1:6.1%}")


def per_call(loop, *args, n=20000, repeat=7):
    """Best-of-``repeat`` time per call [s] of a compiled loop of n calls."""
    loop(10, *args)
    best, _ = best_of(lambda: loop(n, *args), repeat)
    return best / n


def main():
    from uavlaunch.physics.packing import pack

    launcher = reference_launcher()
    p = pack(launcher)
    paper = variant_of(p)  # the lean compiled path, as simulate() uses it
    s = launcher.solver

    t_total, t_setup, out, rec = measure(p, paper, s, METHOD_RODAS4, RTOL, ATOL)
    n_acc, n_rej, nfev = out[9], out[10], out[11]
    T, Y, stage, mode, ev_code, ev_t = rec[0], rec[1], rec[2], rec[3], rec[4], rec[5]
    n_ev = len(ev_code)
    n_jac = n_acc  # a new Jacobian after every accepted step and event (none reused)
    print(f"reference launch, Rodas4 rtol {RTOL:g}: {n_acc} accepted + {n_rej} rejected steps, "
          f"{n_ev} events, {nfev} f-evals")
    print(f"measured total (integrate, record=False, best of 200): {t_total * 1e6:.1f} us")
    print("part costs: compiled loops, best of 7 x 20000 calls (event location: x 2000)\n")

    # a state in the middle of the launch (sliding, wheel lifted)
    j = int(np.searchsorted(T, 0.5 * T[-1]))
    tj, yj, sj, mj = T[j], Y[j].copy(), int(stage[j]), int(mode[j])
    h = T[j + 1] - T[j]
    c_eval = per_call(_loop_evaluate, tj, yj, p, sj, mj, paper)
    c_held = per_call(_loop_evaluate, 0.0, Y[0].copy(), p, int(stage[0]), int(mode[0]), paper)
    c_events = per_call(_loop_events, tj, yj, p, sj, mj, paper)
    c_jac = per_call(_loop_jacobian, tj, yj, p, sj, mj, paper)
    c_step = per_call(_loop_step, METHOD_RODAS4, tj, yj, h, p, sj, mj, paper)
    c_la = per_call(_loop_linear_algebra, tj, yj, h, p, sj, mj, paper)
    print(f"evaluate (sliding / held):           {c_eval * 1e9:7.0f} / {c_held * 1e9:.0f} ns")
    print(f"event_functions:                     {c_events * 1e9:7.0f} ns")
    print(f"jacobian (6 evaluates + differences): {c_jac * 1e9:6.0f} ns "
          f"({c_jac / c_eval:.1f} evaluates)")
    print(f"rodas4_step (5 evaluates + LU + 6 solves): {c_step * 1e9:.0f} ns; "
          f"of it LU + 6 solves {c_la * 1e9:.0f} ns, 5 evaluates {5 * c_eval * 1e9:.0f} ns")

    # event location, at each event of the launch: from the stored point
    # before the event's step, a step 1.5 x as long as the one that hit it
    c_loc = []
    for code, t_ev in zip(ev_code, ev_t, strict=True):
        i = int(np.searchsorted(T, t_ev)) - 1  # the last stored point before the event
        ti, yi, si, mi = T[i], Y[i].copy(), int(stage[i]), int(mode[i])
        hi = 1.5 * (t_ev - ti)
        g_lo, g_hi = _event_bracket(int(code), ti, yi, hi, p, si, mi, paper)
        if not (g_lo > 0.0 >= g_hi):
            print(f"  event {code} at t = {t_ev:.6g} s: no bracket to time (skipped)")
            continue
        c = per_call(_loop_locate, int(code), ti, yi, hi, p, si, mi, paper, n=2000)
        trials, _ = _loop_locate(1, int(code), ti, yi, hi, p, si, mi, paper)
        loc = c - c_step - c_eval - c_events  # the located part, less the crossing step
        c_loc.append(loc)
        print(f"event {int(code):2d} at t = {t_ev * 1e3:9.4f} ms: located in {loc * 1e6:5.2f} us "
              f"({trials} trial steps after the dense-output guess)")
    loc_mean = float(np.mean(c_loc)) if c_loc else 0.0

    parts = [
        ("step attempts x rodas4_step", (n_acc + n_rej) * c_step,
         f"{n_acc + n_rej} x {c_step * 1e9:.0f} ns"),
        ("  of which 5 evaluates", (n_acc + n_rej) * 5 * c_eval, ""),
        ("  of which LU + 6 solves", (n_acc + n_rej) * c_la, ""),
        ("  of which stage vectors, error norm (the rest)",
         (n_acc + n_rej) * (c_step - c_la - 5 * c_eval), ""),
        ("Jacobians x jacobian", n_jac * c_jac, f"{n_jac} x {c_jac * 1e9:.0f} ns"),
        ("per accepted step: 2 evaluate + 2 event_functions",
         n_acc * 2 * (c_eval + c_events), f"{n_acc} x {2 * (c_eval + c_events) * 1e9:.0f} ns"),
        ("event location", n_ev * loc_mean, f"{n_ev} x {loc_mean * 1e6:.2f} us"),
        ("call + setup (integrate with max_steps=0)", t_setup, ""),
    ]
    est = sum(v for name, v, _ in parts if not name.startswith("  "))
    print(f"\n{'estimated breakdown of one launch':52s} {'us':>8} {'share':>6}")
    for name, v, how in parts:
        print(f"{name:52s} {v * 1e6:8.1f} {v / t_total:6.1%}  {how}")
    print(f"{'sum of the parts':52s} {est * 1e6:8.1f} {est / t_total:6.1%}")
    print(f"{'measured total':52s} {t_total * 1e6:8.1f} {1:6.1%}")
    # integrate counts 6 f-evals per Rodas4 step (f0 included; the step itself calls
    # evaluate 5 times), 6 per Jacobian, 2 per accepted step, 20 per dense guess
    f_steps = 6 * (n_acc + n_rej) + 6 * n_jac + 2 * n_acc
    print(f"\nf-evals: {nfev} counted by integrate; steps {6 * (n_acc + n_rej)}, Jacobians "
          f"{6 * n_jac}, per-step {2 * n_acc} -> {nfev - f_steps} for event location "
          f"(and counting conventions)")
    print(f"evaluate calls x evaluate cost: {nfev} x {c_eval * 1e9:.0f} ns = "
          f"{nfev * c_eval * 1e6:.0f} us ({nfev * c_eval / t_total:.0%} of the total)")
    print(f"to reach 50 us at {c_eval * 1e9:.0f} ns per evaluate: at most "
          f"{50e-6 / c_eval:.0f} evaluates per launch, or {50e-6 / t_total * nfev:.0f} "
          f"f-evals at the present total cost per f-eval")
    if "--rodas4-only" not in sys.argv:
        default_path(p, paper, s)


if __name__ == "__main__":
    main()
