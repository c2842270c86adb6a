use super::*;

/// `suspension-lab bench`.
pub(super) fn run(cmd: &Command, catalog: &Catalog, out: &mut dyn Write) -> Result<(), Failure> {
    let Command::Bench { model, runs, json } = cmd else {
        return fail("internal: not bench");
    };
    let id = model.as_deref().unwrap_or("full-car");
    let model = catalog.resolve(id)?;
    let (median, runs) = bench(&model, *runs)?;
    if *json {
        w(
            out,
            &format!(
                "{}\n",
                json!({"model": model.id, "median_s": median, "runs": runs})
            ),
        )
    } else {
        w(
            out,
            &format!(
                "model {}: one slider re-run (assemble + exact step 5 s at 1 kHz + 400-point Bode + modes)\nmedian {} ms over {runs} runs (release build; debug builds are 50-100x slower)\n",
                model.id,
                report::num(median * 1e3)
            ),
        )
    }
}

/// Median time of [`crate::experiment::slider_rerun`] on `model`, s, and the run count.
pub fn bench(model: &Arc<Model>, runs: usize) -> Result<(f64, usize), Failure> {
    let runs = runs.clamp(5, 100_000);
    let base = model.defaults();
    let (pi, v0) = base
        .iter()
        .enumerate()
        .find(|(_, v)| **v != 0.0)
        .map(|(i, v)| (i, *v))
        .unwrap_or((0, 0.0));
    let mut sink = 0.0;
    for i in 0..20 {
        sink += crate::experiment::slider_rerun(model, pi, v0 * (1.0 + 0.001 * i as f64))?;
    }
    let mut times = Vec::with_capacity(runs);
    for i in 0..runs {
        let t = std::time::Instant::now();
        sink += crate::experiment::slider_rerun(model, pi, v0 * (1.0 + 0.0001 * (i % 10) as f64))?;
        times.push(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(sink);
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], runs))
}
