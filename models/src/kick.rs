//! Kicking a clogged MD system: an upward velocity near the orifice.

use discflow_core::{
    FieldError, ModelInfo, Perturbation, PluginInfo, PluginKind, Recycler, Result, SimRng, World,
    inventory,
};
use serde::{Deserialize, Serialize};

/// Breaks a molecular-dynamics clog by adding `speed` upwards to the
/// velocity of every disc within `radius` of `centre` (the hopper's
/// orifice is at the origin), which lifts the arch off the orifice; the
/// discs fall back under gravity. Draws no random numbers. MD only: a
/// Monte Carlo scenario with a `Kick` is refused (it has `Shake`).
///
/// ```toml
/// [unclog]
/// after = 200.0
/// perturbation = { type = "Kick", speed = 0.05, radius = 6.0 }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Kick {
    /// Upward speed added, in units of length per unit time.
    pub speed: f64,
    /// Discs within this distance of `centre` are kicked.
    pub radius: f64,
    /// Where the kicked region is centred.
    #[serde(default)]
    pub centre: [f64; 2],
}

#[typetag::serde]
impl Perturbation for Kick {
    fn validate(&self) -> Result<(), FieldError> {
        discflow_core::error::positive("speed", self.speed)?;
        crate::region::validate(Some(self.radius), self.centre)
    }

    fn validate_for(&self, model: &ModelInfo) -> Result<(), FieldError> {
        if model.on_sites {
            return Err(FieldError::new(
                "type",
                "expected an MD model for Kick (it adds velocities, which particles on a lattice do not have); perturb a lattice model with type = \"LatticeShake\"",
            ));
        }
        if !model.inertial {
            return Err(FieldError::new(
                "type",
                "expected an MD model for Kick (it adds velocities, which Monte Carlo discs do not have); perturb a Monte Carlo state with type = \"Shake\"",
            ));
        }
        Ok(())
    }

    fn perturb(
        &mut self,
        world: &mut World,
        _rng: &mut SimRng,
        _recycler: &Recycler,
    ) -> Result<()> {
        let near = crate::region::members(world, Some(self.radius), self.centre);
        let p = world.particles_mut();
        for i in near {
            p.velocity[i].y += self.speed;
        }
        Ok(())
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Perturbation,
        name: "Kick",
        summary: "breaks an MD clog: adds an upward speed to the discs near the orifice",
        example: "type = \"Kick\"\nspeed = 0.05\nradius = 6.0\ncentre = [0.0, 0.0]   # optional",
    }
}
