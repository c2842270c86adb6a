"""Independent references for the lab's nonlinear physics (issue 21), computed with SciPy.

For each case below the equations of motion are written here from Newton's law on each body,
with gravity and the static preloads written out (not from the lab's matrices or its element
laws), integrated with `scipy.integrate.solve_ivp` twice, DOP853 and Radau, at rtol 1e-11 /
atol 1e-13, and the two answers compared. The DOP853 answer is stored as
tests/reference/nonlinear/CASE.json with its provenance; tests/suite/nonlinear_reference.rs
runs the lab on the same model file and road and compares (the tests do not need Python).

Conventions (those of docs/model-format.md): z up, measured from the static equilibrium under
gravity g = 9.81 m/s^2; pitch nose up; a point at x on the body moves by z + x*theta; the
deflection of an element from P to Q is d = z_P - z_Q (extension positive), and its tension
(spring k*d, damper c*d') pulls P down and Q up, on top of its static preload.

Every law is piecewise smooth. The integration is hybrid: a mode (one sign per switching
function) fixes the branch of every law, the right-hand side of a mode is smooth (each branch
extended beyond its boundary), and a terminal event at each switching function in the
direction that leaves the current sign ends the step there; the mode flips and the
integration restarts from that point. So no step straddles a kink or a contact, and the
solution keeps the method's accuracy. The switching functions:
  - tyre:   total compression  delta = delta_static + r - z_wheel     (lift_off / touch_down)
  - stop:   penetration p = -d - gap_c (compression), d - gap_r (rebound) (stop_contact /
            stop_release), and the stop's force k p + c p' (it cannot pull: a kink, not reported)
  - damper: the deflection rate d' (rebound / compression coefficients)
  - semi-active: v_b, v_r = v_b - v_w, and the clip boundaries f - c_min v_r, f - c_max v_r
    with f the unclipped force (c_sky v_b, or -c_gnd v_w)
Road inputs (src/road/mod.rs): step `height` for t >= at; bump h (1 - cos(2 pi s / L)) / 2 for
s = speed (t - at) in [0, L], a wheel at x seeing it (x_max - x)/speed later; sine
A sin(2 pi f (t - at)) for t >= at. Their edges are breakpoints of the integration too.

Run: python3 scripts/nonlinear_reference.py [CASE ...]   (needs numpy and scipy:
`pip install numpy scipy`); it writes tests/reference/nonlinear/*.json and prints each case's
DOP853-Radau differences and events. Not part of the test suite.
"""
import datetime
import json
import math
import os
import platform
import re
import sys

import numpy as np
import scipy
from scipy.integrate import solve_ivp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "tests", "reference", "nonlinear")
G = 9.81
RTOL, ATOL = 1e-11, 1e-13
TAU = 2.0 * math.pi


# ------------------------------------------------------------------ road profiles (as the lab)

class Step:
    def __init__(self, height, at):
        self.h, self.at = height, at

    def value(self, t, piece):
        return self.h if piece >= 1 else 0.0

    def edges(self):
        return [self.at]

    def piece(self, t):
        return 1 if t > self.at else 0


class Bump:
    def __init__(self, height, length, speed, at):
        self.h, self.L, self.v, self.at = height, length, speed, at

    def value(self, t, piece):
        # piece 1: on the bump (the cosine, extended smoothly beyond its ends if asked)
        if piece != 1:
            return 0.0
        s = self.v * (t - self.at)
        return self.h * 0.5 * (1.0 - math.cos(TAU * s / self.L))

    def edges(self):
        return [self.at, self.at + self.L / self.v]

    def piece(self, t):
        a, b = self.edges()
        return 1 if a < t < b else (0 if t <= a else 2)


class Sine:
    def __init__(self, amplitude, freq, at):
        self.a, self.f, self.at = amplitude, freq, at

    def value(self, t, piece):
        return self.a * math.sin(TAU * self.f * (t - self.at)) if piece >= 1 else 0.0

    def edges(self):
        return [self.at]

    def piece(self, t):
        return 1 if t > self.at else 0


class Zero:
    """No road (an input a targeted profile does not reach)."""

    def value(self, t, piece):
        return 0.0

    def edges(self):
        return []

    def piece(self, t):
        return 0


class Delayed:
    """A profile seen `delay` s later (a rear wheel)."""

    def __init__(self, profile, delay):
        self.p, self.d = profile, delay

    def value(self, t, piece):
        return self.p.value(t - self.d, piece)

    def edges(self):
        return [e + self.d for e in self.p.edges()]

    def piece(self, t):
        return self.p.piece(t - self.d)


def parse_road(spec):
    kind, args = spec.split(":", 1)
    kv = {k: float(v) for k, v in (a.split("=") for a in args.split(","))}
    if kind == "step":
        return Step(kv["height"], kv.get("at", 0.0))
    if kind == "bump":
        return Bump(kv["height"], kv.get("length", 0.5), kv.get("speed", 10.0), kv.get("at", 0.0))
    if kind == "sine":
        return Sine(kv["amplitude"], kv["freq"], kv.get("at", 0.0))
    raise ValueError(spec)


# ------------------------------------------------------------------ element laws (by mode)

def stop_push(p, pdot, k, c, s_p, s_w):
    """A stop's push along its penetration p (> 0 inside), N: k p + c p' while penetrating
    (mode s_p = +1) and pushing (s_w = +1: k p + c p' > 0), else 0."""
    return k * p + c * pdot if (s_p > 0 and s_w > 0) else 0.0


def semi_active_force(law, gain, v_b, v_w, c_min, c_max, s):
    """Tension of a semi-active damper (Karnopp's clipped laws) in the mode s = (sign of v_own,
    sign of v_r, sign of f - c_min v_r, sign of f - c_max v_r): c v_r with
    c = clip(f / v_r, c_min, c_max) where the law is dissipative, else c_min."""
    v_r = v_b - v_w
    f = gain * v_b if law == "skyhook" else -gain * v_w
    s_own, s_r, s_lo, s_hi = s
    # skyhook acts where v_b v_r > 0, groundhook where v_w v_r < 0
    active = (s_own == s_r) if law == "skyhook" else (s_own != s_r)
    if not active:
        return c_min * v_r
    # f / v_r > c_min  <=>  (f - c_min v_r) / v_r > 0  <=>  sign(f - c_min v_r) = sign(v_r)
    if s_lo != s_r:
        return c_min * v_r
    if s_hi == s_r:
        return c_max * v_r
    return f


def semi_active_switches(law, gain, v_b, v_w, c_min, c_max):
    v_r = v_b - v_w
    f = gain * v_b if law == "skyhook" else -gain * v_w
    v_own = v_b if law == "skyhook" else v_w
    return [v_own, v_r, f - c_min * v_r, f - c_max * v_r]


# ------------------------------------------------------------------ the quarter car

class QuarterCar:
    """Body ms on the suspension (spring k, damper, optional stop), wheel mu on a tyre kt that
    can only push. y = [z_s, z_u, v_s, v_u] from static equilibrium."""

    def __init__(self, road, ms=290.0, mu=60.0, k=16812.0, c=1000.0, kt=190000.0,
                 damper=None, stop=None):
        self.ms, self.mu, self.k, self.c, self.kt = ms, mu, k, c, kt
        self.road = road
        # statics: the spring carries the body, the tyre carries both
        self.P_spring = ms * G
        self.F_tyre = (ms + mu) * G
        self.delta_static = self.F_tyre / kt
        self.damper = damper or ("linear",)
        self.stop = stop  # dict(gap_c, k, c) or None
        names = [("tyre", "delta")]
        if self.stop is not None:
            names += [("bump_stop", "p"), ("bump_stop", "w")]
        kind = self.damper[0]
        if kind == "asymmetric":
            names += [("damper", "v")]
        elif kind in ("skyhook", "groundhook"):
            names += [("damper", "own"), ("damper", "v_r"), ("damper", "lo"), ("damper", "hi")]
        self.names = names
        self.outputs = ["body", "wheel"]
        self.inputs = [road]

    def _parts(self, t, y, pieces):
        zs, zu, vs, vu = y
        r = self.road.value(t, pieces[0])
        d, dd = zs - zu, vs - vu  # suspension extension and its rate
        return zs, zu, vs, vu, r, d, dd

    def switches(self, t, y, pieces):
        zs, zu, vs, vu, r, d, dd = self._parts(t, y, pieces)
        g = [self.delta_static + r - zu]
        if self.stop is not None:
            p = -d - self.stop["gap_c"]
            g += [p, self.stop["k"] * p + self.stop["c"] * (-dd)]
        kind = self.damper[0]
        if kind == "asymmetric":
            g += [dd]
        elif kind in ("skyhook", "groundhook"):
            _, gain, c_min, c_max = self.damper
            g += semi_active_switches(kind, gain, vs, vu, c_min, c_max)
        return g

    def rhs(self, t, y, pieces, mode):
        zs, zu, vs, vu, r, d, dd = self._parts(t, y, pieces)
        i = 1
        # the tyre: compression delta, contact force N = kt delta while in contact
        delta = self.delta_static + r - zu
        N = self.kt * delta if mode[0] > 0 else 0.0
        push = 0.0
        if self.stop is not None:
            p = -d - self.stop["gap_c"]
            push = stop_push(p, -dd, self.stop["k"], self.stop["c"], mode[1], mode[2])
            i = 3
        kind = self.damper[0]
        if kind == "linear":
            Fd = self.c * dd
        elif kind == "asymmetric":
            _, c_reb, c_comp = self.damper
            Fd = (c_reb if mode[i] > 0 else c_comp) * dd
        else:
            _, gain, c_min, c_max = self.damper
            Fd = semi_active_force(kind, gain, vs, vu, c_min, c_max, mode[i:i + 4])
        Fs = self.k * d  # spring tension beyond the preload
        # Newton: body (gravity down, preload up, spring and damper tension down, stop up),
        # wheel (gravity and the preload down, tensions up, stop down, the road's push up)
        a_s = (-self.ms * G + self.P_spring - Fs - Fd + push) / self.ms
        a_u = (-self.mu * G - self.P_spring + Fs + Fd - push + N) / self.mu
        return [vs, vu, a_s, a_u]

    def output(self, y):
        return [y[0], y[1]]

    def y0(self):
        return np.zeros(4)


# ------------------------------------------------------------------ the half car (pitch plane)

class HalfCar:
    """models/half-car.toml: body ms, J (heave z, pitch th), points front at x = l1, rear at
    x = -l2 over wheels mf, mr; springs kf, kr and dampers c at both axles, tyres ktf, ktr
    (only push); a stop at the front suspension. y = [z, th, zf, zr, z', th', zf', zr']."""

    def __init__(self, road, stop, front_only=False, ms=600.0, J=730.0, mf=45.0, mr=45.0, l1=1.29, l2=1.26,
                 kf=18000.0, kr=18000.0, ktf=180000.0, ktr=180000.0, c=1500.0):
        self.__dict__.update(ms=ms, J=J, mf=mf, mr=mr, l1=l1, l2=l2, kf=kf, kr=kr,
                             ktf=ktf, ktr=ktr, c=c)
        self.stop = stop  # dict(gap_c, gap_r, k, c)
        speed = road.v if isinstance(road, Bump) else None
        delay = (l1 + l2) / speed if speed else 0.0
        self.inputs = [road, Zero() if front_only else Delayed(road, delay)]
        # statics (moments about the CG): the springs carry the body, the tyres body + wheel
        self.Pf = ms * G * l2 / (l1 + l2)
        self.Pr = ms * G * l1 / (l1 + l2)
        self.Ff = self.Pf + mf * G
        self.Fr = self.Pr + mr * G
        self.df_static = self.Ff / ktf
        self.dr_static = self.Fr / ktr
        self.names = [("front_tyre", "delta"), ("rear_tyre", "delta"),
                      ("front_stop", "p"), ("front_stop", "w"),
                      ("front_stop", "p_r"), ("front_stop", "w_r")]
        self.outputs = ["heave", "pitch", "front_wheel", "rear_wheel"]

    def _kin(self, t, y, pieces):
        z, th, zf, zr, vz, vth, vf, vr = y
        rf = self.inputs[0].value(t, pieces[0])
        rr = self.inputs[1].value(t, pieces[1])
        df = z + self.l1 * th - zf  # front suspension extension
        dr = z - self.l2 * th - zr
        ddf = vz + self.l1 * vth - vf
        ddr = vz - self.l2 * vth - vr
        return z, th, zf, zr, vz, vth, vf, vr, rf, rr, df, dr, ddf, ddr

    def switches(self, t, y, pieces):
        z, th, zf, zr, vz, vth, vf, vr, rf, rr, df, dr, ddf, ddr = self._kin(t, y, pieces)
        s = self.stop
        p, pr = -df - s["gap_c"], df - s["gap_r"]
        return [self.df_static + rf - zf, self.dr_static + rr - zr,
                p, s["k"] * p + s["c"] * (-ddf), pr, s["k"] * pr + s["c"] * ddf]

    def rhs(self, t, y, pieces, mode):
        z, th, zf, zr, vz, vth, vf, vr, rf, rr, df, dr, ddf, ddr = self._kin(t, y, pieces)
        s = self.stop
        Nf = self.ktf * (self.df_static + rf - zf) if mode[0] > 0 else 0.0
        Nr = self.ktr * (self.dr_static + rr - zr) if mode[1] > 0 else 0.0
        push_c = stop_push(-df - s["gap_c"], -ddf, s["k"], s["c"], mode[2], mode[3])
        pull_r = stop_push(df - s["gap_r"], ddf, s["k"], s["c"], mode[4], mode[5])
        # the vertical force each suspension puts on the body at its point (up positive),
        # beyond the preloads: -tension, + the stop's push in compression, - its pull in rebound
        Ff = -self.kf * df - self.c * ddf + push_c - pull_r
        Fr = -self.kr * dr - self.c * ddr
        a_z = (-self.ms * G + self.Pf + self.Pr + Ff + Fr) / self.ms
        # moments about the CG: the preloads' cancel (Pf l1 = Pr l2)
        a_th = (self.Pf * self.l1 - self.Pr * self.l2 + Ff * self.l1 - Fr * self.l2) / self.J
        a_f = (-self.mf * G - self.Pf - Ff + Nf) / self.mf
        a_r = (-self.mr * G - self.Pr - Fr + Nr) / self.mr
        return [vz, vth, vf, vr, a_z, a_th, a_f, a_r]

    def output(self, y):
        return [y[0], y[1], y[2], y[3]]

    def y0(self):
        return np.zeros(8)


# ------------------------------------------------------------------ hybrid integration

REPORT = {"delta": ("touch_down", "lift_off"), "p": ("stop_contact", "stop_release"),
          "p_r": ("stop_contact", "stop_release")}


def integrate(sys_, t_end, dt, method, rtol=RTOL, atol=ATOL):
    """Samples at k dt (k = 0..N) of the outputs, the reportable events [(t, element, kind)]
    and the count of every located switching point."""
    n = int(round(t_end / dt))
    ts = np.arange(n + 1) * dt
    out = np.zeros((len(sys_.outputs), n + 1))
    edges = sorted({e for inp in sys_.inputs for e in inp.edges() if 0.0 < e < t_end})
    bounds = [0.0] + edges + [t_end]
    y = sys_.y0()
    # the statics: at rest on a flat road (every element in its static mode) nothing moves
    rest = sys_.rhs(0.0, y, [0] * len(sys_.inputs), [1 if g >= 0 else -1 for g in
                                                     sys_.switches(0.0, y, [0] * len(sys_.inputs))])
    if max(abs(a) for a in rest) > 1e-12:
        raise RuntimeError(f"not at equilibrium at rest: {rest}")
    # before the first input edge the car rests at equilibrium: the state is exactly 0
    first = 0
    while first + 1 < len(bounds) and all(
            inp.value(0.5 * (bounds[first] + bounds[first + 1]),
                      inp.piece(0.5 * (bounds[first] + bounds[first + 1]))) == 0.0
            for inp in sys_.inputs) and first + 1 < len(bounds) - 1:
        first += 1
    t = bounds[first]
    mode = None
    events, located = [], 0
    for b in range(first, len(bounds) - 1):
        a_, b_ = bounds[b], bounds[b + 1]
        mid = 0.5 * (a_ + b_)
        pieces = [inp.piece(mid) for inp in sys_.inputs]
        g = sys_.switches(t, y, pieces)
        if mode is None:
            mode = [1 if gi >= 0 else -1 for gi in g]
        else:
            # an input jump (a step) may put a switching function beyond its boundary at once
            for i, gi in enumerate(g):
                if gi * mode[i] < 0 and abs(gi) > 1e-9:
                    mode[i] = -mode[i]
                    report(sys_, i, mode[i], t, events)
        restarts_here = 0
        while t < b_:
            evs = []
            for i in range(len(g)):
                def ev(tt, yy, i=i):
                    return sys_.switches(tt, yy, pieces)[i]
                ev.terminal = True
                ev.direction = -mode[i]  # leaving the current sign
                evs.append(ev)
            m = list(mode)
            sol = solve_ivp(lambda tt, yy: sys_.rhs(tt, yy, pieces, m), (t, b_), y,
                            method=method, rtol=rtol, atol=atol, events=evs,
                            dense_output=True)
            if sol.status < 0:
                raise RuntimeError(sol.message)
            t1 = sol.t[-1]
            sel = (ts >= t - 1e-12) & (ts <= t1 + 1e-12)
            if sel.any():
                vals = sol.sol(np.clip(ts[sel], t, t1))
                out[:, sel] = np.array([sys_.output(vals[:, j]) for j in range(vals.shape[1])]).T
            y = sol.y[:, -1].copy()
            if sol.status == 1:
                fired = [i for i, te in enumerate(sol.t_events)
                         if len(te) and abs(te[-1] - t1) <= 1e-13 * max(1.0, t1)]
                for i in fired:
                    mode[i] = -mode[i]
                    located += 1
                    report(sys_, i, mode[i], t1, events)
                restarts_here = restarts_here + 1 if t1 == t else 0
                if restarts_here > 8:
                    raise RuntimeError(f"chattering at t = {t1}")
            t = t1
    # samples before the first edge: at rest
    return ts, out, events, located


def brute_force(sys_, t_end, dt, rtol=1e-12, atol=1e-14):
    """The check of the hybrid machinery: no events, every law's branch taken from the state
    at each call (the right-hand side as a student writes it, max(0, ...) and all), DOP853 at
    rtol 1e-12 split only at the road's edges. Its error control alone has to resolve the
    kinks, so it is less accurate and slower, but it shares no mode bookkeeping."""
    n = int(round(t_end / dt))
    ts = np.arange(n + 1) * dt
    out = np.zeros((len(sys_.outputs), n + 1))
    edges = sorted({e for inp in sys_.inputs for e in inp.edges() if 0.0 < e < t_end})
    bounds = [0.0] + edges + [t_end]
    y = sys_.y0()
    for a_, b_ in zip(bounds[:-1], bounds[1:]):
        pieces = [inp.piece(0.5 * (a_ + b_)) for inp in sys_.inputs]
        if a_ == 0.0 and all(inp.value(0.5 * b_, p) == 0.0 for inp, p in zip(sys_.inputs, pieces)):
            continue  # at rest before the first edge

        def f(tt, yy):
            mode = [1 if g >= 0 else -1 for g in sys_.switches(tt, yy, pieces)]
            return sys_.rhs(tt, yy, pieces, mode)
        sol = solve_ivp(f, (a_, b_), y, method="DOP853", rtol=rtol, atol=atol,
                        dense_output=True)
        sel = (ts >= a_ - 1e-12) & (ts <= b_ + 1e-12)
        vals = sol.sol(np.clip(ts[sel], a_, b_))
        out[:, sel] = np.array([sys_.output(vals[:, j]) for j in range(vals.shape[1])]).T
        y = sol.y[:, -1].copy()
    return out


def report(sys_, i, new_sign, t, events):
    elem, what = sys_.names[i]
    if what in REPORT:
        up, down = REPORT[what]
        events.append((t, elem, up if new_sign > 0 else down))


# ------------------------------------------------------------------ the cases

def bump_stop():
    # a realistic 80 mm free travel in compression; an elastomer stop of 100 kN/m, undamped
    return dict(gap_c=0.08, k=100000.0, c=0.0)


CASES = {
    "quarter_car_lift_off": dict(
        model="tests/models/nonlinear/quarter_car.toml",
        road="bump:height=0.05,length=0.5,speed=10,at=0.5", t_end=2.0,
        about="the thesis quarter car on the lessons' 5 cm bump at 10 m/s: the tyre unloads "
              "beyond its static load and the wheel leaves the road",
        make=lambda road: QuarterCar(road)),
    "quarter_car_bump_stop": dict(
        model="tests/models/nonlinear/quarter_car_bump_stop.toml",
        road="step:height=0.1,at=0.5", t_end=2.0,
        about="the quarter car with a bump stop (compression_gap 0.08 m, k 100000 N/m, c 0) "
              "on a 0.1 m step up",
        make=lambda road: QuarterCar(road, stop=bump_stop())),
    "quarter_car_asymmetric_damper": dict(
        model="tests/models/nonlinear/quarter_car_asymmetric_damper.toml",
        road="sine:amplitude=0.02,freq=1.5,at=0", t_end=5.0,
        about="the quarter car with a damper of 1500 N s/m in rebound and 500 in compression "
              "(average 1000) on a 2 cm sine road at 1.5 Hz: the body's mean position drops "
              "(jacking)",
        make=lambda road: QuarterCar(road, damper=("asymmetric", 1500.0, 500.0))),
    "quarter_car_skyhook": dict(
        model="tests/models/nonlinear/quarter_car_semi_active.toml",
        road="bump:height=0.05,length=2,speed=10,at=0.5", t_end=2.0,
        controller="skyhook:damper=damper,c_sky=2500",
        about="Karnopp's clipped skyhook (c_sky 2500, c in [300, 4000] N s/m) on a 5 cm, "
              "2 m bump at 10 m/s",
        make=lambda road: QuarterCar(road, damper=("skyhook", 2500.0, 300.0, 4000.0))),
    "quarter_car_groundhook": dict(
        model="tests/models/nonlinear/quarter_car_semi_active.toml",
        road="bump:height=0.05,length=2,speed=10,at=0.5", t_end=2.0,
        controller="groundhook:damper=damper,c_gnd=2500",
        about="the clipped groundhook (c_gnd 2500, c in [300, 4000] N s/m) on the same bump",
        make=lambda road: QuarterCar(road, damper=("groundhook", 2500.0, 300.0, 4000.0))),
    "half_car_front_stop": dict(
        model="tests/models/nonlinear/half_car_front_stop.toml",
        road="bump:height=0.1,length=1,speed=10,at=0.2", t_end=3.0,
        about="the half car (models/half-car.toml values) with a front stop (compression_gap "
              "0.05 m, rebound_gap 0.06 m, k 80000 N/m, c 400 N s/m) on a 10 cm, 1 m bump at "
              "10 m/s (the rear wheel 0.255 s later)",
        make=lambda road: HalfCar(road, stop=dict(gap_c=0.05, gap_r=0.06, k=80000.0, c=400.0))),
}


def run_case(name, spec, dt=1e-3):
    road = parse_road(spec["road"])
    sys_ = spec["make"](road)
    ts, dop, ev_d, n_d = integrate(sys_, spec["t_end"], dt, "DOP853")
    _, rad, ev_r, n_r = integrate(sys_, spec["t_end"], dt, "Radau")
    diff = float(np.max(np.abs(dop - rad)))
    brute = float(np.max(np.abs(dop - brute_force(sys_, spec["t_end"], dt))))
    if [(e[1], e[2]) for e in ev_d] != [(e[1], e[2]) for e in ev_r]:
        raise RuntimeError(f"{name}: DOP853 and Radau events differ: {ev_d} vs {ev_r}")
    ev_diff = max([abs(a[0] - b[0]) for a, b in zip(ev_d, ev_r)], default=0.0)
    print(f"{name}: max |DOP853 - Radau| = {diff:.3e} m, events {len(ev_d)} "
          f"(max time difference {ev_diff:.3e} s), switching points located {n_d} / {n_r}; "
          f"max |hybrid - brute force (no events, rtol 1e-12)| = {brute:.3e} m")
    for e in ev_d:
        print(f"    {e[0]:.9f} s  {e[1]}  {e[2]}")
    summary = {}
    for j, o in enumerate(sys_.outputs):
        summary[o] = {"max": float(dop[j].max()), "min": float(dop[j].min()),
                      "mean_last_2s": float(dop[j][ts >= spec["t_end"] - 2.0].mean())}
    print("    " + ", ".join(f"{o}: max {v['max']:.6f} min {v['min']:.6f} "
                             f"mean(last 2 s) {v['mean_last_2s']:.6e}"
                             for o, v in summary.items()))
    doc = {
        "case": name,
        "about": spec["about"],
        "provenance": {
            "script": "scripts/nonlinear_reference.py",
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "date": datetime.date.today().isoformat(),
            "method": "scipy.integrate.solve_ivp DOP853 (stored); Radau (check)",
            "rtol": RTOL,
            "atol": ATOL,
            "switching": "hybrid: terminal events at every contact, stop, damper kink and "
                         "semi-active switch, restarted (no step straddles one)",
            "max_abs_diff_dop853_radau": diff,
            "max_event_time_diff_dop853_radau_s": ev_diff,
            "switching_points_located": n_d,
            "max_abs_diff_brute_force_no_events_rtol_1e-12": brute,
        },
        "model": spec["model"],
        "road": spec["road"],
        "controller": spec.get("controller"),
        "gravity": G,
        "dt": dt,
        "t_end": spec["t_end"],
        "samples": "t_k = k dt, k = 0 .. t_end/dt; displacements from static equilibrium "
                   "(m; pitch rad)",
        "outputs": {o: [float(v) for v in dop[j]] for j, o in enumerate(sys_.outputs)},
        "events": [{"t": e[0], "element": e[1], "kind": e[2]} for e in ev_d],
        "summary": summary,
    }
    os.makedirs(OUT, exist_ok=True)
    text = json.dumps(doc, indent=1)
    # one line per sample list (the files stay readable and diffable)
    text = re.sub(r"\[\s+([^\[\]{}]*?)\s+\]",
                  lambda m: "[" + " ".join(m.group(1).split()) + "]", text)
    with open(os.path.join(OUT, name + ".json"), "w") as fh:
        fh.write(text + "\n")


def self_check():
    """The equations against an independent linear answer: with the tyre in contact throughout
    (a 1 cm step up, below the 3.4 cm lift-off threshold) the quarter car is linear, and its
    body must follow the exact (expm) step response of tests/reference/values.md, "Quarter car:
    step response (road step 0.05 m)", scaled by 0.01 / 0.05."""
    exact = {0.1: 0.02378354013879837, 0.25: 0.06504406504768398, 0.5: 0.0698527976883738,
             1.0: 0.044757975404124066, 2.0: 0.05125543586471226}
    sys_ = QuarterCar(parse_road("step:height=0.01,at=0"))
    ts, out, events, _ = integrate(sys_, 2.0, 1e-3, "DOP853")
    err = max(abs(out[0][int(round(t / 1e-3))] - 0.2 * v) for t, v in exact.items())
    print(f"self-check: linear quarter car, 1 cm step: max |body - exact| = {err:.3e} m, "
          f"events {events}")
    if err > 1e-9 or events:
        raise RuntimeError("the quarter car's equations do not reproduce the linear model")
    # the half car likewise: "Half car: step response of front_body to a unit step on
    # `front`" at c = 1500 N s/m, scaled to a 1 cm step (the stop's gaps not reached)
    exact = {0.25: 1.3664355944602349, 0.5: 1.1612273162662317, 1.0: 1.002406813374959,
             2.0: 1.0045720788410166}
    sys_ = HalfCar(parse_road("step:height=0.01,at=0"),
                   stop=dict(gap_c=0.05, gap_r=0.06, k=80000.0, c=400.0), front_only=True)
    ts, out, events, _ = integrate(sys_, 2.0, 1e-3, "DOP853")
    front_body = out[0] + sys_.l1 * out[1]
    err = max(abs(front_body[int(round(t / 1e-3))] - 0.01 * v) for t, v in exact.items())
    print(f"self-check: linear half car, 1 cm step on the front: max |front_body - exact| = "
          f"{err:.3e} m, events {events}")
    if err > 1e-9 or events:
        raise RuntimeError("the half car's equations do not reproduce the linear model")


def main(argv):
    self_check()
    names = argv or list(CASES)
    for n in names:
        run_case(n, CASES[n])


if __name__ == "__main__":
    main(sys.argv[1:])
