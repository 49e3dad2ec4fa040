//! Named cfgs for the instruction-set specific code, set once here instead of target triples spelled out
//! at every use: `rph_x86_simd` (x86-64: the SSE2 / AVX2 / AVX-512 VNNI passes and row compositing) and
//! `rph_arm_dsp` (bare-metal ARM with a hardware FPU, e.g. thumbv7em-none-eabihf: the Cortex-M4 DSP step).
use std::env;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(rph_x86_simd)");
    println!("cargo::rustc-check-cfg=cfg(rph_arm_dsp)");
    let var = |k: &str| env::var(k).unwrap_or_default();
    let (arch, os, abi) = (var("CARGO_CFG_TARGET_ARCH"), var("CARGO_CFG_TARGET_OS"), var("CARGO_CFG_TARGET_ABI"));
    if arch == "x86_64" {
        println!("cargo::rustc-cfg=rph_x86_simd");
    }
    if arch == "arm" && os == "none" && abi == "eabihf" {
        println!("cargo::rustc-cfg=rph_arm_dsp");
    }
    println!("cargo::rerun-if-changed=build.rs");
}
