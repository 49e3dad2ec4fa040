//! What the binary carries besides code: the trained 3D encoder of `assets/lae/` that `rph demo` shows by
//! default, built in so that a fresh clone or an installed binary has it without a path.

use crate::io::lae_file::{LaeData, LaeFileError};

/// Where the built-in encoder comes from in the repository (and what messages call it).
pub const DEMO_LAE_SOURCE: &str = "assets/lae/3d-green-t8-p64-window512/lae_i8.rlae";

/// The encoder's bytes: 3D, 21 layers, 8 frames, green (red and blue the identity), tile-periodic 64 x 64
/// phases of seed 1, an edge gain map, bound to the default optics at 1280 x 800 (docs/TRAINING.md
/// "Training in a window").
const DEMO_LAE: &[u8] = include_bytes!("../../assets/lae/3d-green-t8-p64-window512/lae_i8.rlae");

/// The built-in encoder, parsed and validated like a file.
pub fn demo_lae() -> Result<LaeData, LaeFileError> {
    LaeData::from_bytes(&format!("{DEMO_LAE_SOURCE} (built in)"), DEMO_LAE.to_vec())
}

#[cfg(test)]
mod tests {
    use rph_core::optics::Colour;
    use rph_core::phase::Period;

    /// The built-in encoder fits the default optics and the phases it was trained for: a change of the
    /// defaults (or of the fingerprint) that would make `rph demo` drop it fails here.
    #[test]
    fn built_in_encoder_fits_the_default_optics() {
        let lae = super::demo_lae().unwrap();
        let optics = crate::config::load_optics(None).unwrap();
        let phases = (8, 1, Period::new(64, 64));
        assert_eq!(lae.check_run(&optics, &Colour::ALL, phases).unwrap(), None);
        assert_eq!((lae.header().width, lae.header().height, lae.header().layers), (1280, 800, 21));
    }
}
