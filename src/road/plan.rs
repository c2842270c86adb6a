//! The routes of a [`RoadSet`] resolved once into what [`RoadSet::eval`] reads per call.
//!
//! Each input sums its terms (in route order): a profile at `t − delay`, or a tabulated random
//! road at the distance `speed·(t − delay)`. Per call, the terms are computed in three kinds:
//! - tabulated terms in groups that read the same distance on tables of the same grid (the
//!   left and right wheels of an axle, whose tracks' tables share their nodes): one
//!   [`RoadTable::locate`] per group, one [`RoadTable::combine`] per wheel;
//! - the other terms from their profiles;
//! - a profile that reaches an earlier input at the same delay (a sine or a step on every
//!   wheel, not a track's own random road): a copy of that value.
//!
//! Every value is the one [`RoadTable::at`] or [`Profile::value`] gives for the term alone.

use super::{Profile, RandomRoad, RoadSet, RoadTable};
use std::sync::Arc;

/// Plans of up to this many terms keep their values on the stack; longer ones (many road
/// specifications at once) evaluate term by term without sharing.
const MEMO: usize = 16;

/// One term: `sources[source]` at `t − delay`, or table `table` at `speed·(t − delay)` (the
/// profile itself outside the table).
#[derive(Debug, Clone, Copy)]
struct Term {
    delay: f64,
    source: usize,
    table: Option<usize>,
    speed: f64,
}

/// A tabulated term and its table.
type Member = (usize, Arc<RoadTable>);

/// Tabulated terms that read one distance: `members[range]` as (term, table).
#[derive(Debug, Clone)]
struct Group {
    delay: f64,
    speed: f64,
    /// The table whose grid the members share.
    table: Arc<RoadTable>,
    range: (usize, usize),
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
    groups: Vec<Group>,
    /// (term, table), group by group.
    members: Vec<Member>,
    /// Every input has one term, and every term is in a group: `eval` writes the groups'
    /// values straight into the inputs.
    single: bool,
    /// Terms evaluated from their profiles.
    direct: Vec<usize>,
    /// (term, earlier term with the same value).
    copies: Vec<(usize, usize)>,
}

impl Plan {
    /// Resolves the routes of `set` (with its tables as they are now).
    pub(super) fn of(set: &RoadSet) -> Plan {
        let mut plan = Plan {
            sources: set.profiles.clone(),
            ..Plan::default()
        };
        // the base profile each term reads when it is not a track's own (for the copies)
        let mut base: Vec<Option<usize>> = Vec::new();
        for (i, routes) in set.routes.iter().enumerate() {
            for &(p, delay) in routes {
                let own = set.track_profiles.get(p).and_then(|tp| tp.get(i)?.as_ref());
                let source = match own {
                    Some(prof) => {
                        plan.sources.push(prof.clone());
                        plan.sources.len() - 1
                    }
                    None => p,
                };
                let (table, speed) = match (set.table_of(p, i), &plan.sources[source]) {
                    (Some(k), Profile::Random(r)) if k < set.tables.len() => (Some(k), r.speed),
                    _ => (None, 0.0),
                };
                plan.terms.push(Term {
                    delay,
                    source,
                    table,
                    speed,
                });
                base.push(own.is_none().then_some(p));
            }
            plan.ends.push(plan.terms.len());
        }
        // copies, groups of tabulated terms, direct terms
        let mut grouped: Vec<(Group, Vec<Member>)> = Vec::new();
        for (j, term) in plan.terms.iter().enumerate() {
            let earlier = base[j].and_then(|p| {
                (0..j).find(|&e| base[e] == Some(p) && plan.terms[e].delay == term.delay)
            });
            if let Some(e) = earlier {
                plan.copies.push((j, e));
                continue;
            }
            let Some(tb) = term.table else {
                plan.direct.push(j);
                continue;
            };
            let table = set.tables[tb].1.clone();
            let shared = grouped.iter_mut().find(|(g, _)| {
                g.delay == term.delay && g.speed == term.speed && g.table.same_grid(&table)
            });
            match shared {
                Some((_, m)) => m.push((j, table)),
                None => grouped.push((
                    Group {
                        delay: term.delay,
                        speed: term.speed,
                        table: table.clone(),
                        range: (0, 0),
                    },
                    vec![(j, table)],
                )),
            }
        }
        for (mut g, m) in grouped {
            g.range = (plan.members.len(), plan.members.len() + m.len());
            plan.members.extend(m);
            plan.groups.push(g);
        }
        plan.single = plan.ends.iter().enumerate().all(|(i, &end)| end == i + 1)
            && plan.members.len() == plan.terms.len();
        plan
    }

    /// The inputs at time `t` into `out` (see [`RoadSet::eval`]).
    #[inline]
    pub(super) fn eval(&self, tables: &[(RandomRoad, Arc<RoadTable>)], t: f64, out: &mut [f64]) {
        if self.single && out.len() == self.terms.len() {
            // a random road alone: term j is input j (the sum of one term is 0 + it)
            return self.eval_groups(t, |j, z| out[j] = 0.0 + z);
        }
        if self.terms.len() > MEMO {
            return self.eval_each(tables, t, out);
        }
        let mut v = [0.0; MEMO];
        self.eval_groups(t, |j, z| v[j] = z);
        for &j in &self.direct {
            let term = &self.terms[j];
            v[j] = self.sources[term.source].value(t - term.delay);
        }
        for &(j, e) in &self.copies {
            v[j] = v[e];
        }
        let mut start = 0;
        for (o, &end) in out.iter_mut().zip(&self.ends) {
            *o = v[start..end].iter().fold(0.0, |sum, x| sum + x);
            start = end;
        }
    }

    /// The grouped terms' values at `t`, as `put(term, value)`.
    #[inline]
    fn eval_groups(&self, t: f64, mut put: impl FnMut(usize, f64)) {
        for g in &self.groups {
            let td = t - g.delay;
            let members = &self.members[g.range.0..g.range.1];
            match g.table.locate(g.speed * td) {
                Some(at) => {
                    for (j, tb) in members {
                        put(*j, tb.combine(&at));
                    }
                }
                None => {
                    for (j, _) in members {
                        put(*j, self.sources[self.terms[*j].source].value(td));
                    }
                }
            }
        }
    }

    /// [`Plan::eval`] term by term (plans longer than [`MEMO`]).
    fn eval_each(&self, tables: &[(RandomRoad, Arc<RoadTable>)], t: f64, out: &mut [f64]) {
        let mut start = 0;
        for (o, &end) in out.iter_mut().zip(&self.ends) {
            *o = self.terms[start..end].iter().fold(0.0, |sum, term| {
                let td = t - term.delay;
                let z = term
                    .table
                    .and_then(|k| tables.get(k)?.1.at(term.speed * td))
                    .unwrap_or_else(|| self.sources[term.source].value(td));
                sum + z
            });
            start = end;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::RoadSpec;
    use super::*;

    /// A random road under four wheels (two axles, two tracks): the tracks' tables share their
    /// grid, so each axle locates its distance once (two groups of two), and the plan writes
    /// the inputs directly.
    #[test]
    fn a_random_road_under_four_wheels_locates_once_per_axle() {
        let spec = RoadSpec::parse("random:class=C,speed=20,seed=1").unwrap();
        let names: Vec<String> = ["fl", "fr", "rl", "rr"].map(String::from).to_vec();
        let mut set = RoadSet::new(
            &[spec],
            &names,
            &[1.3, 1.3, -1.2, -1.2],
            &[0.8, -0.8, 0.8, -0.8],
        )
        .unwrap();
        set.tabulate(-1e-3, 5.0, None);
        let plan = &set.plan;
        assert_eq!(set.tables.len(), 2);
        assert_eq!(plan.groups.len(), 2);
        assert!(plan.groups.iter().all(|g| g.range.1 - g.range.0 == 2));
        assert!(plan.single && plan.copies.is_empty() && plan.direct.is_empty());
    }
}
