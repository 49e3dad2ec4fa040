//! Checkpoints: the run's settings, step, history and every parameter and Adam moment, written atomically
//! (`io::atomic`) so that an interruption loses at most one checkpoint interval.
//!
//! Layout: `RPHCKPT1`, u64 little-endian JSON length, the JSON ([`Meta`]), then per trained colour the f64
//! arrays s, b, m_s, v_s, m_b, v_b (little-endian, each `L * T * H * W`), and with `Meta::averaged` the
//! parameter averages s_avg, b_avg; with edge gain maps (`Meta::gain_len`) then the maps, their two
//! moments and (averaged) their average, each `gain_len` long.

use std::io::Write;
use std::path::Path;

use super::TrainError;
use crate::failed::Context;
use serde::{Deserialize, Serialize};

use super::adam::Adam;
use super::model::Params;

const MAGIC: &[u8; 8] = b"RPHCKPT1";

/// One logged point of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogPoint {
    /// Steps done.
    pub step: u64,
    /// Mean training loss since the previous point.
    pub loss: f64,
    /// Validation PSNR (dB), when validated at this step.
    pub val_psnr: Option<f64>,
    /// Iterations per second since the previous point.
    pub it_per_s: f64,
}

/// What a checkpoint records besides the arrays.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    /// The run's settings (compared on resume).
    pub settings: serde_json::Value,
    /// Steps done.
    pub step: u64,
    /// Loss and validation history.
    pub history: Vec<LogPoint>,
    /// Parameters per colour (L * T * H * W).
    pub len: usize,
    /// Trained colours.
    pub colours: usize,
    /// Validation of the identity (amplitude discard), once computed.
    #[serde(default)]
    pub baseline: Option<super::trainer::Validation>,
    /// Whether each colour's parameter average follows its arrays.
    #[serde(default)]
    pub averaged: bool,
    /// Edge gain-map values per colour (`--edge-map`: L * T * columns * rows; 0 without).
    #[serde(default)]
    pub gain_len: usize,
    /// Validation of the parameters a run started from with `--init`, once computed.
    #[serde(default)]
    pub start: Option<super::trainer::Validation>,
}

/// Parameters and optimiser state of one colour.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourState {
    /// s and b.
    pub params: Params,
    /// Adam on s.
    pub adam_s: Adam,
    /// Adam on b.
    pub adam_b: Adam,
    /// The exponential moving average of s and b over the steps (`--average`), when kept.
    pub average: Option<Params>,
    /// The edge gain maps (`--edge-map`), when trained.
    pub gain: Option<GainState>,
}

/// The edge gain maps of one colour (`super::gain`) and their optimiser state.
#[derive(Clone, Debug, PartialEq)]
pub struct GainState {
    /// Every plane's nodes, planes back to back (layer, frame).
    pub maps: Vec<f64>,
    /// Adam on the maps.
    pub adam: Adam,
    /// Their moving average, kept with the parameters'.
    pub average: Option<Vec<f64>>,
}

/// The most bytes of a checkpoint's JSON header.
const MAX_HEADER_JSON: usize = 1 << 20;

/// What is wrong with a checkpoint's header (the reader adds the file's name).
#[derive(Debug, thiserror::Error)]
pub enum HeaderError {
    /// The magic is missing.
    #[error("not an rph training checkpoint (expected the magic RPHCKPT1)")]
    Magic,
    /// The JSON length is past the bound.
    #[error("header of {0} bytes, expected at most {MAX_HEADER_JSON}")]
    TooLong(u64),
    /// The file ends inside the JSON.
    #[error("truncated header")]
    Truncated,
    /// The JSON does not parse as the metadata.
    #[error("bad header: {0}")]
    Json(#[from] serde_json::Error),
    /// The array sizes it gives do not fit a u64.
    #[error("its header's array sizes overflow")]
    Overflow,
}

/// The header of a checkpoint at the start of `bytes`: its metadata and the JSON length.
fn parse_header(bytes: &[u8]) -> Result<(Meta, usize), HeaderError> {
    if bytes.len() < 16 || &bytes[..8] != MAGIC {
        return Err(HeaderError::Magic);
    }
    let jl = u64::from_le_bytes(bytes[8..16].try_into().unwrap_or_default());
    if jl > MAX_HEADER_JSON as u64 {
        return Err(HeaderError::TooLong(jl));
    }
    let json = bytes.get(16..16 + jl as usize).ok_or(HeaderError::Truncated)?;
    let meta: Meta = serde_json::from_slice(json)?;
    Ok((meta, jl as usize))
}

/// Writes a checkpoint to `path` atomically.
pub fn save(path: &Path, meta: &Meta, states: &[ColourState]) -> Result<(), TrainError> {
    let json = serde_json::to_vec(meta).context("encoding the checkpoint header")?;
    crate::io::atomic::write_file_with(path, |w| {
        w.write_all(MAGIC)?;
        w.write_all(&(json.len() as u64).to_le_bytes())?;
        w.write_all(&json)?;
        let mut put = |a: &[f64]| -> std::io::Result<()> {
            let mut buf = Vec::with_capacity(a.len() * 8);
            a.iter().for_each(|v| buf.extend_from_slice(&v.to_le_bytes()));
            w.write_all(&buf)
        };
        let missing = |what: &str| std::io::Error::other(format!("no {what}"));
        for st in states {
            for a in [&st.params.s, &st.params.b, &st.adam_s.m, &st.adam_s.v, &st.adam_b.m, &st.adam_b.v] {
                put(a)?;
            }
            if meta.averaged {
                let avg = st.average.as_ref().ok_or_else(|| missing("parameter average"))?;
                put(&avg.s)?;
                put(&avg.b)?;
            }
            if meta.gain_len > 0 {
                let g = st.gain.as_ref().ok_or_else(|| missing("edge gain map"))?;
                for a in [&g.maps, &g.adam.m, &g.adam.v] {
                    put(a)?;
                }
                if meta.averaged {
                    put(g.average.as_ref().ok_or_else(|| missing("gain-map average"))?)?;
                }
            }
        }
        Ok(())
    })
    .with_context(|| format!("writing the checkpoint {}", path.display()))?;
    Ok(())
}

/// Reads a checkpoint, checking its structure and lengths.
///
/// The header (magic, JSON length, JSON) is read and checked first; the file must then be exactly as
/// long as the header's array sizes say, within the memory budget, before the arrays are read.
pub fn load(path: &Path) -> Result<(Meta, Vec<ColourState>), TrainError> {
    let name = path.display();
    let total = |prefix: &[u8]| -> Result<u64, HeaderError> {
        let (meta, jl) = parse_header(prefix)?;
        body_len(&meta).and_then(|v| v.checked_add(16 + jl as u64)).ok_or(HeaderError::Overflow)
    };
    let cap = crate::budget::budget_bytes();
    let bytes = crate::io::read::read_sized(path, 16 + MAX_HEADER_JSON, cap, "a checkpoint on this machine", total)?;
    parse(&bytes, &name.to_string())
}

/// Bytes of a checkpoint's arrays, `None` past u64.
fn body_len(meta: &Meta) -> Option<u64> {
    let (arrays, gain_arrays) = if meta.averaged { (8u64, 4u64) } else { (6, 3) };
    let per_colour =
        (arrays.checked_mul(meta.len as u64)?).checked_add(gain_arrays.checked_mul(meta.gain_len as u64)?)?;
    (meta.colours as u64).checked_mul(per_colour)?.checked_mul(8)
}

/// Parses a whole checkpoint held in memory; `name` names it in errors. Never panics.
pub fn parse(bytes: &[u8], name: &str) -> Result<(Meta, Vec<ColourState>), TrainError> {
    let (meta, jl) = parse_header(bytes).map_err(|e| TrainError::Mismatch(format!("{name}: {e}")))?;
    let body = &bytes[16 + jl..];
    let expected = body_len(&meta);
    if expected != Some(body.len() as u64) {
        return Err(TrainError::Mismatch(format!(
            "{name}: {} bytes of arrays, expected {:?} (truncated or corrupt)",
            body.len(),
            expected
        )));
    }
    let mut it = body.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default()));
    let mut take = |n: usize| -> Vec<f64> { (&mut it).take(n).collect() };
    let mut states = Vec::with_capacity(meta.colours);
    let (n, gn) = (meta.len, meta.gain_len);
    for _ in 0..meta.colours {
        let (s, b, ms, vs, mb, vb) = (take(n), take(n), take(n), take(n), take(n), take(n));
        let average = if meta.averaged { Some(Params { s: take(n), b: take(n) }) } else { None };
        let gain = (gn > 0).then(|| {
            let (maps, m, v) = (take(gn), take(gn), take(gn));
            GainState { maps, adam: Adam { m, v }, average: meta.averaged.then(|| take(gn)) }
        });
        states.push(ColourState {
            params: Params { s, b },
            adam_s: Adam { m: ms, v: vs },
            adam_b: Adam { m: mb, v: vb },
            average,
            gain,
        });
    }
    Ok((meta, states))
}
