//! # discflow-core
//!
//! The engine of discflow: the particle store, the cell grid, the random
//! streams, the plugin traits, and the loop that runs one replica.
//!
//! Nothing physical lives here. The Tetris-like model, the hopper and the
//! observers are plugins in the sibling crates, written against the traits
//! below exactly as a user's own plugin would be.
//!
//! | trait | role | reads | changes |
//! |---|---|---|---|
//! | [`Model`] | configuration that builds a [`Dynamics`] | scene | – |
//! | [`Dynamics`] | advances the world one step (cycle or time step) | world | world |
//! | [`MoveProposal`] | proposes a trial displacement | particle | – |
//! | [`AcceptanceRule`] | accepts or rejects a trial position | world | – |
//! | [`ContactLaw`] | normal force between touching soft discs (MD) | pair | – |
//! | [`Boundary`] | fixed geometry: surface distance and normal | – | – |
//! | [`Exit`] | says when a particle has left the system | position | – |
//! | [`Reinjection`] | says where a particle that left comes back | world | – |
//! | [`Placement`] | builds the initial state | scene | world |
//! | [`Observer`] | measures: sees events and the world after each step | world | itself |

pub mod acceptance;
pub mod any;
pub mod boundary;
pub mod checkpoint;
pub mod contact;
pub mod dynamics;
pub mod engine;
pub mod error;
pub mod event;
pub mod exit;
pub mod geometry;
pub mod grid;
pub mod invariants;
pub mod observer;
pub mod particles;
pub mod placement;
pub mod proposal;
pub mod registry;
pub mod reinjection;
pub mod rng;
pub mod scene;
pub mod world;
pub mod xyz;

pub use acceptance::AcceptanceRule;
pub use any::AsAny;
pub use boundary::{Boundary, Container};
pub use checkpoint::{Checkpoint, RunState};
pub use contact::ContactLaw;
pub use dynamics::{Dynamics, Model};
pub use engine::{Engine, Phase, RunOutcome, RunPlan, StepInfo};
pub use error::{Error, FieldError, Result};
pub use event::{Event, Events};
pub use exit::Exit;
pub use geometry::{Aabb, Primitive, Surface};
pub use glam::DVec2;
pub use observer::Observer;
pub use particles::{ParticleState, Particles};
pub use placement::Placement;
pub use proposal::MoveProposal;
pub use registry::{PluginInfo, PluginKind};
pub use reinjection::Reinjection;
pub use rng::SimRng;
pub use scene::Scene;
pub use world::World;

/// Re-exported so that plugin crates use the same versions as discflow.
pub use {dyn_clone, inventory, serde, serde_json, typetag};
