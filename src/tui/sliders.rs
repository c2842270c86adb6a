//! Sliders: a value in a range with a step, and what it changes.

use crate::model::Parameter;

/// What a slider changes.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A model parameter by name.
    Param(String),
    /// The time step of a time response, s.
    Dt,
    /// A controller gain of a lesson chart (`kp`, `r`, ...).
    Gain(String),
}

/// One slider: a value in a range with a step.
#[derive(Debug, Clone, PartialEq)]
pub struct Slider {
    pub name: String,
    pub label: String,
    pub unit: String,
    pub value: f64,
    pub default: f64,
    pub min: f64,
    pub max: f64,
    pub step: f64,
    pub target: Target,
}

impl Slider {
    pub fn param(p: &Parameter) -> Slider {
        let step = if p.step > 0.0 && p.step.is_finite() {
            p.step
        } else {
            ((p.max - p.min) / 100.0).abs().max(1e-12)
        };
        Slider {
            name: p.name.clone(),
            label: p.label.clone(),
            unit: p.unit.clone(),
            value: p.value,
            default: p.value,
            min: p.min.min(p.value),
            max: p.max.max(p.value),
            step,
            target: Target::Param(p.name.clone()),
        }
    }

    pub fn dt(value: f64) -> Slider {
        Slider {
            name: "dt".into(),
            label: "Time step of the solver".into(),
            unit: "s".into(),
            value,
            default: value,
            min: 0.0001,
            max: 0.05,
            step: 0.001,
            target: Target::Dt,
        }
    }

    /// Sets the value, clamped to the range and snapped to a tenth of the step.
    pub fn set(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        let fine = self.step / 10.0;
        let mut v = v.clamp(self.min, self.max);
        if fine > 0.0 {
            let k = ((v - self.min) / fine).round();
            v = (self.min + k * fine).clamp(self.min, self.max);
            // remove representation noise like 1000.0000000002
            v = (v / fine).round() * fine;
            if (v - self.max).abs() < fine * 1e-6 {
                v = self.max;
            }
        }
        self.value = v.clamp(self.min, self.max);
    }

    /// Position in the range, 0..=1.
    pub fn ratio(&self) -> f64 {
        if self.max > self.min {
            ((self.value - self.min) / (self.max - self.min)).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// Checks a typed value: a finite number within the range.
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        let t = text.trim();
        let v: f64 = t.parse().map_err(|_| {
            format!(
                "'{t}' is not a number; type e.g. {}",
                crate::fmt_num(self.default)
            )
        })?;
        if !v.is_finite() {
            return Err(format!("{} must be a finite number", self.name));
        }
        if v < self.min || v > self.max {
            return Err(format!(
                "{} must be between {} and {} {} (got {})",
                self.name,
                crate::fmt_num(self.min),
                crate::fmt_num(self.max),
                self.unit,
                crate::fmt_num(v)
            ));
        }
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slider() -> Slider {
        Slider {
            name: "c".into(),
            label: "Damping".into(),
            unit: "N s/m".into(),
            value: 1000.0,
            default: 1000.0,
            min: 0.0,
            max: 5000.0,
            step: 100.0,
            target: Target::Param("c".into()),
        }
    }

    #[test]
    fn slider_clamps_and_snaps() {
        let mut s = slider();
        s.set(1000.0 + 0.1 * 100.0 * 3.0);
        assert_eq!(s.value, 1030.0);
        s.set(1e9);
        assert_eq!(s.value, 5000.0);
        s.set(-3.0);
        assert_eq!(s.value, 0.0);
        s.set(f64::NAN);
        assert_eq!(s.value, 0.0);
    }

    #[test]
    fn slider_validates_typed_values() {
        let s = slider();
        assert_eq!(s.parse(" 2500 "), Ok(2500.0));
        assert!(s.parse("abc").unwrap_err().contains("not a number"));
        assert!(s
            .parse("9000")
            .unwrap_err()
            .contains("between 0 and 5000 N s/m"));
        assert!(s.parse("inf").is_err());
    }
}
