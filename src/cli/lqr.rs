use super::*;

/// `suspension-lab lqr`.
pub(super) fn run(
    cmd: &Command,
    catalog: &Catalog,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), Failure> {
    let Command::Lqr {
        model,
        common,
        weight,
        r,
    } = cmd
    else {
        return fail("internal: not lqr");
    };
    let (model, params) = load(catalog, model, common)?;
    let e = experiment(model.clone(), params, Kind::Modes);
    let (_, ss) = e.system()?;
    let note = linearisation_note(&e, "lqr", err)?;
    let weights = parse_assignments(weight, "--weight")?;
    if weights.is_empty() {
        return fail("lqr needs at least one --weight NAME=VALUE, e.g. --weight travel=1000");
    }
    let spec_text = format!(
        "lqr:weights={},r={r}",
        weights
            .iter()
            .map(|(n, v)| format!("{n}:{v}"))
            .collect::<Vec<_>>()
            .join(";")
    );
    let spec = ControllerSpec::parse(&spec_text)?;
    let control::Controller::Lqr(l) = &spec.controller else {
        return fail("internal: lqr spec");
    };
    let d = control::lqr(&ss, l, &model.id, &crate::cancel::Token::never())?;
    for wn in &d.warnings {
        let _ = writeln!(err, "{}", report::sanitize(&format!("warning: {wn}")));
    }
    if common.json {
        let k: Vec<Value> = (0..d.k.nrows())
            .map(|i| json!((0..d.k.ncols()).map(|j| d.k[(i, j)]).collect::<Vec<_>>()))
            .collect();
        let ev = |v: &[nalgebra::Complex<f64>]| -> Vec<Value> {
            report::sorted_eigs(v)
                .iter()
                .map(|l| json!([l.re, l.im]))
                .collect()
        };
        let wts: Map<String, Value> = weights.iter().map(|(n, v)| (n.clone(), json!(v))).collect();
        let v = json!({
            "model": model.id, "states": d.states, "actuators": d.actuators, "k": k,
            "closed_loop_eigenvalues": ev(&d.closed_loop_eigenvalues),
            "open_loop_eigenvalues": ev(&d.open_loop_eigenvalues),
            "riccati_residual": d.riccati_residual, "weights": wts, "r": r,
            "warnings": note.iter().map(|n| n.to_string()).chain(d.warnings.iter().map(|w| w.to_string())).collect::<Vec<_>>(),
        });
        return w(out, &format!("{v}\n"));
    }
    if common.csv {
        let mut s = String::from("actuator");
        for st in &d.states {
            s.push(',');
            s.push_str(st);
        }
        s.push('\n');
        for (i, a) in d.actuators.iter().enumerate() {
            s.push_str(a);
            for j in 0..d.k.ncols() {
                s.push_str(&format!(",{}", d.k[(i, j)]));
            }
            s.push('\n');
        }
        return w(out, &s);
    }
    w(out, &report::lqr_text(&model.id, &weights, r, &d))
}
