//! Diagnostics rewritten to say the root cause: a model that does not load (once, not per
//! directive), and a percentage written where a fraction is expected.

use crate::diag::Diagnostic;

/// A lesson on a model that does not load: one error that names the model's own error, not
/// one "unknown model" or "directive has no model" per directive.
pub fn root_cause_once(ld: &mut Vec<Diagnostic>, broken: &[(String, String)]) {
    let Some((i, id, place)) = ld.iter().enumerate().find_map(|(i, x)| {
        broken.iter().find_map(|(id, place)| {
            x.message
                .starts_with(&format!("unknown model '{id}'"))
                .then(|| (i, id.clone(), place.clone()))
        })
    }) else {
        return;
    };
    ld[i].message = format!(
        "model '{id}' does not load (its error: {place}); this lesson's directives are checked once it does"
    );
    let keep = ld[i].clone();
    ld.retain(|x| {
        *x == keep
            || !(x.message.contains("directive has no model")
                || x.message.starts_with(&format!("unknown model '{id}'")))
    });
}

/// `tolerance = "3%"` fails as "invalid type: string \"3%\", expected f64": say how to write
/// 3 % (a fraction, `tolerance = 0.03`) instead.
pub fn explain_percent(diag: &mut Diagnostic, text: &str) {
    let Some(rest) = diag.message.strip_prefix("invalid type: string \"") else {
        return;
    };
    let Some(value) = rest.strip_suffix("\", expected f64") else {
        return;
    };
    let Some(pct) = value
        .trim()
        .strip_suffix('%')
        .and_then(|n| n.trim().parse::<f64>().ok())
    else {
        return;
    };
    let key = text
        .lines()
        .nth(diag.line.saturating_sub(1))
        .and_then(|l| l.split('=').next())
        .map(str::trim)
        .filter(|k| !k.is_empty())
        .unwrap_or("tolerance");
    diag.message = format!(
        "{key} = \"{value}\": write {} % as a fraction, a number without quotes: {key} = {}",
        crate::fmt_sig(pct, 6),
        crate::fmt_sig(pct / 100.0, 6)
    );
}
