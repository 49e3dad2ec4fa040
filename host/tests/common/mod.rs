//! Helpers shared by the binary's integration tests.
#![allow(dead_code)] // each test binary uses the helpers it needs

use std::ffi::OsStr;
use std::path::Path;
use std::process::{Command, Output};

/// The stdout of a run that must have succeeded.
pub fn ok(out: &Output) -> String {
    succeeded(out);
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The stderr of a run that must have succeeded (where `rph` reports with `--quiet` off).
pub fn ok_stderr(out: &Output) -> String {
    succeeded(out);
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn succeeded(out: &Output) {
    assert!(out.status.success(), "rph failed:\n{}", String::from_utf8_lossy(&out.stderr));
}

/// The stderr of a run that must have failed.
pub fn failed(out: &Output) -> String {
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(!out.status.success(), "rph should have failed; stdout:\n{stdout}\nstderr:\n{stderr}");
    stderr.into_owned()
}

/// Runs the built `rph` with `args` in `dir`.
pub fn rph<S: AsRef<OsStr>>(args: &[S], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rph")).args(args).current_dir(dir).output().expect("run rph")
}

/// The bytes of an LAE file (version 1, i8) written with the core writer: every (layer, frame, colour)
/// gets scale `s` and, on layer 1 only, bias `b`; tiles of `tile` (width, height).
pub fn lae_bytes(
    (layers, frames, colours, width, height): (u32, u32, u32, u32, u32),
    tile: (u32, u32),
    s: f32,
    b: f32,
) -> Vec<u8> {
    use rph_core::lae::{LaeHeader, Storage, write};
    let (tw, th) = tile;
    let h = LaeHeader {
        storage: Storage::I8,
        layers,
        frames,
        colours,
        width,
        height,
        tile_width: tw,
        tile_height: th,
        binding: None,
        gain_map: None,
    };
    let mut buf = vec![0u8; write::file_len(&h).unwrap()];
    write::start(&h, &mut buf).unwrap();
    for l in 0..layers {
        for t in 0..frames {
            for c in 0..colours {
                for ty in 0..h.tiles_down() {
                    for tx in 0..h.tiles_across() {
                        let n = (tw.min(width - tw * tx) * th.min(height - th * ty)) as usize;
                        let bias = if l == 1 { b } else { 0.0 };
                        write::put_tile(&h, &mut buf, (l, t, c), (tx, ty), &vec![s; n], &vec![bias; n]).unwrap();
                    }
                }
            }
        }
    }
    write::finish(&h, &mut buf).unwrap();
    buf
}
