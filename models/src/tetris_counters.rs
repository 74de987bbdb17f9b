//! The Tetris model's two counters (SPEC §2 of the paper's model, its
//! lattice analogue too): per particle, `n_no_hit >= 0`, the moves accepted
//! in a row, and `n_hit <= 0`, minus the moves rejected in a row. One of
//! them is always zero, so the model keeps them as one number, its
//! *streak*: `n_no_hit = max(streak, 0)`, `n_hit = min(streak, 0)`. A
//! particle that leaves keeps no counters (both 0 when it comes back).
//!
//! The column is the model's own ([`discflow_core::columns`]); observers
//! and trajectory files see it as the two views `n_hit` and `n_no_hit`.
//!
//! ```
//! use discflow_models::tetris_counters::{STREAK, record};
//!
//! let mut streak = 0;
//! streak = record(streak, true);
//! streak = record(streak, true);
//! assert_eq!(streak, 2); // n_no_hit = 2
//! streak = record(streak, false);
//! assert_eq!(streak, -1); // n_hit = -1, n_no_hit = 0
//! let n_hit = STREAK.views.iter().find(|v| v.name == "n_hit").unwrap();
//! assert_eq!((n_hit.read)(streak), -1);
//! ```

use discflow_core::columns::{ColumnKind, ColumnSpec, View};

/// The column's name.
pub const NAME: &str = "streak";

/// The column a Tetris model declares ([`discflow_core::Model::columns`]).
pub const STREAK: ColumnSpec = ColumnSpec {
    name: NAME,
    summary: "the Tetris counters in one number: n_no_hit = max(streak, 0), n_hit = min(streak, 0)",
    kind: ColumnKind::Integer,
    views: &[
        View {
            name: "n_hit",
            summary: "minus the moves rejected in a row (<= 0)",
            read: n_hit,
            restore: add,
        },
        View {
            name: "n_no_hit",
            summary: "the moves accepted in a row (>= 0)",
            read: n_no_hit,
            restore: add,
        },
    ],
};

/// `n_hit` of a streak: minus the moves rejected in a row, `<= 0`.
pub fn n_hit(streak: i64) -> i64 {
    streak.min(0)
}

/// `n_no_hit` of a streak: the moves accepted in a row, `>= 0`.
pub fn n_no_hit(streak: i64) -> i64 {
    streak.max(0)
}

fn add(column: i64, view: i64) -> i64 {
    column + view
}

/// The streak after one more trial move: accepted, `n_no_hit += 1` and
/// `n_hit = 0`; rejected, `n_hit -= 1` and `n_no_hit = 0`. Chosen without
/// a branch on `accepted`, a coin the processor cannot guess.
#[inline(always)]
pub fn record(streak: i64, accepted: bool) -> i64 {
    std::hint::select_unpredictable(accepted, streak.max(0) + 1, streak.min(0) - 1)
}
