//! `rph device list`: the DLPC900 controllers on USB.

use anyhow::{Result, bail};
use rph_hal::{Error, ErrorKind};

/// Arguments of `rph device`.
#[derive(clap::Args, Debug)]
pub struct DeviceArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: DeviceAction,
}

/// `rph device` subcommands.
#[derive(clap::Subcommand, Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeviceAction {
    /// List TI DLPC900 controllers (USB 0451:c900). Without a USB subsystem (as in CI) it says so and
    /// succeeds: no device is not an error.
    List,
}

/// Runs `rph device`.
pub fn run(args: &DeviceArgs) -> Result<()> {
    match args.action {
        DeviceAction::List => {
            print!("{}", list_text()?);
            Ok(())
        }
    }
}

/// What `rph device list` prints.
pub fn list_text() -> Result<String> {
    match rph_hal::transport::usb::list() {
        Ok(devices) if devices.is_empty() => Ok("no DLPC900 found (USB 0451:c900)\n".to_string()),
        Ok(devices) => {
            Ok(devices.iter().map(|d| format!("DLPC900 on bus {:03} address {:03}\n", d.bus, d.address)).collect())
        }
        Err(e) if e.kind() == ErrorKind::Disconnected => Ok(format!("no device: {e}\n")),
        Err(e) => bail!("listing USB devices: {e}"),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn listing_here_does_not_panic() {
        let text = super::list_text().unwrap();
        assert!(text.contains("DLPC900") || text.contains("no device"), "{text}");
    }
}
