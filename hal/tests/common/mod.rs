//! Helpers shared by the hal's integration tests.
#![allow(dead_code)] // each test binary uses the helpers it needs

use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::Options;
use rph_hal::dlpc900::plm::PlmConfig;
use rph_hal::transport::emulator::Emulator;

/// A level 0..16 from a cheap hash of frame, pixel and `salt`: random phases (incompressible).
pub fn hashed_level(frame: usize, x: u16, y: u16, salt: u64) -> u8 {
    let v = ((frame as u64) << 40 ^ (x as u64) << 20 ^ y as u64 ^ salt).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    (v >> 60) as u8
}

/// The driver for a `cfg` board on `emu`, with the scratch it needs.
pub fn driver_on(emu: Emulator, cfg: PlmConfig, options: Options) -> Dlpc900<Emulator, Vec<u32>> {
    let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
    Dlpc900::new(emu, scratch, cfg, options).unwrap()
}
