//! Semi-active damper laws: a damper whose coefficient a controller sets within its range
//! `[c_min, c_max]` (it can only dissipate, so it needs almost no power).
//!
//! With `v_b` the velocity of the damper's `from` end (the body) and `v_w` of its `to` end
//! (the wheel), relative velocity `v_r = v_b − v_w`:
//! - Karnopp's clipped skyhook: `c = clip(c_sky·v_b / v_r, c_min, c_max)` when
//!   `v_b·v_r > 0`, else `c_min`. The damper force `c·v_r` then follows the ideal skyhook
//!   force `c_sky·v_b` wherever a passive damper can give it (Karnopp, Crosby & Harwood 1974).
//! - Groundhook: `c = clip(−c_gnd·v_w / v_r, c_min, c_max)` when `v_w·v_r < 0`, else
//!   `c_min` (the force `−c_gnd·v_w`... on the wheel, for road holding).
//!
//! (The "skyhook PID" of the active lessons, `pid:output=body_velocity`, is the ideal, active
//! skyhook: an actuator that can push as well as pull.)

/// Which law sets the coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SemiActiveLaw {
    /// `c_sky`, N s/m.
    Skyhook { c_sky: f64 },
    /// `c_gnd`, N s/m.
    Groundhook { c_gnd: f64 },
}

/// A semi-active law on one of the model's dampers (`skyhook:damper=ID,c_sky=C`).
#[derive(Debug, Clone, PartialEq)]
pub struct SemiActiveSpec {
    pub damper: String,
    pub law: SemiActiveLaw,
}

impl SemiActiveLaw {
    /// The coefficient the law asks for at end velocities `v_b` (from) and `v_w` (to), N s/m,
    /// within `[c_min, c_max]`.
    pub fn coefficient(&self, v_b: f64, v_w: f64, c_min: f64, c_max: f64) -> f64 {
        let v_r = v_b - v_w;
        match *self {
            SemiActiveLaw::Skyhook { c_sky } if v_b * v_r > 0.0 => {
                (c_sky * v_b / v_r).clamp(c_min, c_max)
            }
            SemiActiveLaw::Groundhook { c_gnd } if v_w * v_r < 0.0 => {
                (-c_gnd * v_w / v_r).clamp(c_min, c_max)
            }
            _ => c_min,
        }
    }

    /// The law's switching functions at `(v_b, v_w)`: where one changes sign the coefficient
    /// has a kink or a jump (`v_b` or `v_w`, `v_r`, and the two clip boundaries
    /// `c·v_r − c_min·v_r`, `c·v_r − c_max·v_r` written without the division).
    pub fn switches(&self, v_b: f64, v_w: f64, c_min: f64, c_max: f64) -> [f64; 4] {
        let v_r = v_b - v_w;
        // the unclipped force the law asks for, and the sign that makes it dissipative
        let (v_own, f) = match *self {
            SemiActiveLaw::Skyhook { c_sky } => (v_b, c_sky * v_b),
            SemiActiveLaw::Groundhook { c_gnd } => (v_w, -c_gnd * v_w),
        };
        // f / v_r = c_min  ⇔  (f − c_min v_r)·v_r = 0 (v_r ≠ 0): sign changes of f − c v_r
        // carry those of the clip, once multiplied by sign(v_r)
        let s = v_r.signum();
        [v_own, v_r, (f - c_min * v_r) * s, (f - c_max * v_r) * s]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand values, c_min 300, c_max 4000, c_sky 2000.
    #[test]
    fn clipped_skyhook_and_groundhook() {
        let sky = SemiActiveLaw::Skyhook { c_sky: 2000.0 };
        // v_b = 0.2, v_w = 0.1: v_r = 0.1, c = 2000·2 = 4000 (at the top)
        assert_eq!(sky.coefficient(0.2, 0.1, 300.0, 4000.0), 4000.0);
        // v_b = 0.1, v_w = −0.3: v_r = 0.4, c = 2000·0.25 = 500
        assert_eq!(sky.coefficient(0.1, -0.3, 300.0, 4000.0), 500.0);
        // v_b·v_r < 0: c_min
        assert_eq!(sky.coefficient(0.1, 0.3, 300.0, 4000.0), 300.0);
        let gnd = SemiActiveLaw::Groundhook { c_gnd: 2000.0 };
        // v_w = −0.3, v_r = 0.4: v_w v_r < 0, c = 2000·0.3/0.4 = 1500
        assert_eq!(gnd.coefficient(0.1, -0.3, 300.0, 4000.0), 1500.0);
        assert_eq!(gnd.coefficient(0.1, 0.05, 300.0, 4000.0), 300.0);
    }
}
