//! Shaking a clogged lattice: undriven hops near the orifice.

use discflow_core::{
    FieldError, ModelInfo, Perturbation, PluginInfo, PluginKind, Recycler, Result, SimRng, World,
    inventory, rng,
};
use serde::{Deserialize, Serialize};

/// Breaks a lattice model's clog with `cycles` passes of undriven hops:
/// in each pass every particle that was within `radius` of `centre` when
/// the shaking began (the hopper's orifice is at the origin; default:
/// every particle), in index order, picks one of the lattice's directions uniformly (eight on the
/// square lattice, diagonals included; six on the triangular one) and
/// hops there if that site is open and empty. It never hops onto an exit,
/// so no particle leaves by the shaking, and it ignores the model's
/// kinetic rules (a Kob–Andersen constraint): it is the outside shaking
/// that breaks what those rules hold. What the model keeps of a particle
/// on its site goes with it; the model's hop counts (`hops`, `descent`)
/// count the model's hops only. Lattice models whose only constraint on a
/// state is exclusion ([`discflow_core::ModelInfo::free_hops`]): the
/// compaction model, whose excluded volume depends on orientations, is
/// refused, and so is a disc model (shaken with `Shake`).
///
/// ```toml
/// [unclog]
/// after = 200.0
/// perturbation = { type = "LatticeShake", cycles = 20, radius = 6.0 }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeShake {
    /// Passes over the particles.
    #[serde(default = "default_cycles")]
    pub cycles: u64,
    /// Only particles within this distance of `centre` hop (default: all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Where the shaken region is centred.
    #[serde(default)]
    pub centre: [f64; 2],
}

fn default_cycles() -> u64 {
    50
}

#[typetag::serde]
impl Perturbation for LatticeShake {
    fn validate(&self) -> Result<(), FieldError> {
        if self.cycles == 0 {
            return Err(FieldError::new("cycles", "expected at least 1 pass"));
        }
        crate::region::validate(self.radius, self.centre)
    }

    fn validate_for(&self, model: &ModelInfo) -> Result<(), FieldError> {
        if !model.on_sites {
            return Err(FieldError::new(
                "type",
                "expected a lattice model for LatticeShake (it hops particles between sites); shake hard discs with type = \"Shake\", kick an MD state with type = \"Kick\"",
            ));
        }
        if !model.free_hops {
            return Err(FieldError::new(
                "type",
                "this lattice model's excluded volume depends on more than which sites are taken (a compaction model's orientations): LatticeShake could leave particles that overlap; perturb it by its own rules (the compaction model's taps)",
            ));
        }
        Ok(())
    }

    fn perturb(&mut self, world: &mut World, rng: &mut SimRng, _: &Recycler) -> Result<()> {
        let near = crate::region::members(world, self.radius, self.centre);
        let Some((particles, sites)) = world.lattice_mut() else {
            return Ok(());
        };
        let set = sites.set().clone();
        let directions = set.directions();
        for _ in 0..self.cycles {
            for &i in &near {
                if sites.site[i] == discflow_core::Site::NONE {
                    // beyond the lattice's stored sites: nowhere to hop from
                    continue;
                }
                let d = directions[rng::below(rng, directions.len() as u32) as usize];
                let Some(to) = set.neighbour(sites.site[i], d) else {
                    continue;
                };
                if sites.is_free(to) {
                    sites.hop(i, to);
                    particles.position[i] = set.position(to);
                }
            }
        }
        Ok(())
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Perturbation,
        name: "LatticeShake",
        summary: "breaks a lattice model's clog: passes of undriven hops to free neighbouring sites near the orifice",
        example: "type = \"LatticeShake\"\ncycles = 50   # optional\nradius = 6.0   # optional: default every particle\ncentre = [0.0, 0.0]   # optional",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_checked() {
        let bad = |s: LatticeShake| s.validate().unwrap_err().to_string();
        let ok = LatticeShake {
            cycles: 1,
            radius: None,
            centre: [0.0; 2],
        };
        assert!(ok.validate().is_ok());
        assert!(
            bad(LatticeShake {
                cycles: 0,
                ..ok.clone()
            })
            .contains("at least 1 pass"),
        );
        assert!(
            bad(LatticeShake {
                radius: Some(-1.0),
                ..ok.clone()
            })
            .contains("radius")
        );
        assert!(
            bad(LatticeShake {
                centre: [f64::NAN, 0.0],
                ..ok
            })
            .contains("centre")
        );
    }
}
