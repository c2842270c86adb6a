use super::*;

/// `suspension-lab bench`.
pub(super) fn run(cmd: &Command, catalog: &Catalog, out: &mut dyn Write) -> Result<(), Failure> {
    let Command::Bench {
        model,
        runs,
        json,
        physics,
        road,
        t_end,
    } = cmd
    else {
        return fail("internal: not bench");
    };
    let id = model.as_deref().unwrap_or("full-car");
    let model = catalog.resolve(id)?;
    if physics.is_some() || !road.is_empty() {
        return run_simulation(&model, physics.as_deref(), road, *t_end, *runs, *json, out);
    }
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

/// `bench MODEL [--physics P] --road SPEC [--t-end T]`: the median time of one simulation of
/// that road (rk45 in nonlinear physics, exact in linear, 1 kHz samples), in process.
fn run_simulation(
    model: &Arc<Model>,
    physics: Option<&str>,
    road: &[String],
    t_end: f64,
    runs: usize,
    json: bool,
    out: &mut dyn Write,
) -> Result<(), Failure> {
    let (physics, method, _) = super::simulate::physics_and_method(physics, None, &[])?;
    if road.is_empty() {
        return fail(format!(
            "bench --physics {} times a simulation: give its road, e.g. --road bump:height=0.05,length=0.5,speed=10,at=0.5",
            physics.name()
        ));
    }
    let roads: Result<Vec<RoadSpec>, _> = road.iter().map(|r| RoadSpec::parse(r)).collect();
    let sim = Simulation {
        roads: roads.map_err(|e| format!("--road: {e}"))?,
        method,
        dt: 1e-3,
        t_end,
        physics,
        ..Simulation::default()
    };
    let (median, runs) = bench_simulation(model, &sim, runs)?;
    let road = road.join(" ");
    if json {
        w(
            out,
            &format!(
                "{}\n",
                json!({"model": model.id, "median_s": median, "runs": runs, "physics": physics.name(), "method": method.name(), "road": road, "t_end": t_end})
            ),
        )
    } else {
        w(
            out,
            &format!(
                "model {}: one {} simulation ({}, 1 kHz samples over {} s) of road {road}\nmedian {} ms over {runs} runs (release build; debug builds are 50-100x slower)\n",
                model.id,
                physics.name(),
                method.name(),
                report::num(t_end),
                report::num(median * 1e3)
            ),
        )
    }
}

/// Median time of one run of `sim` on `model` at its default parameters, s, and the run
/// count (after 3 warm-up runs; at most 10 000 runs and, after the first 5, about 30 s).
pub fn bench_simulation(
    model: &Arc<Model>,
    sim: &Simulation,
    runs: usize,
) -> Result<(f64, usize), Failure> {
    let runs = runs.clamp(5, 10_000);
    let mut e = Experiment::new(model.clone(), Kind::Simulate(sim.clone()));
    let mut sink = 0.0;
    let mut once = |e: &mut Experiment| -> Result<f64, Failure> {
        let t = std::time::Instant::now();
        let Outcome::Series(s) = e.run()? else {
            return fail("internal: bench expected a time response");
        };
        let dt = t.elapsed().as_secs_f64();
        sink += s.t.len() as f64;
        Ok(dt)
    };
    for _ in 0..3 {
        once(&mut e)?;
    }
    let started = std::time::Instant::now();
    let mut times = Vec::with_capacity(runs);
    while times.len() < runs && (times.len() < 5 || started.elapsed().as_secs_f64() < 30.0) {
        times.push(once(&mut e)?);
    }
    std::hint::black_box(sink);
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], times.len()))
}
