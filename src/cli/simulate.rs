use super::*;
use crate::experiment::{Physics, Warning};

/// `suspension-lab simulate`.
pub(super) fn run(
    cmd: &Command,
    catalog: &Catalog,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), Failure> {
    let Command::Simulate { model, common, sim } = cmd else {
        return fail("internal: not simulate");
    };
    let (model, params) = load(catalog, model, common)?;
    let (spec, note) = simulation_noted(sim)?;
    if let Some(n) = &note {
        let _ = writeln!(err, "note: {}", report::sanitize(&n.to_string()));
    }
    let n_out = spec.outputs.len();
    let (dt, t_end) = (spec.dt, spec.t_end);
    let mut e = experiment(model.clone(), params, Kind::Simulate(spec));
    let (_, ss) = e.system()?;
    let n_out = if n_out == 0 { ss.outputs.len() } else { n_out };
    check_budget(dt, t_end, &ss, n_out, 1)?;
    let Outcome::Series(mut s) = e.run()? else {
        return fail("internal: simulate");
    };
    for wn in &s.warnings {
        let _ = writeln!(err, "warning: {}", report::sanitize(&wn.to_string()));
    }
    // the note was printed first; JSON carries it with the run's warnings
    if let Some(n) = note {
        s.warnings.insert(0, n);
    }
    if common.json {
        write_json(out, &model.id, &s)?;
    } else if common.csv {
        write_csv(out, &s)?;
    } else {
        w(out, &report::series_text(&s))?;
        w(out, &physics_text(&s))?;
    }
    if s.diverged_at.is_some() {
        return fail(
            "the solution diverged (see the warning above); use a smaller --dt or another --method",
        );
    }
    Ok(())
}

/// What the table adds for nonlinear physics: the located events and the power (nothing for
/// a linear run, whose table is as it always was).
fn physics_text(s: &crate::experiment::Series) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    if s.physics == Physics::Linear {
        return out;
    }
    let _ = writeln!(
        out,
        "physics nonlinear: {} events (lift_off, touch_down, stop_contact, stop_release)",
        s.nonlinear_events.len()
    );
    for e in &s.nonlinear_events {
        let _ = writeln!(
            out,
            "  t = {} s  {}  {}",
            crate::fmt_sig(e.t, 6),
            e.element,
            e.kind.name()
        );
    }
    for (name, p) in &s.power {
        let _ = writeln!(out, "power {name}: mean |F·v| = {} W", num(*p));
    }
    out
}

/// Builds a [`Simulation`] from command-line options.
pub fn simulation(sim: &SimArgs) -> Result<Simulation, Failure> {
    simulation_noted(sim).map(|(s, _)| s)
}

/// [`simulation`] with the note to give when a semi-active controller chose nonlinear
/// physics ([`physics_and_method`]).
pub fn simulation_noted(sim: &SimArgs) -> Result<(Simulation, Option<Warning>), Failure> {
    let roads: Result<Vec<RoadSpec>, _> = sim.road.iter().map(|r| RoadSpec::parse(r)).collect();
    let roads = roads.map_err(|e| format!("--road: {e}"))?;
    let initial = parse_assignments(&sim.initial, "--initial")?;
    let controller = match &sim.controller {
        Some(c) => Some(ControllerSpec::parse(c)?),
        None => None,
    };
    let (physics, method, note) = physics_and_method(
        sim.physics.as_deref(),
        sim.method.as_deref(),
        &controller.iter().collect::<Vec<_>>(),
    )?;
    let sim = Simulation {
        roads,
        initial,
        outputs: sim.output.clone(),
        method,
        dt: sim.dt,
        t_end: sim.t_end,
        controller,
        physics,
    };
    Ok((sim, note))
}

/// A run's `"nonlinear_events"`: `{"t", "element", "kind"}` in time order (empty for linear
/// physics).
pub(super) fn nonlinear_events(s: &crate::experiment::Series) -> Vec<Value> {
    s.nonlinear_events
        .iter()
        .map(|e| json!({"t": e.t, "element": e.element, "kind": e.kind.name()}))
        .collect()
}

/// Response metrics of every output of a run.
fn metrics_of(s: &crate::experiment::Series) -> Vec<(String, crate::analysis::Metrics)> {
    s.outputs
        .iter()
        .zip(&s.final_values)
        .map(|((n, _, y), f)| (n.clone(), crate::analysis::metrics(&s.t, y, *f, &s.event)))
        .collect()
}

/// A write error as a [`Failure`].
fn io_fail(e: std::io::Error) -> Failure {
    Failure {
        message: format!("cannot write output: {e}"),
        code: 1,
    }
}

/// `simulate --json`, streamed: the layout of docs/contracts.md (one object, keys sorted as serde_json
/// sorts a map), written sample by sample through a buffer instead of built as one text, so the
/// output costs a few KB on top of the samples.
fn write_json(
    out: &mut dyn Write,
    model: &str,
    s: &crate::experiment::Series,
) -> Result<(), Failure> {
    use std::collections::BTreeMap;
    #[derive(serde::Serialize)]
    struct Doc<'a> {
        #[serde(skip_serializing_if = "Option::is_none")]
        diverged_at: Option<f64>,
        event: Value,
        #[serde(skip_serializing_if = "BTreeMap::is_empty")]
        forces: BTreeMap<&'a str, &'a [f64]>,
        method: &'a str,
        metrics: Map<String, Value>,
        model: &'a str,
        nonlinear_events: Vec<Value>,
        physics: &'a str,
        #[serde(skip_serializing_if = "BTreeMap::is_empty")]
        power: BTreeMap<&'a str, f64>,
        series: BTreeMap<&'a str, &'a [f64]>,
        t: &'a [f64],
        units: BTreeMap<&'a str, &'a str>,
        #[serde(skip_serializing_if = "<[crate::experiment::Warning]>::is_empty")]
        warnings: &'a [crate::experiment::Warning],
    }
    // metrics as in the table: null settling_time unless settling == "settled"
    let metrics: Map<String, Value> = metrics_of(s)
        .into_iter()
        .map(|(n, m)| {
            let o = json!({"peak_abs": m.peak, "t_peak": m.peak_time, "static": m.static_value, "at_t_end": m.at_t_end, "overshoot_pct": m.overshoot_pct, "settling_time": m.settling.time(), "settling": m.settling.status(), "settling_band": m.band, "rms": m.rms});
            (n, o)
        })
        .collect();
    let doc = Doc {
        diverged_at: s.diverged_at,
        event: json!(s.event),
        forces: s
            .forces
            .iter()
            .map(|(n, y)| (n.as_str(), y.as_slice()))
            .collect(),
        method: s.method.name(),
        metrics,
        model,
        nonlinear_events: nonlinear_events(s),
        physics: s.physics.name(),
        power: s.power.iter().map(|(n, p)| (n.as_str(), *p)).collect(),
        series: s
            .outputs
            .iter()
            .map(|(n, _, y)| (n.as_str(), y.as_slice()))
            .collect(),
        t: &s.t,
        units: s
            .outputs
            .iter()
            .map(|(n, u, _)| (n.as_str(), u.as_str()))
            .collect(),
        warnings: &s.warnings,
    };
    let mut buf = std::io::BufWriter::with_capacity(64 * 1024, out);
    serde_json::to_writer(&mut buf, &doc).map_err(|e| io_fail(e.into()))?;
    buf.write_all(b"\n").map_err(io_fail)?;
    buf.flush().map_err(io_fail)
}

/// `simulate --csv`, streamed row by row through a 64 KB buffer: a header `t,OUTPUT...`, then
/// one row a sample. Fields go through the `csv` crate, so an output named with a comma, a
/// quote or a line break is quoted (RFC 4180) and every row has as many fields as the header.
/// Numbers are written as Rust's `Display` writes an `f64` (the shortest text that reads back
/// to the same value).
fn write_csv(out: &mut dyn Write, s: &crate::experiment::Series) -> Result<(), Failure> {
    let mut csv = csv_writer(out);
    let mut field = String::new();
    let mut rows = || -> csv::Result<()> {
        csv.write_field("t")?;
        for (n, _, _) in &s.outputs {
            csv.write_field(n)?;
        }
        csv.write_record(None::<&[u8]>)?;
        for (k, t) in s.t.iter().enumerate() {
            for v in std::iter::once(*t).chain(s.outputs.iter().map(|(_, _, y)| y[k])) {
                field.clear();
                let _ = std::fmt::Write::write_fmt(&mut field, format_args!("{v}"));
                csv.write_field(&field)?;
            }
            csv.write_record(None::<&[u8]>)?;
        }
        csv.flush()?;
        Ok(())
    };
    rows().map_err(csv_fail)
}

/// The physics and method of a run from `--physics` and `--method` (either may be absent) and
/// the controllers it runs, with the note to give when a semi-active controller chose the
/// physics:
/// - `--physics` absent: linear, unless a controller is semi-active (`skyhook:`,
///   `groundhook:`), which runs only in nonlinear physics: nonlinear, and
///   [`Warning::NonlinearSelected`] says so;
/// - `--physics linear` with a semi-active controller: refused, naming it;
/// - the method: `--method`, else exact (linear) or rk45 (nonlinear); nonlinear physics
///   refuses exact (the matrix exponential solves the linear model only).
pub fn physics_and_method(
    physics: Option<&str>,
    method: Option<&str>,
    controllers: &[&ControllerSpec],
) -> Result<(Physics, Method, Option<Warning>), Failure> {
    let semi = controllers
        .iter()
        .find(|c| matches!(c.controller, control::Controller::SemiActive(_)));
    let (physics, note) = match physics.map(str::trim) {
        None => match semi {
            Some(c) => (
                Physics::Nonlinear,
                Some(Warning::NonlinearSelected {
                    controller: c.text.clone(),
                }),
            ),
            None => (Physics::Linear, None),
        },
        Some(p) => {
            let physics = Physics::parse(p).ok_or_else(|| {
                format!("unknown physics '{p}'; use --physics linear or --physics nonlinear")
            })?;
            if let (Physics::Linear, Some(c)) = (physics, semi) {
                return fail(format!(
                    "controller '{}' is a semi-active damper law, which runs only in nonlinear physics; use --physics nonlinear (or leave --physics out)",
                    c.text
                ));
            }
            (physics, None)
        }
    };
    let method = match method {
        None if physics == Physics::Nonlinear => Method::Rk45,
        None => Method::Exact,
        Some(m) => Method::parse(m).ok_or_else(|| {
            format!(
                "unknown method '{m}'; methods: {}",
                crate::experiment::method_names()
            )
        })?,
    };
    if physics == Physics::Nonlinear && method == Method::Exact {
        return fail(
            "--method exact solves the linear model only; nonlinear physics takes rk45 (its default), rk4 or euler",
        );
    }
    Ok((physics, method, note))
}
