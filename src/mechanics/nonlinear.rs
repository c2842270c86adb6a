//! The nonlinear element laws of a model at one set of parameter values: what nonlinear
//! physics integrates instead of `M q'' + C q' + K q = …`.
//!
//! Coordinates stay those of the linear model: `q` from the static equilibrium under gravity.
//! Every element's law gives the force *added to its static preload* as a function of its
//! deflection (or penetration) measured from the static position, so that with every law
//! linear and every tyre in contact the forces are exactly the linear model's:
//!
//! `M q'' = − Σ_springs T_sᵀ f_s(δ_s) − Σ_dampers T_dᵀ f_d(δ̇_d) + Σ_tyres T_Pᵀ (N − F_static)
//!          + Σ_stops T_bᵀ f_b + B_u u`
//!
//! with `δ = T q` (`T = T_from − T_to`, the format's deflection: positive = `from` moves up
//! relative to `to`, i.e. extension when `from` is the upper end), `f_s`, `f_d` tension
//! positive (they pull the ends together when positive), `N ≥ 0` the tyre's contact force and
//! `f_b` the stop's push (≥ 0) in the direction that opens the gap it is in.

use nalgebra::DVector;

/// A piecewise-linear curve through `(0, 0)`: `points` sorted by x, strictly increasing in x,
/// finite; extended beyond its ends by the end segments' slopes.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub points: Vec<(f64, f64)>,
}

impl Curve {
    /// `f(x)`: linear interpolation between the knots, the end slopes beyond them. A curve of
    /// fewer than two points is the zero function (the parser refuses them).
    pub fn value(&self, x: f64) -> f64 {
        let p = &self.points;
        if p.len() < 2 {
            return 0.0;
        }
        let i = self.segment(x);
        let ((x0, y0), (x1, y1)) = (p[i], p[i + 1]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }

    /// The slope at 0, the linear model's coefficient: the segment's slope, or where 0 is a
    /// knot the mean of its two neighbouring segments' slopes (the one segment's at an end).
    pub fn slope_at_zero(&self) -> f64 {
        let p = &self.points;
        if p.len() < 2 {
            return 0.0;
        }
        let slope = |i: usize| (p[i + 1].1 - p[i].1) / (p[i + 1].0 - p[i].0);
        match p.iter().position(|&(x, _)| x == 0.0) {
            Some(0) => slope(0),
            Some(j) if j == p.len() - 1 => slope(j - 1),
            Some(j) => 0.5 * (slope(j - 1) + slope(j)),
            // 0 inside a segment (or beyond an end): that segment's slope
            None => slope(self.segment(0.0)),
        }
    }

    /// The segment `[p_i, p_{i+1}]` holding `x` (the first or the last beyond the knots);
    /// needs two points.
    fn segment(&self, x: f64) -> usize {
        let last = self.points.len().saturating_sub(2);
        match self.points.iter().position(|&(xk, _)| xk > x) {
            Some(0) => 0,
            Some(j) => (j - 1).min(last),
            None => last,
        }
    }

    /// The interior knots' abscissae (where the slope changes): the solver's switching points.
    pub fn knots(&self) -> impl Iterator<Item = f64> + '_ {
        let n = self.points.len();
        self.points
            .iter()
            .enumerate()
            .filter(move |(i, _)| *i > 0 && *i + 1 < n)
            .map(|(_, p)| p.0)
    }
}

/// A spring: `f_s(δ) = k δ`, or `curve(δ)` (N against m of deflection from static).
#[derive(Debug, Clone)]
pub struct SpringLaw {
    pub id: String,
    /// `T_from − T_to`: the deflection per DOF.
    pub t: DVector<f64>,
    /// The linear model's stiffness (the scalar key), N/m.
    pub k: f64,
    pub curve: Option<Curve>,
}

impl SpringLaw {
    /// The force added to the preload at deflection `d`, N (tension positive).
    pub fn force(&self, d: f64) -> f64 {
        match &self.curve {
            Some(c) => c.value(d),
            None => self.k * d,
        }
    }
}

/// A damper: `f_d(v) = c_r v` while the deflection grows (v > 0, rebound) and `c_c v` while it
/// shrinks (compression), or `curve(v)` (N against m/s); semi-active when `range` is given
/// (its coefficient is then set by a control law within `[c_min, c_max]`).
#[derive(Debug, Clone)]
pub struct DamperLaw {
    pub id: String,
    /// `T_from − T_to`.
    pub t: DVector<f64>,
    /// `T_from` and `T_to` alone: the velocities of the two ends (`v_b`, `v_w` of a skyhook).
    pub t_from: DVector<f64>,
    pub t_to: DVector<f64>,
    /// The linear model's coefficient (the scalar key), N s/m.
    pub c: f64,
    /// N s/m in rebound (v > 0) and compression (v < 0); both `c` when the file gives neither.
    pub rebound: f64,
    pub compression: f64,
    pub curve: Option<Curve>,
    /// `(c_min, c_max)`, N s/m: a semi-active damper's range.
    pub range: Option<(f64, f64)>,
}

impl DamperLaw {
    /// The passive force at deflection rate `v`, N (tension positive: it resists `v`).
    pub fn force(&self, v: f64) -> f64 {
        match &self.curve {
            Some(c) => c.value(v),
            None if v > 0.0 => self.rebound * v,
            None => self.compression * v,
        }
    }

    /// True when the law is the linear `c v` (no asymmetry, no curve).
    pub fn is_linear(&self) -> bool {
        self.curve.is_none() && self.rebound == self.c && self.compression == self.c
    }
}

/// A tyre that can only push: total compression `δ_c = δ_static + r − T_P q`, contact force
/// `N = max(0, k δ_c + c δ̇_c)` while `δ_c > 0`, 0 while `δ_c ≤ 0` (airborne).
#[derive(Debug, Clone)]
pub struct TyreLaw {
    pub id: String,
    /// `T_P` of the contact point.
    pub point: DVector<f64>,
    /// Index of the road input.
    pub road: usize,
    /// N/m and N s/m.
    pub k: f64,
    pub c: f64,
    /// The static load `F_static = k δ_static`, N (> 0 presses the tyre on the road), from the
    /// static equilibrium under gravity (`K q_s = −g M u`).
    pub static_load: f64,
}

impl TyreLaw {
    /// `δ_static = F_static / k`, m.
    pub fn static_compression(&self) -> f64 {
        self.static_load / self.k
    }

    /// The contact force at total compression `d` and its rate `v`, N.
    pub fn contact(&self, d: f64, v: f64) -> f64 {
        if d <= 0.0 {
            0.0
        } else {
            (self.k * d + self.c * v).max(0.0)
        }
    }
}

/// A bump or rebound stop between two points: free within `−compression_gap ≤ δ ≤
/// rebound_gap`; beyond a gap, with penetration `p > 0` (`p = −δ − gap_c` in compression,
/// `δ − gap_r` in rebound), it pushes back with `max(0, k p + c ṗ)`.
#[derive(Debug, Clone)]
pub struct StopLaw {
    pub id: String,
    /// `T_from − T_to`.
    pub t: DVector<f64>,
    /// Free travel in compression, m (> 0).
    pub compression_gap: f64,
    /// Free travel in extension, m (> 0); `None`: no rebound stop.
    pub rebound_gap: Option<f64>,
    /// N/m and N s/m.
    pub k: f64,
    pub c: f64,
}

impl StopLaw {
    /// The stop's force along the deflection at deflection `d` and rate `v`, N: positive
    /// pushes the ends apart (in compression), negative pulls them together (in rebound), 0
    /// within the gaps.
    pub fn force(&self, d: f64, v: f64) -> f64 {
        let pc = -d - self.compression_gap;
        if pc > 0.0 {
            return (self.k * pc - self.c * v).max(0.0);
        }
        if let Some(gr) = self.rebound_gap {
            let pr = d - gr;
            if pr > 0.0 {
                return -(self.k * pr + self.c * v).max(0.0);
            }
        }
        0.0
    }
}

/// Every element law of a model at one set of parameter values, in file order.
#[derive(Debug, Clone, Default)]
pub struct Nonlinear {
    /// m/s² (the model's `gravity`, default 9.81).
    pub gravity: f64,
    pub springs: Vec<SpringLaw>,
    pub dampers: Vec<DamperLaw>,
    pub tyres: Vec<TyreLaw>,
    pub stops: Vec<StopLaw>,
}

impl Nonlinear {
    /// True when some element is nonlinear beyond the tyres' lift-off (a curve, an asymmetric
    /// damper, a stop, a semi-active range): `modes`, `bode` and `lqr` say they use the
    /// linearisation.
    pub fn has_nonlinear_elements(&self) -> bool {
        !self.stops.is_empty()
            || self.springs.iter().any(|s| s.curve.is_some())
            || self
                .dampers
                .iter()
                .any(|d| !d.is_linear() || d.range.is_some())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(p: &[(f64, f64)]) -> Curve {
        Curve { points: p.to_vec() }
    }

    /// Hand values: knots (−1, −3), (0, 0), (1, 1), (2, 4): slopes 3, 1, 3.
    #[test]
    fn curve_interpolates_and_extends_by_the_end_slopes() {
        let c = curve(&[(-1.0, -3.0), (0.0, 0.0), (1.0, 1.0), (2.0, 4.0)]);
        assert_eq!(c.value(0.5), 0.5);
        assert_eq!(c.value(1.5), 2.5);
        assert_eq!(c.value(-0.5), -1.5);
        assert_eq!(c.value(3.0), 7.0); // 4 + 3·1
        assert_eq!(c.value(-2.0), -6.0); // −3 − 3·1
        assert_eq!(c.slope_at_zero(), 2.0); // mean of 3 and 1
        assert_eq!(c.knots().collect::<Vec<_>>(), vec![0.0, 1.0]);
        let inside = curve(&[(-1.0, -2.0), (1.0, 2.0), (2.0, 5.0)]);
        assert_eq!(inside.slope_at_zero(), 2.0);
    }

    #[test]
    fn asymmetric_damper_and_stop_and_tyre_laws() {
        let z = DVector::zeros(1);
        let d = DamperLaw {
            id: "d".into(),
            t: z.clone(),
            t_from: z.clone(),
            t_to: z.clone(),
            c: 1000.0,
            rebound: 1500.0,
            compression: 500.0,
            curve: None,
            range: None,
        };
        assert_eq!(d.force(0.1), 150.0);
        assert_eq!(d.force(-0.1), -50.0);
        assert!(!d.is_linear());
        let s = StopLaw {
            id: "s".into(),
            t: z.clone(),
            compression_gap: 0.08,
            rebound_gap: Some(0.1),
            k: 1e5,
            c: 0.0,
        };
        assert_eq!(s.force(-0.05, 0.0), 0.0);
        assert!((s.force(-0.09, 0.0) - 1000.0).abs() < 1e-9);
        assert!((s.force(0.11, 0.0) + 1000.0).abs() < 1e-9);
        let t = TyreLaw {
            id: "t".into(),
            point: z,
            road: 0,
            k: 2e5,
            c: 0.0,
            static_load: 3000.0,
        };
        assert_eq!(t.static_compression(), 0.015);
        assert_eq!(t.contact(-0.001, 0.0), 0.0);
        assert_eq!(t.contact(0.015, 0.0), 3000.0);
    }
}
