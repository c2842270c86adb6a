//! Per-student variants: a pack may vary some model parameters per student, so neighbours
//! cannot copy numbers. Declared in `pack.toml`:
//!
//! ```toml
//! [variants]
//! salt = "spring-2027"   # set by the instructor; change it each term
//! cap = 64               # check validates every variant up to this many
//! parameters = [
//!   { name = "ms", min = 250, max = 350, step = 10 },
//!   { name = "k", model = "quarter-car", min = 15000, max = 20000, step = 500 },
//! ]
//! ```
//!
//! A student's value of each parameter is `min + i·step` with `i = FNV-1a(salt, student,
//! name) mod n` over the `n = ⌊(max − min)/step⌋ + 1` values of its range. The pack is then
//! loaded with the models' values replaced ([`super::Pack::with_variant`]), so every answer,
//! slider default and computed value in the prose is exact for the variant.

use crate::catalog::Catalog;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::sync::Arc;
use toml::Spanned;

/// The most variants `check` validates, whatever `cap` says: each one re-checks the whole
/// pack (every chart, answer and inline number), about a second for the built-in pack, so
/// 1024 is some minutes; a `cap` of 10⁹ ran for ever. A larger `cap` is an error at its
/// position in `pack.toml` ([`cap_problem`]), and [`VariantSpec::to_check`] never takes more.
pub const MAX_CAP: usize = 1024;

/// The `[variants]` table of `pack.toml`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSpec {
    #[serde(default)]
    pub salt: String,
    /// `check` validates every variant up to this many (default 64, at most [`MAX_CAP`]);
    /// beyond, the corners of the ranges plus a seeded sample up to the cap. Spanned for the
    /// message at its position.
    #[serde(default = "default_cap")]
    pub cap: Spanned<usize>,
    pub parameters: Vec<VariedParam>,
}

fn default_cap() -> Spanned<usize> {
    Spanned::new(0..0, 64)
}

/// The message for a `cap` past [`MAX_CAP`], with its offset in `pack.toml`.
pub fn cap_problem(spec: &VariantSpec) -> Option<(usize, String)> {
    let cap = *spec.cap.get_ref();
    (cap > MAX_CAP).then(|| {
        (
            spec.cap.span().start,
            format!("variants: cap {cap} is above {MAX_CAP}, the most variants check validates (each one re-checks the whole pack); use a cap of at most {MAX_CAP}"),
        )
    })
}

/// One varied parameter.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariedParam {
    pub name: String,
    /// Only this model's parameter (default: every model of the pack that has it).
    #[serde(default)]
    pub model: Option<String>,
    pub min: f64,
    pub max: f64,
    pub step: f64,
}

/// A variant: by key (`name`, or `model.name` when the parameter names its model) the value.
pub type Variant = BTreeMap<String, f64>;

impl VariedParam {
    /// The key of the parameter in a [`Variant`].
    pub fn key(&self) -> String {
        match &self.model {
            Some(m) => format!("{m}.{}", self.name),
            None => self.name.clone(),
        }
    }

    /// How many values the range holds, at least 1 (and at most `u64::MAX`: a range of
    /// 1e300 over a step of 1e-300 saturates instead of overflowing to 0).
    pub fn count(&self) -> u64 {
        if !(self.step > 0.0 && self.max >= self.min) {
            return 1;
        }
        // `as` saturates (NaN is 0), the add must too
        (((self.max - self.min) / self.step + 1e-9).floor() as u64).saturating_add(1)
    }

    /// The `i`-th value of the range.
    pub fn value(&self, i: u64) -> f64 {
        // rounded to the step's decimals, so 0.1 steps give 0.3, not 0.30000000000000004
        let v = self.min + i.min(self.count() - 1) as f64 * self.step;
        let scale = 1e9;
        let r = (v * scale).round() / scale;
        // past 1.8e299 the scaled value is infinite: the value as it is
        if r.is_finite() {
            r
        } else {
            v
        }
    }
}

/// FNV-1a, 64 bits (stable across platforms and builds, unlike `std`'s hasher).
pub fn fnv1a(parts: &[&str]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for (i, p) in parts.iter().enumerate() {
        if i > 0 {
            h ^= 0x1f;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        for b in p.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

impl VariantSpec {
    /// The student's variant.
    pub fn for_student(&self, student: &str) -> Variant {
        self.parameters
            .iter()
            .map(|p| {
                let i = fnv1a(&[&self.salt, student, &p.key()]) % p.count();
                (p.key(), p.value(i))
            })
            .collect()
    }

    /// How many variants there are (saturating at `u128::MAX`).
    pub fn total(&self) -> u128 {
        self.parameters
            .iter()
            .map(|p| u128::from(p.count()))
            .fold(1, u128::saturating_mul)
    }

    /// The variants `check` validates, and which they are: every one when there are at most
    /// `cap`; else the corners of the ranges (every min/max combination of the first ten
    /// parameters, at most 1024) plus variants drawn with a generator seeded by the salt, up
    /// to `cap` in all. Never more than [`MAX_CAP`].
    pub fn to_check(&self) -> (Vec<Variant>, String) {
        let total = self.total();
        let cap = (*self.cap.get_ref()).min(MAX_CAP);
        let make = |idx: &[u64]| -> Variant {
            self.parameters
                .iter()
                .zip(idx)
                .map(|(p, i)| (p.key(), p.value(*i)))
                .collect()
        };
        if total <= cap as u128 {
            let mut out = Vec::new();
            let mut idx = vec![0u64; self.parameters.len()];
            loop {
                out.push(make(&idx));
                let mut k = 0;
                loop {
                    if k == idx.len() {
                        let n = out.len();
                        return (out, format!("all {n} variants checked"));
                    }
                    idx[k] += 1;
                    if idx[k] < self.parameters[k].count() {
                        break;
                    }
                    idx[k] = 0;
                    k += 1;
                }
            }
        }
        let mut out: Vec<Variant> = Vec::new();
        // 2¹⁰ = MAX_CAP corners at most
        let k = self.parameters.len().min(10);
        for mask in 0..(1u32 << k) {
            let idx: Vec<u64> = self
                .parameters
                .iter()
                .enumerate()
                .map(|(j, p)| {
                    if j < k && mask & (1 << j) != 0 {
                        p.count() - 1
                    } else {
                        0
                    }
                })
                .collect();
            out.push(make(&idx));
        }
        let corners = out.len();
        let mut state = fnv1a(&[&self.salt, "check"]);
        let mut next = || {
            // SplitMix64
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        let mut tries = 0;
        while out.len() < cap.max(corners) && tries < 100 * cap.max(1) {
            tries += 1;
            let idx: Vec<u64> = self.parameters.iter().map(|p| next() % p.count()).collect();
            let v = make(&idx);
            if !out.contains(&v) {
                out.push(v);
            }
        }
        let sampled = out.len() - corners;
        (
            out,
            format!(
                "{} of {total} variants checked: the {corners} corners of the ranges and {sampled} drawn with a generator seeded by the salt",
                corners + sampled
            ),
        )
    }

    /// What is wrong with the declaration, for `catalog`'s models: a parameter no model has,
    /// an empty range or step, a range outside the parameter's bounds.
    pub fn problems(&self, catalog: &Catalog) -> Vec<String> {
        let mut out = Vec::new();
        for p in &self.parameters {
            let models: Vec<&Arc<crate::model::Model>> = catalog
                .models
                .iter()
                .filter(|m| p.model.as_ref().is_none_or(|id| *id == m.id))
                .filter(|m| m.param_index(&p.name).is_some())
                .collect();
            if models.is_empty() {
                out.push(format!(
                    "variants: no model{} has a parameter '{}'",
                    p.model
                        .as_ref()
                        .map_or(String::new(), |m| format!(" '{m}'")),
                    p.name
                ));
            }
            if !(p.step > 0.0 && p.min <= p.max && p.min.is_finite() && p.max.is_finite()) {
                out.push(format!(
                    "variants: '{}' needs min <= max and step > 0 (got min {}, max {}, step {})",
                    p.name, p.min, p.max, p.step
                ));
            }
            for m in models {
                if let Some(par) = m.param_index(&p.name).and_then(|i| m.parameters.get(i)) {
                    if p.min < par.min || p.max > par.max {
                        out.push(format!(
                            "variants: '{}' varies over {} .. {}, outside its bounds {} .. {} in model '{}' (its sliders could not reach the value)",
                            p.name, p.min, p.max, par.min, par.max, m.id
                        ));
                    }
                }
            }
        }
        out
    }

    /// Replaces the varied parameters' values in the models of `catalog` (a parameter keyed
    /// `model.name` only in that model; `name` in every model that has it).
    pub fn apply(variant: &Variant, catalog: &mut Catalog) {
        for m in &mut catalog.models {
            let mut changed = None;
            for (key, v) in variant {
                let (model, name) = match key.split_once('.') {
                    Some((m, n)) => (Some(m), n),
                    None => (None, key.as_str()),
                };
                if model.is_some_and(|id| id != m.id) {
                    continue;
                }
                if let Some(i) = m.param_index(name) {
                    let nm = changed.get_or_insert_with(|| (**m).clone());
                    let nm: &mut crate::model::Model = nm;
                    nm.parameters[i].value = *v;
                }
            }
            if let Some(nm) = changed {
                *m = Arc::new(nm);
            }
        }
    }
}

/// A variant as text: `ms=300, k=18000`.
pub fn describe(v: &Variant) -> String {
    v.iter()
        .map(|(k, x)| format!("{k}={}", crate::fmt_sig(*x, 6)))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> VariantSpec {
        VariantSpec {
            salt: "s".into(),
            cap: Spanned::new(0..0, 64),
            parameters: vec![
                VariedParam {
                    name: "ms".into(),
                    model: None,
                    min: 250.0,
                    max: 350.0,
                    step: 10.0,
                },
                VariedParam {
                    name: "k".into(),
                    model: Some("quarter-car".into()),
                    min: 15000.0,
                    max: 20000.0,
                    step: 500.0,
                },
            ],
        }
    }

    #[test]
    fn fnv1a_matches_the_published_vectors() {
        // FNV-1a 64 test vectors (Fowler, Noll, Vo: "a" and "foobar")
        assert_eq!(fnv1a(&["a"]), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(&["foobar"]), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn a_variant_is_on_the_grid_and_depends_on_student_and_salt() {
        let s = spec();
        assert_eq!(s.parameters[0].count(), 11);
        assert_eq!(s.total(), 11 * 11);
        let a = s.for_student("alice");
        assert_eq!(a, s.for_student("alice"), "reproducible");
        let ms = a["ms"];
        assert!(
            (250.0..=350.0).contains(&ms) && (ms - 250.0) % 10.0 == 0.0,
            "{ms}"
        );
        let k = a["quarter-car.k"];
        assert!((15000.0..=20000.0).contains(&k) && (k - 15000.0) % 500.0 == 0.0);
        // 60 students do not all get one variant
        let distinct: std::collections::BTreeSet<String> = (0..60)
            .map(|i| describe(&s.for_student(&format!("s{i}"))))
            .collect();
        assert!(distinct.len() > 30, "{}", distinct.len());
        let mut t = s.clone();
        t.salt = "other".into();
        let moved = (0..20)
            .filter(|i| t.for_student(&format!("s{i}")) != s.for_student(&format!("s{i}")))
            .count();
        assert!(moved > 10, "another salt gives other variants ({moved})");
    }

    #[test]
    fn check_takes_all_up_to_the_cap_else_corners_and_a_sample() {
        let mut s = spec();
        s.cap = Spanned::new(0..0, 200);
        let (all, how) = s.to_check();
        assert_eq!(all.len(), 121);
        assert!(how.contains("all 121"), "{how}");
        s.cap = Spanned::new(0..0, 10);
        let (some, how) = s.to_check();
        assert_eq!(some.len(), 10);
        for corner in [
            (250.0, 15000.0),
            (350.0, 15000.0),
            (250.0, 20000.0),
            (350.0, 20000.0),
        ] {
            assert!(some
                .iter()
                .any(|v| v["ms"] == corner.0 && v["quarter-car.k"] == corner.1));
        }
        assert!(
            how.contains("4 corners") && how.contains("6 drawn"),
            "{how}"
        );
    }

    /// Found by the fuzzer (tests/suite/fuzz.rs, pack case 24): a range of more than 2⁶⁴
    /// steps overflowed `count` (a panic in debug, a count of 0 and a division by zero in
    /// `for_student` in release), and three such ranges overflowed `total`.
    #[test]
    fn huge_ranges_saturate_instead_of_overflowing() {
        let p = VariedParam {
            name: "k".into(),
            model: None,
            min: 0.0,
            max: 1e300,
            step: 1e-300,
        };
        assert_eq!(p.count(), u64::MAX);
        let mut s = spec();
        s.parameters = vec![p.clone(), p.clone(), p];
        assert_eq!(s.total(), u128::MAX);
        let v = s.for_student("alice");
        assert!(v.values().all(|x| (0.0..=1e300).contains(x)), "{v:?}");
        let (checked, _) = s.to_check();
        assert!(!checked.is_empty() && checked.len() <= MAX_CAP);
    }

    /// A cap past MAX_CAP is refused with its offset, and to_check never takes more than
    /// MAX_CAP variants nor more than 1024 corners (12 parameters: 4096 corners before).
    #[test]
    fn the_cap_and_the_corners_are_bounded() {
        let mut s = spec();
        s.cap = Spanned::new(40..50, 1_000_000_000);
        let (at, msg) = cap_problem(&s).unwrap();
        assert_eq!(at, 40);
        assert!(msg.contains("cap 1000000000 is above 1024"), "{msg}");
        let (v, how) = s.to_check();
        // 121 variants in all, below the clamped cap: all of them
        assert_eq!(v.len(), 121, "{how}");
        s.cap = Spanned::new(0..0, MAX_CAP);
        assert!(cap_problem(&s).is_none());
        let mut wide = spec();
        wide.cap = Spanned::new(0..0, 1_000_000_000);
        wide.parameters = (0..12)
            .map(|i| VariedParam {
                name: format!("p{i}"),
                model: None,
                min: 0.0,
                max: 10.0,
                step: 1.0,
            })
            .collect();
        let (v, how) = wide.to_check();
        // 11¹² variants: 1024 corners (the first ten parameters at min/max) fill MAX_CAP
        assert_eq!(v.len(), MAX_CAP, "{how}");
        assert!(
            how.contains("1024 corners") && how.contains("0 drawn"),
            "{how}"
        );
    }
}
