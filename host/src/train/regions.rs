//! Where a gain is measured apart from the whole frame: the interior and the edge zone (what a tile-shared
//! encoder can and cannot carry; docs/TRAINING.md "Tile-shared encoders").

use super::TrainError;
use super::maps;
use crate::failed::Context;
use crate::metrics::psnr::psnr_least_squares;

/// Where a gain is measured apart from the whole frame: the *interior*, pixels farther than the long hop's
/// spread (`Optics::long_hop_padding_px`) from every edge, where an encoder sees the frame as if it went on
/// for ever; and the *edge zone*, the rest, where light spreads past the SLM's aperture and is lost.
#[derive(Clone, Debug)]
pub struct Regions {
    interior: Vec<usize>,
    edge: Vec<usize>,
}

impl Regions {
    /// The regions of a `w x h` frame with an edge zone `margin` pixels deep.
    pub fn new(w: usize, h: usize, margin: usize) -> Regions {
        let inside = |x: usize, y: usize| x >= margin && y >= margin && x + margin < w && y + margin < h;
        let (interior, edge) = (0..w * h).partition(|&i| inside(i % w, i / w));
        Regions { interior, edge }
    }

    /// PSNR (least-squares scale over the region) of the interior and of the edge zone; `None` for an
    /// empty region.
    pub fn psnr(&self, recon: &[f64], target: &[f64]) -> Result<[Option<f64>; 2], TrainError> {
        let mut out = [None, None];
        for (o, idx) in out.iter_mut().zip([&self.interior, &self.edge]) {
            if idx.is_empty() {
                continue;
            }
            let pick = |v: &[f64]| maps::plane(idx.len(), 1, idx.iter().map(|&i| v[i]).collect());
            *o = Some(psnr_least_squares(&pick(recon)?, &pick(target)?, 1.0).context("region PSNR")?.db.min(100.0));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interior_is_what_lies_beyond_the_margin_from_every_edge() {
        let r = Regions::new(10, 6, 2);
        assert_eq!(r.interior, (2..4).flat_map(|y| (2..8).map(move |x| y * 10 + x)).collect::<Vec<_>>());
        assert_eq!(r.interior.len() + r.edge.len(), 60);
        assert!(Regions::new(10, 6, 3).interior.is_empty());
        // A reconstruction exact in the interior and off in the edge zone scores 100 dB inside only.
        let target: Vec<f64> = (0..60).map(|i| (i % 7) as f64 / 7.0).collect();
        let mut recon = target.clone();
        for &i in &r.edge {
            recon[i] = 1.0 - recon[i];
        }
        let [inside, edge] = r.psnr(&recon, &target).unwrap();
        assert_eq!(inside, Some(100.0));
        assert!(edge.unwrap() < 20.0, "{edge:?}");
        assert_eq!(Regions::new(10, 6, 3).psnr(&recon, &target).unwrap()[0], None);
    }
}
