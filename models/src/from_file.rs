//! The initial state read from a frame of a `Trajectory` (extended XYZ or GSD).

use std::path::Path;

use discflow_core::world::Overlap;
use discflow_core::xyz::Disc;
use discflow_core::{
    DVec2, FieldError, Placement, PluginInfo, PluginKind, SimRng, World, gsd, inventory, xyz,
};
use serde::{Deserialize, Serialize};

/// Starts from a frame of an extended-XYZ or GSD file (by its `.gsd`
/// extension), such as one written by the `Trajectory` observer:
/// positions, and velocities and counters when the file has them. A GSD
/// frame written by discflow gives back the exact values; one written by
/// another program is read from its HOOMD chunks (single precision, in its
/// own coordinates: HOOMD's box is centred on the origin). The file's discs must match the scenario's
/// `[[particles]]` groups (the same number of discs of each diameter); each
/// disc takes its diameter from the file and its mass from its group.
/// Discs must not overlap each other or a boundary by more than
/// `overlap_tolerance` (0 for hard discs; allow the small overlaps of a
/// settled soft-disc state with, say, 0.05).
///
/// `file` is relative to the working directory.
///
/// ```toml
/// [placement]
/// type = "FromFile"
/// file = "results/settle/trajectories/p0000-r0000.xyz"
/// frame = -1                 # optional: the last frame
/// overlap_tolerance = 0.0    # optional
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FromFile {
    /// The extended-XYZ or GSD file.
    pub file: String,
    /// Which frame: 0 the first, -1 the last.
    #[serde(default = "default_frame")]
    pub frame: i64,
    /// Largest overlap accepted, in units of length.
    #[serde(default)]
    pub overlap_tolerance: f64,
}

fn default_frame() -> i64 {
    -1
}

#[typetag::serde]
impl Placement for FromFile {
    fn validate(&self) -> Result<(), FieldError> {
        if self.file.trim().is_empty() {
            return Err(FieldError::new(
                "file",
                "expected the path of an extended-XYZ or GSD file",
            ));
        }
        discflow_core::error::non_negative("overlap_tolerance", self.overlap_tolerance)
    }

    fn place(&self, world: &mut World, _rng: &mut SimRng) -> Result<(), FieldError> {
        let (discs, here) = self.read()?;
        let n = world.len();
        if discs.len() != n {
            return Err(FieldError::new(
                "placement.file",
                format!(
                    "{here} holds {} discs, the scenario's [[particles]] {n}",
                    discs.len()
                ),
            ));
        }
        // match diameters to the groups: group k has the k-th (diameter,
        // mass, group id) and as many discs as the scenario says
        let p = world.particles();
        let mut kinds: Vec<(f64, f64, u16, usize)> = Vec::new();
        for i in 0..n {
            match kinds.iter_mut().find(|k| k.2 == p.group[i]) {
                Some(k) => k.3 += 1,
                None => kinds.push((p.diameter[i], p.mass[i], p.group[i], 1)),
            }
        }
        let mut assigned = Vec::with_capacity(n);
        for (i, d) in discs.iter().enumerate() {
            // wide enough for the single precision of a foreign GSD file
            let tol = 1e-6 * d.diameter.max(1.0);
            let Some(k) = kinds
                .iter_mut()
                .find(|k| (k.0 - d.diameter).abs() <= tol && k.3 > 0)
            else {
                let wanted: Vec<String> = kinds.iter().map(|k| format!("{}", k.0)).collect();
                return Err(FieldError::new(
                    "placement.file",
                    format!(
                        "{here}: disc {i} has diameter {}, but the scenario's groups (diameters {}) have no disc of it left",
                        d.diameter,
                        wanted.join(", ")
                    ),
                ));
            };
            k.3 -= 1;
            assigned.push((k.0, k.1, k.2));
        }
        {
            let p = world.particles_mut();
            for (i, (d, m, g)) in assigned.into_iter().enumerate() {
                p.diameter[i] = d;
                p.radius[i] = 0.5 * d;
                p.mass[i] = m;
                p.group[i] = g;
                p.velocity[i] = discs[i].velocity;
                let named = |name: &str| discs[i].value(name);
                p.columns.restore_from(i, &named).map_err(|m| {
                    FieldError::new("placement.file", format!("{here}: disc {i}: {m}"))
                })?;
                p.columns
                    .restore_reals_from(i, &|name: &str| discs[i].real(name));
            }
        }
        let area = world.scene().area();
        for (i, d) in discs.iter().enumerate() {
            if !d.active {
                continue;
            }
            let x = d.position;
            let inside = x.x >= area.min.x
                && x.x <= area.max.x
                && x.y >= area.min.y
                && x.y <= area.max.y + (area.max.y - area.min.y);
            if !inside {
                return Err(FieldError::new(
                    "placement.file",
                    format!(
                        "{here}: disc {i} at ({}, {}) is outside the scenario's geometry",
                        x.x, x.y
                    ),
                ));
            }
            world.activate(i, x);
        }
        check_overlaps(world, self.overlap_tolerance)
            .map_err(|m| FieldError::new("placement.file", format!("{here}: {m}")))
    }
}

impl FromFile {
    /// The frame's discs, and where they come from for messages: a GSD
    /// file by its `.gsd` extension, extended XYZ otherwise.
    fn read(&self) -> Result<(Vec<Disc>, String), FieldError> {
        let failed = |e: String| FieldError::new("placement.file", e);
        if self.file.ends_with(".gsd") {
            let file = gsd::Reader::open(Path::new(&self.file)).map_err(failed)?;
            let (frame, count) = file
                .frame_at(self.frame)
                .map_err(|e| failed(format!("{}: {e}", self.file)))?;
            let here = format!("{} (frame {} of {count})", self.file, self.frame);
            return Ok((frame.discs(), here));
        }
        let text = std::fs::read_to_string(&self.file)
            .map_err(|e| failed(format!("cannot read {}: {e}", self.file)))?;
        let (frame, count) = xyz::read_frame(&text, self.frame)
            .map_err(|e| failed(format!("{}: {e}", self.file)))?;
        let here = format!(
            "{} (frame {} of {count}, line {})",
            self.file, self.frame, frame.line
        );
        Ok((frame.discs, here))
    }
}

/// The first overlap deeper than `tolerance` ([`World::find_overlap_deeper`]),
/// with its depth.
fn check_overlaps(world: &World, tolerance: f64) -> Result<(), String> {
    let p = world.particles();
    let hint = if tolerance == 0.0 {
        "; for soft discs allow it with placement.overlap_tolerance"
    } else {
        ""
    };
    match world.find_overlap_deeper(tolerance) {
        None => Ok(()),
        Some(Overlap::Pair(i, j)) => {
            let d: DVec2 = world.grid().image(p.position[i] - p.position[j]);
            let depth = p.radius[i] + p.radius[j] - d.length();
            Err(format!("discs {i} and {j} overlap by {depth}{hint}"))
        }
        Some(Overlap::Boundary { particle, boundary }) => {
            let s = world.scene().boundaries()[boundary].surface(p.position[particle]);
            let depth = p.radius[particle] - s.distance;
            Err(format!(
                "disc {particle} overlaps boundary {boundary} by {depth}{hint}"
            ))
        }
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Placement,
        name: "FromFile",
        summary: "the initial state from a frame of an extended-XYZ or GSD file (a Trajectory), checked for overlaps",
        example: "type = \"FromFile\"\nfile = \"results/settle/trajectories/p0000-r0000.xyz\"\nframe = -1                # optional: the last frame\noverlap_tolerance = 0.0   # optional",
    }
}
