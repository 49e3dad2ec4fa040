//! `rph propagate`: one band-limited angular-spectrum hop of a complex field, in float64.

use std::path::PathBuf;
use std::str::FromStr;

use anyhow::{Context, Result, bail};
use rph_core::optics::{Field as ConfigField, OpticsParams};

use std::io::Write as _;

use super::OutputOpt;
use crate::io::atomic::{Existing, OutputFile};
use crate::io::npy;
use crate::reference::asm::{AsmOptions, AsmPropagator};
use crate::reference::padding::Padding;

/// Arguments of `rph propagate`.
#[derive(clap::Args, Debug)]
pub struct PropagateArgs {
    /// Input field: a 2-D .npy of shape (height, width), complex64/complex128 (real float32/float64 and
    /// uint8 are read as real fields).
    #[arg(long, value_name = "IN.npy")]
    input: PathBuf,
    /// Output field: complex128 .npy, same shape; refused if it exists, unless --force.
    #[arg(long, value_name = "OUT.npy")]
    output: PathBuf,
    /// Propagation distance, millimetres; negative propagates backwards.
    #[arg(long, allow_hyphen_values = true)]
    distance_mm: f64,
    /// Wavelength, nanometres (must be below 2 x pitch).
    #[arg(long)]
    wavelength_nm: f64,
    /// Pixel pitch, micrometres.
    #[arg(long, default_value_t = 10.8)]
    pitch_um: f64,
    /// Zero padding per side: "spread" (the diffraction spread over the distance, rounded up: a linear,
    /// non-wrapping convolution), "spread:M" (M times that), a pixel count, or "none" (periodic).
    #[arg(long, default_value = "spread", value_parser = parse_padding)]
    padding: Padding,
    /// Raised-cosine band-edge taper, fraction of the band in [0, 1] (0: hard edge).
    #[arg(long, default_value_t = 0.0)]
    taper: f64,
    #[command(flatten)]
    out: OutputOpt,
}

fn parse_padding(s: &str) -> Result<Padding, String> {
    match s {
        "spread" => Ok(Padding::Spread),
        "none" | "periodic" => Ok(Padding::Periodic),
        _ => {
            if let Some(m) = s.strip_prefix("spread:") {
                let m = f64::from_str(m).map_err(|e| format!("spread multiple {m:?}: {e}"))?;
                if m.is_finite() && m >= 0.0 {
                    return Ok(Padding::SpreadMultiple(m));
                }
                return Err(format!("spread multiple {m}: expected a finite number >= 0"));
            }
            usize::from_str(s)
                .map(Padding::Pixels)
                .map_err(|_| format!("{s:?}: expected spread, spread:M, none or a pixel count"))
        }
    }
}

/// The most samples of a field `rph propagate` takes: 8192 x 8192 (1 GiB as complex128; the padded
/// FFT grid needs several times that).
pub const MAX_SAMPLES: usize = 8192 * 8192;

/// Validates the flags the way every other stage does, through the optics configuration, for a field of
/// `width x height`; the error names the flag the user typed.
fn checked_params(args: &PropagateArgs, width: usize, height: usize) -> Result<OpticsParams> {
    let params = OpticsParams {
        width: u32::try_from(width).unwrap_or(u32::MAX),
        height: u32::try_from(height).unwrap_or(u32::MAX),
        pitch_m: args.pitch_um / 1e6,
        wavelengths_m: [args.wavelength_nm / 1e9; 3],
        diopter_max: 0.0,
        far_layer_m: args.distance_mm.abs() / 1e3,
        near_layer_m: args.distance_mm.abs() / 1e3,
        ..OpticsParams::default()
    };
    if let Err(e) = params.validate() {
        let flag = match e.field {
            ConfigField::Pitch => "--pitch-um",
            ConfigField::Wavelength(_) => "--wavelength-nm",
            ConfigField::Width | ConfigField::Height => "--input (field shape)",
            _ => "--distance-mm",
        };
        // The message names the config key; on this command the user typed a flag instead.
        bail!("{}", e.to_string().replacen(e.field.name(), flag, 1));
    }
    Ok(params)
}

/// Runs `rph propagate`.
pub fn run(args: &PropagateArgs) -> Result<()> {
    if !args.distance_mm.is_finite() {
        bail!("--distance-mm {}: expected a finite number of millimetres", args.distance_mm);
    }
    if !(args.taper.is_finite() && (0.0..=1.0).contains(&args.taper)) {
        bail!("--taper {}: expected a fraction of the band in [0, 1] (0: hard edge)", args.taper);
    }
    checked_params(args, 1, 1)?;
    // Claimed before the field is read: an existing output without --force is refused at once.
    let output = OutputFile::create(&args.output, Existing::from_force(args.out.force))?;
    let field = npy::read_field(&args.input)?;
    if field.width() * field.height() > MAX_SAMPLES {
        bail!(
            "--input {}: {} x {} samples, more than the {MAX_SAMPLES} (8192 x 8192) rph propagate takes",
            args.input.display(),
            field.width(),
            field.height()
        );
    }
    if let Some(i) = field.data().iter().position(|z| !(z.re.is_finite() && z.im.is_finite())) {
        let (x, y) = (i % field.width(), i / field.width());
        bail!(
            "--input {}: the sample at row {y}, column {x} is {} (expected finite numbers: one NaN or infinity \
             would spread over the whole propagated field)",
            args.input.display(),
            field.data()[i]
        );
    }
    let params = checked_params(args, field.width(), field.height())?;
    let options = AsmOptions { padding: args.padding, taper: args.taper, aperture: None };
    let out = AsmPropagator::new()
        .propagate_raw(&field, params.pitch_m, params.wavelengths_m[0], args.distance_mm / 1e3, &options)
        .with_context(|| format!("propagating {}", args.input.display()))?;
    let bytes = npy::encode_field(&out).map_err(|e| anyhow::anyhow!("{}: {e}", args.output.display()))?;
    output.commit_with(|w| w.write_all(&bytes))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_values() {
        assert_eq!(parse_padding("spread"), Ok(Padding::Spread));
        assert_eq!(parse_padding("none"), Ok(Padding::Periodic));
        assert_eq!(parse_padding("spread:2.5"), Ok(Padding::SpreadMultiple(2.5)));
        assert_eq!(parse_padding("300"), Ok(Padding::Pixels(300)));
        assert!(parse_padding("spread:-1").is_err());
        assert!(parse_padding("lots").is_err());
    }
}
