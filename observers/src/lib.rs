//! # discflow-observers
//!
//! Measurements (SPEC §4). Each observer is a plugin with a typed,
//! serialisable result written into every replica's JSON file.
//!
//! - [`FlowRate`]: egress per unit model time, with block averages to check
//!   the steady state.

pub mod flow_rate;
pub mod stats;

pub use flow_rate::{FlowRate, FlowRateResult};
