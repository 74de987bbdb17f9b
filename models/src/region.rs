//! Where a perturbation acts: the active particles near a point.

use discflow_core::{DVec2, FieldError, ParticleState, World};

/// Checks the fields of a region: `radius` positive when given, `centre`
/// finite; the error names the field.
pub fn validate(radius: Option<f64>, centre: [f64; 2]) -> Result<(), FieldError> {
    if let Some(r) = radius {
        discflow_core::error::positive("radius", r)?;
    }
    if !centre.iter().all(|c| c.is_finite()) {
        return Err(FieldError::new("centre", "expected two finite numbers"));
    }
    Ok(())
}

/// The active particles whose centres are within `radius` of `centre`
/// (every active particle without a radius), in index order.
pub fn members(world: &World, radius: Option<f64>, centre: [f64; 2]) -> Vec<usize> {
    let centre = DVec2::from(centre);
    let reach2 = radius.map_or(f64::INFINITY, |r| r * r);
    let p = world.particles();
    (0..world.len())
        .filter(|&i| {
            p.state[i] == ParticleState::Active && p.position[i].distance_squared(centre) <= reach2
        })
        .collect()
}
