//! A lesson's `matrix` directive: the named matrices of a model at parameter values.

use crate::experiment::{Experiment, Kind};
use ratatui::text::{Line, Span};

use crate::tui::theme::Theme;

pub fn matrix_lines(m: &crate::lesson::MatrixSpec, theme: &Theme) -> Vec<Line<'static>> {
    let mut out = Vec::new();
    let params = m
        .model
        .params_with(&m.set)
        .unwrap_or_else(|_| m.model.defaults());
    let mut e = Experiment::new(m.model.clone(), Kind::Modes);
    e.params = params;
    let (mech, ss) = match e.system() {
        Ok(x) => x,
        Err(err) => return vec![Line::from(Span::styled(err.to_string(), theme.error()))],
    };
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
        for (i, l) in crate::report::matrix(name, mat, rows, cols)
            .lines()
            .enumerate()
        {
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
