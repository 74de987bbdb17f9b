//! # discflow-models
//!
//! How particles move and where they start.
//!
//! - [`MonteCarlo`]: the position-update cycle of the Tetris-like model
//!   (SPEC §2), built from a [`discflow_core::MoveProposal`] and a
//!   [`discflow_core::AcceptanceRule`];
//! - proposals: [`GaussianTetris`];
//! - acceptance rules: [`HardCore`];
//! - placements: [`RandomSequential`].

pub mod gaussian_tetris;
pub mod hard_core;
pub mod monte_carlo;
pub mod random_sequential;

pub use gaussian_tetris::GaussianTetris;
pub use hard_core::HardCore;
pub use monte_carlo::{MonteCarlo, MonteCarloDynamics};
pub use random_sequential::RandomSequential;
