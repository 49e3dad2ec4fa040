//! `Grid<T>`: the row-major 2-D array that every host module passes around (fields, planes, images).

use num_complex::Complex64;
use std::ops::{Index, IndexMut};

/// A complex field sampled on the SLM grid (f64: the reference precision).
pub type Field = Grid<Complex64>;
/// A real-valued plane (intensity, amplitude, phase, alpha).
pub type Plane = Grid<f64>;

/// A `width` x `height` array stored row by row; `(x, y)` indexes column x of row y.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid<T> {
    width: usize,
    height: usize,
    data: Vec<T>,
}

/// The data length does not match the shape.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("grid data has {len} samples, expected {width} x {height} = {}", width * height)]
pub struct ShapeError {
    /// Requested width.
    pub width: usize,
    /// Requested height.
    pub height: usize,
    /// Samples supplied.
    pub len: usize,
}

impl<T: Clone> Grid<T> {
    /// A grid filled with `value`.
    pub fn new(width: usize, height: usize, value: T) -> Self {
        Grid { width, height, data: vec![value; width * height] }
    }
}

impl<T> Grid<T> {
    /// Wraps row-major data; fails when `data.len() != width * height`.
    pub fn from_vec(width: usize, height: usize, data: Vec<T>) -> Result<Self, ShapeError> {
        if width.checked_mul(height) != Some(data.len()) {
            return Err(ShapeError { width, height, len: data.len() });
        }
        Ok(Grid { width, height, data })
    }

    /// A grid whose sample at (x, y) is `f(x, y)`.
    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize, usize) -> T) -> Self {
        let mut data = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                data.push(f(x, y));
            }
        }
        Grid { width, height, data }
    }

    /// Samples per row.
    pub fn width(&self) -> usize {
        self.width
    }
    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }
    /// `(width, height)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.width, self.height)
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.data.len()
    }
    /// True for a grid without samples.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    /// All samples, row-major.
    pub fn data(&self) -> &[T] {
        &self.data
    }
    /// All samples, row-major, mutable.
    pub fn data_mut(&mut self) -> &mut [T] {
        &mut self.data
    }
    /// The samples, row-major.
    pub fn into_vec(self) -> Vec<T> {
        self.data
    }
    /// Row `y`.
    pub fn row(&self, y: usize) -> &[T] {
        &self.data[y * self.width..(y + 1) * self.width]
    }
    /// Row `y`, mutable.
    pub fn row_mut(&mut self, y: usize) -> &mut [T] {
        &mut self.data[y * self.width..(y + 1) * self.width]
    }
    /// Sample (x, y), `None` outside.
    pub fn get(&self, x: usize, y: usize) -> Option<&T> {
        if x < self.width && y < self.height { self.data.get(y * self.width + x) } else { None }
    }
    /// A grid of the same shape with `f` applied to every sample.
    pub fn map<U>(&self, f: impl FnMut(&T) -> U) -> Grid<U> {
        Grid { width: self.width, height: self.height, data: self.data.iter().map(f).collect() }
    }
}

impl<T> Index<(usize, usize)> for Grid<T> {
    type Output = T;
    fn index(&self, (x, y): (usize, usize)) -> &T {
        assert!(x < self.width && y < self.height, "({x}, {y}) outside {}x{}", self.width, self.height);
        &self.data[y * self.width + x]
    }
}

impl<T> IndexMut<(usize, usize)> for Grid<T> {
    fn index_mut(&mut self, (x, y): (usize, usize)) -> &mut T {
        assert!(x < self.width && y < self.height, "({x}, {y}) outside {}x{}", self.width, self.height);
        &mut self.data[y * self.width + x]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_major_indexing() {
        let g = Grid::from_fn(3, 2, |x, y| 10 * y + x);
        assert_eq!(g.data(), &[0, 1, 2, 10, 11, 12]);
        assert_eq!(g[(2, 1)], 12);
        assert_eq!(g.row(1), &[10, 11, 12]);
        assert_eq!(g.get(3, 0), None);
        assert!(Grid::from_vec(3, 2, vec![0; 5]).is_err());
    }
}
