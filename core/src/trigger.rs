//! When an observer observes.

use std::num::NonZeroU64;

/// When the engine calls an observer's [`crate::Observer::observe`], like
/// HOOMD-blue's triggers: every `k` measured steps (step `k`, `2k`, ...) or
/// never. A scenario sets it with `every` (model time) in any
/// `[[observers]]` table; without it, the observer's
/// [`crate::Observer::default_trigger`] applies.
///
/// ```
/// use discflow_core::Trigger;
///
/// let t = Trigger::every(10);
/// assert!(!t.fires(5) && t.fires(10) && t.fires(20));
/// assert!(Trigger::EVERY_STEP.fires(7));
/// assert!(!Trigger::NEVER.fires(7));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Trigger {
    period: Option<NonZeroU64>,
}

impl Trigger {
    /// After every step.
    pub const EVERY_STEP: Trigger = Trigger {
        period: Some(NonZeroU64::MIN),
    };

    /// Never (the observer sees events only).
    pub const NEVER: Trigger = Trigger { period: None };

    /// Every `steps` steps; `every(0)` is [`Trigger::NEVER`].
    pub fn every(steps: u64) -> Self {
        Trigger {
            period: NonZeroU64::new(steps),
        }
    }

    /// The period in steps, if it fires at all.
    pub fn period(&self) -> Option<u64> {
        self.period.map(NonZeroU64::get)
    }

    /// Whether it fires after measured step `step` (1-based).
    #[inline(always)]
    pub fn fires(&self, step: u64) -> bool {
        self.period.is_some_and(|k| step.is_multiple_of(k.get()))
    }
}
