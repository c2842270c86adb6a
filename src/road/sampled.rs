//! The road inputs a solve reads: a [`RoadSet`] and its values at the sample times `k·dt`,
//! computed once per road (and kept across slider moves by the experiment).

use super::RoadSet;
use nalgebra::DVector;

/// A [`RoadSet`] with its values at the samples `t_k = k·dt`, k = 0..count, stored sample by
/// sample; the model's inputs after the road inputs (actuators) read 0.
#[derive(Debug, Clone)]
pub struct SampledRoad {
    set: RoadSet,
    dt: f64,
    count: usize,
    n_road: usize,
    /// `samples[k·n_road + i]` = input i at `t_k`.
    samples: Vec<f64>,
}

impl SampledRoad {
    /// Samples `set` (its `n_road` inputs) at `k·dt` for k = 0..count.
    pub fn new(set: RoadSet, n_road: usize, dt: f64, count: usize) -> SampledRoad {
        let mut samples = vec![0.0; n_road * count];
        for (k, row) in samples.chunks_exact_mut(n_road.max(1)).enumerate() {
            set.eval(k as f64 * dt, row);
        }
        SampledRoad {
            set,
            dt,
            count,
            n_road,
            samples,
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
        match self.sample_index(t) {
            Some(k) => road.copy_from_slice(&self.samples[k * self.n_road..k * self.n_road + n]),
            None => self.set.eval(t, road),
        }
        rest.fill(0.0);
    }

    /// `k` when `t = k·dt` exactly for a stored sample k (k is `⌊t/dt⌋` or the next one:
    /// one division and no call to `round`).
    #[inline]
    fn sample_index(&self, t: f64) -> Option<usize> {
        let x = t / self.dt;
        if !(0.0..self.count as f64).contains(&x) {
            return None;
        }
        let k = x as usize;
        [k, k + 1]
            .into_iter()
            .find(|&k| k < self.count && t == k as f64 * self.dt)
    }
}
