use super::*;

/// `suspension-lab modes`.
pub(super) fn run(
    cmd: &Command,
    catalog: &Catalog,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), Failure> {
    let Command::Modes { model, common } = cmd else {
        return fail("internal: not modes");
    };
    let (model, params) = load(catalog, model, common)?;
    let mut e = experiment(model.clone(), params, Kind::Modes);
    let note = linearisation_note(&e, "modes", err)?;
    let Outcome::Modes(m) = e.run()? else {
        return fail("internal: modes");
    };
    if common.json {
        let und: Vec<Value> = m
            .undamped
            .iter()
            .map(|u| {
                let shape: Map<String, Value> = m
                    .dofs
                    .iter()
                    .zip(u.shape.iter())
                    .map(|(d, v)| (d.clone(), json!(v)))
                    .collect();
                let scaled: Map<String, Value> = m
                    .dofs
                    .iter()
                    .zip(u.scaled.iter())
                    .map(|(d, v)| (d.clone(), json!(v)))
                    .collect();
                json!({"freq_hz": u.freq_hz, "shape": shape, "shape_scaled": scaled})
            })
            .collect();
        let dam: Vec<Value> = m
            .damped
            .iter()
            .map(|d| {
                // freq_hz and damping_ratio as MATLAB's damp (ζ = 1 for a real λ)
                let mut v = json!({"eigenvalue": [d.eigenvalue.re, d.eigenvalue.im], "freq_hz": d.freq_hz, "natural_freq_hz": d.freq_hz, "damped_freq_hz": d.damped_freq_hz, "damping_ratio": d.damping_ratio, "real": d.real});
                if let Some(tau) = d.time_constant_s {
                    v["time_constant_s"] = json!(tau);
                }
                v
            })
            .collect();
        let mut v = json!({"model": model.id, "dofs": m.dofs, "undamped": und, "damped": dam});
        if let Some(n) = note {
            v["warnings"] = json!([n]);
        }
        return w(out, &format!("{v}\n"));
    }
    if common.csv {
        let mut s = String::from("kind,mode,freq_hz,damping_ratio");
        for d in &m.dofs {
            s.push_str(&format!(",{d}"));
        }
        s.push('\n');
        for (i, u) in m.undamped.iter().enumerate() {
            s.push_str(&format!("undamped,{},{},", i + 1, u.freq_hz));
            for v in u.shape.iter() {
                s.push_str(&format!(",{v}"));
            }
            s.push('\n');
        }
        for (i, d) in m.damped.iter().enumerate() {
            s.push_str(&format!(
                "damped,{},{},{}",
                i + 1,
                d.freq_hz,
                d.damping_ratio
            ));
            s.push_str(&",".repeat(m.dofs.len()));
            s.push('\n');
        }
        return w(out, &s);
    }
    w(out, &report::modes_text(&model.id, &m))
}
