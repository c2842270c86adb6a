//! Validation of a model file, part 3: the nonlinear laws of springs and dampers (curves,
//! rebound/compression, the semi-active range) and the 1 % rule between an element's scalar
//! `k`/`c` (the linear model's value) and its law's value at static equilibrium.

use super::build::Builder;
use super::raw::{RawCurve, RawDamper};
use super::*;

/// How far (relative) a scalar may be from its law's value at static equilibrium before
/// `check` warns: 1 %.
pub const SCALAR_TOLERANCE: f64 = 0.01;

/// The most points a curve may have: a measured damper table has tens; nonlinear physics looks
/// a curve up at every force evaluation, and a hostile file could hold 100 000 points.
pub const MAX_CURVE_POINTS: usize = 1000;

impl Builder<'_> {
    /// A `curve = [[x, F], ...]` table: at least two and at most [`MAX_CURVE_POINTS`] points of
    /// two finite numbers, x strictly
    /// increasing (sorted, each x once), F strictly increasing, and a knot at exactly (0, 0).
    /// `what` names it ("curve of spring 's'"), `pair` says the point's units. Each problem is
    /// reported at its point (the table for the missing origin); `None` after an error.
    pub(super) fn curve(&mut self, raw: &RawCurve, what: &str, pair: &str) -> Option<CurveDef> {
        let offset = raw.span().start;
        let rows = raw.get_ref();
        if rows.len() < 2 {
            self.err(
                offset,
                format!(
                    "{what} has {} point{}; it needs at least two points {pair}",
                    rows.len(),
                    if rows.len() == 1 { "" } else { "s" }
                ),
            );
            return None;
        }
        if let Some(extra) = rows.get(MAX_CURVE_POINTS) {
            self.err(
                extra.span().start,
                format!(
                    "{what} has {} points; a curve takes at most {MAX_CURVE_POINTS}",
                    rows.len()
                ),
            );
            return None;
        }
        let mut points: Vec<(f64, f64)> = Vec::with_capacity(rows.len());
        for (i, row) in rows.iter().enumerate() {
            let n = i + 1;
            let xy = row.get_ref();
            let [x, f] = xy.as_slice() else {
                self.err(
                    row.span().start,
                    format!("{what}: point {n} needs two numbers {pair}"),
                );
                return None;
            };
            for v in [x, f] {
                if !v.get_ref().is_finite() {
                    self.err(
                        v.span().start,
                        format!("{what}: point {n} must be finite numbers"),
                    );
                    return None;
                }
            }
            let (x, f) = (*x.get_ref(), *f.get_ref());
            if let Some(&(px, pf)) = points.last() {
                if x <= px {
                    self.err(
                        row.span().start,
                        format!(
                            "{what}: point {n} has x = {}, not above point {}'s {}: sort the points by x, each x once",
                            crate::fmt_num(x),
                            n - 1,
                            crate::fmt_num(px)
                        ),
                    );
                    return None;
                }
                if f <= pf {
                    self.err(
                        row.span().start,
                        format!(
                            "{what}: the force must increase with x, but point {n} has F = {} N, not above point {}'s {} N",
                            crate::fmt_num(f),
                            n - 1,
                            crate::fmt_num(pf)
                        ),
                    );
                    return None;
                }
            }
            if x == 0.0 && f != 0.0 {
                self.err(
                    row.span().start,
                    format!(
                        "{what}: the point at x = 0 has F = {} N; it must be 0 (the curve is the force added to the static preload, which is 0 at the static position)",
                        crate::fmt_num(f)
                    ),
                );
                return None;
            }
            points.push((x, f));
        }
        if !points.iter().any(|&(x, _)| x == 0.0) {
            self.err(
                offset,
                format!("{what} has no point at (0, 0): add the point [0, 0] (the static position; a curve must pass through the origin at a knot)"),
            );
            return None;
        }
        Some(CurveDef { points, offset })
    }

    /// `rebound` and `compression` of a damper (both or neither, each ≥ 0 at the defaults).
    pub(super) fn damper_asymmetry(
        &mut self,
        d: &RawDamper,
        id: &str,
        params: &[Parameter],
    ) -> (Option<Value>, Option<Value>) {
        let read = |b: &mut Self, raw: &Option<super::raw::SNum>, key: &str| {
            raw.as_ref().map(|r| {
                let what = format!("{key} of damper '{id}'");
                let v = b.value(r, params, &what);
                b.check_sign(&v, params, &what, false);
                v
            })
        };
        let rebound = read(self, &d.rebound, "rebound");
        let compression = read(self, &d.compression, "compression");
        match (&rebound, &compression) {
            (Some(v), None) => self.err(
                v.offset,
                format!("damper '{id}' gives rebound but not compression: give both (N s/m)"),
            ),
            (None, Some(v)) => self.err(
                v.offset,
                format!("damper '{id}' gives compression but not rebound: give both (N s/m)"),
            ),
            _ => {}
        }
        (rebound, compression)
    }

    /// `c_min` and `c_max` of a semi-active damper (both or neither, `0 ≤ c_min ≤ c ≤ c_max`
    /// at the default parameters only: a slider may move `c` outside).
    pub(super) fn damper_range(
        &mut self,
        d: &RawDamper,
        id: &str,
        c: &Value,
        params: &[Parameter],
    ) -> (Option<Value>, Option<Value>) {
        let read = |b: &mut Self, raw: &Option<super::raw::SNum>, key: &str, strict| {
            raw.as_ref().map(|r| {
                let what = format!("{key} of damper '{id}'");
                let v = b.value(r, params, &what);
                b.check_sign(&v, params, &what, strict);
                v
            })
        };
        let c_min = read(self, &d.c_min, "c_min", false);
        let c_max = read(self, &d.c_max, "c_max", true);
        let (lo, hi) = match (&c_min, &c_max) {
            (Some(lo), Some(hi)) => (lo, hi),
            (Some(v), None) => {
                self.err(
                    v.offset,
                    format!("damper '{id}' gives c_min but not c_max: a semi-active range needs both (N s/m)"),
                );
                return (c_min, c_max);
            }
            (None, Some(v)) => {
                self.err(
                    v.offset,
                    format!("damper '{id}' gives c_max but not c_min: a semi-active range needs both (N s/m)"),
                );
                return (c_min, c_max);
            }
            (None, None) => return (None, None),
        };
        let val = |v: &Value| self.default_value(v, params);
        if let (Some(l), Some(h), Some(cv)) = (val(lo), val(hi), val(c)) {
            let n = crate::fmt_num;
            if l > h {
                self.err(
                    hi.offset,
                    format!(
                        "damper '{id}': c_max = {} N s/m is below c_min = {} N s/m",
                        n(h),
                        n(l)
                    ),
                );
            } else if cv < l {
                self.err(
                    lo.offset,
                    format!("damper '{id}': c_min = {} N s/m is above c = {} N s/m ('{}') at the default parameters; it needs c_min <= c <= c_max", n(l), n(cv), c.text),
                );
            } else if cv > h {
                self.err(
                    hi.offset,
                    format!("damper '{id}': c_max = {} N s/m is below c = {} N s/m ('{}') at the default parameters; it needs c_min <= c <= c_max", n(h), n(cv), c.text),
                );
            }
        }
        (c_min, c_max)
    }

    /// The 1 % rule: a warning at the scalar when its default value differs from `law` (the
    /// law's coefficient at static equilibrium) by more than [`SCALAR_TOLERANCE`] of `law`.
    pub(super) fn one_percent(
        &mut self,
        scalar: &Value,
        params: &[Parameter],
        law: f64,
        what: &str,
        unit: &str,
        law_what: &str,
    ) {
        let Some(x) = self.default_value(scalar, params) else {
            return;
        };
        if (x - law).abs() > SCALAR_TOLERANCE * law.abs() {
            let pct = if law != 0.0 {
                format!(
                    "{} %",
                    crate::fmt_sig(100.0 * (x - law).abs() / law.abs(), 3)
                )
            } else {
                "more than 1 %".to_string()
            };
            self.warn(
                scalar.offset,
                format!(
                    "{what} = {} {unit} ('{}') differs by {pct} from {law_what}, {} {unit}: the linear model uses the scalar, nonlinear physics the law (make them agree, e.g. write the law over the same parameter)",
                    crate::fmt_num(x),
                    scalar.text,
                    crate::fmt_sig(law, 6)
                ),
            );
        }
    }
}
