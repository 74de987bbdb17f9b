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
//! | [`AcceptanceRule`] | accepts or rejects a [`Trial`] | world | – |
//! | [`ContactLaw`] | normal force between touching soft discs (MD) | pair | – |
//! | [`FrictionLaw`] | tangential force and rolling resistance of a contact (MD) | pair, its history | its history |
//! | [`Boundary`] | fixed geometry: surface distance and normal | – | – |
//! | [`Exit`] | says when a particle has left the system | position | – |
//! | [`Reinjection`] | says where a particle that left comes back | world | – |
//! | [`Placement`] | builds the initial state | scene | world |
//! | [`Observer`] | measures: sees events, and the world when its [`Trigger`] fires | world | itself |
//! | [`Monitor`] | follows the flow: egress, clogs, unclogging; may end the window | events | world (to unclog) |
//!
//! The [`Recycler`] applies [`Exit`] and [`Reinjection`] for every model;
//! the [`Engine`] runs one replica; [`outputs`] declares the figures and
//! tables observers give.

pub mod acceptance;
pub mod analysis;
pub mod boundary;
pub mod checkpoint;
pub mod clock;
pub mod columns;
pub mod contact;
pub mod dynamics;
pub mod engine;
pub mod error;
pub mod event;
pub mod exit;
pub mod friction;
pub mod geometry;
pub mod grid;
pub mod gsd;
pub mod hint;
pub mod hop;
pub mod invariants;
pub mod monitor;
pub mod observer;
pub mod outputs;
pub mod particles;
pub mod perturbation;
pub mod placement;
pub mod proposal;
pub mod recycler;
pub mod registry;
pub mod reinjection;
pub mod rng;
pub mod scene;
pub mod sites;
pub mod trial;
pub mod trigger;
pub mod world;
pub mod xyz;

pub use acceptance::AcceptanceRule;
pub use analysis::{Analysis, FitFigure};
pub use boundary::{Boundary, Container};
pub use checkpoint::{Checkpoint, RunState};
pub use clock::{Clock, Span};
pub use contact::ContactLaw;
pub use dynamics::{Dynamics, Model, ModelInfo};
pub use engine::{Engine, Phase, RunControl, RunOutcome, RunPlan, StepInfo};
pub use error::{Error, FieldError, Result};
pub use event::{Event, Events};
pub use exit::{Exit, ExitRule};
pub use friction::{FrictionLaw, NormalSpring};
pub use geometry::{Aabb, Primitive, Surface};
pub use glam::DVec2;
pub use hop::{Hop, HopProposal, HopRule, LatticeView};
pub use monitor::{Monitor, Verdict};
pub use observer::{Observer, Scheduled};
pub use particles::{ParticleState, Particles};
pub use perturbation::Perturbation;
pub use placement::Placement;
pub use proposal::MoveProposal;
pub use recycler::Recycler;
pub use registry::{PluginInfo, PluginKind};
pub use reinjection::Reinjection;
pub use rng::SimRng;
pub use scene::Scene;
pub use sites::{Direction, Site, SiteSet, Sites};
pub use trial::Trial;
pub use trigger::Trigger;
pub use world::World;

/// Re-exported so that plugin crates use the same versions as discflow.
pub use {dyn_clone, inventory, serde, serde_json, toml, typetag};
