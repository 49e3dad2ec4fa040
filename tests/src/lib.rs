//! Cross-crate integration tests live in tests/tests/.

pub mod pipeline_f64;
