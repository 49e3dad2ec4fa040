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
    let mut res = workload::run_all(&kernel, &mut work);
    // The whole frame through the engine's entry point, with the firmware's geometry and buffer sizes.
    let zero = num_complex::Complex32::new(0.0, 0.0);
    let (fw, fh, fg) = (workload::FW, workload::FH, workload::FGRID);
    let (mut samples, mut reals) = (vec![Default::default(); workload::FSAMPLES], vec![0.0f32; 4 * fw]);
    let (mut front, mut slm, mut grid, mut column) =
        (vec![zero; fw * fh], vec![zero; fw * fh], vec![zero; fg * fg], vec![zero; fg]);
    let mut levels = vec![0u16; fw * fh];
    let taps = <rph_core::Q12 as rph_core::CrsdArith>::prepare(&kernel);
    let table = rph_core::PhasorTable::new();
    let optics = workload::frame_optics().unwrap();
    let mut lae_bytes = vec![0u8; workload::FLAE_LEN];
    assert_eq!(workload::write_lae(&optics, &mut lae_bytes), Ok(workload::FLAE_LEN));
    let lae = rph_core::lae::LaeFile::parse(&lae_bytes).unwrap();
    assert_eq!(
        (lae.header().version(), lae.header().cell(), lae.header().gain_map),
        (4, workload::FPERIOD, Some(workload::FGAIN))
    );
    let mut plain_levels = Vec::new();
    for lae in [None, Some(lae)] {
        let bufs = workload::FrameBufs {
            samples: &mut samples,
            reals: &mut reals,
            front: &mut front,
            slm: &mut slm,
            grid: &mut grid,
            column: &mut column,
            levels: &mut levels,
        };
        let stats = workload::frame::<rph_core::Q12>(&mut rph_core::InOrder, &taps, &table, bufs, lae);
        assert!(stats.is_ok(), "{stats:?}");
        assert!(levels.iter().all(|&l| l < 16) && levels.iter().any(|&l| l != levels[0]));
        match lae {
            None => {
                workload::frame_results(&stats, &levels, &mut res);
                plain_levels = levels.clone();
            }
            Some(_) => {
                workload::lae_frame_results(&stats, &levels, &mut res);
                // The LAE and its periodic phases change the frame.
                assert!(levels.iter().zip(&plain_levels).filter(|(a, b)| a != b).count() > levels.len() / 2);
            }
        }
    }
    assert_eq!(res.frame_steps, (20 * fw * fh) as u64);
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
