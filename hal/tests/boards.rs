//! Board profiles through the driver and the emulator: the DLP670S board's two 1358 × 1600 halves, a
//! 1280 × 800 hologram placed inside its 1358 × 800 frame, and both upload forms (uncompressed and ERLE)
//! decoded back to the exact levels. Needs the `std` feature.
#![cfg(feature = "std")]

mod common;

use rph_hal::board::{self, DLP670S, P67_1280, Placed, Placement};
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::commands as cmd;
use rph_hal::dlpc900::driver::{Options, UploadForm};
use rph_hal::dlpc900::header::{COMPRESSION_ERLE, COMPRESSION_NONE, HEADER_LEN};
use rph_hal::dlpc900::plm::PlmConfig;
use rph_hal::transport::emulator::Emulator;
use rph_hal::{Colour, Error, ErrorKind, FrameTiming, PhaseSequence, Slm, slm};

/// `frames` frames (colours in thirds) of levels from a cheap hash (random phases: incompressible), or of
/// a smooth ramp (compressible).
fn holo(frames: usize, smooth: bool) -> impl PhaseSequence {
    slm::from_fn(
        frames,
        move |j| FrameTiming { colour: Colour::ALL[j * 3 / frames], exposure_us: 700 + j as u32, dark_us: 10 },
        move |j, x, y| {
            if smooth { ((x / 64 + y / 32 + j as u16) % 16) as u8 } else { common::hashed_level(j, x, y, 0) }
        },
    )
}

fn driver(cfg: PlmConfig, upload: UploadForm) -> Dlpc900<Emulator, Vec<u32>> {
    common::driver_on(Emulator::new(cfg), cfg, Options { upload, ..Options::default() })
}

/// Every decoded frame: the hologram inside the placement, the border level outside, exact.
fn assert_placed(d: &mut Dlpc900<Emulator, Vec<u32>>, holo: &impl PhaseSequence, p: Placement) {
    let cfg = *d.config();
    let shown = d.transport().frames().expect("a complete sequence");
    assert_eq!(shown.len(), holo.frame_count());
    for (j, f) in shown.iter().enumerate() {
        assert_eq!(f.timing, holo.timing(j));
        assert_eq!(f.levels.len(), cfg.width as usize * cfg.height as usize);
        for y in 0..cfg.height {
            for x in 0..cfg.width {
                let want = match p.inner(x, y) {
                    Some((ix, iy)) => holo.level(j, ix, iy),
                    None => p.border_level,
                };
                assert_eq!(f.levels[y as usize * cfg.width as usize + x as usize], want, "frame {j} ({x}, {y})");
            }
        }
    }
}

/// The paper's board at full size: 1280 × 800 holograms (24 frames × 3 colours, random phases) centred
/// in the 1358 × 800 PLM frame, every image sent as two 1358 × 1600 halves in the smaller form, decoded
/// back exact; the header the emulator checked is 1358 × 1600. (The constant 39-pixel border makes ERLE
/// pay here, while a frame of random phases alone does not: see `upload_sizes_random_phases_p67_1280`.)
#[test]
fn dlp670s_full_size_placed_holograms_uncompressed_halves() {
    let b = board::DEFAULT_BOARD;
    assert_eq!(b, DLP670S);
    let holo = holo(72, false);
    let p = Placement::centred((b.plm.width, b.plm.height), (1280, 800), board::DEFAULT_BORDER_LEVEL).unwrap();
    assert_eq!((p.x0, p.y0), (39, 0));
    let mut d = driver(b.plm, UploadForm::Smallest);
    d.load(&Placed::new(&holo, p)).unwrap();
    d.start().unwrap();
    assert_placed(&mut d, &holo, p);
    let raw = 1358 * 1600 * 3;
    let ups = d.uploads().to_vec();
    assert_eq!(ups.len(), 6);
    for (i, u) in ups.iter().enumerate() {
        eprintln!(
            "dlp670s image {} controller {}: ERLE {} bytes, uncompressed {} bytes, sent compression {}",
            u.image, u.controller, u.erle_bytes, u.raw_bytes, u.compression
        );
        // Images highest index first, primary then secondary.
        assert_eq!((u.image, u.controller), (2 - i as u8 / 2, i as u8 % 2));
        assert_eq!(u.raw_bytes, raw);
        let smaller = if u.erle_bytes < u.raw_bytes { COMPRESSION_ERLE } else { COMPRESSION_NONE };
        assert_eq!((u.compression, u.bytes), (smaller, u.erle_bytes.min(u.raw_bytes)));
    }
    let got = d.transport().received().to_vec();
    assert_eq!(got.len(), 6);
    for (r, u) in got.iter().zip(&ups) {
        assert_eq!((r.index, r.controller, r.compression), (u.image as u16, u.controller as u16, u.compression));
        assert_eq!(r.total, u.bytes + HEADER_LEN as u32);
    }
    let seen = d.transport().commands_seen();
    assert_eq!(seen.iter().filter(|&&c| c == cmd::INIT_BMP_LOAD_SECONDARY).count(), 3);
}

/// Both forms through the emulator on both boards, forced and chosen, random and smooth: exact levels.
#[test]
fn both_upload_forms_decode_back_exact_on_both_boards() {
    for b in board::BOARDS {
        let cfg = PlmConfig { width: b.plm.width / 16, height: 20, ..b.plm };
        let holo_w = cfg.width - 5;
        for smooth in [false, true] {
            let holo = holo(30, smooth);
            let p = Placement::at((cfg.width, cfg.height), (holo_w, 17), (3, 2), 9).unwrap();
            for form in [UploadForm::Erle, UploadForm::Uncompressed, UploadForm::Smallest] {
                let mut d = driver(cfg, form);
                d.load(&Placed::new(&holo, p)).unwrap();
                d.start().unwrap();
                assert_placed(&mut d, &holo, p);
                let ups = d.uploads().to_vec();
                assert_eq!(ups.len(), 2 * cfg.controllers.count() as usize, "{}", b.name);
                let received = d.transport().received().to_vec();
                for (u, r) in ups.iter().zip(&received) {
                    let want = match form {
                        UploadForm::Erle => COMPRESSION_ERLE,
                        UploadForm::Uncompressed => COMPRESSION_NONE,
                        UploadForm::Smallest if u.erle_bytes < u.raw_bytes => COMPRESSION_ERLE,
                        UploadForm::Smallest => COMPRESSION_NONE,
                    };
                    assert_eq!((u.compression, r.compression), (want, want), "{} {form:?} smooth {smooth}", b.name);
                    assert_eq!(r.total, u.bytes + HEADER_LEN as u32);
                    assert_eq!(u.raw_bytes, cfg.controller_width() as u32 * cfg.mirror_height() as u32 * 3);
                    if smooth {
                        assert!(u.erle_bytes < u.raw_bytes, "a smooth image compresses");
                    }
                }
            }
        }
    }
}

/// Upload sizes of the 1280 × 800 single-controller board for random phases, each form: printed for the
/// docs (`cargo test -p rph-hal --features std --test boards -- --nocapture upload_sizes`).
#[test]
fn upload_sizes_random_phases_p67_1280() {
    for frames in [6usize, 24] {
        let holo = holo(frames, false); // 1280 x 800
        let mut d = driver(P67_1280.plm, UploadForm::Smallest);
        d.load(&holo).unwrap();
        let u = d.uploads()[0];
        eprintln!(
            "p67-1280, {frames} planes of random levels: ERLE {} bytes, uncompressed {} bytes, sent {} (compression {})",
            u.erle_bytes, u.raw_bytes, u.bytes, u.compression
        );
        assert_eq!((u.raw_bytes, u.compression, u.bytes), (12_288_000, COMPRESSION_NONE, 12_288_000));
        assert!(u.erle_bytes > u.raw_bytes);
    }
}

/// A frame that does not match the board is refused before anything is sent (the driver's geometry is
/// the board's); a board mismatch between driver and emulator is a device error at the first upload.
#[test]
fn frame_size_is_checked_per_board() {
    let holo = holo(1, true); // 1280 x 800
    // The DLP670S emulator refuses the single 2560-wide image of the 1280 board.
    let cfg = P67_1280.plm;
    let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&DLP670S.plm)];
    let mut d = Dlpc900::new(Emulator::new(DLP670S.plm), scratch, cfg, Options::default()).unwrap();
    let e = d.load(&holo).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Device);
    assert!(e.to_string().contains("size"), "{e}");
    // A hologram larger than the frame cannot be placed.
    assert_eq!(Placement::centred((1280, 800), (1358, 800), 0), Err(ErrorKind::InvalidArgument));
}
