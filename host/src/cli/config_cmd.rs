//! `rph config --show`.

use std::fmt::Write;

use anyhow::{Result, bail};
use rph_core::optics::{Colour, EyepieceModel, Optics};

use super::ConfigOpt;

/// Arguments of `rph config`.
#[derive(clap::Args, Debug)]
pub struct ConfigArgs {
    #[command(flatten)]
    config: ConfigOpt,
    /// Print the resolved layer table and derived figures.
    #[arg(long)]
    show: bool,
    /// Print the resolved configuration as a complete TOML file instead (a starting point to edit).
    #[arg(long)]
    toml: bool,
}

/// Runs `rph config`.
pub fn run(args: &ConfigArgs) -> Result<()> {
    let optics = crate::config::load_optics(args.config.config.as_deref())?;
    if args.toml {
        print_out!("{}", crate::config::ConfigFile::from_params(optics.params()).to_toml())?;
    } else if args.show {
        print_out!("{}", layer_table(&optics))?;
    } else {
        bail!("nothing to do: pass --show (layer table) or --toml (the resolved file)");
    }
    Ok(())
}

/// The human-readable summary `rph config --show` prints.
pub fn layer_table(o: &Optics) -> String {
    let mut s = String::new();
    let p = o.params();
    let _ = writeln!(s, "SLM: {} x {} px, pitch {} um", p.width, p.height, p.pitch_m * 1e6);
    let eyepiece = match o.eyepiece() {
        EyepieceModel::Telecentric => "telecentric (eye at the back focal plane)",
        EyepieceModel::ThinLens => "thin lens (eye at the lens)",
    };
    let focal = o.focal_length().map_or("-".to_string(), |f| format!("{:.3} mm", f * 1e3));
    let _ = writeln!(s, "Eyepiece: {eyepiece}, focal length {focal}");
    let _ = writeln!(
        s,
        "Volume: {} layers, {} D to {} D, step {:.4} D\n",
        o.layer_count(),
        p.diopter_min,
        p.diopter_max,
        o.diopter_step()
    );
    let _ = writeln!(s, "{:>5}  {:>9}  {:>13}  {:>11}", "layer", "diopter", "distance (mm)", "gap (mm)");
    for l in o.layers() {
        let gap = if l.index == 0 { "-".to_string() } else { format!("{:.6}", l.gap_before_m * 1e3) };
        let _ = writeln!(s, "{:>5}  {:>9.4}  {:>13.6}  {:>11}", l.index, l.diopter, l.distance_m * 1e3, gap);
    }
    let _ = writeln!(s, "\nLong hop back to the SLM: {:.3} mm. Per colour:", o.long_hop_distance() * 1e3);
    let _ = writeln!(
        s,
        "{:>6}  {:>15}  {:>21}  {:>19}",
        "colour", "wavelength (nm)", "half-angle (deg)", "padding/side (px)"
    );
    for c in Colour::ALL {
        let _ = writeln!(
            s,
            "{:>6}  {:>15.1}  {:>21.4}  {:>19}",
            c.name(),
            o.wavelength(c) * 1e9,
            o.diffraction_half_angle(c).to_degrees(),
            o.long_hop_padding_px(c)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_lists_every_layer_and_colour() {
        let t = layer_table(&Optics::default());
        assert!(t.contains("21 layers"));
        assert!(t.contains("   20     6.0000     100.000000     0.250000"), "{t}");
        assert!(t.contains("    0     0.0000      95.000000            -"), "{t}");
        assert!(t.contains("   red            660.0"), "{t}");
        assert!(t.contains("284"), "{t}");
    }
}
