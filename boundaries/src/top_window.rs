//! Reinjection at the top border (SPEC §2.4).

use discflow_core::error::{finite, positive};
use discflow_core::sites::{EXIT, OPEN, Site};
use discflow_core::{
    DVec2, FieldError, PluginInfo, PluginKind, Reinjection, Scene, SimRng, World, inventory, rng,
};
use serde::{Deserialize, Serialize};

/// A particle that left comes back at `x` uniform in a window of `width`
/// centred on the container's axis, one radius below the top border
/// (`y = L − d/2`). When that spot overlaps, a new `x` is drawn, up to
/// `attempts` times; if all overlap, the particle waits outside and is
/// retried at the start of every later cycle.
///
/// On a lattice model's sites: a site drawn uniformly among the open sites
/// of the highest row that has any within the window (`|x − axis| <=
/// width / 2`), drawn again while it is taken, up to `attempts` times.
///
/// ```toml
/// [reinjection]
/// type = "TopWindow"
/// width = 41.5    # optional, default: half the top width (W = L/2)
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopWindow {
    /// Window width `W`; default half the container's top width.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Height of the top border; default the container's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top: Option<f64>,
    /// Draws of `x` per try.
    #[serde(default = "default_attempts")]
    pub attempts: u32,
    #[serde(skip)]
    resolved: Option<(f64, f64, f64)>,
    /// On sites: the window's sites and their centres, found at the first
    /// reinjection.
    #[serde(skip)]
    sites: Option<Vec<(Site, DVec2)>>,
}

fn default_attempts() -> u32 {
    100
}

impl Default for TopWindow {
    fn default() -> Self {
        Self {
            width: None,
            top: None,
            attempts: default_attempts(),
            resolved: None,
            sites: None,
        }
    }
}

#[typetag::serde]
impl Reinjection for TopWindow {
    fn validate(&self) -> Result<(), FieldError> {
        if let Some(w) = self.width {
            positive("width", w)?;
        }
        if let Some(t) = self.top {
            finite("top", t)?;
        }
        if self.attempts == 0 {
            return Err(FieldError::new("attempts", "expected at least 1"));
        }
        Ok(())
    }

    fn setup(&mut self, scene: &Scene) -> Result<(), FieldError> {
        let container = scene.container();
        let centre = container.map_or(0.0, |c| c.centre_x);
        let width = match (self.width, container) {
            (Some(w), _) => w,
            (None, Some(c)) => 0.5 * c.top_width,
            (None, None) => {
                return Err(FieldError::new(
                    "width",
                    "no container to take a default from; set it",
                ));
            }
        };
        let top = match (self.top, container) {
            (Some(t), _) => t,
            (None, Some(c)) => c.top,
            (None, None) => {
                return Err(FieldError::new(
                    "top",
                    "no container to take a default from; set it",
                ));
            }
        };
        self.resolved = Some((centre - 0.5 * width, centre + 0.5 * width, top));
        Ok(())
    }

    fn reinject(&mut self, i: usize, world: &World, rng: &mut SimRng) -> Option<DVec2> {
        let (x0, x1, top) = self
            .resolved
            .expect("TopWindow::setup runs before reinject");
        if let Some(sites) = world.sites() {
            let window = self
                .sites
                .get_or_insert_with(|| window_sites(world, x0, x1, top));
            if window.is_empty() {
                return None;
            }
            // the same test as `world.overlaps(i, p)` at a site's centre,
            // without locating the site again
            for _ in 0..self.attempts {
                let (site, p) = window[rng::below(rng, window.len() as u32) as usize];
                if sites.free_for(i, site) {
                    return Some(p);
                }
            }
            return None;
        }
        let y = top - world.particles().radius[i];
        for _ in 0..self.attempts {
            let p = DVec2::new(rng::uniform_in(rng, x0, x1), y);
            if !world.overlaps(i, p) {
                return Some(p);
            }
        }
        None
    }
}

/// The open sites of the highest row that has any with `x0 <= x <= x1`
/// (below `top`), with their centres.
fn window_sites(world: &World, x0: f64, x1: f64, top: f64) -> Vec<(Site, DVec2)> {
    let Some(sites) = world.sites() else {
        return Vec::new();
    };
    let set = sites.set();
    for row in (0..set.rows()).rev() {
        let found: Vec<(Site, DVec2)> = set
            .columns(row)
            .map(|col| Site::new(row, col))
            .filter(|&s| set.flags(set.slot(s)) & (OPEN | EXIT) == OPEN)
            .map(|s| (s, set.position(s)))
            .filter(|(_, p)| p.x >= x0 && p.x <= x1 && p.y < top)
            .collect();
        if !found.is_empty() {
            return found;
        }
    }
    Vec::new()
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Reinjection,
        name: "TopWindow",
        summary: "reinject at x uniform in a window centred on the axis, one radius below the top border (the Monte Carlo default)",
        example: "type = \"TopWindow\"\nwidth = 41.5    # optional, default: half the top width\ntop = 83.0      # optional, default: the container's top border\nattempts = 100  # optional: draws of x per try",
    }
}
