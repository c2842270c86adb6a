//! Nonlinear physics: the element laws of [`crate::mechanics::nonlinear`] integrated with
//! every switching point located (tyre contact, stops, damper kinks, semi-active switches),
//! in the linear model's coordinates and from its initial state.
//!
//! The state is the linear model's, `x = [q; x₂]` with `x₂ = q' − G r`, `G = M⁻¹C_r`
//! ([`StateSpace::from_mechanics`]), so that the two physics start from the same state and
//! their samples compare one to one. Then `q' = x₂ + G r` and
//!
//! `M q'' = − Σ T_sᵀ f_s(δ_s) − Σ T_dᵀ f_d(δ̇_d) + Σ T_Pᵀ (N − F_static) + Σ T_bᵀ f_b`,
//! `x₂' = q'' − G ṙ`,
//!
//! with `δ = T q`, `δ̇ = T q'`, the tyre's total compression `δ_c = δ_static + r − T_P q`,
//! `δ̇_c = ṙ − T_P q'` and `N = max(0, k δ_c + c δ̇_c)` while `δ_c > 0`, else 0. With every
//! law linear and every tyre on the road this is the linear model term by term. The road
//! velocity `ṙ` is needed only when a tyre is damped (`C_r ≠ 0`): while the tyre is in contact
//! its `c ṙ` cancels against `G ṙ`, airborne it does not. It is taken from the road profile by
//! a central difference over ±[`ROAD_RATE_STEP`] (one-sided, second order, next to a road
//! breakpoint), which is exact to ~1e-9 m/s on the lab's roads.
//!
//! Switching functions (located by [`crate::solve::EventSolver`]): each tyre's `δ_c`, and for
//! a damped tyre `k δ_c + c δ̇_c`; each stop's penetrations (and `k p + c ṗ` when damped);
//! each damper's `δ̇` when asymmetric, `δ̇ − v_k` at each knot of its curve; each spring
//! curve's `δ − δ_k`; a semi-active law's four ([`crate::control::SemiActiveLaw::switches`]).
//! Only the tyres' and the stops' crossings are reported (`lift_off`, `touch_down`,
//! `stop_contact`, `stop_release`).
//!
//! Methods: rk45 (rtol [`NONLINEAR_RTOL`], atol [`NONLINEAR_ATOL`]), rk4, euler; `exact` is
//! refused. Controllers: a semi-active law (`skyhook:`/`groundhook:`) on a damper with a range
//! `c_min..c_max` (its mean `|F·v|` is [`Series::power`]); PID and LQR are refused with a
//! message (they run in linear physics). A random road starts from the linear model's
//! stationary state; metrics skip [`NONLINEAR_RUN_IN_S`].
//!
//! Outputs: `y = row.q·q + row.v·q' + row.a·q'' + row.r·r + row.ṙ·ṙ + row.offset
//! + Σ w_e (F_e,nl − F_e,lin)` (the raw [`crate::model::OutputRow`]s; forces tension
//! positive: a tyre's `force` is `F_static − N`, a stop's `−f_b`).

use super::*;
use crate::control::{Controller, SemiActiveLaw};
use crate::mechanics::nonlinear::{Curve, Nonlinear};
use crate::model::{ElementForce, OutputRow};
use crate::solve::{EventSolver, SwitchedRun};
use std::cell::RefCell;

/// rk45's relative tolerance in nonlinear physics (the linear path's default is 1e-6): tight
/// enough that the solution agrees with SciPy's DOP853/Radau references to 1e-6 m and with
/// the exact linear solution to 1e-8 m.
pub const NONLINEAR_RTOL: f64 = 1e-9;
/// rk45's absolute tolerance in nonlinear physics (m, rad, m/s).
pub const NONLINEAR_ATOL: f64 = 1e-11;

/// The run-in a metric of a nonlinear run on a random road skips, s: the run starts from the
/// linear model's stationary state, and where the nonlinear mean differs (an asymmetric
/// damper's jacking) the first second is a transient.
pub const NONLINEAR_RUN_IN_S: f64 = 1.0;

/// The half-width of the road's central difference for `ṙ`, s.
pub const ROAD_RATE_STEP: f64 = 1e-6;

/// What a switching function watches (index into the law lists).
#[derive(Debug, Clone, Copy)]
enum Watch {
    /// `δ_c` of tyre i: its crossings are lift-off and touch-down.
    Contact(usize),
    /// `k δ_c + c δ̇_c` of a damped tyre.
    ContactForce(usize),
    /// Penetration in compression of stop i: stop contact and release.
    StopCompression(usize),
    StopRebound(usize),
    /// `k p + c ṗ` of a damped stop, compression (`true`) or rebound.
    StopForce(usize, bool),
    /// `δ̇` of an asymmetric damper.
    DamperRate(usize),
    /// `δ̇ − v` at a knot of a damper curve.
    DamperKnot(usize, f64),
    /// `δ − d` at a knot of a spring curve.
    SpringKnot(usize, f64),
    /// The semi-active law's j-th function.
    SemiActive(usize),
}

/// The watch indices each law's branch is read from.
#[derive(Debug, Clone, Default)]
struct Branches {
    /// Per tyre: its contact watch and, damped, its force watch.
    tyres: Vec<(usize, Option<usize>)>,
    /// Per stop: (compression, its force watch), then (rebound, its force watch).
    stops: Vec<(usize, Option<usize>, Option<Side>)>,
    /// Per damper: its rate watch, or its knots' first watch and count.
    dampers: Vec<DamperBranch>,
    /// Per spring: its knots' first watch and count.
    springs: Vec<Option<(usize, usize)>>,
    /// The semi-active law's first watch (four).
    semi: usize,
}

/// A contact's watch and, when the contact is damped, the watch of its force's sign.
type Side = (usize, Option<usize>);

#[derive(Debug, Clone, Copy)]
enum DamperBranch {
    Linear,
    Rate(usize),
    Knots(usize, usize),
    Semi,
}

/// `a·b` over slices (the laws' rows are short: a tight loop, no generic dispatch).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `y += a·x` over slices.
#[inline]
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// The value on segment `seg` of a piecewise-linear curve (`seg` = how many interior knots
/// lie below `x`), extended by the segment's line.
fn curve_on(c: &Curve, seg: usize, x: f64) -> f64 {
    let p = &c.points;
    if p.len() < 2 {
        return 0.0;
    }
    let j = seg.min(p.len() - 2);
    let ((x0, y0), (x1, y1)) = (p[j], p[j + 1]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

/// A semi-active damper: its index, law and range.
#[derive(Debug, Clone, Copy)]
struct Semi {
    damper: usize,
    law: SemiActiveLaw,
    c_min: f64,
    c_max: f64,
}

/// Scratch of one right-hand side evaluation (no allocation per call).
struct Scratch {
    /// Inputs `w = [r; u]`.
    w: DVector<f64>,
    /// Road rates `ṙ`.
    rd: Vec<f64>,
    wp: DVector<f64>,
    wm: DVector<f64>,
    qd: DVector<f64>,
    f: DVector<f64>,
    qdd: DVector<f64>,
}

/// The nonlinear plant as the event solver sees it.
struct Plant<'a> {
    n: usize,
    nr: usize,
    laws: &'a Nonlinear,
    minv: DMatrix<f64>,
    /// `G = M⁻¹C_r` when some tyre is damped.
    g_cr: Option<DMatrix<f64>>,
    semi: Option<Semi>,
    watches: Vec<Watch>,
    /// Which watches each law's branch reads ([`Branches`]).
    branches: Branches,
    /// The side (`g > 0`) of each watch: the branch every law evaluates
    /// ([`solve::Switched::set_sides`]).
    sides: RefCell<Vec<bool>>,
    input: &'a dyn Fn(f64, &mut DVector<f64>),
    /// The times the solver splits at (rk45: every road breakpoint; rk4, euler: the jumps).
    jumps: Vec<f64>,
    /// The road's breakpoints, sorted (the road rate is one-sided next to them).
    breaks: Vec<f64>,
    scratch: RefCell<Scratch>,
    /// Each tyre's `δ_static = F_static / k`, m (once, not a division per evaluation).
    static_compression: Vec<f64>,
}

/// One evaluation's element quantities, for the outputs and the power.
#[derive(Debug, Clone, Copy, Default)]
struct Eval {
    /// The semi-active damper's force and deflection rate.
    semi_fv: (f64, f64),
}

impl Plant<'_> {
    /// `r`, `ṙ` (when needed), `q'` and `q''` at `(t, x)` into the scratch, every law on the
    /// branch [`Plant::sides`] holds.
    fn eval(&self, t: f64, x: &DVector<f64>, s: &mut Scratch) -> Eval {
        let n = self.n;
        self.velocities(t, x, s);
        let sides = self.sides.borrow();
        let q = &x.as_slice()[..n];
        s.f.fill(0.0);
        for (i, sp) in self.laws.springs.iter().enumerate() {
            let d = dot(sp.t.as_slice(), q);
            let f = self.spring_force(i, d, &sides);
            axpy(s.f.as_mut_slice(), -f, sp.t.as_slice());
        }
        let mut ev = Eval::default();
        for (i, dl) in self.laws.dampers.iter().enumerate() {
            let v = dot(dl.t.as_slice(), s.qd.as_slice());
            let f = self.damper_force(i, v, &s.qd, &sides);
            if self.semi.is_some_and(|sa| sa.damper == i) {
                ev.semi_fv = (f, v);
            }
            axpy(s.f.as_mut_slice(), -f, dl.t.as_slice());
        }
        for (i, ty) in self.laws.tyres.iter().enumerate() {
            let (dc, dcd) = self.tyre_state(i, q, s);
            let nf = self.contact(i, dc, dcd, &sides);
            axpy(s.f.as_mut_slice(), nf - ty.static_load, ty.point.as_slice());
        }
        for (i, st) in self.laws.stops.iter().enumerate() {
            let (d, v) = (
                dot(st.t.as_slice(), q),
                dot(st.t.as_slice(), s.qd.as_slice()),
            );
            let fb = self.stop_force(i, d, v, &sides);
            if fb != 0.0 {
                axpy(s.f.as_mut_slice(), fb, st.t.as_slice());
            }
        }
        // q'' = M⁻¹ F (column-major, as the matrix is stored)
        let (m, f, qdd) = (self.minv.as_slice(), s.f.as_slice(), s.qdd.as_mut_slice());
        qdd.fill(0.0);
        for (j, fj) in f.iter().enumerate() {
            axpy(qdd, *fj, &m[j * n..(j + 1) * n]);
        }
        ev
    }

    /// `r` (and `ṙ` when some tyre is damped) and `q' = x₂ + G r` into the scratch.
    fn velocities(&self, t: f64, x: &DVector<f64>, s: &mut Scratch) {
        let n = self.n;
        (self.input)(t, &mut s.w);
        if let Some(g) = &self.g_cr {
            self.road_rate(t, s);
            for i in 0..n {
                let mut v = x[n + i];
                for j in 0..self.nr {
                    v += g[(i, j)] * s.w[j];
                }
                s.qd[i] = v;
            }
        } else {
            for i in 0..n {
                s.qd[i] = x[n + i];
            }
        }
    }

    /// Spring `i`'s force at deflection `d` on its branch, N.
    fn spring_force(&self, i: usize, d: f64, sides: &[bool]) -> f64 {
        let sp = &self.laws.springs[i];
        match (&sp.curve, self.branches.springs[i]) {
            (Some(c), Some((first, count))) => curve_on(
                c,
                sides[first..first + count].iter().filter(|b| **b).count(),
                d,
            ),
            _ => sp.force(d),
        }
    }

    /// Tyre `i`'s contact force `N` on its branch (in contact and, damped, pushing), N.
    fn contact(&self, i: usize, dc: f64, dcd: f64, sides: &[bool]) -> f64 {
        let ty = &self.laws.tyres[i];
        let (on, pushing) = self.branches.tyres[i];
        if !sides[on] || pushing.is_some_and(|p| !sides[p]) {
            0.0
        } else {
            ty.k * dc + ty.c * dcd
        }
    }

    /// Stop `i`'s push along its deflection on its branch (see [`crate::mechanics::nonlinear::StopLaw::force`]), N.
    fn stop_force(&self, i: usize, d: f64, v: f64, sides: &[bool]) -> f64 {
        let st = &self.laws.stops[i];
        let (comp, comp_push, reb) = self.branches.stops[i];
        let mut f = 0.0;
        if sides[comp] && comp_push.is_none_or(|p| sides[p]) {
            f += st.k * (-d - st.compression_gap) - st.c * v;
        }
        if let (Some((r, r_push)), Some(gap)) = (reb, st.rebound_gap) {
            if sides[r] && r_push.is_none_or(|p| sides[p]) {
                f -= st.k * (d - gap) + st.c * v;
            }
        }
        f
    }

    /// `δ_c`, `δ̇_c` of tyre `i` (`ṙ` only when some tyre is damped).
    fn tyre_state(&self, i: usize, q: &[f64], s: &Scratch) -> (f64, f64) {
        let ty = &self.laws.tyres[i];
        let dc = self.static_compression[i] + s.w[ty.road] - dot(ty.point.as_slice(), q);
        let dcd = if self.g_cr.is_some() {
            s.rd[ty.road] - dot(ty.point.as_slice(), s.qd.as_slice())
        } else {
            -dot(ty.point.as_slice(), s.qd.as_slice())
        };
        (dc, dcd)
    }

    /// The force of damper `i` at deflection rate `v` on its branch (`qd` for a semi-active
    /// law's ends), N.
    fn damper_force(&self, i: usize, v: f64, qd: &DVector<f64>, sides: &[bool]) -> f64 {
        let dl = &self.laws.dampers[i];
        match self.branches.dampers[i] {
            DamperBranch::Linear => dl.force(v),
            DamperBranch::Rate(w) => {
                if sides[w] {
                    dl.rebound * v
                } else {
                    dl.compression * v
                }
            }
            DamperBranch::Knots(first, count) => match &dl.curve {
                Some(c) => curve_on(
                    c,
                    sides[first..first + count].iter().filter(|b| **b).count(),
                    v,
                ),
                None => dl.force(v),
            },
            DamperBranch::Semi => match self.semi {
                Some(sa) => {
                    let m = &sides[self.branches.semi..self.branches.semi + 4];
                    let (vb, vw) = (
                        dot(dl.t_from.as_slice(), qd.as_slice()),
                        dot(dl.t_to.as_slice(), qd.as_slice()),
                    );
                    // the law's force where it is active and within the range (Karnopp):
                    // c_sky v_b, or −c_gnd v_w; the switches are [v_own, v_r, c > c_min,
                    // c > c_max] (semi_active::SemiActiveLaw::switches)
                    let (active, f) = match sa.law {
                        SemiActiveLaw::Skyhook { c_sky } => (m[0] == m[1], c_sky * vb),
                        SemiActiveLaw::Groundhook { c_gnd } => (m[0] != m[1], -c_gnd * vw),
                    };
                    if !active || !m[2] {
                        sa.c_min * v
                    } else if m[3] {
                        sa.c_max * v
                    } else {
                        f
                    }
                }
                None => dl.force(v),
            },
        }
    }

    /// `ṙ` at `t` into `s.rd`: the central difference over ±ε, or the one-sided second-order
    /// difference on the side of `t` next to a breakpoint within ε.
    fn road_rate(&self, t: f64, s: &mut Scratch) {
        let e = ROAD_RATE_STEP;
        let near = self
            .breaks
            .iter()
            .find(|&&b| (b - t).abs() < 2.0 * e)
            .copied();
        match near {
            Some(b) if t < b => {
                // backward: (3 r(t) − 4 r(t − ε) + r(t − 2ε)) / 2ε
                (self.input)(t - e, &mut s.wp);
                (self.input)(t - 2.0 * e, &mut s.wm);
                for j in 0..self.nr {
                    s.rd[j] = (3.0 * s.w[j] - 4.0 * s.wp[j] + s.wm[j]) / (2.0 * e);
                }
            }
            Some(_) => {
                (self.input)(t + e, &mut s.wp);
                (self.input)(t + 2.0 * e, &mut s.wm);
                for j in 0..self.nr {
                    s.rd[j] = (-3.0 * s.w[j] + 4.0 * s.wp[j] - s.wm[j]) / (2.0 * e);
                }
            }
            None => {
                (self.input)(t + e, &mut s.wp);
                (self.input)(t - e, &mut s.wm);
                for j in 0..self.nr {
                    s.rd[j] = (s.wp[j] - s.wm[j]) / (2.0 * e);
                }
            }
        }
    }
}

impl solve::Dynamics for Plant<'_> {
    fn dim(&self) -> usize {
        2 * self.n
    }
    fn n_inputs(&self) -> usize {
        self.scratch.borrow().w.len()
    }
    fn inputs(&self, t: f64, w: &mut DVector<f64>) {
        (self.input)(t, w)
    }
    fn deriv(&self, t: f64, x: &DVector<f64>, dx: &mut DVector<f64>) {
        let mut s = self.scratch.borrow_mut();
        let s = &mut *s;
        self.eval(t, x, s);
        let n = self.n;
        for i in 0..n {
            dx[i] = s.qd[i];
            let mut a = s.qdd[i];
            if let Some(g) = &self.g_cr {
                for j in 0..self.nr {
                    a -= g[(i, j)] * s.rd[j];
                }
            }
            dx[n + i] = a;
        }
    }
    fn input_jumps(&self) -> Vec<f64> {
        self.jumps.clone()
    }
}

impl solve::Switched for Plant<'_> {
    fn n_switches(&self) -> usize {
        self.watches.len()
    }
    fn switches(&self, t: f64, x: &DVector<f64>, g: &mut [f64]) {
        let mut s = self.scratch.borrow_mut();
        let s = &mut *s;
        let n = self.n;
        self.velocities(t, x, s);
        let q = &x.as_slice()[..n];
        let laws = self.laws;
        for (gi, w) in g.iter_mut().zip(&self.watches) {
            *gi = match *w {
                Watch::Contact(i) => self.tyre_state(i, q, s).0,
                Watch::ContactForce(i) => {
                    let ty = &laws.tyres[i];
                    let (dc, dcd) = self.tyre_state(i, q, s);
                    ty.k * dc + ty.c * dcd
                }
                Watch::StopCompression(i) => {
                    let st = &laws.stops[i];
                    -dot(st.t.as_slice(), q) - st.compression_gap
                }
                Watch::StopRebound(i) => {
                    let st = &laws.stops[i];
                    dot(st.t.as_slice(), q) - st.rebound_gap.unwrap_or(f64::INFINITY)
                }
                Watch::StopForce(i, compression) => {
                    let st = &laws.stops[i];
                    let (d, v) = (
                        dot(st.t.as_slice(), q),
                        dot(st.t.as_slice(), s.qd.as_slice()),
                    );
                    if compression {
                        st.k * (-d - st.compression_gap) - st.c * v
                    } else {
                        st.k * (d - st.rebound_gap.unwrap_or(f64::INFINITY)) + st.c * v
                    }
                }
                Watch::DamperRate(i) => dot(laws.dampers[i].t.as_slice(), s.qd.as_slice()),
                Watch::DamperKnot(i, v) => dot(laws.dampers[i].t.as_slice(), s.qd.as_slice()) - v,
                Watch::SpringKnot(i, d) => dot(laws.springs[i].t.as_slice(), q) - d,
                Watch::SemiActive(j) => match self.semi {
                    Some(sa) => {
                        let dl = &laws.dampers[sa.damper];
                        let (vb, vw) = (
                            dot(dl.t_from.as_slice(), s.qd.as_slice()),
                            dot(dl.t_to.as_slice(), s.qd.as_slice()),
                        );
                        sa.law.switches(vb, vw, sa.c_min, sa.c_max)[j]
                    }
                    None => 1.0,
                },
            };
        }
    }
    fn set_sides(&self, g: &[f64]) {
        let mut sides = self.sides.borrow_mut();
        for (s, v) in sides.iter_mut().zip(g) {
            *s = *v > 0.0;
        }
    }
}

/// The switching functions of `laws` (and of a semi-active law), in a fixed order, and which
/// of them each law's branch reads.
fn watches(laws: &Nonlinear, semi: Option<Semi>) -> (Vec<Watch>, Branches) {
    let mut w = Vec::new();
    let mut br = Branches::default();
    for (i, t) in laws.tyres.iter().enumerate() {
        let on = w.len();
        w.push(Watch::Contact(i));
        let push = (t.c != 0.0).then(|| {
            w.push(Watch::ContactForce(i));
            w.len() - 1
        });
        br.tyres.push((on, push));
    }
    for (i, st) in laws.stops.iter().enumerate() {
        let comp = w.len();
        w.push(Watch::StopCompression(i));
        let comp_push = (st.c != 0.0).then(|| {
            w.push(Watch::StopForce(i, true));
            w.len() - 1
        });
        let reb = st.rebound_gap.map(|_| {
            let r = w.len();
            w.push(Watch::StopRebound(i));
            let push = (st.c != 0.0).then(|| {
                w.push(Watch::StopForce(i, false));
                w.len() - 1
            });
            (r, push)
        });
        br.stops.push((comp, comp_push, reb));
    }
    for (i, d) in laws.dampers.iter().enumerate() {
        let b = if semi.is_some_and(|s| s.damper == i) {
            DamperBranch::Semi
        } else {
            match &d.curve {
                Some(c) => {
                    let first = w.len();
                    w.extend(c.knots().map(|v| Watch::DamperKnot(i, v)));
                    DamperBranch::Knots(first, w.len() - first)
                }
                None if d.rebound != d.compression => {
                    w.push(Watch::DamperRate(i));
                    DamperBranch::Rate(w.len() - 1)
                }
                None => DamperBranch::Linear,
            }
        };
        br.dampers.push(b);
    }
    for (i, s) in laws.springs.iter().enumerate() {
        br.springs.push(s.curve.as_ref().map(|c| {
            let first = w.len();
            w.extend(c.knots().map(|d| Watch::SpringKnot(i, d)));
            (first, w.len() - first)
        }));
    }
    br.semi = w.len();
    if semi.is_some() {
        w.extend((0..4).map(Watch::SemiActive));
    }
    (w, br)
}

impl Experiment {
    /// A nonlinear time response of `mech`, the mechanics of this experiment's model with its
    /// laws possibly edited (a spring curve, a stop, an asymmetric damper): what the tests and
    /// a model built in code use before the model format gives those laws. `s.physics` is
    /// not read (this is nonlinear physics).
    ///
    /// `tolerances`: rk45's `(rtol, atol)` instead of [`NONLINEAR_RTOL`], [`NONLINEAR_ATOL`]
    /// (a conservation test asks for more digits than a lesson needs).
    pub fn simulate_nonlinear_mechanics(
        &mut self,
        mech: &Mechanics,
        s: &Simulation,
        tolerances: Option<(f64, f64)>,
        cancel: &Token,
    ) -> Result<Series, ExperimentError> {
        let ss = StateSpace::from_mechanics(mech)?;
        if !ss.is_finite() {
            return Err(NumericsError::NotFinite.into());
        }
        let (rtol, atol) = tolerances.unwrap_or((NONLINEAR_RTOL, NONLINEAR_ATOL));
        if !(rtol > 0.0 && atol > 0.0 && rtol.is_finite() && atol.is_finite()) {
            return Err(InputError::Physics(format!(
                "rk45 tolerances must be > 0 and finite, got rtol {rtol}, atol {atol}"
            ))
            .into());
        }
        self.simulate_nonlinear_with(mech, &ss, s, (rtol, atol), cancel)
    }

    /// A time response in nonlinear physics (see the module docs).
    pub(super) fn simulate_nonlinear(
        &mut self,
        mech: &Mechanics,
        ss: &StateSpace,
        s: &Simulation,
        cancel: &Token,
    ) -> Result<Series, ExperimentError> {
        self.simulate_nonlinear_with(mech, ss, s, (NONLINEAR_RTOL, NONLINEAR_ATOL), cancel)
    }

    /// [`Experiment::simulate_nonlinear`] with rk45's `(rtol, atol)`.
    fn simulate_nonlinear_with(
        &mut self,
        mech: &Mechanics,
        ss: &StateSpace,
        s: &Simulation,
        (rtol, atol): (f64, f64),
        cancel: &Token,
    ) -> Result<Series, ExperimentError> {
        if s.method == Method::Exact {
            return Err(InputError::Physics(
                "exact solves the linear model only; nonlinear physics uses rk45, rk4 or euler"
                    .into(),
            )
            .into());
        }
        let semi = semi_active(mech, s)?;
        let plan = self.plan(ss, mech, s, cancel)?;
        let cache = self
            .road_cache
            .as_ref()
            .ok_or(NumericsError::Internal("the road cache is filled by plan"))?;
        let reader = cache.road.reader();
        let input = |t: f64, w: &mut DVector<f64>| reader.fill(t, w);
        let set = cache.road.set();
        let road = RoadInputs {
            input: &input,
            until: &|t| t,
            sines: set.sinusoids(),
            jumps: set.jumps(),
            breaks: set.breakpoints(),
        };
        let plant = plant(
            mech,
            semi,
            &input,
            road.stops(s.method),
            road.breaks.clone(),
        )?;
        // a random road: the linear model's stationary state (as the linear path)
        let modal = modal_form(!road.sines.is_empty(), &ss.a, cancel)?;
        let x0 =
            &plan.x0 + stationary_state_with(&ss.a, &ss.b, modal.as_ref(), &road.sines, cancel)?;
        let solver = EventSolver {
            method: s.method,
            rtol,
            atol,
        };
        let out = solver.integrate(SwitchedRun {
            sys: &plant,
            x0: &x0,
            dt: s.dt,
            t_end: s.t_end,
            cancel,
        })?;
        // the outputs asked for, from the raw rows, with the nonlinear forces and q''
        let rows: Vec<&OutputRow> = plan
            .sel
            .outputs
            .iter()
            .filter_map(|name| mech.outputs.iter().find(|o| &o.name == name))
            .collect();
        if rows.len() != plan.sel.outputs.len() {
            return Err(NumericsError::Internal("every selected output has a row").into());
        }
        let traj = &out.traj;
        let samples = traj.t.len();
        let mut power = 0.0;
        let mut x = DVector::zeros(2 * plant.n);
        let mut g = vec![0.0; plant.watches.len()];
        // each row's linear part as one dense row over z = [q; q'; q''; r; ṙ; u]: the samples'
        // z as the columns of Z, then Y = C_z Z in one product (the rows that name element
        // forces get their corrections sample by sample)
        let nz = 3 * plant.n + 2 * plant.nr + (plant.scratch.borrow().w.len() - plant.nr);
        let mut cz = DMatrix::zeros(rows.len(), nz);
        for (i, r) in rows.iter().enumerate() {
            for (j, c) in row_coefficients(r).into_iter().enumerate().take(nz) {
                cz[(i, j)] = c;
            }
        }
        let mut zs = DMatrix::zeros(nz, samples);
        let corrected: Vec<usize> = (0..rows.len())
            .filter(|&i| !rows[i].element_forces.is_empty())
            .collect();
        let mut corrections = DMatrix::zeros(corrected.len(), samples);
        // the forces (q'' and the element laws) are evaluated at the samples only where a row
        // reads them or a semi-active damper's power is wanted
        let forces_needed = semi.is_some()
            || !corrected.is_empty()
            || rows.iter().any(|r| r.a.iter().any(|v| *v != 0.0));
        for (k, &t) in traj.t.iter().enumerate() {
            if k.is_multiple_of(crate::solve::CANCEL_INTERVAL * 16) {
                cancel.check()?;
            }
            x.copy_from(&traj.x.column(k));
            if !forces_needed {
                // no row reads q'' or an element's force: q' and the inputs are enough
                let mut sc = plant.scratch.borrow_mut();
                plant.velocities(t, &x, &mut sc);
                sample_vector(&plant, &x, &sc, zs.column_mut(k).as_mut_slice());
                continue;
            }
            // each sample on the branch its own state is on
            solve::Switched::switches(&plant, t, &x, &mut g);
            solve::Switched::set_sides(&plant, &g);
            let mut sc = plant.scratch.borrow_mut();
            let sc = &mut *sc;
            let ev = plant.eval(t, &x, sc);
            power += (ev.semi_fv.0 * ev.semi_fv.1).abs();
            sample_vector(&plant, &x, sc, zs.column_mut(k).as_mut_slice());
            for (ci, &i) in corrected.iter().enumerate() {
                corrections[(ci, k)] = element_correction(&plant, rows[i], &x, sc);
            }
        }
        // Y = C_z Z (one matrix product), transposed so that each output is one contiguous
        // column
        let mut yt = (&cz * &zs).transpose();
        for (ci, &i) in corrected.iter().enumerate() {
            let mut col = yt.column_mut(i);
            col += corrections.row(ci).transpose();
        }
        let y: Vec<Vec<f64>> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| yt.column(i).iter().map(|v| v + r.offset).collect())
            .collect();
        let solution = Solution {
            solved: Solved::Outputs(solve::Outputs {
                t: traj.t.clone(),
                y,
                diverged_at: traj.diverged_at,
                modal: false,
            }),
            forces: Vec::new(),
            a_eff: ss.a.clone(),
            method_used: s.method,
            warnings: Vec::new(),
        };
        // report adds the rows' constant offsets to linear runs only (the nonlinear outputs
        // carry them already)
        let s_nl = Simulation {
            physics: Physics::Nonlinear,
            ..s.clone()
        };
        let mut series = report(&plan, solution, &road, &s_nl, &self.model.id);
        series.physics = Physics::Nonlinear;
        series.nonlinear_events = events(&plant, &out.crossings);
        if let Some(sa) = semi {
            let mean = if samples > 0 {
                power / samples as f64
            } else {
                0.0
            };
            series
                .power
                .push((mech.nonlinear.dampers[sa.damper].id.clone(), mean));
        }
        Ok(series)
    }
}

/// The semi-active law of the simulation's controller, checked against the model's dampers;
/// PID and LQR are refused (they run in linear physics).
fn semi_active(mech: &Mechanics, s: &Simulation) -> Result<Option<Semi>, ExperimentError> {
    let Some(spec) = &s.controller else {
        return Ok(None);
    };
    match &spec.controller {
        Controller::SemiActive(sa) => {
            let dampers = &mech.nonlinear.dampers;
            let Some(i) = dampers.iter().position(|d| d.id == sa.damper) else {
                let ids: Vec<String> = dampers.iter().map(|d| d.id.clone()).collect();
                return Err(unknown_name("damper", &sa.damper, &ids, &mech.model_id).into());
            };
            let Some((c_min, c_max)) = dampers[i].range else {
                return Err(InputError::Physics(format!(
                    "controller '{}': damper '{}' of model '{}' has no c_min/c_max: a \
                     semi-active law needs the damper's range (c_min = ..., c_max = ... in \
                     its [[dampers]] table)",
                    spec.text, sa.damper, mech.model_id
                ))
                .into());
            };
            let gain = match sa.law {
                SemiActiveLaw::Skyhook { c_sky } => c_sky,
                SemiActiveLaw::Groundhook { c_gnd } => c_gnd,
            };
            if !(gain.is_finite() && c_min.is_finite() && c_max.is_finite() && c_min <= c_max) {
                return Err(InputError::Physics(format!(
                    "controller '{}': the gain and the range c_min..c_max must be finite with \
                     c_min <= c_max",
                    spec.text
                ))
                .into());
            }
            Ok(Some(Semi {
                damper: i,
                law: sa.law,
                c_min,
                c_max,
            }))
        }
        Controller::Pid(_) | Controller::Lqr(_) => Err(InputError::Physics(format!(
            "controller '{}': PID and LQR run in linear physics only; in nonlinear physics use \
             a semi-active law (skyhook:damper=ID,c_sky=C or groundhook:damper=ID,c_gnd=C)",
            spec.text
        ))
        .into()),
    }
}

/// The plant of `mech`'s laws under `semi`, reading the road from `input`.
fn plant<'a>(
    mech: &'a Mechanics,
    semi: Option<Semi>,
    input: &'a dyn Fn(f64, &mut DVector<f64>),
    jumps: Vec<f64>,
    mut breaks: Vec<f64>,
) -> Result<Plant<'a>, ExperimentError> {
    let n = mech.dofs.len();
    let nr = mech.roads.len();
    let nw = nr + mech.actuators.len();
    let laws = &mech.nonlinear;
    let finite = |v: &DVector<f64>| v.iter().all(|x| x.is_finite());
    let ok = laws.springs.iter().all(|s| finite(&s.t) && s.k.is_finite())
        && laws
            .dampers
            .iter()
            .all(|d| finite(&d.t) && d.rebound.is_finite() && d.compression.is_finite())
        && laws
            .tyres
            .iter()
            .all(|t| finite(&t.point) && t.k > 0.0 && t.k.is_finite() && t.static_load.is_finite())
        && laws
            .stops
            .iter()
            .all(|s| finite(&s.t) && s.k.is_finite() && s.c.is_finite());
    if !ok {
        return Err(NumericsError::NotFinite.into());
    }
    let minv = mech
        .m
        .clone()
        .cholesky()
        .ok_or(crate::lti::LtiError::MassNotPositive)?
        .inverse();
    let damped = laws.tyres.iter().any(|t| t.c != 0.0);
    let g_cr = damped.then(|| &minv * &mech.cr);
    breaks.retain(|b| b.is_finite());
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let (watches, branches) = watches(laws, semi);
    let sides = RefCell::new(vec![false; watches.len()]);
    Ok(Plant {
        static_compression: laws.tyres.iter().map(|t| t.static_compression()).collect(),
        n,
        nr,
        laws,
        minv,
        g_cr,
        semi,
        watches,
        branches,
        sides,
        input,
        jumps,
        breaks,
        scratch: RefCell::new(Scratch {
            w: DVector::zeros(nw),
            rd: vec![0.0; nr],
            wp: DVector::zeros(nw),
            wm: DVector::zeros(nw),
            qd: DVector::zeros(n),
            f: DVector::zeros(n),
            qdd: DVector::zeros(n),
        }),
    })
}

/// An output row's linear part as one row over `z = [q; q'; q''; r; ṙ; u]` (see
/// [`sample_vector`]).
fn row_coefficients(row: &OutputRow) -> Vec<f64> {
    [&row.q, &row.v, &row.a, &row.r, &row.rdot, &row.u]
        .iter()
        .flat_map(|v| v.iter().copied())
        .collect()
}

/// `z = [q; q'; q''; r; ṙ; u]` at a sample evaluated into `s` (`ṙ` 0 when no tyre is damped:
/// then no row's linear part reads it).
fn sample_vector(plant: &Plant, x: &DVector<f64>, s: &Scratch, z: &mut [f64]) {
    let (n, nr) = (plant.n, plant.nr);
    let parts: [&[f64]; 3] = [&x.as_slice()[..n], s.qd.as_slice(), s.qdd.as_slice()];
    let mut i = 0;
    for p in parts {
        for v in p {
            if let Some(zi) = z.get_mut(i) {
                *zi = *v;
            }
            i += 1;
        }
    }
    for j in 0..nr {
        if let Some(zi) = z.get_mut(i + j) {
            *zi = s.w[j];
        }
        if let Some(zi) = z.get_mut(i + nr + j) {
            *zi = if plant.g_cr.is_some() { s.rd[j] } else { 0.0 };
        }
    }
    i += 2 * nr;
    for (j, wj) in s.w.iter().skip(nr).enumerate() {
        if let Some(zi) = z.get_mut(i + j) {
            *zi = *wj;
        }
    }
}

/// `Σ w_e (F_e,nl − F_e,lin)` of an output row at a sample evaluated into `s`.
fn element_correction(plant: &Plant, row: &OutputRow, x: &DVector<f64>, s: &Scratch) -> f64 {
    let q = &x.as_slice()[..plant.n];
    let mut y = 0.0;
    let laws = plant.laws;
    let sides = plant.sides.borrow();
    for &(e, wgt) in &row.element_forces {
        let diff = match e {
            ElementForce::Spring(i) => laws.springs.get(i).map(|sp| {
                let d = dot(sp.t.as_slice(), q);
                plant.spring_force(i, d, &sides) - sp.k * d
            }),
            ElementForce::Damper(i) => laws.dampers.get(i).map(|dl| {
                let v = dot(dl.t.as_slice(), s.qd.as_slice());
                plant.damper_force(i, v, &s.qd, &sides) - dl.c * v
            }),
            ElementForce::Tyre(i) => laws.tyres.get(i).map(|ty| {
                // force(T) = F_static − N (nonlinear), F_static − (k δ_c + c δ̇_c) (linear)
                let (dc, dcd) = plant.tyre_state(i, q, s);
                (ty.k * dc + ty.c * dcd) - plant.contact(i, dc, dcd, &sides)
            }),
            ElementForce::Stop(i) => laws.stops.get(i).map(|st| {
                let (d, v) = (
                    dot(st.t.as_slice(), q),
                    dot(st.t.as_slice(), s.qd.as_slice()),
                );
                -plant.stop_force(i, d, v, &sides)
            }),
        };
        y += wgt * diff.unwrap_or(0.0);
    }
    y
}

/// The reported events: the tyres' and the stops' crossings.
fn events(plant: &Plant, crossings: &[solve::Crossing]) -> Vec<NonlinearEvent> {
    let laws = plant.laws;
    crossings
        .iter()
        .filter_map(|c| {
            let (element, kind) = match plant.watches.get(c.index)? {
                Watch::Contact(i) => (
                    &laws.tyres[*i].id,
                    if c.rising {
                        EventKind::TouchDown
                    } else {
                        EventKind::LiftOff
                    },
                ),
                Watch::StopCompression(i) | Watch::StopRebound(i) => (
                    &laws.stops[*i].id,
                    if c.rising {
                        EventKind::StopContact
                    } else {
                        EventKind::StopRelease
                    },
                ),
                _ => return None,
            };
            Some(NonlinearEvent {
                t: c.t,
                element: element.clone(),
                kind,
            })
        })
        .collect()
}
