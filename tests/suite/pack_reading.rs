//! What reading every page of the default pack at 80x24 and 120x40 found (issue 12), pinned
//! so that it stays fixed: tables that fit the 80-column text pane, and questions that do not
//! show their answer under the chart before they are answered.

use suspension_lab::lesson::{Block, ChartKind, DirectiveKind, Pack};

/// The text pane's inner width at 80x24: the terminal less the two border columns.
const TEXT_WIDTH_80X24: usize = 78;

/// The width the lesson screen gives a Markdown table row: the widest cell of each column,
/// joined by " │ " (as `tui::markdown` lays it out), with inline code and emphasis marks gone.
fn table_width(rows: &[Vec<String>]) -> usize {
    let ncols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..ncols)
        .map(|i| {
            rows.iter()
                .filter_map(|r| r.get(i))
                .map(|c| c.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    widths.iter().sum::<usize>() + 3 * ncols.saturating_sub(1)
}

/// The tables of one Markdown block (outside code fences), each as rows of cell texts.
fn tables(md: &str) -> Vec<Vec<Vec<String>>> {
    let mut out = Vec::new();
    let mut cur: Vec<Vec<String>> = Vec::new();
    let mut fence = false;
    for line in md.lines() {
        let t = line.trim();
        if t.starts_with("```") {
            fence = !fence;
        }
        if !fence && t.starts_with('|') {
            let cells: Vec<String> = t
                .trim_matches('|')
                .split('|')
                .map(|c| c.trim().replace(['`', '*'], ""))
                .collect();
            // the |---|---| rule is drawn by the screen, not counted as a row
            if !cells
                .iter()
                .all(|c| c.chars().all(|ch| ch == '-' || ch == ':'))
            {
                cur.push(cells);
            }
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Every table of the default pack fits the 80x24 text pane: a wider one wraps each row into
/// fragments (lessons 2, 5 and 6 did before their tables were narrowed).
#[test]
fn default_pack_tables_fit_the_80x24_text_pane() {
    let (pack, _) = Pack::builtin_with_diagnostics();
    let mut wide = Vec::new();
    let mut count = 0;
    for l in &pack.lessons {
        for (i, st) in l.steps.iter().enumerate() {
            for b in &st.blocks {
                if let Block::Markdown(md) = b {
                    for t in tables(md) {
                        count += 1;
                        let w = table_width(&t);
                        if w > TEXT_WIDTH_80X24 {
                            wide.push(format!("{} page {}: {:?} is {w} wide", l.id, i + 1, t[0]));
                        }
                    }
                }
            }
        }
    }
    assert!(count >= 8, "the pack's tables were not found ({count})");
    assert!(wide.is_empty(), "{}", wide.join("\n"));
}

/// The helper itself: lesson 5's old table, 80 columns, fails; the new one, 78, passes.
#[test]
fn table_width_counts_as_the_screen_does() {
    let old = "| quantity | lab name | value | where from |\n|---|---|---|---|\n\
               | unsprung mass, per axle | `load_front`, `_rear` | 535, 520 kg | assumed: 1055 − 2·70 |\n";
    let t = tables(old);
    assert_eq!(t.len(), 1);
    assert_eq!(t[0].len(), 2, "the rule is not a row");
    // 23 + 17 + 11 + 20 + 3·3
    assert_eq!(table_width(&t[0]), 80);
    let new = old.replace("unsprung mass, per axle", "curb load front, rear");
    assert_eq!(table_width(&tables(&new)[0]), 78);
}

/// A question whose answer is a number that its page's chart prints under the curves (peak,
/// overshoot and settling in the metrics of a time chart; the peaks of a Bode chart) hides
/// that number until it is answered, unless reading the number is the exercise.
#[test]
fn questions_hide_the_number_their_chart_prints() {
    // reading the printed number is the point of these (lesson 8's Bryson rule needs the
    // passive car's peak travel as an input, not as a prediction)
    const READING: &[&str] = &["passive-travel"];
    let (pack, _) = Pack::builtin_with_diagnostics();
    let mut shown = Vec::new();
    let mut checked = 0;
    for l in &pack.lessons {
        for (i, st) in l.steps.iter().enumerate() {
            let (mut time, mut bode) = (false, false);
            for b in &st.blocks {
                if let Block::Directive(d) = b {
                    if let DirectiveKind::Chart(c) = &d.kind {
                        if c.kind == ChartKind::Bode {
                            bode = true;
                        } else {
                            time = true;
                        }
                    }
                }
            }
            for q in st.questions() {
                if q.design.is_some() {
                    continue;
                }
                let a = q.answer_text.replace(' ', "");
                let metric = ["peak(", "overshoot(", "settling_time("]
                    .iter()
                    .any(|f| a.starts_with(f));
                let peak = a.starts_with("bode_peak_");
                let hidden = |name: &str| q.hides.iter().any(|h| h == name);
                if (time && metric && !hidden("metrics")) || (bode && peak && !hidden("peaks")) {
                    if !READING.contains(&q.id.as_str()) {
                        shown.push(format!("{} page {}: {}", l.id, i + 1, q.id));
                    }
                } else if (time && metric) || (bode && peak) {
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 8, "too few such questions found ({checked})");
    assert!(
        shown.is_empty(),
        "these show their answer before it is asked:\n{}",
        shown.join("\n")
    );
}
