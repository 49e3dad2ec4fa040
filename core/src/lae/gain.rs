//! The edge gain map of format version 4: a coarse grid of gains per (layer, frame, colour), bilinear
//! between its nodes, that multiplies both `s` and `b` of the tile-periodic cell.
//!
//! Why: light that the long hop spreads past the SLM's aperture is lost, so a frame's edge zone comes out
//! darker by a factor that depends on the distance to the edge, smoothly, and not on the scene. A period
//! cell cannot know where it lies in the frame; a map of a few hundred gains can, at a cost of a few
//! hundred bytes per plane instead of per-pixel parameters over the edge zone (most of a display-size
//! frame at 100 mm).

/// Where pixel `p` of an axis of `pixels` pixels lies between the `nodes` nodes of a gain map axis
/// (`nodes >= 2`, node `i` at pixel `i (pixels - 1) / (nodes - 1)`): `(i, rem, den)` with the pixel at
/// node `i` plus `rem / den` of the way to node `i + 1` (`i <= nodes - 2`, `0 <= rem <= den`; the last
/// pixel is `(nodes - 2, den, den)`). Integer, so that the trainer (f64) and the reader (f32) agree on
/// the weights exactly. Degenerate axes (`pixels < 2` or `nodes < 2`) give `(0, 0, 1)`.
pub fn gain_node(p: u32, pixels: u32, nodes: u32) -> (u32, u64, u64) {
    if pixels < 2 || nodes < 2 {
        return (0, 0, 1);
    }
    let den = u64::from(pixels - 1);
    let num = u64::from(p.min(pixels - 1)) * u64::from(nodes - 1);
    let (i, rem) = ((num / den) as u32, num % den);
    if i >= nodes - 1 { (nodes - 2, den, den) } else { (i, rem, den) }
}
