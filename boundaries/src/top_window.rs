//! Reinjection at the top border (SPEC §2.4).

use discflow_core::error::{finite, positive};
use discflow_core::sites::{EXIT, OCCUPIED, OPEN, Site, is_free_state};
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
/// On a lattice model's sites: a site drawn uniformly among the free sites
/// of the window's row (the highest row that has open sites within
/// `|x − axis| <= width / 2`); when all of them are taken, the particle
/// waits outside and is retried at the start of every later step.
/// `attempts` is not used on sites: the draw is exact.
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
    /// Draws of `x` per try (off a lattice).
    #[serde(default = "default_attempts")]
    pub attempts: u32,
    #[serde(skip)]
    resolved: Option<(f64, f64, f64)>,
    /// On sites: the window's sites, found at the first reinjection.
    #[serde(skip)]
    sites: Option<Window>,
}

/// The sites of a window's row: their slots (in the occupancy's `state`)
/// and centres, in the order of the row.
#[derive(Debug, Clone, PartialEq)]
struct Window {
    slots: Vec<usize>,
    centres: Vec<DVec2>,
    /// The slots as one range, when they follow each other (a row without
    /// a closed site among the window's): counted a block at a time.
    run: Option<std::ops::Range<usize>>,
}

/// How many states of `block` are free, eight at a time: a byte is free
/// when its `OPEN` bit is set and its `OCCUPIED` bit is not.
fn free_in(block: &[u8]) -> usize {
    const LOW: u64 = 0x0101_0101_0101_0101;
    let (o, c) = (OPEN.trailing_zeros(), OCCUPIED.trailing_zeros());
    let mut chunks = block.chunks_exact(8);
    let mut n = 0;
    for chunk in &mut chunks {
        let mut word = [0u8; 8];
        word.copy_from_slice(chunk);
        let x = u64::from_le_bytes(word);
        n += ((x >> o) & !(x >> c) & LOW).count_ones() as usize;
    }
    n + chunks
        .remainder()
        .iter()
        .filter(|&&s| is_free_state(s))
        .count()
}

impl Window {
    /// How many of the sites are free.
    fn free_count(&self, state: &[u8]) -> usize {
        match &self.run {
            Some(run) => free_in(&state[run.clone()]),
            None => self
                .slots
                .iter()
                .filter(|&&k| is_free_state(state[k]))
                .count(),
        }
    }

    /// The centre of the `n`-th free site (from 0).
    fn nth_free(&self, state: &[u8], n: usize) -> Option<DVec2> {
        self.slots
            .iter()
            .zip(&self.centres)
            .filter(|&(&k, _)| is_free_state(state[k]))
            .nth(n)
            .map(|(_, &c)| c)
    }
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

    /// On sites the draw is among the free sites: refused only when the
    /// window is full, for every particle.
    fn refusal_is_for_all(&self) -> bool {
        self.sites.is_some()
    }

    fn reinject(&mut self, i: usize, world: &World, rng: &mut SimRng) -> Option<DVec2> {
        let (x0, x1, top) = self
            .resolved
            .expect("TopWindow::setup runs before reinject");
        if let Some(sites) = world.sites() {
            // a particle coming back sits on no site: "free" is "free for it"
            let window = self
                .sites
                .get_or_insert_with(|| window_sites(world, x0, x1, top));
            let n = window.free_count(&sites.state);
            if n == 0 {
                return None;
            }
            let k = rng::below(rng, n as u32) as usize;
            return window.nth_free(&sites.state, k);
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
/// (below `top`).
fn window_sites(world: &World, x0: f64, x1: f64, top: f64) -> Window {
    let empty = Window {
        slots: Vec::new(),
        centres: Vec::new(),
        run: None,
    };
    let Some(sites) = world.sites() else {
        return empty;
    };
    let set = sites.set();
    for row in (0..set.rows()).rev() {
        let (slots, centres): (Vec<usize>, Vec<DVec2>) = set
            .columns(row)
            .map(|col| Site::new(row, col))
            .filter(|&s| set.flags(set.slot(s)) & (OPEN | EXIT) == OPEN)
            .map(|s| (set.slot(s), set.position(s)))
            .filter(|(_, p)| p.x >= x0 && p.x <= x1 && p.y < top)
            .unzip();
        if let (Some(&first), Some(&last)) = (slots.first(), slots.last()) {
            let run = (last + 1 - first == slots.len()
                && slots.windows(2).all(|w| w[1] == w[0] + 1))
            .then_some(first..last + 1);
            return Window {
                slots,
                centres,
                run,
            };
        }
    }
    empty
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Reinjection,
        name: "TopWindow",
        summary: "reinject at x uniform in a window centred on the axis, one radius below the top border (the Monte Carlo default)",
        example: "type = \"TopWindow\"\nwidth = 41.5    # optional, default: half the top width\ntop = 83.0      # optional, default: the container's top border\nattempts = 100  # optional: draws of x per try",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_sites_are_counted_eight_at_a_time_as_one_by_one() {
        // every state byte, in runs of every length from 0 to 40
        let states: Vec<u8> = (0..=255u8).chain((0..=255u8).rev()).collect();
        for start in 0..64 {
            for len in 0..40 {
                let block = &states[start..start + len];
                let want = block.iter().filter(|&&s| is_free_state(s)).count();
                assert_eq!(free_in(block), want, "{block:?}");
            }
        }
    }
}
