//! Holograms from rph-core through the DLPC900 driver into the emulated controller and back: the frames the
//! emulator decodes from its ERLE images must equal, level for level, what the engine computed, and the
//! engine's quantised phases must be exactly levels of the table the device reports (one quantiser for both).

use indicatif::ProgressBar;
use rph_core::optics::{Colour, Optics, OpticsParams};
use rph_core::phase::{RandomPhase, index_to_radians};
use rph_core::quantise::{PhaseLevels, quantise_phases};
use rph_hal::board::{DLP670S, Placed, Placement};
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::{Options, UploadForm};
use rph_hal::dlpc900::header::{COMPRESSION_ERLE, COMPRESSION_NONE};
use rph_hal::dlpc900::plm::{Controllers, PlmConfig};
use rph_hal::frames::FrameList;
use rph_hal::transport::emulator::Emulator;
use rph_hal::{FrameTiming, PhaseSequence, Slm};
use rph_host::engine::{EngineOptions, core_holograms};
use rph_host::holo::Levels;
use rph_host::scene::{SceneKind, SceneParams};

fn plm(optics: &Optics, controllers: Controllers) -> PlmConfig {
    PlmConfig { width: optics.width() as u16, height: optics.height() as u16, controllers, ..PlmConfig::P67 }
}

/// Upload `seq` to an emulated DLPC900 and check every decoded frame against it.
fn round_trip(cfg: PlmConfig, seq: &FrameList) {
    let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
    let mut d = Dlpc900::new(Emulator::new(cfg), scratch, cfg, Options::default()).unwrap();
    d.load(seq).unwrap();
    d.start().unwrap();
    let shown = d.transport().frames().expect("a complete sequence");
    assert_eq!(shown.len(), seq.frame_count());
    for (j, s) in shown.iter().enumerate() {
        assert_eq!(s.timing, seq.timing(j), "timing of frame {j}");
        assert!(seq.levels(j) == Some(&s.levels[..]), "frame {j}: decoded levels differ");
    }
    d.stop().unwrap();
}

/// Upload `seq` placed at `p` in board frame `cfg` in the upload form `form` and check every decoded frame:
/// the hologram inside, the border level outside. Returns the compression bytes of the uploads.
fn round_trip_placed(cfg: PlmConfig, seq: &FrameList, p: Placement, form: UploadForm) -> Vec<u8> {
    let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
    let mut d = Dlpc900::new(Emulator::new(cfg), scratch, cfg, Options { upload: form, ..Options::default() }).unwrap();
    let placed = Placed::new(seq, p);
    d.load(&placed).unwrap();
    d.start().unwrap();
    let shown = d.transport().frames().expect("a complete sequence");
    assert_eq!(shown.len(), seq.frame_count());
    for (j, s) in shown.iter().enumerate() {
        assert_eq!(s.timing, seq.timing(j), "timing of frame {j}");
        let same = (0..cfg.height).all(|y| {
            (0..cfg.width).all(|x| s.levels[y as usize * cfg.width as usize + x as usize] == placed.level(j, x, y))
        });
        assert!(same, "frame {j}: decoded levels differ ({form:?})");
    }
    d.stop().unwrap();
    d.uploads().iter().map(|u| u.compression).collect()
}

/// The engine (Q4.12 C-RSD, default kernel, PLM levels) on a small pillars scene, 24 frames x 3 colours.
#[test]
fn engine_holograms_through_driver_and_emulator() {
    let optics = OpticsParams { width: 64, height: 40, ..OpticsParams::default() }.validate().unwrap();
    let mpi = SceneKind::Pillars.generate(&SceneParams { seed: 2, width: 64, height: 40 }, &optics).unwrap();
    let options = EngineOptions::new(Colour::ALL.to_vec(), 24, 9, Levels::TiPlm);
    let (set, _) = core_holograms(&mpi, &optics, &options, &ProgressBar::hidden()).unwrap();
    let cfg = plm(&optics, Controllers::Single);

    let mut seq = FrameList::new(64, 40);
    let emu_driver = {
        let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
        Dlpc900::new(Emulator::new(cfg), scratch, cfg, Options::default()).unwrap()
    };
    for &c in &Colour::ALL {
        let nm = (optics.wavelength(c) * 1e9).round() as u32;
        let device = emu_driver.phase_levels(nm).unwrap();
        let engine = PhaseLevels::ti_plm_for(&optics, c).unwrap();
        assert_eq!((device.len(), engine.len()), (16, 16));
        for plane in set.phases(c).unwrap() {
            let mut frame = Vec::with_capacity(64 * 40);
            for y in 0..40 {
                for x in 0..64 {
                    let p = plane[(x, y)] as f32;
                    let k = device.nearest(p);
                    // The engine's phase is a level of the device's table (same table, same wavelength).
                    let level = device.level(k).unwrap();
                    assert!((level - p).abs() < 1e-5, "{c:?} ({x}, {y}): phase {p} is not level {k} = {level}");
                    assert_eq!(engine.nearest(p), k);
                    frame.push(k as u8);
                }
            }
            seq.push(FrameTiming { colour: c, exposure_us: 1000, dark_us: 20 }, frame).unwrap();
        }
    }
    assert_eq!(seq.frame_count(), 72);
    // The holograms use the levels: not a constant frame.
    assert!((0..72).all(|j| seq.levels(j).unwrap().iter().any(|&l| l != seq.level(j, 0, 0))));
    round_trip(cfg, &seq);
    round_trip(plm(&optics, Controllers::Dual), &seq);
    // The paper's board layout (two controllers), the 64 x 40 holograms off-centre in a 90 x 44 frame with
    // a border at level 3, uploaded uncompressed and ERLE.
    let board = PlmConfig { width: 90, height: 44, ..DLP670S.plm };
    let p = Placement::at((90, 44), (64, 40), (20, 3), 3).unwrap();
    assert_eq!(round_trip_placed(board, &seq, p, UploadForm::Uncompressed), [COMPRESSION_NONE; 6]);
    assert_eq!(round_trip_placed(board, &seq, p, UploadForm::Erle), [COMPRESSION_ERLE; 6]);
}

/// Full PLM size, 1280 x 800, 24 frames x 3 colours: the core's random phase quantised by the core's
/// quantiser to the PLM table (the incompressible worst case for the ERLE images), one and two controllers.
#[test]
fn full_size_core_phases_through_driver_and_emulator() {
    let optics = OpticsParams::default().validate().unwrap();
    assert_eq!((optics.width(), optics.height()), (1280, 800));
    let phases = RandomPhase::new(4);
    let mut seq = FrameList::new(1280, 800);
    let mut index = vec![0u16; 1280 * 800];
    let mut radians = vec![0f32; 1280 * 800];
    let mut levels = vec![0u16; 1280 * 800];
    for &c in &Colour::ALL {
        let table = PhaseLevels::ti_plm_for(&optics, c).unwrap();
        for t in 0..24 {
            phases.fill_tile(c, t, 0, (0, 0), (1280, 800), &mut index).unwrap();
            for (r, &i) in radians.iter_mut().zip(&index) {
                *r = index_to_radians(i);
            }
            quantise_phases(&table, &radians, &mut levels).unwrap();
            let timing = FrameTiming { colour: c, exposure_us: 500 + t, dark_us: 0 };
            seq.push(timing, levels.iter().map(|&l| l as u8).collect()).unwrap();
        }
    }
    round_trip(plm(&optics, Controllers::Single), &seq);
    round_trip(plm(&optics, Controllers::Dual), &seq);
    // The paper's board: 1358 x 800 behind two controllers, the 1280 x 800 holograms centred, the smaller
    // form chosen per half.
    let p = Placement::centred((1358, 800), (1280, 800), 0).unwrap();
    assert_eq!(round_trip_placed(DLP670S.plm, &seq, p, UploadForm::Smallest).len(), 6);
}
