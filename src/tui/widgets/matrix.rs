//! A lesson's `matrix` directive: the named matrices of a model at parameter values, computed
//! once as text ([`matrices`]) and drawn at view time ([`lines`]).

use crate::experiment::{Experiment, Kind};
use ratatui::text::{Line, Span};

use crate::tui::theme::Theme;

/// The text of each matrix the directive shows (its first line is the heading), or why
/// the model's matrices cannot be built.
pub fn matrices(m: &crate::lesson::MatrixSpec) -> Result<Vec<Vec<String>>, String> {
    let params = m
        .model
        .params_with(&m.set)
        .unwrap_or_else(|_| m.model.defaults());
    let mut e = Experiment::new(m.model.clone(), Kind::Modes);
    e.params = params;
    let (mech, ss) = e.system().map_err(|err| err.to_string())?;
    let mut out = Vec::new();
    for name in &m.show {
        let (mat, rows, cols) = match name.as_str() {
            "M" => (&mech.m, &mech.dofs, &mech.dofs),
            "C" => (&mech.c, &mech.dofs, &mech.dofs),
            "K" => (&mech.k, &mech.dofs, &mech.dofs),
            "K_r" => (&mech.kr, &mech.dofs, &mech.roads),
            "C_r" => (&mech.cr, &mech.dofs, &mech.roads),
            "B_u" => (&mech.bu, &mech.dofs, &mech.actuators),
            "A" => (&ss.a, &ss.states, &ss.states),
            "B" => (&ss.b, &ss.states, &ss.inputs),
            "C_out" => (&ss.c, &ss.outputs, &ss.states),
            "D" => (&ss.d, &ss.outputs, &ss.inputs),
            _ => continue,
        };
        out.push(
            crate::report::matrix(name, mat, rows, cols)
                .lines()
                .map(str::to_string)
                .collect(),
        );
    }
    Ok(out)
}

/// The lines of [`matrices`]: each heading in the title style, a blank line after each.
pub fn lines(m: &Result<Vec<Vec<String>>, String>, theme: &Theme) -> Vec<Line<'static>> {
    let mats = match m {
        Ok(mats) => mats,
        Err(err) => return vec![Line::from(Span::styled(err.clone(), theme.error()))],
    };
    let mut out = Vec::new();
    for mat in mats {
        for (i, l) in mat.iter().enumerate() {
            let style = if i == 0 {
                theme.title()
            } else {
                ratatui::style::Style::new()
            };
            out.push(Line::from(Span::styled(format!("  {l}"), style)));
        }
        out.push(Line::default());
    }
    out
}
