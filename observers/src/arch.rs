//! The arch that blocks an orifice: a chain of discs in contact spanning it
//! from wall to wall.

use discflow_core::{DVec2, ParticleState, World};
use serde::{Deserialize, Serialize};

/// An arch, its discs in order from the left wall to the right one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Arch {
    /// Particle ids, left to right.
    pub discs: Vec<u32>,
    /// Horizontal extent, from the left edge of its leftmost disc to the
    /// right edge of its rightmost.
    pub span: f64,
    /// The largest angle, in degrees, that a disc makes with its two
    /// neighbours, measured on the side of the orifice (below): under 180
    /// everywhere for an arch curved like a vault; one above 180 is a
    /// disc that sits below its neighbours (Lozano et al. predict the
    /// arch's stability from it). 0 for an arch of fewer than 3 discs.
    pub max_angle: f64,
}

/// Where the search looks and what counts as a contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Search {
    /// The orifice's centre.
    pub centre: DVec2,
    /// Only discs whose centres are less than this above `centre` count.
    pub height: f64,
    /// Two discs touch when their gap is below this (hard discs never
    /// touch exactly); a disc touches a wall likewise.
    pub tolerance: f64,
}

/// One disc the search sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    /// Particle id.
    pub id: u32,
    /// Centre.
    pub position: DVec2,
    /// Radius.
    pub radius: f64,
    /// Whether it touches a wall, and on which side of the centre.
    pub wall: Option<Side>,
}

/// Left or right of the orifice's centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// `x` below the centre's.
    Left,
    /// `x` above it.
    Right,
}

/// The discs of `world` that the search sees: active, within `height`
/// above the centre, each with the wall it touches.
pub fn discs_near(world: &World, search: &Search) -> Vec<Disc> {
    let p = world.particles();
    let boundaries = world.scene().boundaries();
    (0..p.len())
        .filter(|&i| p.state[i] == ParticleState::Active)
        .filter(|&i| (p.position[i].y - search.centre.y).abs() < search.height)
        .map(|i| {
            let x = p.position[i];
            let touches = boundaries
                .iter()
                .any(|b| b.surface(x).distance < p.radius[i] + search.tolerance);
            let side = if x.x < search.centre.x {
                Side::Left
            } else {
                Side::Right
            };
            Disc {
                id: i as u32,
                position: x,
                radius: p.radius[i],
                wall: touches.then_some(side),
            }
        })
        .collect()
}

/// The arch among `discs`: the chain of fewest discs in contact from a disc
/// touching the left wall to one touching the right (ties: the lowest
/// start), or `None` when no chain spans the orifice.
pub fn find(discs: &[Disc], tolerance: f64) -> Option<Arch> {
    let n = discs.len();
    let touch =
        |a: &Disc, b: &Disc| a.position.distance(b.position) < a.radius + b.radius + tolerance;
    // breadth-first from every left-wall disc at once, lowest first
    let mut starts: Vec<usize> = (0..n)
        .filter(|&i| discs[i].wall == Some(Side::Left))
        .collect();
    starts.sort_by(|&a, &b| discs[a].position.y.total_cmp(&discs[b].position.y));
    let mut from = vec![usize::MAX; n];
    let mut queue = std::collections::VecDeque::new();
    for &s in &starts {
        from[s] = s;
        queue.push_back(s);
    }
    while let Some(i) = queue.pop_front() {
        if discs[i].wall == Some(Side::Right) {
            let mut chain = vec![i];
            let mut k = i;
            while from[k] != k {
                k = from[k];
                chain.push(k);
            }
            chain.reverse();
            return Some(describe(discs, &chain));
        }
        for j in 0..n {
            if from[j] == usize::MAX && touch(&discs[i], &discs[j]) {
                from[j] = i;
                queue.push_back(j);
            }
        }
    }
    None
}

fn describe(discs: &[Disc], chain: &[usize]) -> Arch {
    let at = |k: usize| discs[chain[k]].position;
    let left = chain
        .iter()
        .map(|&i| discs[i].position.x - discs[i].radius)
        .fold(f64::INFINITY, f64::min);
    let right = chain
        .iter()
        .map(|&i| discs[i].position.x + discs[i].radius)
        .fold(f64::NEG_INFINITY, f64::max);
    let max_angle = (1..chain.len().saturating_sub(1))
        .map(|k| {
            let (a, b) = (at(k - 1) - at(k), at(k + 1) - at(k));
            // from the link to the left neighbour anticlockwise to the one
            // to the right: the angle on the lower side
            (b.y.atan2(b.x) - a.y.atan2(a.x))
                .to_degrees()
                .rem_euclid(360.0)
        })
        .fold(0.0, f64::max);
    Arch {
        discs: chain.iter().map(|&i| discs[i].id).collect(),
        span: right - left,
        max_angle,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(id: u32, x: f64, y: f64, wall: Option<Side>) -> Disc {
        Disc {
            id,
            position: DVec2::new(x, y),
            radius: 0.5,
            wall,
        }
    }

    #[test]
    fn a_constructed_vault_is_found_with_its_span_and_angles() {
        // five touching discs on a circle of radius 2 about (0, 0), from
        // 180 to 0 degrees, the outer two against the walls; a loose disc
        // above it and one alone on the right wall are not part of it
        let on_circle = |k: u32| {
            let t = std::f64::consts::PI * (1.0 - f64::from(k) / 4.0);
            (2.0 * t.cos(), 2.0 * t.sin())
        };
        let mut discs: Vec<Disc> = (0..5)
            .map(|k| {
                let (x, y) = on_circle(k);
                let wall = match k {
                    0 => Some(Side::Left),
                    4 => Some(Side::Right),
                    _ => None,
                };
                disc(10 + k, x, y, wall)
            })
            .collect();
        discs.push(disc(99, 0.0, 4.0, None));
        discs.push(disc(98, 2.0, 5.0, Some(Side::Right)));
        // neighbours 45 degrees apart on radius 2: 1.53 apart, so a
        // tolerance of 0.6 makes them touch
        let arch = find(&discs, 0.6).unwrap();
        assert_eq!(arch.discs, [10, 11, 12, 13, 14]);
        assert!((arch.span - 5.0).abs() < 1e-12, "{}", arch.span);
        // every inner angle of a regular polygon's chain: 180 - 45
        assert!((arch.max_angle - 135.0).abs() < 1e-9, "{}", arch.max_angle);
        // a disc pushed below its neighbours makes an angle above 180
        discs[2].position = DVec2::new(0.0, 0.9);
        let arch = find(&discs, 0.8).unwrap();
        assert!(arch.max_angle > 180.0, "{}", arch.max_angle);
        // with too small a tolerance nothing spans the orifice
        assert_eq!(find(&discs, 0.1), None);
    }
}
