//! [`FrameList`]: phase frames held in memory as level indices (feature `std`), the [`PhaseSequence`] a host
//! builds from computed holograms before handing them to an [`Slm`](crate::Slm).

use std::vec::Vec;

use crate::error::ErrorKind;
use crate::slm::{FrameTiming, PhaseSequence};

/// Frames of `width x height` level indices, row-major, each with its timing.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FrameList {
    width: u16,
    height: u16,
    timings: Vec<FrameTiming>,
    levels: Vec<Vec<u8>>,
}

impl FrameList {
    /// An empty list of `width x height` frames.
    pub fn new(width: u16, height: u16) -> Self {
        FrameList { width, height, timings: Vec::new(), levels: Vec::new() }
    }

    /// Append a frame; `InvalidArgument` unless it holds exactly `width x height` levels.
    pub fn push(&mut self, timing: FrameTiming, levels: Vec<u8>) -> Result<(), ErrorKind> {
        if levels.len() != self.width as usize * self.height as usize {
            return Err(ErrorKind::InvalidArgument);
        }
        self.timings.push(timing);
        self.levels.push(levels);
        Ok(())
    }

    /// The levels of frame `j`, row-major.
    pub fn levels(&self, j: usize) -> Option<&[u8]> {
        self.levels.get(j).map(Vec::as_slice)
    }

    /// Every frame's timing, in order.
    pub fn timings(&self) -> &[FrameTiming] {
        &self.timings
    }
}

impl PhaseSequence for FrameList {
    fn frame_count(&self) -> usize {
        self.levels.len()
    }
    fn timing(&self, j: usize) -> FrameTiming {
        self.timings[j]
    }
    fn level(&self, j: usize, x: u16, y: u16) -> u8 {
        self.levels[j][y as usize * self.width as usize + x as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Colour;

    #[test]
    fn push_checks_the_size_and_level_reads_row_major() {
        let t = FrameTiming { colour: Colour::Green, exposure_us: 10, dark_us: 0 };
        let mut f = FrameList::new(3, 2);
        assert_eq!(f.push(t, std::vec![0; 5]), Err(ErrorKind::InvalidArgument));
        f.push(t, std::vec![0, 1, 2, 3, 4, 5]).unwrap();
        assert_eq!((f.frame_count(), f.level(0, 2, 0), f.level(0, 0, 1)), (1, 2, 3));
        assert_eq!(f.levels(0), Some(&[0, 1, 2, 3, 4, 5][..]));
        assert_eq!(f.timings(), &[t]);
    }
}
