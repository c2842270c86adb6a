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
    insta::glob!("../models", "*.toml", |path| {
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
    // field names of DESIGN.md's JSON contract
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
