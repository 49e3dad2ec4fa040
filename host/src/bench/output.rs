//! The bench's table (terminal and Markdown), CSV and JSON.

use std::fmt::Write as _;

use serde_json::{Value, json};

use super::run::{BenchResult, Row};
use crate::engine::Arithmetic;

/// The CSV header, in column order.
pub const CSV_COLUMNS: [&str; 22] = [
    "id",
    "group",
    "method",
    "scene",
    "k",
    "design",
    "separable",
    "arithmetic",
    "long_hop",
    "skip",
    "merge_gaps",
    "frames",
    "seconds_per_rgb_frame",
    "reps",
    "rel_l2_field",
    "phase_rms_rad",
    "psnr_vs_f64_db",
    "psnr_vs_target_db",
    "saturated",
    "steps_skipped",
    "pareto",
    "note",
];

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or(String::new(), |x| format!("{x:.digits$}"))
}

fn arith(a: Arithmetic) -> &'static str {
    match a {
        Arithmetic::Fixed => "q4.12",
        Arithmetic::F32 => "f32",
    }
}

fn pareto(r: &Row) -> &'static str {
    match (r.pareto_field, r.pareto_target) {
        (true, true) => "field+target",
        (true, false) => "field",
        (false, true) => "target",
        (false, false) => "",
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// The CSV text (header and one line per row; empty cells where a number does not apply).
pub fn csv(result: &BenchResult) -> String {
    let mut s = CSV_COLUMNS.join(",") + "\n";
    for r in &result.rows {
        let v = &r.variant;
        let cells = [
            r.id.to_string(),
            v.group.to_string(),
            v.method.name(),
            v.scene.name().to_string(),
            v.kernel_size.to_string(),
            v.design.name().to_string(),
            v.separable.to_string(),
            arith(v.arithmetic).to_string(),
            v.hop.name(),
            v.skip.to_string(),
            v.merge_gaps.to_string(),
            v.frames.to_string(),
            opt(r.seconds_per_rgb_frame, 4),
            r.reps.to_string(),
            opt(r.rel_l2_field, 5),
            opt(r.phase_rms_rad, 5),
            opt(r.psnr_vs_f64_db, 3),
            opt(r.psnr_vs_target_db, 3),
            r.saturated.map_or(String::new(), |s| s.to_string()),
            opt(r.steps_skipped, 4),
            pareto(r).to_string(),
            r.note.clone(),
        ];
        s += &cells.iter().map(|c| csv_field(c)).collect::<Vec<_>>().join(",");
        s.push('\n');
    }
    s
}

fn cells(r: &Row) -> [String; 11] {
    [
        r.id.to_string(),
        r.variant.group.to_string(),
        r.label.clone(),
        opt(r.seconds_per_rgb_frame, 3),
        opt(r.rel_l2_field, 4),
        opt(r.phase_rms_rad, 3),
        opt(r.psnr_vs_f64_db, 2),
        opt(r.psnr_vs_target_db, 2),
        r.saturated.map_or(String::new(), |s| s.to_string()),
        r.steps_skipped.map_or(String::new(), |f| format!("{:.0} %", f * 100.0)),
        pareto(r).to_string(),
    ]
}

const HEADER: [&str; 11] = [
    "#",
    "group",
    "configuration",
    "s / RGB frame",
    "rel L2 field",
    "phase RMS rad",
    "PSNR vs f64 dB",
    "PSNR vs target dB",
    "saturated",
    "steps skipped",
    "Pareto",
];

/// A fixed-width table for the terminal.
pub fn terminal_table(result: &BenchResult) -> String {
    let rows: Vec<[String; 11]> = result.rows.iter().map(cells).collect();
    let mut widths = HEADER.map(str::len);
    for r in &rows {
        for (w, c) in widths.iter_mut().zip(r) {
            *w = (*w).max(c.len());
        }
    }
    let mut s = String::new();
    let line = |s: &mut String, c: &[String]| {
        for (i, (c, w)) in c.iter().zip(widths).enumerate() {
            let _ = if i == 2 || i == 1 { write!(s, "{c:<w$}  ") } else { write!(s, "{c:>w$}  ") };
        }
        s.push('\n');
    };
    line(&mut s, &HEADER.map(String::from));
    for r in &rows {
        line(&mut s, r);
    }
    for r in result.rows.iter().filter(|r| !r.note.is_empty()) {
        let _ = writeln!(s, "#{}: {}", r.id, r.note);
    }
    s
}

/// The same table in Markdown (for docs/BENCHMARKS.md).
pub fn markdown_table(result: &BenchResult) -> String {
    let mut s = format!("| {} |\n|{}\n", HEADER.join(" | "), "---|".repeat(HEADER.len()));
    for r in &result.rows {
        let _ = writeln!(s, "| {} |", cells(r).join(" | "));
    }
    s
}

/// `report.json`: the run's setting, the machine, and every row.
pub fn json(result: &BenchResult, command: &str, machine: Value, date: &str) -> Value {
    json!({
        "command": command,
        "date_utc": date,
        "machine": machine,
        "width": result.width, "height": result.height, "layers": result.layers,
        "scored_planes": result.planes,
        "seed": result.seed,
        "timing": "seconds per RGB frame: the minimum over the timed repetitions (reps); colours in parallel",
        "errors": {
            "rel_l2_field": "||a - b|| / ||b|| of the complex SLM field (frame 0, before amplitude discard), pooled over colours, b = f64 pipeline with an exact ASM per gap",
            "phase_rms_rad": "RMS of the wrapped arg(a conj(b)) of the same fields, uniform weights, sqrt of the mean over colours of the squares",
            "psnr_vs_f64_db": "mean over the scored planes and colours of the PSNR (least-squares scale, linear intensity, peak = the plane's maximum) of the simulated focal plane (mean over frames) against the f64 pipeline's, same frames",
            "psnr_vs_target_db": "the same against the target focal stack (peak 1)",
        },
        "seconds_total": result.seconds_total,
        "rows": result.rows,
    })
}
