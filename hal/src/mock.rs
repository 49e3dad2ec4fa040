//! Mocks for tests and the host's `--device mock` (feature `std`): an SLM that keeps what it was
//! given, and the mock lasers from [`crate::laser::mock`].

use crate::error::ErrorKind;
use crate::slm::{FrameTiming, Geometry, PhaseLevels, PhaseSequence, Slm, SlmStatus};
use std::vec::Vec;

pub use crate::laser::mock::{Event as LaserEvent, MockLasers};

/// An SLM that stores the frames it is given, with uniform 16 levels.
pub struct MockSlm {
    geometry: Geometry,
    /// Timing of each loaded frame.
    pub timings: Vec<FrameTiming>,
    /// Levels of each loaded frame, row-major.
    pub frames: Vec<Vec<u8>>,
    status: SlmStatus,
    /// Fail the next call with this kind.
    pub fail_next: Option<ErrorKind>,
    /// Frame being shown by [`MockSlm::advance`].
    pub current: usize,
}

impl MockSlm {
    /// Empty, of the given size.
    pub fn new(geometry: Geometry) -> Self {
        Self { geometry, timings: Vec::new(), frames: Vec::new(), status: SlmStatus::Idle, fail_next: None, current: 0 }
    }

    fn injected(&mut self) -> Result<(), ErrorKind> {
        match self.fail_next.take() {
            Some(k) => Err(k),
            None => Ok(()),
        }
    }

    /// Show frame `j` (for software sequencing in step with mock lasers).
    pub fn advance(&mut self, j: usize) -> Result<(), ErrorKind> {
        self.injected()?;
        if !matches!(self.status, SlmStatus::Running { .. }) || j >= self.frames.len() {
            return Err(ErrorKind::InvalidState);
        }
        self.current = j;
        Ok(())
    }
}

impl Slm for MockSlm {
    type Error = ErrorKind;
    fn geometry(&self) -> Geometry {
        self.geometry
    }
    /// 16 uniform levels at every wavelength but 0.
    fn phase_levels(&self, wavelength_nm: u32) -> Result<PhaseLevels, ErrorKind> {
        if wavelength_nm == 0 {
            return Err(ErrorKind::InvalidArgument);
        }
        PhaseLevels::uniform(4).map_err(|_| ErrorKind::InvalidArgument)
    }
    fn load<S: PhaseSequence>(&mut self, seq: &S) -> Result<(), ErrorKind> {
        self.injected()?;
        let (w, h) = (self.geometry.width, self.geometry.height);
        self.timings = (0..seq.frame_count()).map(|j| seq.timing(j)).collect();
        self.frames = (0..seq.frame_count())
            .map(|j| (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| seq.level(j, x, y)).collect())
            .collect();
        self.status = SlmStatus::Loaded { frames: self.frames.len() as u16 };
        Ok(())
    }
    fn start(&mut self) -> Result<(), ErrorKind> {
        self.injected()?;
        match self.status {
            SlmStatus::Loaded { frames } | SlmStatus::Running { frames } => {
                self.status = SlmStatus::Running { frames };
                Ok(())
            }
            SlmStatus::Idle => Err(ErrorKind::InvalidState),
        }
    }
    fn stop(&mut self) -> Result<(), ErrorKind> {
        if let SlmStatus::Running { frames } = self.status {
            self.status = SlmStatus::Loaded { frames };
        }
        Ok(())
    }
    fn status(&mut self) -> Result<SlmStatus, ErrorKind> {
        Ok(self.status)
    }
}
