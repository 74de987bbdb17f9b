//! Shaking a clogged Monte Carlo system: undriven moves near the orifice.

use discflow_core::{
    DVec2, FieldError, ModelInfo, Perturbation, PluginInfo, PluginKind, Recycler, Result, SimRng,
    World, inventory, rng,
};
use serde::{Deserialize, Serialize};

/// Breaks a Monte Carlo clog with `cycles` passes of isotropic, undriven
/// trial moves `(σ ξ1, σ ξ2)` (no downward drive), each accepted when the
/// disc overlaps nothing and stays on this side of the exit, for the
/// discs within `radius` of `centre` (the hopper's orifice is at the
/// origin; default: every disc). Hard discs only: an MD scenario with a
/// `Shake` is refused (its state is perturbed with `Kick`), and so is a
/// lattice model (shaken with `LatticeShake`).
///
/// ```toml
/// [unclog]
/// after = 2000.0
/// perturbation = { type = "Shake", cycles = 50, sigma = 0.3, radius = 6.0 }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shake {
    /// Passes over the discs.
    #[serde(default = "default_cycles")]
    pub cycles: u64,
    /// Standard deviation of each displacement component.
    #[serde(default = "default_sigma")]
    pub sigma: f64,
    /// Only discs within this distance of `centre` move (default: all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Where the shaken region is centred.
    #[serde(default)]
    pub centre: [f64; 2],
}

fn default_cycles() -> u64 {
    50
}

fn default_sigma() -> f64 {
    0.3
}

#[typetag::serde]
impl Perturbation for Shake {
    fn validate(&self) -> Result<(), FieldError> {
        if self.cycles == 0 {
            return Err(FieldError::new("cycles", "expected at least 1 pass"));
        }
        discflow_core::error::positive("sigma", self.sigma)?;
        crate::region::validate(self.radius, self.centre)
    }

    fn validate_for(&self, model: &ModelInfo) -> Result<(), FieldError> {
        if model.on_sites {
            return Err(FieldError::new(
                "type",
                "expected a disc model for Shake (it moves discs by continuous displacements); shake a lattice model with type = \"LatticeShake\"",
            ));
        }
        if model.inertial {
            return Err(FieldError::new(
                "type",
                "expected a Monte Carlo model for Shake (it moves hard discs that must not overlap); perturb an MD state with type = \"Kick\"",
            ));
        }
        Ok(())
    }

    fn perturb(&mut self, world: &mut World, rng: &mut SimRng, recycler: &Recycler) -> Result<()> {
        let near = crate::region::members(world, self.radius, self.centre);
        for _ in 0..self.cycles {
            for &i in &near {
                let step = DVec2::new(rng::normal(rng), rng::normal(rng)) * self.sigma;
                let to = world.position(i) + step;
                if !recycler.has_left(to) && !world.overlaps(i, to) {
                    world.move_to(i, to);
                }
            }
        }
        Ok(())
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Perturbation,
        name: "Shake",
        summary: "breaks a Monte Carlo clog: passes of isotropic, undriven hard-disc moves near the orifice",
        example: "type = \"Shake\"\ncycles = 50   # optional\nsigma = 0.3   # optional\nradius = 10.0   # optional: default every disc\ncentre = [0.0, 0.0]   # optional",
    }
}
