//! A random road tabulated once as height against distance, read by a cubic Hermite
//! interpolant: no solver stage re-evaluates the 200 cosines of [`RandomRoad::at_distance`].

use super::RandomRoad;
use std::f64::consts::TAU;

/// Nodes per wavelength of the road's shortest band (`1/n_max`): `Δs = 1/(40·n_max)`.
pub const NODES_PER_WAVELENGTH: f64 = 40.0;

/// The most nodes one table may hold (8 MiB of `(z, Δs·z')` pairs, about 4.6 km of road at
/// the 113 nodes a metre of [`NODES_PER_WAVELENGTH`] over the 2.83 cycles/m of the shortest
/// band). A run that needs more distance (a speed of 10⁵ m/s over 5 s is 500 km, 5.7·10⁷
/// nodes, 900 MB) gets no table: its road is the cosine sum at each sample, whose cost grows
/// with the samples, not with the speed ([`RoadTable::fits`]).
pub const MAX_NODES: usize = 1 << 19;

/// How many nodes the band phases are advanced by rotation before they are recomputed from
/// `sin`/`cos` (keeps the recurrence's round-off at ~`256·ε`).
const REANCHOR: usize = 256;

/// `z(s)` and `Δs·z'(s)` at the nodes `s_k = s₀ + kΔs` of one [`RandomRoad`], and the cubic
/// Hermite interpolant between them: on `[s_k, s_{k+1}]`, with `u = (s − s_k)/Δs`,
///
/// `p(s) = h₀₀(u) z_k + h₁₀(u) Δs z'_k + h₀₁(u) z_{k+1} + h₁₁(u) Δs z'_{k+1}`,
/// `h₀₀ = 2u³ − 3u² + 1`, `h₁₀ = u³ − 2u² + u`, `h₀₁ = −2u³ + 3u²`, `h₁₁ = u³ − u²`.
///
/// `p` is C¹ (no kinks: RK4 keeps its order, rk45 its step size) and its error is
/// `|z(s) − p(s)| ≤ Δs⁴/384 · max|z⁗| ≤ Δs⁴/384 · Σ_i A_i (2π n_i)⁴` ([`RoadTable::error_bound`]),
/// the Hermite remainder `z⁗(ξ)/4! · (s − s_k)²(s − s_{k+1})²` at its worst point `u = ½`.
/// With `Δs = 1/(40 n_max)` a band at `n_max` is off by at most `(2π/40)⁴/384 ≈ 1.6·10⁻⁶` of
/// its amplitude.
///
/// The nodes come from the band phasors `e^{jθ_i(s_k)}`, `θ_i(s) = 2π n_i s + φ_i`, advanced
/// node to node by the rotation `e^{j 2π n_i Δs}` and recomputed every 256 nodes:
/// `z_k = Σ A_i cos θ_i`, `Δs z'_k = −Δs Σ A_i 2π n_i sin θ_i`.
///
/// Reference: de Boor, *A Practical Guide to Splines*, ch. IV (cubic Hermite error bound).
/// A distance located on a [`RoadTable`]'s grid: the node below it and the four Hermite
/// weights there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Located {
    pub k: usize,
    pub h: [f64; 4],
}

#[derive(Debug, Clone)]
pub struct RoadTable {
    s0: f64,
    ds: f64,
    /// `(z(s_k), Δs·z'(s_k))`, node by node (one lookup reads two adjacent pairs).
    nodes: Vec<[f64; 2]>,
    bound: f64,
}

impl RoadTable {
    /// The node spacing of `road`'s table, m: `Δs = 1/(40·n_max)`.
    fn spacing_of(road: &RandomRoad) -> f64 {
        let n_max = road.bands.iter().map(|b| b.0).fold(0.0, f64::max).max(1e-9);
        1.0 / (NODES_PER_WAVELENGTH * n_max)
    }

    /// The nodes a table of `road` over `[s_min, s_max]` m needs: `⌈(s_max − s_min)/Δs⌉ + 5`,
    /// or `None` when the range is not finite or the count is past [`MAX_NODES`].
    pub fn node_count(road: &RandomRoad, s_min: f64, s_max: f64) -> Option<usize> {
        let span = ((s_max - s_min) / Self::spacing_of(road)).ceil().max(0.0);
        // (NaN.max(0) is 0: the ends themselves must be finite)
        let finite = s_min.is_finite() && s_max.is_finite() && span.is_finite();
        (finite && span <= (MAX_NODES - 5) as f64).then(|| span as usize + 5)
    }

    /// True when a table of `road` over `[s_min, s_max]` m stays within [`MAX_NODES`].
    pub fn fits(road: &RandomRoad, s_min: f64, s_max: f64) -> bool {
        Self::node_count(road, s_min, s_max).is_some()
    }

    /// Tabulates `road` over at least `[s_min, s_max]` m (two nodes of margin each side). A
    /// range past [`MAX_NODES`] (see [`RoadTable::fits`]) is cut to its first `MAX_NODES`
    /// nodes: the reader finds the rest outside the table and sums the cosines there.
    pub fn new(road: &RandomRoad, s_min: f64, s_max: f64) -> RoadTable {
        let ds = Self::spacing_of(road);
        let s0 = if s_min.is_finite() { s_min } else { 0.0 } - 2.0 * ds;
        let nodes = Self::node_count(road, s_min, s_max).unwrap_or(MAX_NODES);
        let mut table = vec![[0.0; 2]; nodes];
        let nb = road.bands.len();
        let amp: Vec<f64> = road.bands.iter().map(|b| b.1).collect();
        // Δs·z' weights: −A_i 2π n_i Δs
        let slope: Vec<f64> = road.bands.iter().map(|b| -b.1 * TAU * b.0 * ds).collect();
        let rot: Vec<(f64, f64)> = road
            .bands
            .iter()
            .map(|b| (TAU * b.0 * ds).sin_cos())
            .collect();
        let (mut c, mut s) = (vec![0.0; nb], vec![0.0; nb]);
        for (k, node) in table.iter_mut().enumerate() {
            if k % REANCHOR == 0 {
                let sk = s0 + k as f64 * ds;
                for (i, b) in road.bands.iter().enumerate() {
                    (s[i], c[i]) = (TAU * b.0 * sk + b.2).sin_cos();
                }
            }
            let (mut zk, mut dzk) = (0.0, 0.0);
            for i in 0..nb {
                zk += amp[i] * c[i];
                dzk += slope[i] * s[i];
                let (sr, cr) = rot[i];
                let (ci, si) = (c[i], s[i]);
                c[i] = ci * cr - si * sr;
                s[i] = ci * sr + si * cr;
            }
            *node = [zk, dzk];
        }
        let bound = ds.powi(4) / 384.0
            * road
                .bands
                .iter()
                .map(|b| b.1 * (TAU * b.0).powi(4))
                .sum::<f64>();
        RoadTable {
            s0,
            ds,
            nodes: table,
            bound,
        }
    }

    /// The interpolated height at distance `s` m, or `None` outside the table.
    #[inline]
    pub fn at(&self, s: f64) -> Option<f64> {
        self.locate(s).map(|at| self.combine(&at))
    }

    /// Where `s` m falls: the node `k` below it and the Hermite weights
    /// `(h₀₀(u), h₁₀(u), h₀₁(u), h₁₁(u))`, or `None` outside the table. Tables on the same
    /// grid ([`RoadTable::same_grid`]) share it: [`RoadTable::combine`] of each.
    #[inline]
    pub fn locate(&self, s: f64) -> Option<Located> {
        let x = (s - self.s0) / self.ds;
        // NaN and negative x are outside, and x past the last interval; x < 2⁶³ here, so the
        // conversions are exact
        if x.is_nan() || x < 0.0 || x >= self.nodes.len().saturating_sub(1) as f64 {
            return None;
        }
        let k = x as i64;
        let u = x - k as f64;
        let (u2, u3) = (u * u, u * u * u);
        Some(Located {
            k: k as usize,
            h: [
                2.0 * u3 - 3.0 * u2 + 1.0,
                u3 - 2.0 * u2 + u,
                3.0 * u2 - 2.0 * u3,
                u3 - u2,
            ],
        })
    }

    /// The interpolant at a located distance: `h₀₀ z_k + h₁₀ Δs z'_k + h₀₁ z_{k+1} +
    /// h₁₁ Δs z'_{k+1}` (0 past the last node, which `locate` of this table never gives).
    #[inline]
    pub fn combine(&self, at: &Located) -> f64 {
        match self.nodes.get(at.k..at.k + 2) {
            Some(&[[z0, d0], [z1, d1]]) => {
                at.h[0] * z0 + at.h[1] * d0 + at.h[2] * z1 + at.h[3] * d1
            }
            _ => 0.0,
        }
    }

    /// True when `other` has the same nodes `s_k` (first node, spacing and count), so that one
    /// [`RoadTable::locate`] serves both.
    pub fn same_grid(&self, other: &RoadTable) -> bool {
        self.s0 == other.s0 && self.ds == other.ds && self.nodes.len() == other.nodes.len()
    }

    /// The bound on `|z(s) − p(s)|` inside the table, m (see the type's documentation).
    pub fn error_bound(&self) -> f64 {
        self.bound
    }

    /// True when the table holds `[s_min, s_max]` (with the interpolant's two nodes).
    pub fn covers(&self, s_min: f64, s_max: f64) -> bool {
        s_min >= self.s0 + self.ds && s_max <= self.s0 + (self.nodes.len() as f64 - 2.0) * self.ds
    }

    /// The node spacing Δs, m.
    pub fn spacing(&self) -> f64 {
        self.ds
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table against the cosine sum on a fine grid of distances (off the nodes too): the
    /// error stays inside the stated bound, and the bound is small against the road's height.
    #[test]
    fn table_matches_the_cosine_sum_within_its_bound() {
        for class in [0, 2, 7] {
            let r = RandomRoad::new(class, 20.0, 3);
            let t = RoadTable::new(&r, -3.0, 120.0);
            let mut worst = 0.0f64;
            for i in 0..=200_000 {
                let s = -3.0 + 123.0 * i as f64 / 200_000.0;
                let e = (t.at(s).unwrap() - r.at_distance(s)).abs();
                worst = worst.max(e);
            }
            assert!(worst <= t.error_bound(), "{worst} > {}", t.error_bound());
            let sd = r.variance().sqrt();
            assert!(
                t.error_bound() < 1e-5 * sd,
                "bound {} vs sd {sd}",
                t.error_bound()
            );
            assert!(t.at(-3.0 - 3.0 * t.spacing()).is_none());
            assert!(t.at(130.0).is_none());
        }
    }

    /// The node count is bounded whatever the range (issue 20, item 13: `speed=1e6` asked for
    /// 8.97 GB): past [`MAX_NODES`] `fits` is false, and a table built anyway holds
    /// `MAX_NODES` nodes and reads `None` beyond them.
    #[test]
    fn a_table_never_holds_more_than_max_nodes() {
        let r = RandomRoad::new(2, 1e6, 1);
        // Δs = 1/(40·n_max), n_max the top band's geometric centre: 200 log-spaced bands
        // over 0.011..2.83 cycles/m, so n_max = 2.83·e^(−ln(2.83/0.011)/400) ≈ 2.791
        let ds = RoadTable::new(&r, 0.0, 1.0).spacing();
        let n_max = 2.83 * (-(2.83f64 / 0.011).ln() / 400.0).exp();
        assert!((ds * 40.0 * n_max - 1.0).abs() < 1e-12, "{ds}");
        let edge = (MAX_NODES - 5) as f64 * ds;
        assert_eq!(
            RoadTable::node_count(&r, 0.0, edge * (1.0 - 1e-9)),
            Some(MAX_NODES)
        );
        assert!(!RoadTable::fits(&r, 0.0, edge * 1.001));
        assert!(!RoadTable::fits(&r, 0.0, 5e6));
        assert!(!RoadTable::fits(&r, 0.0, f64::INFINITY));
        assert!(!RoadTable::fits(&r, f64::NAN, 1.0));
        let t = RoadTable::new(&r, 0.0, 5e6);
        assert_eq!(t.nodes.len(), MAX_NODES);
        assert!(t.at(1.0).is_some());
        assert!(t.at(edge * 1.01).is_none());
    }
}
