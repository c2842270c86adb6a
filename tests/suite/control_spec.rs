//! Controller specs as a user writes them: each key, each weight name and each per-actuator `r`
//! is given once, and a repeat is an error that names it (issue 10, item 11), instead of the
//! last one silently winning.

use suspension_lab::control::{ControlError, Controller, ControllerSpec, RWeight};

fn error_of(text: &str) -> String {
    match ControllerSpec::parse(text) {
        Ok(spec) => panic!("'{text}' parsed as {spec:?}; expected an error"),
        Err(ControlError::Spec(m)) => m,
        Err(other) => panic!("'{text}': expected a spec error, got {other:?}"),
    }
}

#[test]
fn a_weight_given_twice_is_an_error_naming_it() {
    let m = error_of("lqr:weights=travel:1;travel:2,r=1");
    assert_eq!(
        m,
        "controller 'lqr:weights=travel:1;travel:2,r=1': weight 'travel' given twice; give each name once"
    );
}

#[test]
fn r_given_twice_is_an_error() {
    let m = error_of("lqr:weights=travel:1,r=1,r=2");
    assert!(m.ends_with("key 'r' given twice"), "{m}");
    // the example has both repeats: the key repeat is found first
    let m = error_of("lqr:weights=travel:1;travel:2,r=1,r=2");
    assert!(m.contains("'r' given twice"), "{m}");
}

#[test]
fn a_per_actuator_r_given_twice_is_an_error() {
    let m = error_of("lqr:weights=travel:1,r=front:1e-4;front:2e-4");
    assert!(
        m.ends_with("r of 'front' given twice; give each name once"),
        "{m}"
    );
}

#[test]
fn pid_keys_given_twice_are_errors() {
    for key in ["kp", "ki", "kd", "tf", "output", "actuator", "umax"] {
        let v = match key {
            "output" => "travel",
            "actuator" => "u",
            "umax" => "none",
            _ => "1",
        };
        let text = format!("pid:output=travel,kp=1,{key}={v},{key}={v}");
        let m = error_of(&text);
        assert!(m.ends_with(&format!("key '{key}' given twice")), "{m}");
    }
}

#[test]
fn distinct_names_still_parse_in_order() {
    let spec = ControllerSpec::parse("lqr:weights=travel:1;body_velocity:2,r=front:1;rear:2")
        .expect("a valid spec");
    let Controller::Lqr(l) = spec.controller else {
        panic!("expected lqr");
    };
    assert_eq!(
        l.weights,
        vec![
            ("travel".to_string(), 1.0),
            ("body_velocity".to_string(), 2.0)
        ]
    );
    match l.r {
        RWeight::PerActuator(r) => {
            assert_eq!(
                r,
                vec![("front".to_string(), 1.0), ("rear".to_string(), 2.0)]
            )
        }
        RWeight::Scalar(x) => panic!("expected per-actuator r, got {x}"),
    }
}
