//! `rph bench`: seconds per RGB frame against error, over the engine's configurations and the baselines.

use std::path::PathBuf;
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result};
use serde_json::{Value, json};

use super::progress::Progress;
use super::{ConfigOpt, OutputOpt};
use crate::bench::{self, BenchOptions, output, svg};
use crate::io::atomic::{self, Existing};

/// Arguments of `rph bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Output directory: bench.csv, bench.svg, table.md, table.txt and report.json.
    #[arg(long, value_name = "DIR", default_value = "out/bench")]
    out: PathBuf,
    /// 160 x 100 and a dozen rows, one repetition each: seconds, for tests and a first look.
    #[arg(long)]
    quick: bool,
    /// Most timed repetitions per row (the minimum is reported); a row stops repeating once its runs add
    /// up to 10 s.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    reps: u32,
    /// Seed of the scenes and the random phases.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Frame size WxH instead of the optics' (e.g. 640x400 for a shorter run); speed claims are at the
    /// display's own size.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    size: Option<(u32, u32)>,
    /// Only these row groups (comma-separated: default, baseline, kxdesign, arithmetic, longhop,
    /// skipping, merging, frames); the default row is always run (the baselines start from it).
    #[arg(long, value_name = "GROUPS", value_delimiter = ',', value_parser = ["default", "baseline", "kxdesign", "arithmetic", "longhop", "skipping", "merging", "frames"])]
    only: Vec<String>,
    /// No progress bar and no table on the terminal.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    config: ConfigOpt,
    #[command(flatten)]
    output: OutputOpt,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    super::values::parse_wxh(s, 16..=4096, "640x400")
}

/// `YYYY-MM-DD HH:MM UTC` of now (days to civil date: Howard Hinnant's algorithm).
pub fn utc_now() -> String {
    let secs = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs() as i64).unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02} UTC", rem / 3600, rem % 3600 / 60)
}

/// Cores and CPU model (from /proc/cpuinfo where there is one).
fn machine() -> Value {
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    json!({ "cores": cores, "cpu": cpu, "os": std::env::consts::OS, "arch": std::env::consts::ARCH,
            "rayon_threads": rayon::current_num_threads() })
}

/// Runs `rph bench`.
pub fn run(args: &BenchArgs) -> Result<()> {
    // Claimed before the (long) run: a refusal comes at once, and nothing appears until it is whole.
    let dir = atomic::AtomicDir::create(&args.out, Existing::from_force(args.output.force))?;
    let base = crate::config::load_optics(args.config.config.as_deref())?;
    let (width, height) = match (args.size, args.quick) {
        (Some(s), _) => s,
        (None, true) => (160, 100),
        (None, false) => (base.width(), base.height()),
    };
    let mut plan = bench::plan(args.quick);
    if !args.only.is_empty() {
        let key = |g: &str| g.replace(' ', "").to_lowercase();
        plan.retain(|v| v.group == "default" || args.only.iter().any(|o| *o == key(v.group)));
    }
    let options = BenchOptions {
        width,
        height,
        seed: args.seed,
        reps: if args.quick { 1 } else { args.reps },
        rep_budget_s: 10.0,
        plan,
    };
    let progress = Progress::new(args.quiet);
    progress.note(&format!("rph bench: {} rows at {width} x {height}", options.plan.len()));
    let bar = progress.bar(0, "bench");
    let quiet = args.quiet;
    let result = bench::run(&base, &options, &bar, &|line: &str| {
        if !quiet {
            bar.suspend(|| say_err!("{line}"));
        }
    })?;
    bar.finish_and_clear();

    let mut command = format!("rph bench --out {} --reps {} --seed {}", args.out.display(), args.reps, args.seed);
    if args.quick {
        command.push_str(" --quick");
    }
    if let Some((w, h)) = args.size {
        command.push_str(&format!(" --size {w}x{h}"));
    }
    if !args.only.is_empty() {
        command.push_str(&format!(" --only {}", args.only.join(",")));
    }
    if let Some(c) = &args.config.config {
        command.push_str(&format!(" --config {}", c.display()));
    }
    let date = utc_now();
    let title = format!("rph bench {width} x {height}, {date}");
    let table = output::terminal_table(&result);
    atomic::write_file(&dir.join("bench.csv"), output::csv(&result).as_bytes())?;
    atomic::write_file(&dir.join("bench.svg"), svg::plot(&result, &title).as_bytes())?;
    atomic::write_file(&dir.join("table.txt"), table.as_bytes())?;
    atomic::write_file(&dir.join("table.md"), output::markdown_table(&result).as_bytes())?;
    let report = output::json(&result, &command, machine(), &date);
    atomic::write_file(&dir.join("report.json"), serde_json::to_string_pretty(&report)?.as_bytes())?;
    let out = dir.commit().context("moving the bench output into place")?;
    if !args.quiet {
        say_out!("{table}")?;
    }
    progress.note(&format!("wrote {} in {:.1} s", out.display(), result.seconds_total));
    Ok(())
}
