//! A uniform cell grid for neighbour queries.
//!
//! - [`layout`]: how the area is cut into cells ([`GridLayout`]), shared by
//!   the scene's cell lists and every replica's grid;
//! - [`storage`](CellGrid): which particle sits in which slot of which cell;
//! - queries: overlap tests and neighbour visits over the 3 × 3 block;
//! - kernels: the SIMD arithmetic of those queries.
//!
//! Cells are squares of side at least the largest interaction range, so
//! every disc that can touch a point lies in the 3 × 3 block of cells
//! around it. A periodic layout tiles its box exactly, wraps the neighbour
//! cells around the edges and measures distances by the minimum image.

mod kernels;
pub mod layout;
mod query;
mod storage;

pub use layout::{GridLayout, MAX_CELLS, Periodic};
pub use storage::{CellGrid, Slot};

/// The overlap kernel this processor runs: `AVX` (chosen at run time),
/// `SSE2` (every x86-64) or `scalar`; the same results in every case.
pub fn overlap_kernel() -> &'static str {
    if kernels::has_avx() {
        "AVX"
    } else if cfg!(target_arch = "x86_64") {
        "SSE2"
    } else {
        "scalar"
    }
}
