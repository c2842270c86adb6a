//! Snapshots of what a user reads: `show` and `modes` for every shipped model (glob over
//! models/), and the default text output of each subcommand. Numbers are printed with six
//! significant digits by `report`, so the snapshots are stable across machines.

use clap::Parser;
use suspension_lab::catalog::Catalog;
use suspension_lab::cli::{run_command, Cli};

fn run(args: &[&str]) -> (i32, String, String) {
    let cli =
        Cli::try_parse_from(std::iter::once("suspension-lab").chain(args.iter().copied())).unwrap();
    let catalog = Catalog::builtin().unwrap();
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = run_command(cli.command.as_ref().unwrap(), &catalog, &mut out, &mut err);
    (
        code,
        String::from_utf8(out).unwrap(),
        String::from_utf8(err).unwrap(),
    )
}

#[test]
fn show_and_modes_of_every_model() {
    insta::glob!("../../models", "*.toml", |path| {
        let p = path.to_str().unwrap();
        let (code, out, err) = run(&["modes", p]);
        assert_eq!(code, 0, "{err}");
        insta::assert_snapshot!("modes", out);
        let (code, out, err) = run(&["show", p]);
        assert_eq!(code, 0, "{err}");
        insta::assert_snapshot!("show", out);
    });
}

#[test]
fn models_table() {
    insta::assert_snapshot!(run(&["models"]).1);
}

#[test]
fn simulate_default_text() {
    let (code, out, err) = run(&[
        "simulate",
        "quarter-car",
        "--road",
        "step:height=0.05",
        "--output",
        "body",
        "--output",
        "travel",
        "--t-end",
        "3",
    ]);
    assert_eq!(code, 0, "{err}");
    insta::assert_snapshot!(out);
}

#[test]
fn simulate_euler_divergence_text() {
    let (code, out, err) = run(&[
        "simulate",
        "quarter-car",
        "--road",
        "step:height=0.05",
        "--output",
        "body",
        "--method",
        "euler",
        "--dt",
        "0.01",
        "--t-end",
        "5",
    ]);
    assert_eq!(code, 1);
    insta::assert_snapshot!(format!("{out}\n--- stderr ---\n{err}"));
}

#[test]
fn bode_default_text() {
    let (code, out, err) = run(&["bode", "quarter-car", "--from", "road", "--to", "body"]);
    assert_eq!(code, 0, "{err}");
    insta::assert_snapshot!(out);
}

#[test]
fn json_contracts() {
    // field names of the JSON contract (docs/contracts.md)
    let v: serde_json::Value =
        serde_json::from_str(&run(&["modes", "quarter-car", "--json"]).1).unwrap();
    for k in ["model", "undamped", "damped"] {
        assert!(v.get(k).is_some(), "modes.{k}");
    }
    assert!(v["undamped"][0]["shape"]["body"].is_number());
    assert!(
        v["damped"][0]["eigenvalue"][1].is_number() && v["damped"][0]["damping_ratio"].is_number()
    );
    let v: serde_json::Value = serde_json::from_str(
        &run(&[
            "simulate",
            "half-car",
            "--set",
            "c=500",
            "--road",
            "front=step:height=1",
            "--output",
            "front_body",
            "--t-end",
            "2",
            "--json",
        ])
        .1,
    )
    .unwrap();
    assert_eq!(v["t"].as_array().unwrap().len(), 2001);
    assert_eq!(v["series"]["front_body"].as_array().unwrap().len(), 2001);
    assert_eq!(v["units"]["front_body"], "m");
    assert_eq!(v["method"], "exact");
    let v: serde_json::Value = serde_json::from_str(
        &run(&[
            "bode",
            "quarter-car",
            "--from",
            "road",
            "--to",
            "body",
            "--json",
        ])
        .1,
    )
    .unwrap();
    for k in [
        "model",
        "from",
        "to",
        "f_hz",
        "magnitude_db",
        "phase_deg",
        "peaks",
    ] {
        assert!(v.get(k).is_some(), "bode.{k}");
    }
    assert_eq!(v["peaks"].as_array().unwrap().len(), 2);
    let v: serde_json::Value = serde_json::from_str(
        &run(&[
            "simulate",
            "mpv-pitch-plane",
            "--initial",
            "front_wheel=0.05",
            "--t-end",
            "1",
            "--json",
        ])
        .1,
    )
    .unwrap();
    for dof in ["pitch", "front_wheel", "rear_wheel", "heave"] {
        assert_eq!(v["series"][dof].as_array().unwrap().len(), 1001, "{dof}");
    }
    let csv = run(&[
        "simulate",
        "quarter-car",
        "--road",
        "step:height=0.05",
        "--output",
        "body",
        "--t-end",
        "0.002",
        "--csv",
    ])
    .1;
    assert_eq!(csv.lines().next(), Some("t,body"));
    assert_eq!(csv.lines().count(), 4);
}

/// Undamped natural frequencies of the quarter car, rad/s, in closed form: the roots of
/// det(K − ω²M) = 0, i.e. ms·mu·ω⁴ − (k·mu + (k + kt)·ms)·ω² + k·kt = 0, with the values of
/// models/quarter-car.toml (ms 290 kg, mu 60 kg, k 16812 N/m, kt 190000 N/m).
fn quarter_car_omegas() -> (f64, f64) {
    let (ms, mu, k, kt) = (290.0f64, 60.0f64, 16812.0f64, 190000.0f64);
    let (a, b, c) = (ms * mu, -(k * mu + (k + kt) * ms), k * kt);
    let d = (b * b - 4.0 * a * c).sqrt();
    (((-b - d) / (2.0 * a)).sqrt(), ((-b + d) / (2.0 * a)).sqrt())
}

/// Issue 8, item 2: with c = 0 the eigenvalues are ±jω up to round-off (Re λ ≈ ±5e-15 before);
/// ζ must be exactly 0, Re λ exactly 0, and the frequencies the closed-form ω/2π.
#[test]
fn undamped_modes_have_zeta_exactly_zero_in_json() {
    let (code, out, err) = run(&["modes", "quarter-car", "--set", "c=0", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (w1, w2) = quarter_car_omegas();
    let damped = v["damped"].as_array().unwrap();
    assert_eq!(damped.len(), 2);
    for (d, w) in damped.iter().zip([w1, w2]) {
        assert_eq!(d["damping_ratio"].as_f64(), Some(0.0), "{d}");
        assert_eq!(d["eigenvalue"][0].as_f64(), Some(0.0), "{d}");
        assert_eq!(d["real"], false);
        assert!(d.get("time_constant_s").is_none());
        let f = w / std::f64::consts::TAU;
        for key in ["freq_hz", "natural_freq_hz", "damped_freq_hz"] {
            let got = d[key].as_f64().unwrap();
            assert!((got - f).abs() <= 1e-10 * f, "{key} {got} vs {f}");
        }
    }
    // the text table says 0 too
    let (_, out, _) = run(&["modes", "quarter-car", "--set", "c=0"]);
    assert!(!out.contains("e-15") && !out.contains("e-16"), "{out}");
}

/// Issue 8, item 2: Euler's region |1 + hλ| ≤ 1 touches the imaginary axis only at 0, so no
/// step is stable for an undamped mode: say so (before: no warning, the wheel grew to 243 m).
/// RK4's region holds the imaginary axis up to |hλ| = 2√2, so its limit stays finite.
#[test]
fn euler_warns_that_no_step_is_stable_for_an_undamped_mode() {
    let args = |m: &'static str| {
        [
            "simulate",
            "quarter-car",
            "--set",
            "c=0",
            "--road",
            "step:height=0.05",
            "--output",
            "wheel",
            "--method",
            m,
            "--json",
        ]
    };
    let (_, out, err) = run(&args("euler"));
    assert!(
        err.contains("no time step is stable for an undamped mode"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("no time step is stable")));
    let (code, _, err) = run(&args("rk4"));
    assert_eq!(code, 0, "{err}");
    // (the 5 cm step lifts the undamped wheel: issue 21's validity warning, nothing else)
    assert!(
        err.lines().all(|l| l.contains("would lift off")),
        "rk4 at dt = 1 ms is inside its limit: {err}"
    );
    // rk4 above its limit 2√2/ω₂ says so with the closed-form number (3 digits)
    let (_, w2) = quarter_car_omegas();
    let limit = 2.0 * 2f64.sqrt() / w2;
    let (_, _, err) = run(&[
        "simulate",
        "quarter-car",
        "--set",
        "c=0",
        "--road",
        "step:height=0.05",
        "--method",
        "rk4",
        "--dt",
        "0.05",
        "--t-end",
        "1",
    ]);
    let want = format!(
        "rk4 stability limit {} s",
        suspension_lab::fmt_sig(limit, 3)
    );
    assert!(err.contains(&want), "{err} (want {want})");
}

/// Issue 8, item 5: the full car's in-phase heave-with-wheels pair is overdamped: two real
/// eigenvalues. Reference: tests/reference/full_car.py (numpy.linalg.eig of
/// A = [[0, I], [−M⁻¹K, −M⁻¹C]] with M, C, K written out term by term) prints
/// "real eigenvalue -16.653396672577863" and "-50.30536855961452"; τ = −1/λ.
#[test]
fn real_eigenvalues_are_flagged_with_time_constants() {
    let (code, out, err) = run(&["modes", "full-car", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let damped = v["damped"].as_array().unwrap();
    let real: Vec<&serde_json::Value> = damped.iter().filter(|d| d["real"] == true).collect();
    assert_eq!(real.len(), 2);
    assert_eq!(damped.iter().filter(|d| d["real"] == false).count(), 6);
    for (d, lam) in real
        .iter()
        .zip([-16.653396672577863f64, -50.30536855961452])
    {
        let re = d["eigenvalue"][0].as_f64().unwrap();
        assert!((re - lam).abs() <= 1e-9 * lam.abs(), "{re} vs {lam}");
        assert_eq!(d["eigenvalue"][1].as_f64(), Some(0.0));
        // MATLAB damp's convention: ζ = 1, freq_hz = |λ|/2π
        assert_eq!(d["damping_ratio"].as_f64(), Some(1.0));
        let f = lam.abs() / std::f64::consts::TAU;
        assert!((d["freq_hz"].as_f64().unwrap() - f).abs() <= 1e-9 * f);
        assert!((d["natural_freq_hz"].as_f64().unwrap() - f).abs() <= 1e-9 * f);
        assert_eq!(d["damped_freq_hz"].as_f64(), Some(0.0));
        let tau = d["time_constant_s"].as_f64().unwrap();
        assert!((tau + 1.0 / lam).abs() <= 1e-9 / lam.abs(), "τ {tau}");
    }
    // τ: 0.0600478100450605 s and 0.019878594047371727 s (−1/λ of the values above)
    let (_, text, _) = run(&["modes", "full-car"]);
    assert!(text.contains("real eigenvalues"), "{text}");
    assert!(
        text.contains("0.0600478") && text.contains("0.0198786"),
        "{text}"
    );
}

/// Issue 8, item 6: without damping the front body's response to the front road has four
/// undamped poles, all seen (reference: tests/reference/half_car.py, scipy.linalg.eigh(K, M)
/// with c = 0 gives f = 1.174378059493023, 1.3579301111819018, 10.563764555572547,
/// 10.566036037020533 Hz, and every modal residue (c·φ)(φ·F) is non-zero: 25.0, 40.5, −25.0,
/// −40.5). Their peaks are unbounded (before: "282 dB", the grid's sampled value).
#[test]
fn undamped_bode_peaks_are_unbounded() {
    let (code, out, err) = run(&[
        "bode",
        "half-car",
        "--set",
        "c=0",
        "--from",
        "front",
        "--to",
        "front_body",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let peaks = v["peaks"].as_array().unwrap();
    let want = [
        1.174378059493023,
        1.3579301111819018,
        10.563764555572547,
        10.566036037020533,
    ];
    assert_eq!(peaks.len(), 4, "{peaks:?}");
    for (p, f) in peaks.iter().zip(want) {
        assert_eq!(p["unbounded"], true, "{p}");
        assert!(p.get("magnitude_db").is_none(), "{p}");
        let got = p["f_hz"].as_f64().unwrap();
        assert!((got - f).abs() <= 1e-9 * f, "{got} vs {f}");
    }
    let (_, text, _) = run(&[
        "bode",
        "half-car",
        "--set",
        "c=0",
        "--from",
        "front",
        "--to",
        "front_body",
    ]);
    let table: String = text.lines().take(9).collect::<Vec<_>>().join("\n");
    assert_eq!(table.matches("unbounded").count(), 5, "{table}");
    assert!(!table.contains("282"), "{table}");
    // damped: ordinary peaks say "unbounded": false and keep magnitude_db
    let (_, out, _) = run(&[
        "bode",
        "quarter-car",
        "--from",
        "road",
        "--to",
        "body",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for p in v["peaks"].as_array().unwrap() {
        assert_eq!(p["unbounded"], false);
        assert!(p["magnitude_db"].is_number());
    }
}

/// Issue 8, item 6: an undamped pole that the response cannot see is no peak. The full car
/// has a = b, so with c = 0 heave couples only to the in-phase wheel motion: of the seven
/// undamped modes (tests/reference/full_car.py, eigh(K, M)) only mode 3 (2.486224486935685 Hz)
/// and mode 7 (9.854125878651162 Hz) have a heave component; roll, pitch and the other wheel
/// modes are cancelled in fr → heave.
#[test]
fn cancelled_undamped_poles_are_no_peaks() {
    let (code, out, err) = run(&[
        "bode", "full-car", "--set", "c=0", "--from", "fr", "--to", "heave", "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let peaks = v["peaks"].as_array().unwrap();
    let f: Vec<f64> = peaks.iter().map(|p| p["f_hz"].as_f64().unwrap()).collect();
    assert_eq!(peaks.len(), 2, "{f:?}");
    for (p, want) in peaks.iter().zip([2.486224486935685, 9.854125878651162]) {
        assert_eq!(p["unbounded"], true);
        let got = p["f_hz"].as_f64().unwrap();
        assert!((got - want).abs() <= 1e-9 * want, "{got} vs {want}");
    }
}

/// Issue 21: what `--physics`, the semi-active controllers and `bench --physics` say when they
/// cannot run as asked (each command's exit code, stdout and stderr).
#[test]
fn physics_flags_and_their_errors() {
    let bump = "bump:height=0.05,length=0.5,speed=10,at=0.5";
    let cases: [&[&str]; 9] = [
        // no --physics: nonlinear is selected (the note), and the run's own refusal reaches
        // the user (the example pack's bus has a damper without c_min/c_max)
        &[
            "simulate",
            "examples/pack/models/bus.toml",
            "--road",
            bump,
            "--controller",
            "skyhook:damper=damper,c_sky=2500",
        ],
        &[
            "simulate",
            "quarter-car",
            "--road",
            bump,
            "--physics",
            "quantum",
        ],
        &[
            "simulate",
            "quarter-car",
            "--road",
            bump,
            "--physics",
            "nonlinear",
            "--method",
            "exact",
        ],
        &[
            "simulate",
            "quarter-car",
            "--road",
            bump,
            "--physics",
            "linear",
            "--controller",
            "skyhook:damper=damper,c_sky=2500",
        ],
        &[
            "simulate",
            "quarter-car",
            "--road",
            bump,
            "--controller",
            "skyhook:damper=damper,c_sky=-1",
        ],
        &[
            "simulate",
            "quarter-car",
            "--road",
            bump,
            "--controller",
            "groundhook:damper=damper,c_sky=2500",
        ],
        &[
            "compare",
            "quarter-car",
            "--road",
            bump,
            "--physics",
            "linear",
            "--controller",
            "groundhook:damper=damper,c_gnd=2500",
        ],
        &[
            "compare",
            "quarter-car",
            "--road",
            bump,
            "--physics",
            "nonlinear",
            "--method",
            "exact",
        ],
        &["bench", "quarter-car", "--physics", "nonlinear"],
    ];
    let mut text = String::new();
    for args in cases {
        let (code, out, err) = run(args);
        assert_eq!(code, 1, "{args:?}: {out}{err}");
        text.push_str(&format!("$ {}\nexit {code}\n{out}{err}\n", args.join(" ")));
    }
    insta::assert_snapshot!(text);
}

/// Class H at 100 m/s: the linear tyre would lift off about half the time. The table must not
/// show that as a plain number: the lift-off share carries a `!` and the line under the table
/// says the linear model is out of its validity; JSON flags the runs (`lift_off`), each run's
/// warnings say when and for how long; the PID run reports its actuator's power.
#[test]
fn compare_flags_linear_lift_off_on_a_class_h_road() {
    let args = [
        "compare",
        "quarter-car",
        "--road",
        "random:class=H,speed=100,seed=1",
        "--controller",
        "pid:output=body_velocity,kp=3000",
    ];
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning (passive): tyre 'tyre' would lift off at t = "),
        "{err}"
    );
    insta::assert_snapshot!(out);
    let mut json_args = args.to_vec();
    json_args.push("--json");
    let (code, out, err) = run(&json_args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["physics"], "linear");
    assert!(v["run_in"].is_null());
    for r in v["runs"].as_array().unwrap() {
        assert_eq!(r["lift_off"], true, "{}", r["label"]);
        assert_eq!(r["physics"], "linear");
    }
    assert!(v["runs"][0]["power"].is_null());
    assert!(v["runs"][1]["power"].as_f64().unwrap() > 0.0);
    // a 1 cm bump lifts nothing: no flag, no line
    let (code, out, err) = run(&[
        "compare",
        "quarter-car",
        "--road",
        "bump:height=0.01,length=0.5,speed=10,at=0.5",
        "--controller",
        "pid:output=body_velocity,kp=3000",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains('!') && !out.contains("validity"), "{out}");
}

fn json_of(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = run(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

/// `--physics nonlinear` on `simulate` and `compare` (issue 21). The quarter car on the 5 cm
/// bump at 10 m/s leaves the road where the linear contact force crosses 0 (SciPy, see
/// tests/suite/linear_validity.rs: 0.5391174520 s; the two physics are the same model until
/// then), and the body peaks at 16.6 mm (the issue's own SciPy run with a tyre that only
/// pushes). In `compare` the passive run is flagged by its `lift_off` event; the PID run,
/// which nonlinear physics does not run, runs linear and the comparison says so.
#[test]
fn nonlinear_physics_on_simulate_and_compare() {
    let bump = "bump:height=0.05,length=0.5,speed=10,at=0.5";
    let v = json_of(&[
        "simulate",
        "quarter-car",
        "--road",
        bump,
        "--physics",
        "nonlinear",
        "--t-end",
        "2",
        "--json",
    ]);
    assert_eq!(v["physics"], "nonlinear");
    assert_eq!(v["method"], "rk45");
    let ev = v["nonlinear_events"].as_array().unwrap();
    assert_eq!(ev[0]["kind"], "lift_off");
    assert_eq!(ev[0]["element"], "tyre");
    let t = ev[0]["t"].as_f64().unwrap();
    assert!((t - 0.539_117_452_018).abs() < 1e-6, "{t}");
    assert_eq!(ev[1]["kind"], "touch_down");
    let v = json_of(&[
        "compare",
        "quarter-car",
        "--road",
        bump,
        "--physics",
        "nonlinear",
        "--controller",
        "pid:output=body_velocity,kp=3000",
        "--json",
    ]);
    assert_eq!(v["physics"], "nonlinear");
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs[0]["physics"], "nonlinear");
    assert_eq!(runs[0]["lift_off"], true);
    let peak = runs[0]["body_peak"].as_f64().unwrap();
    assert!((peak - 0.0166).abs() < 1e-4, "{peak}");
    assert_eq!(runs[1]["physics"], "linear");
    let note = v["warnings"][0].as_str().unwrap();
    assert!(note.contains("pid in linear physics"), "{note}");
}

/// On a random road the nonlinear metrics skip the run-in: `compare`'s RMS body acceleration
/// is the RMS of `simulate`'s samples at t ≥ 1 s (recomputed here from the series).
#[test]
fn nonlinear_random_road_metrics_skip_the_run_in() {
    let road = "random:class=C,speed=20,seed=1";
    let common = [
        "--road",
        road,
        "--physics",
        "nonlinear",
        "--t-end",
        "3",
        "--json",
    ];
    let mut args = vec!["compare", "quarter-car"];
    args.extend(common);
    let v = json_of(&args);
    assert_eq!(v["run_in"].as_f64(), Some(1.0));
    let got = v["runs"][0]["body_accel_rms"].as_f64().unwrap();
    let mut args = vec!["simulate", "quarter-car"];
    args.extend(common);
    let s = json_of(&args);
    let t = s["t"].as_array().unwrap();
    let a = s["series"]["body_accel"].as_array().unwrap();
    let kept: Vec<f64> = t
        .iter()
        .zip(a)
        .filter(|(t, _)| t.as_f64().unwrap() >= 1.0)
        .map(|(_, a)| a.as_f64().unwrap())
        .collect();
    assert_eq!(kept.len(), 2001);
    let want = (kept.iter().map(|x| x * x).sum::<f64>() / kept.len() as f64).sqrt();
    assert!(((got - want) / want).abs() < 1e-12, "{got} vs {want}");
    // the table says so
    let (code, out, err) = run(&[
        "compare",
        "quarter-car",
        "--road",
        road,
        "--physics",
        "nonlinear",
        "--t-end",
        "3",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("(physics nonlinear; metrics from t = 1 s: the nonlinear run-in on a random road is skipped)"),
        "{out}"
    );
}

/// A semi-active controller without `--physics` (the built-in quarter car's damper has
/// c_min = 300, c_max = 4000 N s/m): every run of the comparison is nonlinear, said once
/// (JSON `warnings`), and the semi-active run reports its damper's power.
#[test]
fn compare_with_skyhook_is_nonlinear_for_every_run() {
    let v = json_of(&[
        "compare",
        "quarter-car",
        "--road",
        "bump:height=0.05,length=0.5,speed=10,at=0.5",
        "--controller",
        "skyhook:damper=damper,c_sky=2500",
        "--json",
    ]);
    assert_eq!(v["physics"], "nonlinear");
    let w = v["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1);
    let w = w[0].as_str().unwrap();
    assert!(
        w.starts_with("controller 'skyhook:damper=damper,c_sky=2500' is a semi-active damper law")
            && w.ends_with("every run of the comparison uses nonlinear physics"),
        "{w}"
    );
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs[1]["label"], "skyhook");
    for r in runs {
        assert_eq!(r["physics"], "nonlinear");
        assert_eq!(r["method"], "rk45");
    }
    assert!(runs[1]["power"].as_f64().unwrap() > 0.0);
}
