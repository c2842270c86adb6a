//! Sliders. The data is the core's one slider type, [`crate::scenario::Slider`] (what it
//! changes, label, unit, range, step and value), used as is: the TUI keeps only the focus, the
//! text being typed and each slider's reset value ([`crate::tui::live::Live`]). [`SliderExt`]
//! adds what moving a slider needs.

use super::error::SliderInputError;
pub use crate::lesson::{Slider, SliderTarget as Target};
use crate::model::Parameter;

/// A slider over a model parameter, at its default value.
pub fn param(p: &Parameter) -> Slider {
    normalized(Slider {
        target: Target::Param(p.name.clone()),
        label: p.label.clone(),
        unit: p.unit.clone(),
        min: p.min,
        max: p.max,
        step: p.step,
        value: p.value,
    })
}

/// The slider of the solver's time step, s.
pub fn dt(value: f64) -> Slider {
    Slider {
        target: Target::Dt,
        label: "Time step of the solver".into(),
        unit: "s".into(),
        min: 0.0001,
        max: 0.05,
        step: 0.001,
        value,
    }
}

/// A slider whose step is positive (a hundredth of the range when it is not) and whose
/// range holds its value.
pub fn normalized(mut s: Slider) -> Slider {
    if !(s.step > 0.0 && s.step.is_finite()) {
        s.step = ((s.max - s.min) / 100.0).abs().max(1e-12);
    }
    s.min = s.min.min(s.value);
    s.max = s.max.max(s.value);
    s
}

/// Moving and reading a slider.
pub trait SliderExt {
    /// The short name shown and typed: the parameter, `dt`, or the gain.
    fn name(&self) -> &str;
    /// Sets the value, clamped to the range and snapped to a tenth of the step.
    fn set(&mut self, v: f64);
    /// Position in the range, 0..=1.
    fn ratio(&self) -> f64;
    /// Checks a typed value: a finite number within the range (`example` is offered when
    /// the text is not a number).
    fn parse(&self, text: &str, example: f64) -> Result<f64, SliderInputError>;
}

impl SliderExt for Slider {
    fn name(&self) -> &str {
        match &self.target {
            Target::Param(p) => p,
            Target::Dt => "dt",
            Target::Gain(g) => g,
        }
    }

    fn set(&mut self, v: f64) {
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

    fn ratio(&self) -> f64 {
        if self.max > self.min {
            ((self.value - self.min) / (self.max - self.min)).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    fn parse(&self, text: &str, example: f64) -> Result<f64, SliderInputError> {
        let t = text.trim();
        let v: f64 = t.parse().map_err(|_| SliderInputError::NotANumber {
            text: t.to_string(),
            example: crate::fmt_num(example),
        })?;
        if !v.is_finite() {
            return Err(SliderInputError::NotFinite(self.name().to_string()));
        }
        if v < self.min || v > self.max {
            return Err(SliderInputError::OutOfRange {
                name: self.name().to_string(),
                min: crate::fmt_num(self.min),
                max: crate::fmt_num(self.max),
                unit: self.unit.clone(),
                got: crate::fmt_num(v),
            });
        }
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slider() -> Slider {
        Slider {
            label: "Damping".into(),
            unit: "N s/m".into(),
            value: 1000.0,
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
        assert_eq!(s.parse(" 2500 ", 1000.0), Ok(2500.0));
        assert!(s
            .parse("abc", 1000.0)
            .unwrap_err()
            .to_string()
            .contains("not a number"));
        assert!(s
            .parse("9000", 1000.0)
            .unwrap_err()
            .to_string()
            .contains("between 0 and 5000 N s/m"));
        assert!(s.parse("inf", 1000.0).is_err());
    }
}
