//! NumPy `.npy` arrays: the exchange format with Python (fields, planes, masks).
//!
//! Reading accepts format versions 1.0, 2.0 and 3.0, C or Fortran order (Fortran is transposed into
//! C order), any number of dimensions, and the little-endian dtypes `<c8`, `<c16`, `<f4`, `<f8` and
//! `|u1` / `<u1`. Big-endian and every other dtype are refused with a message saying so. The shape is
//! checked against the bytes actually present *before* anything is allocated from it, so a hostile
//! header cannot make the reader allocate. Writing produces version 1.0 (2.0 only when the header
//! would not fit), byte-identical with `numpy.save`.
//!
//! 2-D arrays follow NumPy's `(rows, columns)` = `(height, width)` order and map onto [`Grid`].

use std::path::Path;

use num_complex::{Complex32, Complex64};

use crate::grid::{Field, Grid, Plane};
use crate::io::atomic;

const MAGIC: &[u8; 6] = b"\x93NUMPY";
/// Most dimensions accepted (NumPy's own limit is 64).
pub const MAX_DIMS: usize = 64;
/// Longest header accepted, bytes (NumPy's reader refuses more than 10 000 by default).
pub const MAX_HEADER: usize = 1 << 20;

/// The element types rph reads and writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DType {
    /// `<c8`: complex64 (two little-endian f32).
    C8,
    /// `<c16`: complex128 (two little-endian f64).
    C16,
    /// `<f4`: little-endian f32.
    F4,
    /// `<f8`: little-endian f64.
    F8,
    /// `|u1`: unsigned byte.
    U1,
}

impl DType {
    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            DType::C8 => 8,
            DType::C16 => 16,
            DType::F4 => 4,
            DType::F8 => 8,
            DType::U1 => 1,
        }
    }

    /// The descriptor string NumPy writes.
    pub fn descr(self) -> &'static str {
        match self {
            DType::C8 => "<c8",
            DType::C16 => "<c16",
            DType::F4 => "<f4",
            DType::F8 => "<f8",
            DType::U1 => "|u1",
        }
    }

    fn parse(descr: &str) -> Result<DType, Problem> {
        Ok(match descr {
            "<c8" => DType::C8,
            "<c16" => DType::C16,
            "<f4" => DType::F4,
            "<f8" => DType::F8,
            "|u1" | "<u1" => DType::U1,
            d if d.starts_with('>') => return Err(Problem::BigEndian(d.to_string())),
            d => return Err(Problem::UnsupportedDType(d.to_string())),
        })
    }
}

/// The elements of an array, in C order.
#[derive(Clone, Debug, PartialEq)]
pub enum NpyData {
    /// complex64.
    C8(Vec<Complex32>),
    /// complex128.
    C16(Vec<Complex64>),
    /// float32.
    F4(Vec<f32>),
    /// float64.
    F8(Vec<f64>),
    /// uint8.
    U1(Vec<u8>),
}

impl NpyData {
    /// The element type.
    pub fn dtype(&self) -> DType {
        match self {
            NpyData::C8(_) => DType::C8,
            NpyData::C16(_) => DType::C16,
            NpyData::F4(_) => DType::F4,
            NpyData::F8(_) => DType::F8,
            NpyData::U1(_) => DType::U1,
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        match self {
            NpyData::C8(v) => v.len(),
            NpyData::C16(v) => v.len(),
            NpyData::F4(v) => v.len(),
            NpyData::F8(v) => v.len(),
            NpyData::U1(v) => v.len(),
        }
    }

    /// True without elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// An n-dimensional array: shape (NumPy order, slowest axis first) and C-order data.
#[derive(Clone, Debug, PartialEq)]
pub struct NpyArray {
    /// Extent of each axis; empty for a 0-d (scalar) array.
    pub shape: Vec<usize>,
    /// The elements, C order; `data.len()` is the product of `shape`.
    pub data: NpyData,
}

/// What is wrong with an `.npy` file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Problem {
    /// Not starting with `\x93NUMPY`.
    #[error("not a .npy file (no \\x93NUMPY magic)")]
    Magic,
    /// A format version other than 1.0, 2.0, 3.0.
    #[error("unsupported .npy format version {0}.{1} (1.0, 2.0 and 3.0 are)")]
    Version(u8, u8),
    /// The file ends inside the preamble or header.
    #[error("truncated header: {needed} bytes needed, {have} present")]
    TruncatedHeader {
        /// Bytes the header claims.
        needed: usize,
        /// Bytes in the file.
        have: usize,
    },
    /// The header length field is absurd.
    #[error("header length {0} exceeds the limit of {MAX_HEADER} bytes")]
    HeaderTooLong(usize),
    /// The header dictionary does not parse.
    #[error("malformed header at byte {at}: {what}")]
    Header {
        /// Offset inside the header text.
        at: usize,
        /// What was expected.
        what: String,
    },
    /// Big-endian data.
    #[error(
        "dtype '{0}' is big-endian; only little-endian arrays are supported (numpy: a.astype(a.dtype.newbyteorder('<')))"
    )]
    BigEndian(String),
    /// A dtype rph does not handle.
    #[error("dtype '{0}' is not supported (<c8, <c16, <f4, <f8, |u1 are)")]
    UnsupportedDType(String),
    /// More dimensions than [`MAX_DIMS`].
    #[error("{0} dimensions (at most {MAX_DIMS})")]
    TooManyDims(usize),
    /// The shape's element or byte count overflows.
    #[error("shape {0:?} is too large (element count overflows)")]
    ShapeOverflow(Vec<usize>),
    /// Fewer data bytes than the shape needs.
    #[error("truncated data: shape {shape:?} of {dtype} needs {needed} bytes, the file has {have}")]
    TruncatedData {
        /// The shape.
        shape: Vec<usize>,
        /// The dtype descriptor.
        dtype: &'static str,
        /// Bytes needed.
        needed: usize,
        /// Bytes present after the header.
        have: usize,
    },
    /// Bytes after the data.
    #[error("{0} unexpected bytes after the array data")]
    TrailingData(usize),
    /// Not the number of dimensions asked for.
    #[error("expected a {expected}-D array, got shape {got:?}")]
    Dims {
        /// Dimensions wanted.
        expected: usize,
        /// The shape found.
        got: Vec<usize>,
    },
    /// A dtype that cannot convert to what was asked.
    #[error("dtype {got} cannot be read as {wanted}")]
    Convert {
        /// The file's dtype.
        got: &'static str,
        /// What the caller asked for.
        wanted: &'static str,
    },
    /// The array is too large to write.
    #[error("shape {0:?} does not match {1} elements")]
    WriteShape(Vec<usize>, usize),
    /// An I/O error (message only, so the error stays `Clone`).
    #[error("{0}")]
    Io(String),
}

/// An `.npy` error with the file (or other origin) it came from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {problem}")]
pub struct NpyError {
    /// The file name or other description of the source.
    pub origin: String,
    /// What is wrong.
    pub problem: Problem,
}

fn fail<T>(origin: &str, problem: Problem) -> Result<T, NpyError> {
    Err(NpyError { origin: origin.to_string(), problem })
}

/// The parsed header dictionary.
#[derive(Debug)]
struct Header {
    dtype: DType,
    fortran: bool,
    shape: Vec<usize>,
}

/// A strict, small parser for the Python dict literal NumPy writes.
struct Lexer<'a> {
    s: &'a [u8],
    at: usize,
}

enum Value {
    Str(String),
    Bool(bool),
    Tuple(Vec<usize>),
}

impl<'a> Lexer<'a> {
    fn err<T>(&self, what: impl Into<String>) -> Result<T, Problem> {
        Err(Problem::Header { at: self.at, what: what.into() })
    }
    fn ws(&mut self) {
        while self.at < self.s.len() && matches!(self.s[self.at], b' ' | b'\t' | b'\n' | b'\r') {
            self.at += 1;
        }
    }
    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.at).copied()
    }
    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.at += 1;
            true
        } else {
            false
        }
    }
    fn expect(&mut self, c: u8) -> Result<(), Problem> {
        if self.eat(c) { Ok(()) } else { self.err(format!("expected '{}'", c as char)) }
    }
    fn string(&mut self) -> Result<String, Problem> {
        let q = match self.peek() {
            Some(q @ (b'\'' | b'"')) => q,
            _ => return self.err("expected a quoted string"),
        };
        self.at += 1;
        let start = self.at;
        while self.at < self.s.len() && self.s[self.at] != q {
            if self.s[self.at] == b'\\' {
                return self.err("escapes are not supported in header strings");
            }
            self.at += 1;
        }
        if self.at >= self.s.len() {
            return self.err("unterminated string");
        }
        let text = String::from_utf8_lossy(&self.s[start..self.at]).into_owned();
        self.at += 1;
        Ok(text)
    }
    fn word(&mut self) -> &'a [u8] {
        self.ws();
        let start = self.at;
        while self.at < self.s.len() && self.s[self.at].is_ascii_alphanumeric() {
            self.at += 1;
        }
        &self.s[start..self.at]
    }
    fn int(&mut self) -> Result<usize, Problem> {
        let at = self.at;
        let w = self.word();
        // Python 2 era files write longs as `3L`.
        let digits = w.strip_suffix(b"L").unwrap_or(w);
        if digits.is_empty() || !digits.iter().all(u8::is_ascii_digit) {
            self.at = at;
            return self.err("expected a non-negative integer");
        }
        digits.iter().try_fold(0usize, |n, &d| n.checked_mul(10)?.checked_add((d - b'0') as usize)).map_or_else(
            || {
                self.at = at;
                self.err("dimension does not fit in usize")
            },
            Ok,
        )
    }
    fn value(&mut self) -> Result<Value, Problem> {
        match self.peek() {
            Some(b'\'' | b'"') => Ok(Value::Str(self.string()?)),
            Some(b'(') => {
                self.at += 1;
                let mut dims = Vec::new();
                loop {
                    if self.eat(b')') {
                        break;
                    }
                    if dims.len() >= MAX_DIMS {
                        return Err(Problem::TooManyDims(dims.len() + 1));
                    }
                    dims.push(self.int()?);
                    if self.eat(b')') {
                        // Python requires the comma in a 1-tuple; NumPy always writes it.
                        if dims.len() == 1 {
                            return self.err("a 1-tuple needs a trailing comma");
                        }
                        break;
                    }
                    self.expect(b',')?;
                }
                Ok(Value::Tuple(dims))
            }
            Some(b'[') => Err(Problem::UnsupportedDType("structured (record) dtype".to_string())),
            _ => match self.word() {
                b"True" => Ok(Value::Bool(true)),
                b"False" => Ok(Value::Bool(false)),
                _ => self.err("expected a string, True, False or a tuple"),
            },
        }
    }
}

fn parse_header(text: &[u8]) -> Result<Header, Problem> {
    let mut lx = Lexer { s: text, at: 0 };
    lx.expect(b'{')?;
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    loop {
        if lx.eat(b'}') {
            break;
        }
        let key_at = lx.at;
        let key = lx.string()?;
        lx.expect(b':')?;
        let value = lx.value()?;
        let dup = match (key.as_str(), value) {
            ("descr", Value::Str(s)) => descr.replace(s).is_some(),
            ("fortran_order", Value::Bool(b)) => fortran.replace(b).is_some(),
            ("shape", Value::Tuple(t)) => shape.replace(t).is_some(),
            ("descr" | "fortran_order" | "shape", _) => {
                return Err(Problem::Header { at: key_at, what: format!("wrong value type for '{key}'") });
            }
            _ => return Err(Problem::Header { at: key_at, what: format!("unknown key '{key}'") }),
        };
        if dup {
            return Err(Problem::Header { at: key_at, what: format!("duplicate key '{key}'") });
        }
        if lx.eat(b'}') {
            break;
        }
        lx.expect(b',')?;
    }
    if lx.peek().is_some() {
        return lx.err("text after the dictionary");
    }
    let missing = |k: &str| Problem::Header { at: 0, what: format!("missing key '{k}'") };
    let descr = descr.ok_or_else(|| missing("descr"))?;
    let fortran = fortran.ok_or_else(|| missing("fortran_order"))?;
    let shape = shape.ok_or_else(|| missing("shape"))?;
    Ok(Header { dtype: DType::parse(&descr)?, fortran, shape })
}

/// Reads the little-endian elements of `bytes` (exactly `n * dtype.size()` long).
fn decode(dtype: DType, bytes: &[u8]) -> NpyData {
    fn f4(b: &[u8]) -> f32 {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
    fn f8(b: &[u8]) -> f64 {
        let mut a = [0u8; 8];
        a.copy_from_slice(&b[..8]);
        f64::from_le_bytes(a)
    }
    match dtype {
        DType::C8 => NpyData::C8(bytes.chunks_exact(8).map(|b| Complex32::new(f4(b), f4(&b[4..]))).collect()),
        DType::C16 => NpyData::C16(bytes.chunks_exact(16).map(|b| Complex64::new(f8(b), f8(&b[8..]))).collect()),
        DType::F4 => NpyData::F4(bytes.chunks_exact(4).map(f4).collect()),
        DType::F8 => NpyData::F8(bytes.chunks_exact(8).map(f8).collect()),
        DType::U1 => NpyData::U1(bytes.to_vec()),
    }
}

/// Reorders Fortran-order (first axis fastest) elements into C order (last axis fastest).
fn fortran_to_c<T: Copy>(shape: &[usize], f: Vec<T>) -> Vec<T> {
    if shape.len() < 2 || f.is_empty() {
        return f;
    }
    // Fortran strides: axis k advances by prod(shape[..k]).
    let mut strides = vec![1usize; shape.len()];
    for k in 1..shape.len() {
        strides[k] = strides[k - 1] * shape[k - 1];
    }
    let mut idx = vec![0usize; shape.len()];
    let mut out = Vec::with_capacity(f.len());
    let mut off = 0usize;
    for _ in 0..f.len() {
        out.push(f[off]);
        // Advance the C-order multi-index (last axis fastest) and the Fortran offset with it.
        for k in (0..shape.len()).rev() {
            idx[k] += 1;
            off += strides[k];
            if idx[k] < shape[k] {
                break;
            }
            off -= strides[k] * shape[k];
            idx[k] = 0;
        }
    }
    out
}

/// Parses the preamble and header at the start of `bytes`: the header and where the data starts. Needs
/// only the first `12 + MAX_HEADER` bytes.
fn parse_preamble(bytes: &[u8]) -> Result<(Header, usize, usize), Problem> {
    if bytes.len() < 8 || &bytes[..6] != MAGIC {
        return Err(if bytes.len() < 8 && MAGIC.starts_with(bytes) {
            Problem::TruncatedHeader { needed: 10, have: bytes.len() }
        } else {
            Problem::Magic
        });
    }
    let (major, minor) = (bytes[6], bytes[7]);
    let (len_bytes, utf8) = match (major, minor) {
        (1, 0) => (2, false),
        (2, 0) => (4, false),
        (3, 0) => (4, true),
        _ => return Err(Problem::Version(major, minor)),
    };
    let start = 8 + len_bytes;
    if bytes.len() < start {
        return Err(Problem::TruncatedHeader { needed: start, have: bytes.len() });
    }
    let mut n = [0u8; 4];
    n[..len_bytes].copy_from_slice(&bytes[8..start]);
    let header_len = u32::from_le_bytes(n) as usize;
    if header_len > MAX_HEADER {
        return Err(Problem::HeaderTooLong(header_len));
    }
    let data_start = start + header_len;
    if bytes.len() < data_start {
        return Err(Problem::TruncatedHeader { needed: data_start, have: bytes.len() });
    }
    let text = &bytes[start..data_start];
    if utf8 && std::str::from_utf8(text).is_err() {
        return Err(Problem::Header { at: 0, what: "version 3.0 header is not UTF-8".into() });
    }
    let h = parse_header(text)?;
    let count = h.shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
    let needed = count.and_then(|c| c.checked_mul(h.dtype.size()));
    let (Some(_), Some(needed)) = (count, needed) else {
        return Err(Problem::ShapeOverflow(h.shape));
    };
    Ok((h, data_start, needed))
}

/// Parses a whole `.npy` file held in memory; `origin` names it in errors. Never panics.
pub fn parse(bytes: &[u8], origin: &str) -> Result<NpyArray, NpyError> {
    let (h, data_start, needed) =
        parse_preamble(bytes).map_err(|problem| NpyError { origin: origin.to_string(), problem })?;
    let have = bytes.len() - data_start;
    if have < needed {
        return fail(origin, Problem::TruncatedData { shape: h.shape, dtype: h.dtype.descr(), needed, have });
    }
    if have > needed {
        return fail(origin, Problem::TrailingData(have - needed));
    }
    // Only now, with the size proven by bytes that exist, is anything allocated.
    let mut data = decode(h.dtype, &bytes[data_start..]);
    if h.fortran {
        data = match data {
            NpyData::C8(v) => NpyData::C8(fortran_to_c(&h.shape, v)),
            NpyData::C16(v) => NpyData::C16(fortran_to_c(&h.shape, v)),
            NpyData::F4(v) => NpyData::F4(fortran_to_c(&h.shape, v)),
            NpyData::F8(v) => NpyData::F8(fortran_to_c(&h.shape, v)),
            NpyData::U1(v) => NpyData::U1(fortran_to_c(&h.shape, v)),
        };
    }
    Ok(NpyArray { shape: h.shape, data })
}

/// Reads and parses an `.npy` file.
///
/// The header is read and checked first; the file must then be exactly as long as its header says and
/// at most [`MAX_FILE_BYTES`], so nothing the header declares is allocated before it is bounded.
pub fn read(path: &Path) -> Result<NpyArray, NpyError> {
    let origin = path.display().to_string();
    let total = |prefix: &[u8]| parse_preamble(prefix).map(|(_, start, needed)| (start + needed) as u64);
    let bytes = crate::io::read::read_sized(path, 12 + MAX_HEADER, MAX_FILE_BYTES, "an .npy file here", total)
        .map_err(|e| NpyError { origin: origin.clone(), problem: Problem::Io(e.problem()) })?;
    parse(&bytes, &origin)
}

/// The most bytes of an `.npy` file rph reads: a 8192 x 8192 complex128 field and its header.
pub const MAX_FILE_BYTES: u64 = (8192 * 8192 * 16) as u64 + 12 + MAX_HEADER as u64;

/// The bytes of a C-order `.npy` file, as `numpy.save` writes them (1.0, or 2.0 for a huge header).
pub fn encode(array: &NpyArray) -> Result<Vec<u8>, Problem> {
    let count = array.shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
    if count != Some(array.data.len()) {
        return Err(Problem::WriteShape(array.shape.clone(), array.data.len()));
    }
    let shape = match array.shape.as_slice() {
        [] => "()".to_string(),
        [d] => format!("({d},)"),
        s => format!("({})", s.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
    };
    let mut header =
        format!("{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}", array.data.dtype().descr());
    // numpy >= 1.24 leaves room for the first axis to grow to 21 digits in place.
    if let Some(first) = array.shape.first() {
        header.extend(std::iter::repeat_n(' ', 21usize.saturating_sub(first.to_string().len())));
    }
    let (version, len_bytes) = if header.len() + 1 + 10 <= 65535 { (1u8, 2usize) } else { (2, 4) };
    let pre = 8 + len_bytes;
    let total = (pre + header.len() + 1).div_ceil(64) * 64;
    header.extend(std::iter::repeat_n(' ', total - pre - header.len() - 1));
    header.push('\n');
    let mut out = Vec::with_capacity(total + array.data.len() * array.data.dtype().size());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[version, 0]);
    if version == 1 {
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    } else {
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    }
    out.extend_from_slice(header.as_bytes());
    match &array.data {
        NpyData::C8(v) => v.iter().for_each(|c| {
            out.extend_from_slice(&c.re.to_le_bytes());
            out.extend_from_slice(&c.im.to_le_bytes());
        }),
        NpyData::C16(v) => v.iter().for_each(|c| {
            out.extend_from_slice(&c.re.to_le_bytes());
            out.extend_from_slice(&c.im.to_le_bytes());
        }),
        NpyData::F4(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::F8(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::U1(v) => out.extend_from_slice(v),
    }
    Ok(out)
}

/// Writes an array to `path` atomically.
pub fn write(path: &Path, array: &NpyArray) -> Result<(), NpyError> {
    let origin = || path.display().to_string();
    let bytes = encode(array).map_err(|problem| NpyError { origin: origin(), problem })?;
    atomic::write_file(path, &bytes).map_err(|e| NpyError { origin: origin(), problem: Problem::Io(e.to_string()) })
}

impl NpyArray {
    /// `(width, height)` of a 2-D array (shape `(height, width)`).
    fn dims2(&self) -> Result<(usize, usize), Problem> {
        match self.shape.as_slice() {
            &[h, w] => Ok((w, h)),
            s => Err(Problem::Dims { expected: 2, got: s.to_vec() }),
        }
    }

    /// A 2-D array of any supported dtype as a complex128 field.
    pub fn into_field(self) -> Result<Field, Problem> {
        let (w, h) = self.dims2()?;
        let v: Vec<Complex64> = match self.data {
            NpyData::C8(v) => v.into_iter().map(|c| Complex64::new(c.re as f64, c.im as f64)).collect(),
            NpyData::C16(v) => v,
            NpyData::F4(v) => v.into_iter().map(|x| Complex64::new(x as f64, 0.0)).collect(),
            NpyData::F8(v) => v.into_iter().map(|x| Complex64::new(x, 0.0)).collect(),
            NpyData::U1(v) => v.into_iter().map(|x| Complex64::new(x as f64, 0.0)).collect(),
        };
        Grid::from_vec(w, h, v).map_err(|e| Problem::Io(e.to_string()))
    }

    /// A 2-D real array (`<f4`, `<f8`, `|u1`) as an f64 plane; complex dtypes are refused, not truncated.
    pub fn into_plane(self) -> Result<Plane, Problem> {
        let (w, h) = self.dims2()?;
        let v: Vec<f64> = match self.data {
            NpyData::F4(v) => v.into_iter().map(f64::from).collect(),
            NpyData::F8(v) => v,
            NpyData::U1(v) => v.into_iter().map(f64::from).collect(),
            d => return Err(Problem::Convert { got: d.dtype().descr(), wanted: "a real plane" }),
        };
        Grid::from_vec(w, h, v).map_err(|e| Problem::Io(e.to_string()))
    }

    /// A 2-D `|u1` array as a byte plane (no other dtype converts losslessly).
    pub fn into_u8_plane(self) -> Result<Grid<u8>, Problem> {
        let (w, h) = self.dims2()?;
        match self.data {
            NpyData::U1(v) => Grid::from_vec(w, h, v).map_err(|e| Problem::Io(e.to_string())),
            d => Err(Problem::Convert { got: d.dtype().descr(), wanted: "a u8 plane" }),
        }
    }

    fn from_grid<T: Clone>(g: &Grid<T>, wrap: impl FnOnce(Vec<T>) -> NpyData) -> NpyArray {
        NpyArray { shape: vec![g.height(), g.width()], data: wrap(g.data().to_vec()) }
    }
}

fn convert<T>(origin: &Path, r: Result<T, Problem>) -> Result<T, NpyError> {
    r.map_err(|problem| NpyError { origin: origin.display().to_string(), problem })
}

/// Reads a 2-D array of any supported dtype as a complex128 field.
pub fn read_field(path: &Path) -> Result<Field, NpyError> {
    convert(path, read(path)?.into_field())
}

/// The `.npy` bytes of a complex field (complex128), for writers that place the file themselves.
pub fn encode_field(field: &Field) -> Result<Vec<u8>, Problem> {
    encode(&NpyArray::from_grid(field, NpyData::C16))
}

/// Writes a field as a 2-D `<c16` array.
pub fn write_field(path: &Path, field: &Field) -> Result<(), NpyError> {
    write(path, &NpyArray::from_grid(field, NpyData::C16))
}

/// Reads a 2-D real array (`<f4`, `<f8`, `|u1`) as an f64 plane.
pub fn read_plane(path: &Path) -> Result<Plane, NpyError> {
    convert(path, read(path)?.into_plane())
}

/// Writes a plane as a 2-D `<f8` array.
pub fn write_plane_f64(path: &Path, plane: &Plane) -> Result<(), NpyError> {
    write(path, &NpyArray::from_grid(plane, NpyData::F8))
}

/// Writes a plane as a 2-D `<f4` array (rounded to nearest f32).
pub fn write_plane_f32(path: &Path, plane: &Plane) -> Result<(), NpyError> {
    let g = plane.map(|&x| x as f32);
    write(path, &NpyArray::from_grid(&g, NpyData::F4))
}

/// Reads a 2-D `|u1` array as a byte plane.
pub fn read_u8_plane(path: &Path) -> Result<Grid<u8>, NpyError> {
    convert(path, read(path)?.into_u8_plane())
}

/// Writes a byte plane as a 2-D `|u1` array.
pub fn write_u8_plane(path: &Path, plane: &Grid<u8>) -> Result<(), NpyError> {
    write(path, &NpyArray::from_grid(plane, NpyData::U1))
}

#[cfg(test)]
mod tests;
