use super::*;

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
    let spec = simulation(sim)?;
    let mut e = experiment(model.clone(), params, Kind::Simulate(spec));
    let Outcome::Series(s) = e.run()? else {
        return fail("internal: simulate");
    };
    for wn in &s.warnings {
        let _ = writeln!(err, "warning: {wn}");
    }
    if common.json {
        let series: Map<String, Value> = s
            .outputs
            .iter()
            .map(|(n, _, y)| (n.clone(), json!(y)))
            .collect();
        let units: Map<String, Value> = s
            .outputs
            .iter()
            .map(|(n, u, _)| (n.clone(), json!(u)))
            .collect();
        let mut v = json!({"model": model.id, "method": s.method.name(), "t": s.t, "series": series, "units": units});
        if !s.forces.is_empty() {
            let f: Map<String, Value> = s
                .forces
                .iter()
                .map(|(n, y)| (n.clone(), json!(y)))
                .collect();
            v["forces"] = Value::Object(f);
        }
        // metrics as in the table: null settling_time unless settling == "settled"
        let metrics: Map<String, Value> = metrics_of(&s)
            .into_iter()
            .map(|(n, m)| {
                let o = json!({"peak_abs": m.peak, "t_peak": m.peak_time, "static": m.static_value, "at_t_end": m.at_t_end, "overshoot_pct": m.overshoot_pct, "settling_time": m.settling.time(), "settling": m.settling.status(), "settling_band": m.band, "rms": m.rms});
                (n, o)
            })
            .collect();
        v["metrics"] = Value::Object(metrics);
        v["event"] = json!(s.event);
        if let Some(t) = s.diverged_at {
            v["diverged_at"] = json!(t);
        }
        if !s.warnings.is_empty() {
            v["warnings"] = json!(s.warnings);
        }
        w(out, &format!("{v}\n"))?;
    } else if common.csv {
        let mut txt = String::from("t");
        for (n, _, _) in &s.outputs {
            txt.push(',');
            txt.push_str(n);
        }
        txt.push('\n');
        for (k, t) in s.t.iter().enumerate() {
            txt.push_str(&format!("{t}"));
            for (_, _, y) in &s.outputs {
                txt.push_str(&format!(",{}", y[k]));
            }
            txt.push('\n');
        }
        w(out, &txt)?;
    } else {
        w(out, &report::series_text(&s))?;
    }
    if s.diverged_at.is_some() {
        return fail(
            "the solution diverged (see the warning above); use a smaller --dt or another --method",
        );
    }
    Ok(())
}

/// Builds a [`Simulation`] from command-line options.
pub fn simulation(sim: &SimArgs) -> Result<Simulation, Failure> {
    let method = Method::parse(&sim.method).ok_or_else(|| {
        format!(
            "unknown method '{}'; methods: {}",
            sim.method,
            crate::experiment::method_names()
        )
    })?;
    let roads: Result<Vec<RoadSpec>, _> = sim.road.iter().map(|r| RoadSpec::parse(r)).collect();
    let roads = roads.map_err(|e| format!("--road: {e}"))?;
    let initial = parse_assignments(&sim.initial, "--initial")?;
    let controller = match &sim.controller {
        Some(c) => Some(ControllerSpec::parse(c)?),
        None => None,
    };
    Ok(Simulation {
        roads,
        initial,
        outputs: sim.output.clone(),
        method,
        dt: sim.dt,
        t_end: sim.t_end,
        controller,
    })
}

/// Response metrics of every output of a run.
fn metrics_of(s: &crate::experiment::Series) -> Vec<(String, crate::analysis::Metrics)> {
    s.outputs
        .iter()
        .zip(&s.final_values)
        .map(|((n, _, y), f)| (n.clone(), crate::analysis::metrics(&s.t, y, *f, &s.event)))
        .collect()
}
