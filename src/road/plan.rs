//! The routes of a [`RoadSet`] resolved once into what [`RoadSet::eval`] reads per call: for
//! each input the list of its terms, each a profile at a delay, or a tabulated random road at
//! a distance shift, with the profiles it shares with an earlier input found once, not per
//! call.

use super::{Profile, RoadSet, RoadTable};
use std::sync::Arc;

/// No table, no earlier term.
const NONE: usize = usize::MAX;

/// Terms whose values are kept for the later inputs that read the same profile at the same
/// delay (a sine or a step on every wheel); past it the terms are evaluated each.
const MEMO: usize = 16;

/// One term of an input: `sources[source]` at `t − delay`, or its table at the distance
/// `speed·(t − delay)` (the profile itself outside the table).
#[derive(Debug, Clone, Copy)]
struct Term {
    delay: f64,
    source: usize,
    /// Index into the set's tables, or [`NONE`].
    table: usize,
    /// The tabulated road's speed, m/s.
    speed: f64,
    /// An earlier term (< [`MEMO`]) with the same value, or [`NONE`].
    same_as: usize,
}

/// The flat evaluation plan of a [`RoadSet`].
#[derive(Debug, Clone, Default)]
pub(super) struct Plan {
    /// Input by input, in route order.
    terms: Vec<Term>,
    /// Input i sums `terms[ends[i − 1]..ends[i]]`.
    ends: Vec<usize>,
    /// The profiles the terms read: the set's profiles, then each track's own.
    sources: Vec<Profile>,
}

impl Plan {
    /// Resolves the routes of `set` (its tables as they are now).
    pub(super) fn of(set: &RoadSet) -> Plan {
        let mut sources = set.profiles.clone();
        let mut terms: Vec<Term> = Vec::new();
        let mut ends = Vec::with_capacity(set.routes.len());
        for (i, routes) in set.routes.iter().enumerate() {
            for &(p, delay) in routes {
                let own = set.track_profiles.get(p).and_then(|tp| tp.get(i)?.as_ref());
                let source = match own {
                    Some(prof) => {
                        sources.push(prof.clone());
                        sources.len() - 1
                    }
                    None => p,
                };
                let (table, speed) = match (set.table_of(p, i), &sources[source]) {
                    (Some(k), Profile::Random(r)) if k < set.tables.len() => (k, r.speed),
                    _ => (NONE, 0.0),
                };
                // the same profile at the same delay (not a track's own): the same value
                let same_as = if own.is_none() {
                    terms
                        .iter()
                        .take(MEMO)
                        .position(|u| u.source == p && u.delay == delay)
                        .unwrap_or(NONE)
                } else {
                    NONE
                };
                terms.push(Term {
                    delay,
                    source,
                    table,
                    speed,
                    same_as,
                });
            }
            ends.push(terms.len());
        }
        Plan {
            terms,
            ends,
            sources,
        }
    }

    /// The inputs at time `t` into `out` (see [`RoadSet::eval`]).
    #[inline]
    pub(super) fn eval(
        &self,
        tables: &[(super::RandomRoad, Arc<RoadTable>)],
        t: f64,
        out: &mut [f64],
    ) {
        let mut memo = [0.0; MEMO];
        let mut k = 0;
        for (o, &end) in out.iter_mut().zip(&self.ends) {
            let mut sum = 0.0;
            while k < end {
                let term = &self.terms[k];
                let v = if term.same_as < k {
                    memo[term.same_as]
                } else {
                    let td = t - term.delay;
                    let tabulated = tables
                        .get(term.table)
                        .and_then(|(_, tb)| tb.at(term.speed * td));
                    match tabulated {
                        Some(z) => z,
                        None => self.sources[term.source].value(td),
                    }
                };
                if k < MEMO {
                    memo[k] = v;
                }
                sum += v;
                k += 1;
            }
            *o = sum;
        }
    }
}
