//! A hand-written SVG of run time against error, two panels: field rel L2 (one-step rows) and focal-stack
//! PSNR to the target (every row, baselines included). Each point carries its row number; points on the
//! Pareto front are ringed, joined by the front's staircase and labelled in full.

use std::fmt::Write as _;

use super::run::{BenchResult, Row};

const W: f64 = 1400.0;
const PANEL_H: f64 = 640.0;
const LEFT: f64 = 90.0;
const RIGHT: f64 = 30.0;
const TOP: f64 = 50.0;
const BOTTOM: f64 = 60.0;

/// Colour per row group.
fn colour(group: &str) -> &'static str {
    match group {
        "default" => "#d62728",
        "baseline" => "#111111",
        "K x design" => "#1f77b4",
        "arithmetic" => "#ff7f0e",
        "long hop" => "#2ca02c",
        "skipping" => "#9467bd",
        "merging" => "#e377c2",
        "frames" => "#8c564b",
        _ => "#7f7f7f",
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    a: f64,
    b: f64,
}

impl Axis {
    /// An axis over `values` mapped to pixels `a..b`, with 5 % headroom.
    fn new(values: &[f64], log: bool, a: f64, b: f64) -> Axis {
        let f = |v: f64| if log { v.max(1e-12).log10() } else { v };
        let (mut lo, mut hi) =
            values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(f(v)), h.max(f(v))));
        if !lo.is_finite() || !hi.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.06).max(if log { 0.1 } else { 0.5 });
        Axis { lo: lo - pad, hi: hi + pad, log, a, b }
    }
    fn px(&self, v: f64) -> f64 {
        let v = if self.log { v.max(1e-12).log10() } else { v };
        self.a + (v - self.lo) / (self.hi - self.lo) * (self.b - self.a)
    }
    /// Tick values: 1-2-5 per decade on a log axis, about 8 round steps on a linear one.
    fn ticks(&self) -> Vec<f64> {
        if self.log {
            let mut t = Vec::new();
            for d in self.lo.floor() as i32..=self.hi.ceil() as i32 {
                for m in [1.0, 2.0, 5.0] {
                    let v = m * 10f64.powi(d);
                    if (self.lo..=self.hi).contains(&v.log10()) {
                        t.push(v);
                    }
                }
            }
            t
        } else {
            let raw = (self.hi - self.lo) / 8.0;
            let mag = 10f64.powf(raw.log10().floor());
            let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|&s| s >= raw).unwrap_or(raw);
            let mut v = (self.lo / step).ceil() * step;
            let mut t = Vec::new();
            while v <= self.hi {
                t.push(v);
                v += step;
            }
            t
        }
    }
}

fn fmt_tick(v: f64) -> String {
    if v >= 1.0 && v.fract() == 0.0 { format!("{v:.0}") } else { format!("{v}") }
}

/// One panel: `points` are (row, x = seconds, y), `lower_better` says which way y improves.
fn panel(
    s: &mut String,
    y0: f64,
    title: &str,
    ylabel: &str,
    points: &[(&Row, f64, f64)],
    ylog: bool,
    lower_better: bool,
) {
    let (x0, x1) = (LEFT, W - RIGHT);
    let (yt, yb) = (y0 + TOP, y0 + PANEL_H - BOTTOM);
    let xs: Vec<f64> = points.iter().map(|p| p.1).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.2).collect();
    let ax = Axis::new(&xs, true, x0, x1);
    let ay = Axis::new(&ys, ylog, yb, yt);
    let _ =
        write!(s, "<text x=\"{x0}\" y=\"{}\" font-size=\"18\" font-weight=\"bold\">{}</text>", y0 + 30.0, esc(title));
    let _ = write!(
        s,
        "<rect x=\"{x0}\" y=\"{yt}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333\"/>",
        x1 - x0,
        yb - yt
    );
    for t in ax.ticks() {
        let x = ax.px(t);
        let _ = write!(
            s,
            "<line x1=\"{x:.1}\" y1=\"{yt}\" x2=\"{x:.1}\" y2=\"{yb}\" stroke=\"#ddd\"/><text x=\"{x:.1}\" y=\"{}\" font-size=\"12\" text-anchor=\"middle\">{}</text>",
            yb + 16.0,
            fmt_tick(t)
        );
    }
    for t in ay.ticks() {
        let y = ay.px(t);
        let _ = write!(
            s,
            "<line x1=\"{x0}\" y1=\"{y:.1}\" x2=\"{x1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"end\">{}</text>",
            x0 - 6.0,
            y + 4.0,
            fmt_tick((t * 1e6).round() / 1e6)
        );
    }
    let _ = write!(
        s,
        "<text x=\"{}\" y=\"{}\" font-size=\"14\" text-anchor=\"middle\">seconds per RGB frame (log scale)</text>\
         <text x=\"20\" y=\"{}\" font-size=\"14\" text-anchor=\"middle\" transform=\"rotate(-90 20 {})\">{}</text>",
        (x0 + x1) / 2.0,
        yb + 40.0,
        (yt + yb) / 2.0,
        (yt + yb) / 2.0,
        esc(ylabel)
    );
    // The front's staircase, fastest first.
    let mut front: Vec<&(&Row, f64, f64)> =
        points.iter().filter(|p| if lower_better { p.0.pareto_field } else { p.0.pareto_target }).collect();
    front.sort_by(|a, b| a.1.total_cmp(&b.1));
    if !front.is_empty() {
        let mut d = String::new();
        for (i, p) in front.iter().enumerate() {
            let (x, y) = (ax.px(p.1), ay.px(p.2));
            if i == 0 {
                let _ = write!(d, "M{x:.1},{y:.1}");
            } else {
                let _ = write!(d, " H{x:.1} V{y:.1}");
            }
        }
        let _ = write!(
            s,
            "<path d=\"{d}\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"1.5\" stroke-dasharray=\"6 3\"/>"
        );
    }
    for (r, x, y) in points {
        let (px, py) = (ax.px(*x), ay.px(*y));
        let on = if lower_better { r.pareto_field } else { r.pareto_target };
        let _ = write!(
            s,
            "<circle cx=\"{px:.1}\" cy=\"{py:.1}\" r=\"4.5\" fill=\"{}\"><title>{}</title></circle>",
            colour(r.variant.group),
            esc(&format!("#{} {}", r.id, r.label))
        );
        if on {
            let _ = write!(
                s,
                "<circle cx=\"{px:.1}\" cy=\"{py:.1}\" r=\"8\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"2\"/>"
            );
        }
        let text = if on { format!("{} {}", r.id, r.label) } else { r.id.to_string() };
        let _ = write!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"{}\" fill=\"{}\">{}</text>",
            px + 7.0,
            py - 6.0,
            if on { 12 } else { 10 },
            if on { "#000" } else { "#555" },
            esc(&text)
        );
    }
}

/// The whole plot.
pub fn plot(result: &BenchResult, title: &str) -> String {
    let h = 2.0 * PANEL_H + 60.0;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{h}\" viewBox=\"0 0 {W} {h}\" \
         font-family=\"sans-serif\"><rect width=\"100%\" height=\"100%\" fill=\"white\"/>"
    );
    let field: Vec<(&Row, f64, f64)> = result
        .rows
        .iter()
        .filter_map(|r| Some((r, r.seconds_per_rgb_frame?, r.rel_l2_field?)))
        .filter(|p| p.1.is_finite() && p.2.is_finite() && p.2 > 0.0)
        .collect();
    let target: Vec<(&Row, f64, f64)> = result
        .rows
        .iter()
        .filter_map(|r| Some((r, r.seconds_per_rgb_frame?, r.psnr_vs_target_db?)))
        .filter(|p| p.1.is_finite() && p.2.is_finite())
        .collect();
    panel(
        &mut s,
        0.0,
        &format!("{title}: SLM-field error against the f64 exact-ASM pipeline (lower is better)"),
        "relative L2 of the SLM field (log scale)",
        &field,
        true,
        true,
    );
    panel(
        &mut s,
        PANEL_H,
        "Focal-stack PSNR against the target stack, baselines included (higher is better)",
        "PSNR vs target, dB",
        &target,
        false,
        false,
    );
    // Legend.
    let mut x = LEFT;
    let y = 2.0 * PANEL_H + 30.0;
    for g in ["default", "K x design", "arithmetic", "long hop", "skipping", "merging", "frames", "baseline"] {
        let _ = write!(
            s,
            "<circle cx=\"{x}\" cy=\"{}\" r=\"5\" fill=\"{}\"/><text x=\"{}\" y=\"{y}\" font-size=\"13\">{g}</text>",
            y - 4.0,
            colour(g),
            x + 9.0
        );
        x += 135.0;
    }
    let _ = write!(
        s,
        "<circle cx=\"{x}\" cy=\"{}\" r=\"8\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"2\"/><text x=\"{}\" y=\"{y}\" font-size=\"13\">Pareto front (dashed; dense scene, T = 1)</text></svg>",
        y - 4.0,
        x + 12.0
    );
    s
}
