//! A trial move, located once.

use glam::DVec2;

/// A trial move of one particle (Monte Carlo): where it is, where it would
/// go, and where that is in the neighbour grid.
///
/// The world makes one with [`crate::World::trial`], which finds the
/// target's grid cell; the acceptance rule asks the world about it
/// ([`crate::World::trial_overlaps`]) and the dynamics moves the particle
/// with [`crate::World::apply`]. Both reuse the cell, so a trial is located
/// once however many questions are asked about it. A trial describes the
/// world as it was when it was made: apply it before the world changes.
///
/// ```
/// # use std::sync::Arc;
/// # use discflow_core::{Boundary, DVec2, Particles, Primitive, Scene, Surface, World};
/// # use discflow_core::geometry::nearest_surface;
/// # #[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
/// # struct Floor;
/// # #[typetag::serde]
/// # impl Boundary for Floor {
/// #     fn surface(&self, p: DVec2) -> Surface { nearest_surface(&self.primitives().unwrap(), p) }
/// #     fn primitives(&self) -> Option<Vec<Primitive>> {
/// #         Some(vec![Primitive::segment(DVec2::new(-5.0, 0.0), DVec2::new(5.0, 0.0))])
/// #     }
/// # }
/// let scene = Scene::new(vec![Box::new(Floor)], 1.0, 1.0, 1.0).unwrap();
/// let mut world = World::new(Arc::new(scene), Particles::new(vec![1.0; 2], vec![1.0; 2], vec![0; 2]));
/// world.activate(0, DVec2::new(0.0, 2.0));
/// world.activate(1, DVec2::new(1.2, 2.0));
///
/// let blocked = world.trial(0, DVec2::new(0.5, 2.0)); // 0.7 from disc 1
/// assert!(world.trial_overlaps(&blocked));
/// let free = world.trial(0, DVec2::new(-0.1, 2.0));
/// assert!(!world.trial_overlaps(&free));
/// world.apply(&free);
/// assert_eq!(world.position(0), DVec2::new(-0.1, 2.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trial {
    particle: usize,
    from: DVec2,
    to: DVec2,
    /// The target's unclamped grid coordinates, and the cell's index when
    /// it is interior (its 3 × 3 block inside the grid): private, so that
    /// no plugin depends on how the grid is laid out.
    pub(crate) cell: (i32, i32),
    pub(crate) interior: Option<usize>,
}

impl Trial {
    pub(crate) fn new(
        particle: usize,
        from: DVec2,
        to: DVec2,
        cell: (i32, i32),
        interior: Option<usize>,
    ) -> Self {
        Self {
            particle,
            from,
            to,
            cell,
            interior,
        }
    }

    /// The particle that would move.
    #[inline(always)]
    pub fn particle(&self) -> usize {
        self.particle
    }

    /// Its position now.
    #[inline(always)]
    pub fn from(&self) -> DVec2 {
        self.from
    }

    /// The position it would move to.
    #[inline(always)]
    pub fn to(&self) -> DVec2 {
        self.to
    }

    /// `to - from`.
    #[inline(always)]
    pub fn displacement(&self) -> DVec2 {
        self.to - self.from
    }
}
