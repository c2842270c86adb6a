use super::*;

/// `check DIR`: prints every problem and a summary line on stdout; 1 on errors.
pub fn run_check(dir: &std::path::Path, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let report = crate::lesson::check_dir(dir);
    let mut text = String::new();
    for d in &report.diagnostics {
        text.push_str(&format!("{d}\n"));
    }
    if let Some(v) = &report.variants {
        text.push_str(&format!("variants: {v}\n"));
    }
    text.push_str(&report.summary());
    text.push('\n');
    if let Err(e) = out.write_all(text.as_bytes()) {
        let _ = writeln!(err, "error: cannot write output: {e}");
        return 1;
    }
    report.exit_code()
}
