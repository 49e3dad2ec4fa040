//! Prints the C-RSD accuracy table of docs/ACCURACY.md: every K and design, 2-D and separable, against
//! exact periodic ASM at 0.25 mm on a 64 x 64 random-phase field (660 / 520 / 450 nm per cell).
//!
//! `cargo run -p rph-tests --example crsd_table --profile test`

mod crsd_util;

use crsd_util::*;
use rph_core::kernel::{DEFAULT_BAND, Design, Kernel, KernelSpec, SUPPORTED_K};

fn main() {
    let n = 64;
    let u0 = random_phase(n, n, 21);
    let exact1: Vec<_> = LAMBDAS.iter().map(|&l| asm_chain(&u0, l, GAP, 1)).collect();
    let exact20: Vec<_> = LAMBDAS.iter().map(|&l| asm_chain(&u0, l, GAP, 20)).collect();
    println!(
        "| design | sep | K | max\\|G\\| Q1.15 | energy kept b0.8 | DC phase err (rad) | 1 step | 20 steps | 20 steps b0.8 |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for design in Design::ALL {
        for sep in [false, true] {
            for k in SUPPORTED_K {
                let mut cells = vec![String::new(); 6];
                for (i, &l) in LAMBDAS.iter().enumerate() {
                    let spec = KernelSpec {
                        k,
                        design,
                        separable: sep,
                        band: DEFAULT_BAND,
                        renormalise: false,
                        gap_m: GAP,
                        wavelength_m: l,
                        pitch_m: PITCH,
                    };
                    let kern = Kernel::design(&spec).expect("valid spec");
                    let r = kern.report();
                    let q = kern.quantised();
                    let one = rel_l2(&kernel_chain(&q, &u0, 1), &exact1[i]);
                    let c20 = kernel_chain(&q, &u0, 20);
                    let sep_char = if i == 0 { "" } else { "/" };
                    for (c, v) in cells.iter_mut().zip([
                        format!("{:.4}", r.max_gain_q15),
                        format!("{:.4}", r.energy_kept_band),
                        format!("{:+.4}", r.dc_phase_error),
                        format!("{one:.3}"),
                        format!("{:.3}", rel_l2(&c20, &exact20[i])),
                        format!("{:.4}", rel_l2_band(&c20, &exact20[i], 0.8)),
                    ]) {
                        c.push_str(sep_char);
                        c.push_str(&v);
                    }
                }
                println!("| {} | {} | {k} | {} |", design.name(), if sep { "yes" } else { "no" }, cells.join(" | "));
            }
        }
    }
}
