use super::*;

/// `suspension-lab models`.
pub(super) fn run(cmd: &Command, catalog: &Catalog, out: &mut dyn Write) -> Result<(), Failure> {
    let Command::Models { json } = cmd else {
        return fail("internal: not models");
    };
    if *json {
        let list: Vec<Value> = catalog
            .models
            .iter()
            .map(
                |m| json!({"id": m.id, "title": m.title, "dofs": m.dofs.len(), "source": m.source}),
            )
            .collect();
        w(out, &format!("{}\n", json!({ "models": list })))
    } else {
        let rows: Vec<Vec<String>> = catalog
            .models
            .iter()
            .map(|m| {
                vec![
                    m.id.clone(),
                    m.dofs.len().to_string(),
                    m.title.clone(),
                    m.source.clone(),
                ]
            })
            .collect();
        w(
            out,
            &report::table(&["id", "DOFs", "title", "source"], &rows),
        )
    }
}
