use super::*;

/// `suspension-lab bode`.
pub(super) fn run(
    cmd: &Command,
    catalog: &Catalog,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), Failure> {
    let Command::Bode {
        model,
        common,
        from,
        to,
        f_min,
        f_max,
        points,
    } = cmd
    else {
        return fail("internal: not bode");
    };
    let (model, params) = load(catalog, model, common)?;
    let spec = BodeSpec {
        from: from.clone(),
        to: to.clone(),
        f_min: *f_min,
        f_max: *f_max,
        points: *points,
    };
    let mut e = experiment(model.clone(), params, Kind::Bode(spec));
    let note = linearisation_note(&e, "bode", err)?;
    let Outcome::Bode(fr) = e.run()? else {
        return fail("internal: bode");
    };
    if common.json {
        let peaks: Vec<Value> = fr
            .peaks
            .iter()
            .map(|p| {
                // JSON has no infinity: an unbounded peak has no magnitude_db
                if p.unbounded {
                    json!({"f_hz": p.f_hz, "unbounded": true})
                } else {
                    json!({"f_hz": p.f_hz, "magnitude_db": p.magnitude_db, "unbounded": false})
                }
            })
            .collect();
        let v = json!({"model": model.id, "from": fr.from, "to": fr.to, "unit": fr.unit, "f_hz": fr.f_hz, "magnitude_db": fr.magnitude_db, "phase_deg": fr.phase_deg, "peaks": peaks});
        let mut v = v;
        if let Some(n) = note {
            v["warnings"] = json!([n]);
        }
        return w(out, &format!("{v}\n"));
    }
    if common.csv {
        let mut s = String::from("f_hz,magnitude_db,phase_deg\n");
        for i in 0..fr.f_hz.len() {
            s.push_str(&format!(
                "{},{},{}\n",
                fr.f_hz[i], fr.magnitude_db[i], fr.phase_deg[i]
            ));
        }
        return w(out, &s);
    }
    w(out, &report::bode_text(&model.id, &fr))
}
