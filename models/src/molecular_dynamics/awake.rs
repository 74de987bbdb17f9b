//! Keeping the pool's other threads awake through a split step.
//!
//! A step split over the threads ([`super::MolecularDynamics::parallel_from`])
//! runs four rounds of tasks — the drift, the pair forces, their sums, the
//! kick — with a little serial work between them. A rayon worker that
//! finds no work yields 32 times (a few microseconds) and then sleeps, and
//! waking it takes tens to hundreds of microseconds where the processors
//! are virtual: at 262,144 discs (3 ms steps on two threads) the second
//! thread began the pair-force round about 100 µs late on average, while
//! the first did more of the round's work (BENCHMARKS.md). So, as OpenMP
//! runtimes spin before they sleep, the other threads are given a task
//! that runs whatever work is pending ([`rayon::yield_now`]) until the
//! step is over.
//!
//! Only while the step is the only one split in the process: replicas
//! that share a pool (a sweep of large replicas) keep every thread busy
//! anyway, and a thread that took up one step's waiting task in the
//! middle of another replica's step would hold that step up (4 replicas of
//! 32,768 discs on 2 threads ran 12% slower with it).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How long a thread kept awake waits with nothing to run before it gives
/// up (a list build, which runs on one thread, takes milliseconds).
const IDLE_MAX: Duration = Duration::from_micros(200);

/// How many split steps are under way in the process.
static IN_FLIGHT: AtomicUsize = AtomicUsize::new(0);

/// Counts a step in [`IN_FLIGHT`] while it lives (a panic included).
struct InFlight;

impl InFlight {
    /// Counts one more; says whether it is the only one.
    fn enter() -> (Self, bool) {
        (Self, IN_FLIGHT.fetch_add(1, Ordering::AcqRel) == 0)
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        IN_FLIGHT.fetch_sub(1, Ordering::AcqRel);
    }
}

/// Runs `step` on this thread, with the other threads of the current pool
/// kept awake until it returns when it is the only split step under way
/// (they stop when another starts, or when they have had nothing to run
/// for [`IDLE_MAX`]). Changes nothing that the step computes.
pub(super) fn with_pool_awake<R: Send>(step: impl FnOnce() -> R + Send) -> R {
    let threads = rayon::current_num_threads();
    let (_counted, alone) = InFlight::enter();
    if threads < 2 || !alone {
        return step();
    }
    let done = AtomicBool::new(false);
    rayon::scope(|s| {
        let caller = rayon::current_thread_index();
        for _ in 1..threads {
            let done = &done;
            s.spawn(move |_| keep_awake(done, caller));
        }
        let out = step();
        done.store(true, Ordering::Release);
        out
    })
}

/// Runs pending work until `done`, until another split step starts, or
/// until there has been none for [`IDLE_MAX`]. On the step's own thread
/// (which takes it up when it finds it first) it returns at once. It
/// never waits for anything but time and those flags, so a thread that
/// took it up while it waited for other work gets back to that soon.
fn keep_awake(done: &AtomicBool, caller: Option<usize>) {
    if rayon::current_thread_index() == caller {
        return;
    }
    let mut idle_since: Option<Instant> = None;
    while !done.load(Ordering::Acquire) && IN_FLIGHT.load(Ordering::Acquire) == 1 {
        if rayon::yield_now() == Some(rayon::Yield::Executed) {
            idle_since = None;
            continue;
        }
        let now = Instant::now();
        if now - *idle_since.get_or_insert(now) > IDLE_MAX {
            return;
        }
        std::hint::spin_loop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn a_step_kept_awake_returns_its_result_and_its_tasks_all_run() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let sum = pool.install(|| {
            with_pool_awake(|| (0..10_000u64).into_par_iter().map(|i| i * i).sum::<u64>())
        });
        assert_eq!(sum, (0..10_000u64).map(|i| i * i).sum::<u64>());
    }

    #[test]
    fn steps_of_several_replicas_sharing_a_pool_all_finish() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let sums: Vec<u64> = pool.install(|| {
            (0..8u64)
                .into_par_iter()
                .map(|r| {
                    (0..20)
                        .map(|_| {
                            with_pool_awake(|| {
                                (0..2_000u64).into_par_iter().map(|i| i ^ r).sum::<u64>()
                            })
                        })
                        .sum()
                })
                .collect()
        });
        let expect: Vec<u64> = (0..8u64)
            .map(|r| 20 * (0..2_000u64).map(|i| i ^ r).sum::<u64>())
            .collect();
        assert_eq!(sums, expect);
    }

    #[test]
    fn on_one_thread_the_step_runs_as_it_is() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        assert_eq!(pool.install(|| with_pool_awake(|| 7)), 7);
    }
}
