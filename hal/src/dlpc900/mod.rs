//! TI DLPC900 controller: protocol pieces (each in its own module, each pure) and the driver.

/// A `#[repr(u8)]` enum of a protocol byte, each variant with its value written once: the enum and a
/// private `from_repr(b)`, the variant whose value is `b` (`None` for any other byte).
macro_rules! byte_enum {
    ($(#[$meta:meta])* pub enum $name:ident { $($(#[$vmeta:meta])* $variant:ident = $value:literal,)* }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(u8)]
        pub enum $name {
            $($(#[$vmeta])* $variant = $value,)*
        }

        impl $name {
            const fn from_repr(b: u8) -> Option<Self> {
                match b {
                    $($value => Some(Self::$variant),)*
                    _ => None,
                }
            }
        }
    };
}

pub mod commands;
pub mod driver;
pub mod erle;
pub mod header;
pub mod info;
pub mod packet;
pub mod planes;
pub mod plm;
pub mod raw;
pub mod video;

pub use driver::{Dlpc900, DriverError};
