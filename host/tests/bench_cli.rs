//! `rph bench --quick` end to end: the files, the CSV columns, and the numbers' relations that the
//! physics and the engine's design fix (not their values, which belong to docs/BENCHMARKS.md).

use std::collections::HashMap;
use std::process::Command;

const COLUMNS: &str = "id,group,method,scene,k,design,separable,arithmetic,long_hop,skip,merge_gaps,frames,\
seconds_per_rgb_frame,reps,rel_l2_field,phase_rms_rad,psnr_vs_f64_db,psnr_vs_target_db,saturated,steps_skipped,pareto,note";

/// Splits one CSV line (quoted cells may hold commas).
fn split(line: &str) -> Vec<String> {
    let (mut cells, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    for ch in line.chars() {
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    cells.push(cur);
    cells
}

struct Csv {
    rows: Vec<HashMap<String, String>>,
}

impl Csv {
    fn row(&self, group: &str, f: impl Fn(&HashMap<String, String>) -> bool) -> &HashMap<String, String> {
        self.rows.iter().find(|r| r["group"] == group && f(r)).unwrap_or_else(|| panic!("no {group} row"))
    }
}

fn num(r: &HashMap<String, String>, col: &str) -> f64 {
    let v: f64 = r[col].parse().unwrap_or_else(|_| panic!("row {}: {col} = {:?} is not a number", r["id"], r[col]));
    assert!(v.is_finite(), "row {}: {col} = {v}", r["id"]);
    v
}

#[test]
fn bench_quick_writes_a_table_whose_numbers_hang_together() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bench");
    let run = Command::new(env!("CARGO_BIN_EXE_rph"))
        .args(["bench", "--quick", "--quiet", "--out"])
        .arg(&out)
        .output()
        .expect("run rph");
    assert!(run.status.success(), "rph bench failed:\n{}", String::from_utf8_lossy(&run.stderr));
    for f in ["bench.csv", "bench.svg", "table.md", "table.txt", "report.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let text = std::fs::read_to_string(out.join("bench.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(COLUMNS));
    let names: Vec<String> = split(COLUMNS);
    let csv = Csv {
        rows: lines
            .map(|l| {
                let cells = split(l);
                assert_eq!(cells.len(), names.len(), "{l}");
                names.iter().cloned().zip(cells).collect()
            })
            .collect(),
    };
    assert_eq!(csv.rows.len(), 13);

    // Every one-step row: finite time and errors, field error between 0 and 1 (a sane fast path).
    for r in csv.rows.iter().filter(|r| r["method"] == "rph one-step") {
        assert!(r["note"].is_empty() || !r["note"].starts_with("failed"), "row {}: {}", r["id"], r["note"]);
        // The SLM field the bench rebuilds from the engine's pieces is the engine's (same phases).
        assert!(!r["note"].contains("differs from the engine"), "row {}: {}", r["id"], r["note"]);
        assert!(num(r, "seconds_per_rgb_frame") > 0.0);
        let e = num(r, "rel_l2_field");
        assert!(e > 0.0 && e < 1.0, "row {}: rel L2 {e}", r["id"]);
        assert!(num(r, "phase_rms_rad") > 0.0);
        assert!(num(r, "psnr_vs_f64_db") > 10.0);
        num(r, "psnr_vs_target_db");
    }
    // Every baseline row has a time and a score against the target.
    for m in ["f64 reference", "GS x3", "Adam x3"] {
        let r = csv.rows.iter().find(|r| r["method"] == m).unwrap_or_else(|| panic!("no {m} row"));
        assert!(num(r, "seconds_per_rgb_frame") > 0.0);
        num(r, "psnr_vs_target_db");
    }

    let default = csv.row("default", |_| true);
    let f32 = csv.row("arithmetic", |r| r["arithmetic"] == "f32");
    let (eq, ef) = (num(default, "rel_l2_field"), num(f32, "rel_l2_field"));
    // Q4.12 rounding adds ~2^-12 / sqrt(12) per component and step, ~1e-3 of the field after 20 steps,
    // in quadrature with the kernels' ~0.1: the two errors agree within 1 %, and f32 never saturates.
    assert!((eq - ef).abs() <= 0.01 * ef, "Q4.12 {eq} vs f32 {ef}");
    assert_eq!(num(f32, "saturated"), 0.0);
    // A 5-tap kernel follows the ASM worse than the 9-tap default.
    let k5 = csv.row("K x design", |r| r["k"] == "5");
    assert!(num(k5, "rel_l2_field") > 2.0 * eq, "K5 {} vs K9 {eq}", num(k5, "rel_l2_field"));
    // Skipping is exact: the same field errors with it off, on both scenes.
    for scene in ["dense", "sparse"] {
        let on = csv
            .rows
            .iter()
            .find(|r| {
                r["scene"] == scene
                    && r["skip"] == "true"
                    && r["merge_gaps"] == "1"
                    && r["frames"] == "1"
                    && r["method"] == "rph one-step"
                    && r["long_hop"] == "full"
                    && r["k"] == "9"
                    && r["design"] == "band-fit"
                    && r["arithmetic"] == "q4.12"
            })
            .unwrap();
        let off = csv.row("skipping", |r| r["scene"] == scene && r["skip"] == "false");
        assert_eq!(on["rel_l2_field"], off["rel_l2_field"], "{scene}");
        assert_eq!(on["psnr_vs_f64_db"], off["psnr_vs_f64_db"], "{scene}");
    }
    let sparse = csv.row("skipping", |r| r["scene"] == "sparse" && r["skip"] == "true");
    // The field is zero before the middle layer (layer 10 of 21): at least the first 10 of the 20 steps.
    assert!(num(sparse, "steps_skipped") >= 0.5, "sparse scene skipped {}", sparse["steps_skipped"]);
    // Merged steps over the sparse scene's empty layers skip more steps and are not exact.
    let merged = csv.row("merging", |r| r["scene"] == "sparse" && r["merge_gaps"] == "3");
    assert!(
        num(merged, "steps_skipped") > num(sparse, "steps_skipped"),
        "{} vs {}",
        merged["steps_skipped"],
        sparse["steps_skipped"]
    );
    assert_ne!(merged["rel_l2_field"], sparse["rel_l2_field"]);
    // Four frames average speckle: closer to the target than one.
    let t4 = csv.row("frames", |_| true);
    assert!(num(t4, "psnr_vs_target_db") > num(default, "psnr_vs_target_db") + 1.0);
    // Adam descends the focal-stack loss from the default pattern: it must end closer to the target.
    let adam = csv.rows.iter().find(|r| r["method"] == "Adam x3").unwrap();
    assert!(num(adam, "psnr_vs_target_db") > num(default, "psnr_vs_target_db"));
    // Something is on each front; the plot and the JSON carry the rows.
    assert!(csv.rows.iter().any(|r| r["pareto"].contains("field")));
    assert!(csv.rows.iter().any(|r| r["pareto"].contains("target")));
    let svg = std::fs::read_to_string(out.join("bench.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.ends_with("</svg>") && svg.contains("Pareto front"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().map(Vec::len), Some(13));
    assert!(json["machine"]["cores"].as_u64().unwrap_or(0) >= 1);
}

#[test]
fn bench_refuses_an_existing_output_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bench");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "x").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_rph"))
        .args(["bench", "--quick", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!run.status.success());
    assert!(out.join("keep.txt").is_file(), "the existing directory was touched");
}
