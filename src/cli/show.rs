use super::*;

/// `suspension-lab show`.
pub(super) fn run(cmd: &Command, catalog: &Catalog, out: &mut dyn Write) -> Result<(), Failure> {
    let Command::Show { model, common } = cmd else {
        return fail("internal: not show");
    };
    let (model, params) = load(catalog, model, common)?;
    let e = experiment(model.clone(), params.clone(), Kind::Modes);
    let (mech, ss) = e.system()?;
    if common.json {
        let mat = |m: &nalgebra::DMatrix<f64>| -> Value {
            Value::Array(
                (0..m.nrows())
                    .map(|i| Value::Array((0..m.ncols()).map(|j| json!(m[(i, j)])).collect()))
                    .collect(),
            )
        };
        let eq = mechanics::equations(&model, &params, true)?;
        let eqn = mechanics::equations(&model, &params, false)?;
        let v = json!({
            "model": model.id, "dofs": mech.dofs, "states": ss.states, "inputs": ss.inputs, "outputs": ss.outputs,
            "equations": eq, "equations_numeric": eqn,
            "m": mat(&mech.m), "c": mat(&mech.c), "k": mat(&mech.k),
            "a": mat(&ss.a), "b": mat(&ss.b), "c_out": mat(&ss.c), "d": mat(&ss.d),
        });
        return w(out, &format!("{v}\n"));
    }
    if common.csv {
        return fail("show has no CSV form; use --json");
    }
    w(out, &show_text(&model, &params, &mech, &ss)?)
}

/// The `show` text: parameters, equations (symbolic and numeric), matrices.
pub fn show_text(
    model: &Model,
    params: &[f64],
    mech: &mechanics::Mechanics,
    ss: &crate::lti::StateSpace,
) -> Result<String, Failure> {
    let mut s = format!("model {}: {}\n", model.id, model.title);
    if !model.source.is_empty() {
        s.push_str(&format!("source: {}\n", model.source));
    }
    s.push_str("\nparameters\n");
    let rows: Vec<Vec<String>> = model
        .parameters
        .iter()
        .zip(params)
        .map(|(p, v)| {
            vec![
                p.name.clone(),
                num(*v),
                p.unit.clone(),
                format!("{} .. {}", num(p.min), num(p.max)),
                p.label.clone(),
            ]
        })
        .collect();
    s.push_str(&report::table(
        &["name", "value", "unit", "range", "label"],
        &rows,
    ));
    let dofs: Vec<String> = mech
        .dofs
        .iter()
        .zip(&mech.dof_units)
        .map(|(d, u)| format!("{d} [{u}]"))
        .collect();
    s.push_str(&format!("\nDOFs q: {}\n", dofs.join(", ")));
    s.push_str(&format!("road inputs r: {}\n", mech.roads.join(", ")));
    if !mech.actuators.is_empty() {
        s.push_str(&format!(
            "actuator forces u: {}\n",
            mech.actuators.join(", ")
        ));
    }
    s.push_str("\nequations of motion (z up, from static equilibrium; ' = d/dt)\n");
    for l in mechanics::equations(model, params, true)? {
        s.push_str(&format!("  {l}\n"));
    }
    s.push_str("with numbers:\n");
    for l in mechanics::equations(model, params, false)? {
        s.push_str(&format!("  {l}\n"));
    }
    s.push_str("\nM q'' + C q' + K q = K_r r + C_r r' + B_u u\n\n");
    s.push_str(&report::matrix("M", &mech.m, &mech.dofs, &mech.dofs));
    s.push('\n');
    s.push_str(&report::matrix("C", &mech.c, &mech.dofs, &mech.dofs));
    s.push('\n');
    s.push_str(&report::matrix("K", &mech.k, &mech.dofs, &mech.dofs));
    s.push('\n');
    s.push_str(&report::matrix("K_r", &mech.kr, &mech.dofs, &mech.roads));
    if mech.cr.iter().any(|v| *v != 0.0) {
        s.push('\n');
        s.push_str(&report::matrix("C_r", &mech.cr, &mech.dofs, &mech.roads));
    }
    if !mech.actuators.is_empty() {
        s.push('\n');
        s.push_str(&report::matrix(
            "B_u",
            &mech.bu,
            &mech.dofs,
            &mech.actuators,
        ));
    }
    s.push_str("\nstate space x' = A x + B [r; u], y = C x + D [r; u]\n\n");
    s.push_str(&report::matrix("A", &ss.a, &ss.states, &ss.states));
    s.push('\n');
    s.push_str(&report::matrix("B", &ss.b, &ss.states, &ss.inputs));
    s.push('\n');
    s.push_str(&report::matrix("C", &ss.c, &ss.outputs, &ss.states));
    s.push('\n');
    s.push_str(&report::matrix("D", &ss.d, &ss.outputs, &ss.inputs));
    Ok(s)
}
