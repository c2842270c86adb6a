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

/// Issue 21: `skyhook:damper=ID,c_sky=C` and `groundhook:damper=ID,c_gnd=C`, typed, with the
/// canonical text reading back to the same controller.
#[test]
fn semi_active_specs_parse_and_round_trip() {
    use suspension_lab::control::{SemiActiveLaw, SemiActiveSpec};
    for (text, law) in [
        (
            "skyhook:damper=d_s,c_sky=2500",
            SemiActiveLaw::Skyhook { c_sky: 2500.0 },
        ),
        (
            " groundhook: c_gnd = 1e3 , damper = d_s ",
            SemiActiveLaw::Groundhook { c_gnd: 1000.0 },
        ),
        (
            "skyhook:damper=d_s,c_sky=0",
            SemiActiveLaw::Skyhook { c_sky: 0.0 },
        ),
    ] {
        let spec = ControllerSpec::parse(text).expect("a valid semi-active spec");
        assert_eq!(
            spec.controller,
            Controller::SemiActive(SemiActiveSpec {
                damper: "d_s".into(),
                law
            }),
            "{text}"
        );
        let canonical = spec.to_string();
        let again = ControllerSpec::parse(&canonical).expect("the canonical text parses");
        assert_eq!(again.controller, spec.controller, "{canonical}");
        assert_eq!(again.to_string(), canonical);
    }
    assert_eq!(
        ControllerSpec::parse("groundhook:damper=d,c_gnd=1e3")
            .expect("valid")
            .to_string(),
        "groundhook:damper=d,c_gnd=1000"
    );
    let spec = ControllerSpec::parse("skyhook:damper=d_s,c_sky=2500").expect("valid");
    assert_eq!(spec.label(), "skyhook");
    assert_eq!(spec.gain("c_sky"), Some(2500.0));
}

#[test]
fn semi_active_spec_errors_name_the_problem() {
    let m = error_of("skyhook:damper=d_s,c_sky=-1");
    assert_eq!(
        m,
        "controller 'skyhook:damper=d_s,c_sky=-1': c_sky must be >= 0 N s/m, got -1"
    );
    let m = error_of("skyhook:damper=d_s,c_sky=inf");
    assert!(m.ends_with("c_sky must be finite, got inf"), "{m}");
    let m = error_of("skyhook:damper=d_s,c_sky=NaN");
    assert!(m.ends_with("c_sky must be finite, got NaN"), "{m}");
    let m = error_of("skyhook:damper=d_s,c_sky=abc");
    assert!(m.ends_with("c_sky='abc' is not a number"), "{m}");
    // the other law's gain is an unknown key, with a hint
    let m = error_of("skyhook:damper=d_s,c_gnd=100");
    assert!(
        m.contains("unknown key 'c_gnd'") && m.contains("(keys: damper, c_sky)"),
        "{m}"
    );
    let m = error_of("groundhook:damper=d_s,c_gdn=100");
    assert!(m.contains("did you mean 'c_gnd'"), "{m}");
    let m = error_of("skyhook:c_sky=100");
    assert!(m.contains("skyhook needs damper=ID"), "{m}");
    let m = error_of("groundhook:damper=d_s");
    assert!(m.contains("groundhook needs c_gnd=C"), "{m}");
    let m = error_of("skyhook:damper=,c_sky=1");
    assert!(m.contains("damper= needs the id of a damper"), "{m}");
    let m = error_of("skyhook:damper=a,damper=b,c_sky=1");
    assert!(m.ends_with("key 'damper' given twice"), "{m}");
    let m = error_of("mpc:x=1");
    assert!(m.contains("use pid, lqr, skyhook or groundhook"), "{m}");
}
