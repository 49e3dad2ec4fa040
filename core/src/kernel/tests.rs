use super::*;

fn spec(k: u32, design: Design, separable: bool, lambda: f64) -> KernelSpec {
    KernelSpec { k, design, separable, band: DEFAULT_BAND, renormalise: false, gap_m: 0.25e-3, wavelength_m: lambda, pitch_m: 10.8e-6 }
}

#[test]
fn print_reports() {
    for sep in [false, true] {
        for d in Design::ALL {
            for k in SUPPORTED_K {
                let t = std::time::Instant::now();
                let kern = Kernel::design(&spec(k, d, sep, 520e-9)).unwrap();
                let r = kern.report();
                std::println!("{sep} {} {k}: {:?} {:?}", d.name(), r, t.elapsed());
            }
        }
    }
}
