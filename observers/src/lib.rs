//! # discflow-observers
//!
//! Measurements (SPEC §4). Each observer is a plugin with a typed,
//! serialisable result written into every replica's JSON file.
//!
//! - [`FlowRate`]: egress per unit model time, with block averages to check
//!   the steady state;
//! - [`EgressIntervals`]: time lapses between egress events and their CCDF;
//! - [`HitStatistics`]: `|n_hit|` below the obstacle and its CCDF;
//! - [`Clogging`]: avalanches between clogs, the time to clog as a survival
//!   curve, clog durations;
//! - [`Fields`]: coarse-grained fields on a grid of bins (area fraction,
//!   velocity, acceptance, `|n_hit|`), drawn as heat maps;
//! - [`FieldDifference`] (a study analysis): one point's fields minus
//!   another's, in standard errors too;
//! - [`BeverlooFit`] (a study analysis): Beverloo's law fitted to the flow
//!   rate against the orifice width;
//! - [`KinematicFit`] (a study analysis): the kinematic model fitted to a
//!   velocity field, the spreading length `b` of the flow above an orifice;
//! - [`LatticeCurrent`]: a lattice model's hop rate and current down;
//! - [`LatticeDensity`]: the occupied fraction of a lattice region over time;
//! - [`Pressure`]: the pressure of hard discs in a periodic box, from the
//!   scale distribution function;
//! - [`Trajectory`]: frames in extended XYZ or GSD for OVITO and freud, or to
//!   start another run;
//! - [`flow`]: the monitors of the flow every model uses: egress count, clog
//!   watch, unclogging.

pub mod arch;
pub mod beverloo_fit;
pub mod clogging;
pub mod egress_intervals;
pub mod field_difference;
pub mod fields;
pub mod fit;
pub mod flow;
pub mod flow_rate;
pub mod frame_file;
pub mod histogram;
pub mod hit_statistics;
pub mod kinematic_fit;
pub mod lattice_current;
pub mod lattice_density;
pub mod pressure;
pub mod stats;
pub mod survival;
mod swept;
pub mod trajectory;

pub use beverloo_fit::BeverlooFit;
pub use clogging::{ClogReplica, ClogSummary, Clogging};
pub use egress_intervals::{EgressIntervals, EgressIntervalsResult};
pub use field_difference::FieldDifference;
pub use fields::{Fields, FieldsResult};
pub use flow_rate::{FlowRate, FlowRateResult};
pub use histogram::{Ccdf, CcdfBand, Histogram, Pooled};
pub use hit_statistics::{HitStatistics, HitStatisticsResult};
pub use kinematic_fit::KinematicFit;
pub use lattice_current::{LatticeCurrent, LatticeCurrentResult};
pub use lattice_density::{LatticeDensity, LatticeDensityResult};
pub use pressure::{Pressure, PressureResult};
pub use trajectory::{Trajectory, TrajectoryResult};
