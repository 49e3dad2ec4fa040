//! PNG images: decoding to normalised RGBA, the sRGB transfer functions, and phase patterns.
//!
//! Decoding accepts grey, grey + alpha, RGB, RGBA and palette PNGs of any bit depth (palette and
//! depths below 8 are expanded to 8 bits; transparency chunks become an alpha channel) and returns
//! RGBA samples in [0, 1] *as stored* (no transfer function applied): whether they are sRGB-encoded
//! or linear is the caller's knowledge. Images larger than [`PngLimits`] are refused before their
//! pixels are decompressed, so a small file cannot make the decoder allocate gigabytes.
//!
//! Phase patterns are 8-bit grey PNGs: value `v` means phase `v * 2 pi / 256` (uniform on the
//! circle, 0 included, 2 pi excluded), and a phase `p` is stored as `round(p / 2 pi * 256) mod 256`,
//! so any real phase (negative, beyond 2 pi) maps to its nearest level on the circle.

use std::f64::consts::TAU;
use std::io::Cursor;
use std::path::Path;

use crate::grid::{Grid, Plane};
use crate::io::atomic;

/// Size limits applied before decoding pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PngLimits {
    /// Largest width or height, pixels.
    pub max_side: u32,
    /// Largest width x height.
    pub max_pixels: u64,
}

impl Default for PngLimits {
    /// 32768 pixels a side and 64 Mpx in all (a 16-bit RGBA image of that size is 512 MiB raw).
    fn default() -> Self {
        PngLimits { max_side: 32_768, max_pixels: 1 << 26 }
    }
}

/// The most bytes of a PNG file read within [`PngLimits::default`]: its 64 Mpx of 16-bit RGBA (512 MiB
/// raw) and room for zlib's overhead and ancillary chunks.
pub const MAX_PNG_BYTES: u64 = 600 << 20;

/// How a PNG stores its pixels (before decoding expanded them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PngColour {
    /// One grey channel.
    Grey,
    /// Grey and alpha.
    GreyAlpha,
    /// Red, green, blue.
    Rgb,
    /// Red, green, blue, alpha.
    Rgba,
    /// Palette indices.
    Indexed,
}

impl PngColour {
    /// True when the stored pixels carry an alpha channel (a palette's or grey/RGB's `tRNS` chunk
    /// does not count: it is a colour key, not coverage).
    pub fn has_alpha(self) -> bool {
        matches!(self, PngColour::GreyAlpha | PngColour::Rgba)
    }

    /// Lower-case name for messages.
    pub fn name(self) -> &'static str {
        match self {
            PngColour::Grey => "grey",
            PngColour::GreyAlpha => "grey+alpha",
            PngColour::Rgb => "RGB",
            PngColour::Rgba => "RGBA",
            PngColour::Indexed => "palette",
        }
    }
}

/// A decoded PNG.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodedPng {
    /// RGBA samples in [0, 1] as stored (grey replicated into R, G, B; alpha 1 where the file has none).
    pub rgba: Grid<[f32; 4]>,
    /// The colour layout in the file.
    pub colour: PngColour,
    /// Bits per sample in the file (1, 2, 4, 8 or 16).
    pub bit_depth: u8,
}

/// Why an image could not be read or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {problem}")]
pub struct ImageError {
    /// The file or other source.
    pub origin: String,
    /// What went wrong.
    pub problem: String,
}

fn error(origin: &str, problem: impl std::fmt::Display) -> ImageError {
    ImageError { origin: origin.to_string(), problem: problem.to_string() }
}

/// sRGB-encoded value -> linear intensity, IEC 61966-2-1 (inputs clamped to [0, 1], NaN -> 0).
pub fn srgb_to_linear(v: f32) -> f32 {
    crate::srgb::decode(v as f64) as f32
}

/// Linear intensity -> sRGB-encoded value, IEC 61966-2-1 (inputs clamped to [0, 1], NaN -> 0).
pub fn linear_to_srgb(l: f32) -> f32 {
    crate::srgb::encode(l as f64) as f32
}

/// A value in [0, 1] (clamped; NaN -> 0) as the nearest of `max + 1` integer levels.
pub fn quantise(v: f32, max: u16) -> u16 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (v * max as f32).round() as u16
}

/// The 8-bit phase level of a phase in radians: `round(phase / 2 pi * 256) mod 256` (NaN -> 0).
pub fn phase_to_level(phase: f64) -> u8 {
    if !phase.is_finite() {
        return 0;
    }
    let turns = phase / TAU;
    // Reduce to one turn first, so huge phases keep their fractional part's precision.
    ((turns - turns.floor()) * 256.0).round().rem_euclid(256.0) as u8
}

/// The phase of an 8-bit level, radians: `level * 2 pi / 256`.
pub fn level_to_phase(level: u8) -> f64 {
    level as f64 * TAU / 256.0
}

/// Decodes a PNG held in memory with the default limits.
pub fn decode_png(bytes: &[u8], origin: &str) -> Result<DecodedPng, ImageError> {
    decode_png_with(bytes, origin, PngLimits::default())
}

/// A `PLTE` chunk of this many bytes, which the `png` crate would panic on.
#[derive(Debug, thiserror::Error)]
#[error("PLTE chunk of {0} bytes (a palette is 1 to 256 RGB triples)")]
struct BadPalette(usize);

/// Checks the chunks the `png` crate (0.18.1) trusts: a `PLTE` whose length is not a multiple of 3
/// (or holds more than 256 entries) makes its palette expansion panic, so such files are refused here.
/// Stops quietly at truncation; the decoder reports that.
fn check_chunks(bytes: &[u8]) -> Result<(), BadPalette> {
    let mut at = 8usize;
    while let Some(head) = bytes.get(at..at.saturating_add(8)) {
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        if &head[4..8] == b"PLTE" && (!len.is_multiple_of(3) || len == 0 || len > 768) {
            return Err(BadPalette(len));
        }
        if &head[4..8] == b"IDAT" || &head[4..8] == b"IEND" {
            break;
        }
        at = at.saturating_add(12).saturating_add(len);
    }
    Ok(())
}

/// Decodes a PNG held in memory; never panics.
pub fn decode_png_with(bytes: &[u8], origin: &str, limits: PngLimits) -> Result<DecodedPng, ImageError> {
    check_chunks(bytes).map_err(|e| error(origin, format!("not a valid PNG: {e}")))?;
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    decoder.set_ignore_text_chunk(true);
    let info = decoder.read_header_info().map_err(|e| error(origin, format!("not a valid PNG: {e}")))?;
    let (w, h) = (info.width, info.height);
    if w > limits.max_side || h > limits.max_side || w as u64 * h as u64 > limits.max_pixels {
        return Err(error(
            origin,
            format!("{w} x {h} exceeds the size limit ({} a side, {} pixels)", limits.max_side, limits.max_pixels),
        ));
    }
    let colour = match info.color_type {
        png::ColorType::Grayscale => PngColour::Grey,
        png::ColorType::GrayscaleAlpha => PngColour::GreyAlpha,
        png::ColorType::Rgb => PngColour::Rgb,
        png::ColorType::Rgba => PngColour::Rgba,
        png::ColorType::Indexed => PngColour::Indexed,
    };
    let bit_depth = info.bit_depth as u8;
    let mut reader = decoder.read_info().map_err(|e| error(origin, format!("not a valid PNG: {e}")))?;
    let size = reader.output_buffer_size().ok_or_else(|| error(origin, "image too large for memory"))?;
    let mut buf = vec![0u8; size];
    let out = reader.next_frame(&mut buf).map_err(|e| error(origin, format!("corrupt PNG data: {e}")))?;
    let channels = match out.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err(error(origin, "palette was not expanded")),
    };
    let sixteen = out.bit_depth == png::BitDepth::Sixteen;
    let (width, height) = (out.width as usize, out.height as usize);
    let bytes_per = if sixteen { 2 } else { 1 };
    let line = out.line_size;
    if line < width * channels * bytes_per || buf.len() < line * height {
        return Err(error(origin, "decoder returned a short buffer"));
    }
    // Division (not multiplication by a reciprocal) so that code / max is the correctly rounded f32.
    let sample = |row: &[u8], i: usize| -> f32 {
        if sixteen { u16::from_be_bytes([row[2 * i], row[2 * i + 1]]) as f32 / 65535.0 } else { row[i] as f32 / 255.0 }
    };
    let mut data = Vec::with_capacity(width * height);
    for y in 0..height {
        let row = &buf[y * line..y * line + width * channels * bytes_per];
        for x in 0..width {
            let i = x * channels;
            data.push(match channels {
                1 => {
                    let g = sample(row, i);
                    [g, g, g, 1.0]
                }
                2 => {
                    let g = sample(row, i);
                    [g, g, g, sample(row, i + 1)]
                }
                3 => [sample(row, i), sample(row, i + 1), sample(row, i + 2), 1.0],
                _ => [sample(row, i), sample(row, i + 1), sample(row, i + 2), sample(row, i + 3)],
            });
        }
    }
    let rgba = Grid::from_vec(width, height, data).map_err(|e| error(origin, e))?;
    Ok(DecodedPng { rgba, colour, bit_depth })
}

/// Reads and decodes a PNG file.
pub fn read_png(path: &Path) -> Result<DecodedPng, ImageError> {
    let origin = path.display().to_string();
    let bytes = crate::io::read::read_capped(path, MAX_PNG_BYTES, "a PNG within the default limits")
        .map_err(|e| error(&origin, e.problem()))?;
    decode_png(&bytes, &origin)
}

/// Bits per sample when writing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Depth {
    /// 8 bits.
    Eight,
    /// 16 bits (the default for MPI layers: sRGB at 8 bits bands in dark gradients).
    #[default]
    Sixteen,
}

impl Depth {
    /// Bits per sample.
    pub fn bits(self) -> u8 {
        match self {
            Depth::Eight => 8,
            Depth::Sixteen => 16,
        }
    }
}

/// What the values handed to a writer are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// Linear intensity: the writer applies the sRGB encoding.
    Linear,
    /// Already sRGB-encoded (or otherwise display-ready): written as is.
    Encoded,
}

fn encode_value(v: f32, encoding: Encoding) -> f32 {
    match encoding {
        Encoding::Linear => linear_to_srgb(v),
        Encoding::Encoded => v,
    }
}

/// Encodes interleaved samples in [0, 1] (`channels` per pixel, row-major) as PNG bytes.
/// Channel counts 1 to 4 are grey, grey + alpha, RGB and RGBA.
pub fn encode_png(
    width: usize,
    height: usize,
    channels: usize,
    depth: Depth,
    samples: &[f32],
) -> Result<Vec<u8>, String> {
    let colour = match channels {
        1 => png::ColorType::Grayscale,
        2 => png::ColorType::GrayscaleAlpha,
        3 => png::ColorType::Rgb,
        4 => png::ColorType::Rgba,
        n => return Err(format!("{n} channels (1 to 4 can be written)")),
    };
    if width.checked_mul(height).and_then(|n| n.checked_mul(channels)) != Some(samples.len()) {
        return Err(format!("{} samples for {width} x {height} x {channels}", samples.len()));
    }
    let (w, h) = match (u32::try_from(width), u32::try_from(height)) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 => (w, h),
        _ => return Err(format!("a PNG cannot be {width} x {height}")),
    };
    let raw: Vec<u8> = match depth {
        Depth::Eight => samples.iter().map(|&v| quantise(v, 255) as u8).collect(),
        Depth::Sixteen => samples.iter().flat_map(|&v| quantise(v, 65535).to_be_bytes()).collect(),
    };
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(colour);
    enc.set_depth(if depth == Depth::Eight { png::BitDepth::Eight } else { png::BitDepth::Sixteen });
    let mut writer = enc.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(&raw).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

fn write_samples(
    path: &Path,
    width: usize,
    height: usize,
    channels: usize,
    depth: Depth,
    s: &[f32],
) -> Result<(), ImageError> {
    let origin = path.display().to_string();
    let bytes = encode_png(width, height, channels, depth, s).map_err(|e| error(&origin, e))?;
    atomic::write_file(path, &bytes).map_err(|e| error(&origin, e))
}

/// Writes an 8-bit grey PNG from values in [0, 1] (clamped), sRGB-encoding them first if `Linear`.
pub fn write_grey8(path: &Path, plane: &Grid<f32>, encoding: Encoding) -> Result<(), ImageError> {
    let s: Vec<f32> = plane.data().iter().map(|&v| encode_value(v, encoding)).collect();
    write_samples(path, plane.width(), plane.height(), 1, Depth::Eight, &s)
}

/// Writes an 8-bit RGB PNG from three planes in [0, 1] (clamped), sRGB-encoding them if `Linear`.
pub fn write_rgb8(path: &Path, rgb: [&Grid<f32>; 3], encoding: Encoding) -> Result<(), ImageError> {
    let origin = path.display().to_string();
    let (w, h) = rgb[0].shape();
    if rgb.iter().any(|g| g.shape() != (w, h)) {
        return Err(error(&origin, "the three colour planes differ in size"));
    }
    let mut s = Vec::with_capacity(w * h * 3);
    for i in 0..w * h {
        s.extend(rgb.iter().map(|g| encode_value(g.data()[i], encoding)));
    }
    write_samples(path, w, h, 3, Depth::Eight, &s)
}

/// The phase levels of a phase plane (radians), see the module docs.
pub fn phase_levels(phase: &Plane) -> Grid<u8> {
    phase.map(|&p| phase_to_level(p))
}

/// Encodes a phase plane (radians) as an 8-bit grey PNG.
pub fn encode_phase_png(phase: &Plane) -> Result<Vec<u8>, String> {
    let s: Vec<f32> = phase.data().iter().map(|&p| phase_to_level(p) as f32 / 255.0).collect();
    encode_png(phase.width(), phase.height(), 1, Depth::Eight, &s)
}

/// Writes a phase plane (radians) as an 8-bit grey PNG.
pub fn write_phase_png(path: &Path, phase: &Plane) -> Result<(), ImageError> {
    let origin = path.display().to_string();
    let bytes = encode_phase_png(phase).map_err(|e| error(&origin, e))?;
    atomic::write_file(path, &bytes).map_err(|e| error(&origin, e))
}

/// Decodes a phase PNG (radians in [0, 2 pi)); only 8-bit grey without alpha is a phase pattern.
pub fn decode_phase_png(bytes: &[u8], origin: &str) -> Result<Plane, ImageError> {
    let img = decode_png(bytes, origin)?;
    if img.colour != PngColour::Grey || img.bit_depth != 8 {
        return Err(error(
            origin,
            format!("a phase pattern is 8-bit grey, this is {}-bit {}", img.bit_depth, img.colour.name()),
        ));
    }
    Ok(img.rgba.map(|p| level_to_phase((p[0] * 255.0).round() as u8)))
}

/// Reads a phase PNG (radians in [0, 2 pi)).
pub fn read_phase_png(path: &Path) -> Result<Plane, ImageError> {
    let origin = path.display().to_string();
    let bytes = crate::io::read::read_capped(path, MAX_PNG_BYTES, "a PNG within the default limits")
        .map_err(|e| error(&origin, e.problem()))?;
    decode_phase_png(&bytes, &origin)
}

#[cfg(test)]
mod tests;
