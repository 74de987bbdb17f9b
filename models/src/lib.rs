//! # discflow-models
//!
//! How particles move and where they start.
//!
//! - [`MonteCarlo`]: the position-update cycle of the Tetris-like model
//!   (SPEC §2), built from a [`discflow_core::MoveProposal`] and a
//!   [`discflow_core::AcceptanceRule`];
//! - proposals: [`GaussianTetris`], [`UniformDisc`];
//! - acceptance rules: [`HardCore`];
//! - placements: [`RandomSequential`], [`Lattice`], [`FromFile`];
//! - [`MolecularDynamics`]: frictionless soft discs (SPEC §3) with the
//!   [`LinearSpringDashpot`] contact and a Verlet [`NeighborList`].
//!
//! A (proposal, acceptance) pair registered with [`monte_carlo_kernel!`],
//! or a contact law registered with [`molecular_dynamics_kernel!`], runs in
//! a loop compiled for it — the built-in plugins are registered that way,
//! and a user's crate registers its own in one line.

pub mod cundall_strack;
pub mod from_file;
pub mod gaussian_tetris;
pub mod hard_core;
mod kernel;
pub mod kick;
pub mod lattice;
pub mod lattice_fill;
pub mod linear_spring_dashpot;
pub mod molecular_dynamics;
pub mod monte_carlo;
pub mod neighbor_list;
pub mod random_sequential;
pub mod region;
pub mod shake;
pub mod tetris_counters;
pub mod uniform_disc;

pub use cundall_strack::CundallStrack;
pub use from_file::FromFile;
pub use kick::Kick;
pub use lattice_fill::Lattice;
pub use linear_spring_dashpot::LinearSpringDashpot;
pub use molecular_dynamics::{MdDynamics, MdKernel, MolecularDynamics};
pub use neighbor_list::NeighborList;

pub use gaussian_tetris::GaussianTetris;
pub use hard_core::HardCore;
pub use monte_carlo::{MonteCarlo, MonteCarloDynamics, MonteCarloKernel};

/// Re-exported for the kernel registration macros.
pub use discflow_core::inventory;
pub use random_sequential::RandomSequential;
pub use shake::Shake;
pub use uniform_disc::UniformDisc;
