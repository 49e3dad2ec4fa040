//! The 3D Gaussian Splatting PLY layout, read by a small parser of our own.
//!
//! Why not a PLY crate: a 3DGS file is one `vertex` element of scalar properties, and the reader must
//! bound memory by the file's size *before* it allocates (a header declaring 10^9 vertices in a 1 kB
//! file is refused at once), read both binary little-endian and ASCII bodies, and never panic. That is
//! about 200 lines here, all of them tested and fuzzed (`fuzz/fuzz_targets/ply_splats.rs`).
//!
//! Accepted: `ply`, `format binary_little_endian 1.0` or `format ascii 1.0`, `comment` / `obj_info`
//! lines, elements of scalar properties (`char uchar short ushort int uint float double` and their
//! `int8 ... float64` names). Elements before `vertex` are skipped; lists are refused. Required
//! vertex properties: `x y z`, `f_dc_0..2`, `opacity`, `scale_0..2`, `rot_0..3`; optional `f_rest_*`
//! (0, 9, 24 or 45 of them: SH degree 0 to 3, stored colour-major). Activations: opacity =
//! sigmoid(stored), scale = exp(stored), rotation = the normalised (w, x, y, z) quaternion.

use std::path::Path;

use super::{RenderError, read_input};

/// Largest header, bytes.
const MAX_HEADER: usize = 64 * 1024;

/// A set of 3D Gaussians, activated.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Splats {
    /// Centres, world metres.
    pub position: Vec<[f32; 3]>,
    /// Opacity in (0, 1).
    pub opacity: Vec<f32>,
    /// Standard deviations along the local axes, metres.
    pub scale: Vec<[f32; 3]>,
    /// Unit quaternions (w, x, y, z).
    pub rotation: Vec<[f32; 4]>,
    /// SH degree, 0..=3.
    pub degree: usize,
    /// SH coefficients, `(degree + 1)^2` per splat, each an RGB triple: coefficient-major.
    pub sh: Vec<[f32; 3]>,
}

impl Splats {
    /// Number of Gaussians.
    pub fn len(&self) -> usize {
        self.position.len()
    }
    /// True without Gaussians.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
    /// SH coefficients per splat.
    pub fn coefficients(&self) -> usize {
        (self.degree + 1) * (self.degree + 1)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn read_le(self, b: &[u8]) -> f64 {
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
        }
    }
}

struct Element {
    name: String,
    count: u64,
    props: Vec<(String, Scalar)>,
}

/// Reads a 3DGS PLY file.
pub fn load(path: &Path) -> Result<Splats, RenderError> {
    let bytes = read_input(path)?;
    parse(&bytes, path)
}

/// Parses 3DGS PLY bytes (see the module's note). Never panics; refuses counts the file cannot hold.
pub fn parse(bytes: &[u8], origin: &Path) -> Result<Splats, RenderError> {
    let bad = |what: String| RenderError::input(origin, what);
    let head_end = find_end_header(bytes).ok_or_else(|| {
        bad(format!("expected a PLY header ('ply' ... 'end_header') within the first {MAX_HEADER} bytes"))
    })?;
    let header = std::str::from_utf8(&bytes[..head_end.0]).map_err(|_| bad("PLY header is not text".into()))?;
    let body = &bytes[head_end.1..];
    let mut lines = header.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err(bad("not a PLY file: expected 'ply' on the first line".into()));
    }
    let mut ascii = None;
    let mut elements: Vec<Element> = Vec::new();
    for (no, line) in lines.enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, "1.0"] => {
                ascii = Some(match *f {
                    "ascii" => true,
                    "binary_little_endian" => false,
                    other => return Err(bad(format!("format {other}: expected binary_little_endian or ascii"))),
                })
            }
            ["element", name, count] => {
                let count = count
                    .parse::<u64>()
                    .map_err(|_| bad(format!("element {name}: count '{count}' is not a number")))?;
                elements.push(Element { name: name.to_string(), count, props: Vec::new() });
            }
            ["property", "list", ..] => {
                return Err(bad(format!(
                    "header line {}: list properties are not part of a Gaussian splat file",
                    no + 2
                )));
            }
            ["property", ty, name] => {
                let t = Scalar::parse(ty).ok_or_else(|| bad(format!("property {name}: unknown type '{ty}'")))?;
                let e = elements.last_mut().ok_or_else(|| bad(format!("property {name} before any element")))?;
                if e.props.iter().any(|(n, _)| n == name) {
                    return Err(bad(format!("property {name} appears twice")));
                }
                e.props.push((name.to_string(), t));
            }
            _ => return Err(bad(format!("header line {}: '{}' is not a PLY header line", no + 2, line.trim()))),
        }
    }
    let ascii = ascii.ok_or_else(|| bad("no 'format' line in the PLY header".into()))?;
    let vi = elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| bad("no 'element vertex' in the header".into()))?;
    let vertex = &elements[vi];
    let col = |name: &str| vertex.props.iter().position(|(n, _)| n == name);
    let need = |name: &str| {
        col(name).ok_or_else(|| bad(format!("vertex property '{name}' missing: expected the 3DGS layout (x y z f_dc_0..2 opacity scale_0..2 rot_0..3)")))
    };
    let pos = [need("x")?, need("y")?, need("z")?];
    let dc = [need("f_dc_0")?, need("f_dc_1")?, need("f_dc_2")?];
    let opacity = need("opacity")?;
    let scale = [need("scale_0")?, need("scale_1")?, need("scale_2")?];
    let rot = [need("rot_0")?, need("rot_1")?, need("rot_2")?, need("rot_3")?];
    let rest_count = vertex.props.iter().filter(|(n, _)| n.starts_with("f_rest_")).count();
    let degree = match rest_count {
        0 => 0,
        9 => 1,
        24 => 2,
        45 => 3,
        n => return Err(bad(format!("{n} f_rest_* properties: expected 0, 9, 24 or 45 (SH degree 0 to 3)"))),
    };
    let rest: Vec<usize> = (0..rest_count)
        .map(|j| {
            col(&format!("f_rest_{j}"))
                .ok_or_else(|| bad(format!("f_rest_{j} missing (f_rest_* must be numbered from 0)")))
        })
        .collect::<Result<_, _>>()?;
    // Bound every count by what the body can hold before allocating anything.
    let (mut skip, mut tokens_before) = (0usize, 0u64);
    for e in &elements[..vi] {
        let rec: usize = e.props.iter().map(|(_, t)| t.size()).sum();
        let size = (rec as u64).checked_mul(e.count).filter(|&s| s <= body.len() as u64);
        let size = size
            .ok_or_else(|| bad(format!("element {} declares {} records, more than the file holds", e.name, e.count)))?;
        skip += size as usize;
        tokens_before += e.count.saturating_mul(e.props.len() as u64);
    }
    let n = vertex.count;
    let width = vertex.props.len();
    let record: usize = vertex.props.iter().map(|(_, t)| t.size()).sum();
    let fits = if ascii {
        // Each value takes at least one character and one separator.
        n.checked_mul(width as u64).and_then(|v| v.checked_mul(2)).is_some_and(|v| v <= body.len() as u64 + 1)
    } else {
        n.checked_mul(record as u64).is_some_and(|v| v <= (body.len() - skip.min(body.len())) as u64)
    };
    if !fits {
        return Err(bad(format!("header declares {n} vertices, more than the {} bytes after it can hold", body.len())));
    }
    if n == 0 {
        return Err(bad("no Gaussians (element vertex 0)".into()));
    }
    let n = n as usize;
    let k = (degree + 1) * (degree + 1);
    let mut out = Splats {
        position: Vec::with_capacity(n),
        opacity: Vec::with_capacity(n),
        scale: Vec::with_capacity(n),
        rotation: Vec::with_capacity(n),
        degree,
        sh: Vec::with_capacity(n * k),
    };
    let mut row = vec![0.0f64; width];
    let mut push = |row: &[f64], i: usize| -> Result<(), RenderError> {
        if let Some(j) = row.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!("vertex {i}: property {} is not finite", vertex.props[j].0)));
        }
        out.position.push(pos.map(|c| row[c] as f32));
        out.opacity.push((1.0 / (1.0 + (-row[opacity]).exp())) as f32);
        let s = scale.map(|c| row[c].exp() as f32);
        if s.iter().any(|v| !v.is_finite()) {
            return Err(bad(format!("vertex {i}: scale overflows (exp of stored log-scale)")));
        }
        out.scale.push(s);
        let q = rot.map(|c| row[c]);
        let qn = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        if qn.is_nan() || qn <= 1e-12 || !qn.is_finite() {
            return Err(bad(format!("vertex {i}: rotation quaternion is zero")));
        }
        out.rotation.push(q.map(|v| (v / qn) as f32));
        out.sh.push(dc.map(|c| row[c] as f32));
        // f_rest is colour-major: all of red's (k - 1) coefficients, then green's, then blue's.
        for coef in 1..k {
            out.sh.push([0, 1, 2].map(|ch| row[rest[ch * (k - 1) + coef - 1]] as f32));
        }
        Ok(())
    };
    if ascii {
        let text = std::str::from_utf8(body).map_err(|_| bad("ASCII PLY body is not text".into()))?;
        let mut tokens = text.split_ascii_whitespace().skip(tokens_before.min(usize::MAX as u64) as usize);
        for i in 0..n {
            for v in row.iter_mut() {
                let t = tokens.next().ok_or_else(|| bad(format!("ASCII body ends inside vertex {i} of {n}")))?;
                *v = t.parse::<f64>().map_err(|_| bad(format!("vertex {i}: '{t}' is not a number")))?;
            }
            push(&row, i)?;
        }
    } else {
        let data = &body[skip..];
        let offsets: Vec<usize> = vertex
            .props
            .iter()
            .scan(0usize, |o, (_, t)| {
                let here = *o;
                *o += t.size();
                Some(here)
            })
            .collect();
        for (i, rec) in data.chunks_exact(record).take(n).enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = vertex.props[j].1.read_le(&rec[offsets[j]..]);
            }
            push(&row, i)?;
        }
    }
    Ok(out)
}

/// (end of the header text, start of the body) or `None`.
fn find_end_header(bytes: &[u8]) -> Option<(usize, usize)> {
    let hay = &bytes[..bytes.len().min(MAX_HEADER)];
    let key = b"end_header";
    let at = hay.windows(key.len()).position(|w| w == key)?;
    let mut body = at + key.len();
    if bytes.get(body) == Some(&b'\r') {
        body += 1;
    }
    if bytes.get(body) != Some(&b'\n') {
        return None;
    }
    Some((at, body + 1))
}

/// Writes splats as a binary little-endian 3DGS PLY (the sample generator and tests use it).
pub fn encode(s: &Splats) -> Vec<u8> {
    let k = s.coefficients();
    let mut h = String::from("ply\nformat binary_little_endian 1.0\ncomment written by rph\n");
    h.push_str(&format!("element vertex {}\n", s.len()));
    for name in ["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"] {
        h.push_str(&format!("property float {name}\n"));
    }
    for j in 0..3 * (k - 1) {
        h.push_str(&format!("property float f_rest_{j}\n"));
    }
    for name in ["opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"] {
        h.push_str(&format!("property float {name}\n"));
    }
    h.push_str("end_header\n");
    let mut out = h.into_bytes();
    let mut put = |v: f32| out.extend_from_slice(&v.to_le_bytes());
    for i in 0..s.len() {
        s.position[i].iter().for_each(|&v| put(v));
        [0.0; 3].iter().for_each(|&v| put(v));
        s.sh[i * k].iter().for_each(|&v| put(v));
        for ch in 0..3 {
            for coef in 1..k {
                put(s.sh[i * k + coef][ch]);
            }
        }
        let o = s.opacity[i].clamp(1e-6, 1.0 - 1e-6);
        put((o / (1.0 - o)).ln());
        s.scale[i].iter().for_each(|&v| put(v.ln()));
        s.rotation[i].iter().for_each(|&v| put(v));
    }
    out
}
