//! The road inputs a solve reads: a [`RoadSet`] and its values at the sample times `k·dt`,
//! computed once per road (and kept across slider moves by the experiment).

use super::RoadSet;
use crate::cancel::{Cancelled, Token};
use nalgebra::DVector;
use std::cell::Cell;

/// [`SampledRoad::new`] checks its token once every this many samples.
pub const SAMPLE_CANCEL_INTERVAL: usize = 4096;

/// The most road inputs a [`RoadReader`] keeps the last values of.
const KEPT: usize = 8;

/// A [`RoadSet`] with its values at the samples `t_k = k·dt`, k = 0..count, stored sample by
/// sample; the model's inputs after the road inputs (actuators) read 0.
#[derive(Debug, Clone)]
pub struct SampledRoad {
    set: RoadSet,
    dt: f64,
    /// `1/dt`.
    per_dt: f64,
    count: usize,
    n_road: usize,
    /// `samples[k·n_road + i]` = input i at `t_k`.
    samples: Vec<f64>,
}

impl SampledRoad {
    /// Samples `set` (its `n_road` inputs) at `k·dt` for k = 0..count, with `cancel` checked
    /// every [`SAMPLE_CANCEL_INTERVAL`] samples.
    pub fn new(
        set: RoadSet,
        n_road: usize,
        dt: f64,
        count: usize,
        cancel: &Token,
    ) -> Result<SampledRoad, Cancelled> {
        let mut samples = vec![0.0; n_road * count];
        for (k, row) in samples.chunks_exact_mut(n_road.max(1)).enumerate() {
            if k.is_multiple_of(SAMPLE_CANCEL_INTERVAL) {
                cancel.check()?;
            }
            set.eval(k as f64 * dt, row);
        }
        Ok(SampledRoad {
            set,
            dt,
            per_dt: 1.0 / dt,
            count,
            n_road,
            samples,
        })
    }

    /// A reader for one solve (see [`RoadReader`]).
    pub fn reader(&self) -> RoadReader<'_> {
        RoadReader {
            road: self,
            last: Cell::new(None),
            values: Default::default(),
        }
    }

    /// The road set behind the samples.
    pub fn set(&self) -> &RoadSet {
        &self.set
    }

    /// The inputs at time `t` into `w` (`w.len()` ≥ the road inputs; the rest are set to 0).
    /// The solvers ask for the sample times as `k·dt` exactly, which read the stored samples;
    /// any other time (an RK stage, the one-sided limits at a jump) is evaluated. Both give
    /// the same value: the samples are [`RoadSet::eval`] at `k·dt`.
    pub fn fill(&self, t: f64, w: &mut DVector<f64>) {
        let w = w.as_mut_slice();
        let n = self.n_road.min(w.len());
        let (road, rest) = w.split_at_mut(n);
        if !self.read_sample(t, road) {
            self.set.eval(t, road);
        }
        zero(rest);
    }

    /// The stored sample at `t` into `road` when `t` is a sample time; false otherwise.
    #[inline]
    fn read_sample(&self, t: f64, road: &mut [f64]) -> bool {
        let Some(k) = self.sample_index(t) else {
            return false;
        };
        let row = self.samples.get(k * self.n_road..(k + 1) * self.n_road);
        for (w, v) in road.iter_mut().zip(row.into_iter().flatten()) {
            *w = *v;
        }
        true
    }

    /// `k` when `t = k·dt` exactly for a stored sample k: `k` is `⌊t·(1/dt)⌋` or the next
    /// one (`t·(1/dt)` is within a few ulps of k; no division, no call to `round`).
    #[inline]
    fn sample_index(&self, t: f64) -> Option<usize> {
        // saturating (NaN → 0), exact below 2⁵³; the comparisons below decide
        let k = (t * self.per_dt) as i64;
        let kf = k as f64;
        let k = if t == kf * self.dt {
            k
        } else if t == (kf + 1.0) * self.dt {
            k.checked_add(1)?
        } else {
            return None;
        };
        usize::try_from(k).ok().filter(|&k| k < self.count)
    }
}

/// [`SampledRoad::fill`] for one solve, keeping the values of the last time it evaluated off
/// the sample grid: Dormand–Prince asks twice for the end of each step (its sixth stage and
/// the seventh, first-same-as-last), and reads the road once there. The same values as
/// [`SampledRoad::fill`]; one reader per solve (it is not `Sync`).
pub struct RoadReader<'a> {
    road: &'a SampledRoad,
    /// The bits of the last time evaluated.
    last: Cell<Option<u64>>,
    values: [Cell<f64>; KEPT],
}

impl RoadReader<'_> {
    /// The inputs at time `t` into `w`, as [`SampledRoad::fill`].
    pub fn fill(&self, t: f64, w: &mut DVector<f64>) {
        let r = self.road;
        if r.n_road > KEPT {
            return r.fill(t, w);
        }
        let w = w.as_mut_slice();
        let n = r.n_road.min(w.len());
        let (road, rest) = w.split_at_mut(n);
        if !r.read_sample(t, road) {
            if self.last.get() == Some(t.to_bits()) {
                for (w, v) in road.iter_mut().zip(&self.values) {
                    *w = v.get();
                }
            } else {
                r.set.eval(t, road);
                for (v, w) in self.values.iter().zip(road.iter()) {
                    v.set(*w);
                }
                self.last.set(Some(t.to_bits()));
            }
        }
        zero(rest);
    }
}

/// Sets `rest` to 0 (the actuator inputs, already 0 after the first call: no `memset` call
/// for a few entries).
#[inline]
fn zero(rest: &mut [f64]) {
    for x in rest {
        if *x != 0.0 {
            *x = 0.0;
        }
    }
}
