use super::*;

/// `suspension-lab compare`.
pub(super) fn run(
    cmd: &Command,
    catalog: &Catalog,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), Failure> {
    let Command::Compare {
        model,
        common,
        road,
        controller,
        method,
        physics,
        dt,
        t_end,
    } = cmd
    else {
        return fail("internal: not compare");
    };
    let (model, params) = load(catalog, model, common)?;
    let roads: Result<Vec<RoadSpec>, _> = road.iter().map(|r| RoadSpec::parse(r)).collect();
    let roads = roads.map_err(|e| format!("--road: {e}"))?;
    if roads.is_empty() {
        return fail("compare needs a road input, e.g. --road step:height=0.05,at=1");
    }
    let controllers: Result<Vec<ControllerSpec>, _> = controller
        .iter()
        .map(|c| ControllerSpec::parse(c))
        .collect();
    let controllers = controllers?;
    let (physics, method, chosen) = super::simulate::physics_and_method(
        physics.as_deref(),
        method.as_deref(),
        &controllers.iter().collect::<Vec<_>>(),
    )?;
    // no --physics and a semi-active controller: the comparison itself makes every run
    // nonlinear and says so once (scenario::compare::physics_of)
    let physics = if chosen.is_some() {
        crate::experiment::Physics::Linear
    } else {
        physics
    };
    let spec = crate::scenario::compare::CompareSpec {
        roads,
        controllers,
        method,
        dt: *dt,
        t_end: *t_end,
        physics,
    };
    {
        let e = experiment(model.clone(), params.clone(), Kind::Modes);
        let (_, ss) = e.system()?;
        let runs = spec.controllers.len() + 1;
        check_budget(*dt, *t_end, &ss, ss.outputs.len(), runs)?;
    }
    let cmp = crate::scenario::compare::compare(&model, &params, &spec)?;
    // said once: in the table, or (JSON, CSV) on stderr
    if let Some(n) = cmp
        .physics_note
        .as_ref()
        .filter(|_| common.json || common.csv)
    {
        let _ = writeln!(err, "note: {}", report::sanitize(n));
    }
    for r in &cmp.runs {
        for wn in &r.warnings {
            let _ = writeln!(
                err,
                "{}",
                report::sanitize(&format!("warning ({}): {wn}", r.label))
            );
        }
    }
    if common.json {
        let mut v = json!({"model": cmp.model, "road": road, "t_end": t_end, "dt": dt, "outputs": cmp.outputs, "event": cmp.event, "runs": cmp.runs, "physics": cmp.physics, "run_in": cmp.run_in});
        if let Some(n) = &cmp.physics_note {
            v["warnings"] = json!([n]);
        }
        return w(out, &format!("{v}\n"));
    }
    if common.csv {
        let mut s = String::from("label,controller,method,body_accel_peak,body_accel_rms,body_peak,body_settling_time,travel_peak,travel_rms,tire_deflection_peak,force_peak,force_rms,body_settling,tire_load_rms,tire_load_rms_pct,lift_off_pct,physics,power,lift_off\n");
        // empty cell: not settled / not applicable (see body_settling), or no tyre load
        let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
        for r in &cmp.runs {
            s.push_str(&format!(
                "{},\"{}\",{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                r.label,
                r.controller.clone().unwrap_or_default(),
                r.method,
                r.body_accel_peak,
                r.body_accel_rms,
                r.body_peak,
                opt(r.body_settling_time),
                r.travel_peak,
                r.travel_rms,
                r.tire_deflection_peak,
                r.force_peak,
                r.force_rms,
                r.body_settling,
                opt(r.tire_load_rms),
                opt(r.tire_load_rms_pct),
                opt(r.lift_off_pct),
                r.physics,
                opt(r.power),
                r.lift_off
            ));
        }
        return w(out, &s);
    }
    w(out, &report::comparison_text(&cmp, &road.join(" ")))
}
