//! TI DLPC900 controller: protocol pieces (each in its own module, each pure) and the driver.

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
