//! The host side of the Cortex-M4F check (`mcu/`): runs the firmware's workload (the same source file,
//! `mcu/src/workload.rs`) on the host with rph-core and compares it with `mcu/golden.txt`, the file the
//! QEMU run compares against. `RPH_BLESS=1 cargo test -p rph-tests --test mcu_golden` rewrites the file.

#[allow(dead_code)]
#[path = "../../mcu/src/workload.rs"]
mod workload;

use std::path::PathBuf;

const HEADER: &str = "# Expected results of the mcu/ workload, computed on the host with rph-core by\n\
# tests/tests/mcu_golden.rs (RPH_BLESS=1 to rewrite). The QEMU run (mcu/run.sh) must print every line.\n";

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../mcu/golden.txt")
}

fn host_lines() -> String {
    let kernel = rph_core::kernel::Kernel::design(&workload::spec()).expect("the recommended kernel designs");
    let mut work = Box::new(workload::Work::new());
    let res = workload::run_all(&kernel, &mut work);
    // Guard the workload itself: no saturation, levels in range, a non-trivial output.
    assert_eq!((res.crsd_sat, res.pipe_sat), (0, 0));
    assert!(work.levels.iter().all(|&l| l < 16));
    assert!(work.c.iter().any(|s| s.re != 0 || s.im != 0));
    let mut s = String::new();
    res.write_lines(&mut s).unwrap();
    s
}

#[test]
fn mcu_workload_matches_the_golden_file() {
    let lines = host_lines();
    let path = golden_path();
    if std::env::var_os("RPH_BLESS").is_some() {
        std::fs::write(&path, format!("{HEADER}{lines}")).unwrap();
    }
    let golden = std::fs::read_to_string(&path).expect("mcu/golden.txt");
    let golden: Vec<&str> = golden.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')).collect();
    let ours: Vec<&str> = lines.lines().collect();
    assert_eq!(
        ours, golden,
        "host results differ from mcu/golden.txt (RPH_BLESS=1 to rewrite after a reviewed change)"
    );
}

#[test]
fn the_separable_k9_kernel_uses_the_i32_accumulator() {
    use rph_core::crsd::{CrsdArith, Q12};
    let kernel = rph_core::kernel::Kernel::design(&workload::spec()).unwrap();
    let taps = Q12::prepare(&kernel);
    assert_eq!(taps.k(), 9);
    assert!(!taps.uses_wide_accumulator().1, "the timed MCU loop is the i32 one");
}
