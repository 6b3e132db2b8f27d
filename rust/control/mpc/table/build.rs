//! The one table build engine: a batched law evaluated at every grid point, in chunks, on
//! `threads` threads, the calling thread among them, which also reports progress and may cancel.
//!
//! Every table is built here: from a Rust law ([`Table::build`], [`Table::build_monitored`]) or
//! from a law that can fail, such as a Python callable ([`Table::try_build_monitored`]; the
//! Python binding hands it Python laws). Chunks are handed out in grid order and each lands at
//! its own offset, so the values do not depend on the chunk size or the thread count.
//!
//! The calling thread works like the others and runs the monitor after each of its chunks: with
//! one thread nothing is spawned, and a law that needs the calling thread between chunks (a
//! Python law: the GIL, Ctrl-C) gets it as a worker does, without a thread of its own to wake.

use std::convert::Infallible;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

use super::{invalid, Storage, Table, TableInfo, TableLayout, INPUTS};
use crate::error::Result;

/// How a [`Table::try_build_monitored`] ended.
#[derive(Debug)]
pub enum BuildOutcome<E> {
    /// Every grid point evaluated: the table, values stored as f64.
    Built(Table),
    /// The monitor returned `false`.
    Cancelled,
    /// The law failed: the error of the first failing chunk in grid order.
    LawFailed(E),
}

impl Table {
    /// Evaluate `law` at every grid point, in chunks of `chunk` points on all available cores.
    ///
    /// `law(inputs, out)` receives the physical inputs (Fcl_r, Fcl, ω, Tm(k−1)) of up to `chunk`
    /// points and writes ΔTm [N·m] for each; it must be deterministic (the result does not depend
    /// on the thread count or order). `progress(done, total)` is called on the calling thread
    /// after each chunk it evaluates and at the end. The values are stored as f64 (convert with
    /// [`Self::with_storage`]).
    pub fn build<L, P>(layout: TableLayout, info: TableInfo, law: L, chunk: usize, progress: P) -> Result<Self>
    where
        L: Fn(&[[f64; INPUTS]], &mut [f64]) + Sync,
        P: FnMut(usize, usize),
    {
        let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        Self::build_with_threads(layout, info, law, chunk, progress, threads)
    }

    /// [`Self::build`] on `threads` threads (the calling thread and `threads − 1` spawned).
    pub fn build_with_threads<L, P>(
        layout: TableLayout,
        info: TableInfo,
        law: L,
        chunk: usize,
        mut progress: P,
        threads: usize,
    ) -> Result<Self>
    where
        L: Fn(&[[f64; INPUTS]], &mut [f64]) + Sync,
        P: FnMut(usize, usize),
    {
        let monitor = |done, total| {
            progress(done, total);
            true
        };
        Self::build_monitored(layout, info, law, chunk, threads, monitor)?
            .ok_or_else(|| invalid("build", "cancelled"))
    }

    /// [`Self::build`] that can be cancelled: `threads` threads evaluate chunks, the calling
    /// thread among them, which runs `monitor(done, total)` after each of its chunks and once at
    /// the end; returning `false` stops the workers after their current chunk and gives
    /// `Ok(None)`. (The Python binding checks for Ctrl-C here.)
    pub fn build_monitored<L, M>(
        layout: TableLayout,
        info: TableInfo,
        law: L,
        chunk: usize,
        threads: usize,
        monitor: M,
    ) -> Result<Option<Self>>
    where
        L: Fn(&[[f64; INPUTS]], &mut [f64]) + Sync,
        M: FnMut(usize, usize) -> bool,
    {
        let infallible = |_: usize, inputs: &[[f64; INPUTS]], out: &mut [f64]| -> std::result::Result<(), Infallible> {
            law(inputs, out);
            Ok(())
        };
        Ok(match Self::try_build_monitored(layout, info, infallible, chunk, threads, monitor)? {
            BuildOutcome::Built(table) => Some(table),
            BuildOutcome::Cancelled => None,
            BuildOutcome::LawFailed(never) => match never {},
        })
    }

    /// [`Self::build_monitored`] for a law that can fail: `law(start, inputs, out)` also gets the
    /// index of its chunk's first grid point and returns `Err` to stop the build. Chunk k goes to
    /// thread k mod `threads` (the calling thread is thread 0), each thread taking its chunks in
    /// grid order: so the calling thread, which runs the monitor between its chunks, always gets
    /// its share even when a law that holds a lock (the GIL of a Python law) lets another thread
    /// run ahead. After a failure every thread still evaluates its chunks before the failing one
    /// and skips the rest, so the error returned is the first failing chunk's in grid order,
    /// whatever the thread count.
    pub fn try_build_monitored<L, E, M>(
        layout: TableLayout,
        info: TableInfo,
        law: L,
        chunk: usize,
        threads: usize,
        mut monitor: M,
    ) -> Result<BuildOutcome<E>>
    where
        L: Fn(usize, &[[f64; INPUTS]], &mut [f64]) -> std::result::Result<(), E> + Sync,
        E: Send,
        M: FnMut(usize, usize) -> bool,
    {
        if chunk == 0 {
            return Err(invalid("chunk", "must be ≥ 1 point"));
        }
        let total = layout.points();
        let threads = threads.clamp(1, total.div_ceil(chunk));
        let mut values = vec![f64::NAN; total];
        let done = AtomicUsize::new(0);
        let cancelled = AtomicBool::new(false);
        // The first grid point of the earliest failing chunk so far (no chunk from there on runs).
        let failed_at = AtomicUsize::new(usize::MAX);
        let failure: Mutex<Option<(usize, E)>> = Mutex::new(None);
        let mut shares: Vec<Vec<(usize, &mut [f64])>> = (0..threads).map(|_| Vec::new()).collect();
        for (index, out) in values.chunks_mut(chunk).enumerate() {
            shares[index % threads].push((index * chunk, out));
        }
        // One thread's share, in grid order, until it is done or the build stops; `after_chunk`
        // runs after each chunk (the calling thread's monitor).
        let work = |share: Vec<(usize, &mut [f64])>, after_chunk: &mut dyn FnMut()| {
            let mut inputs = Vec::with_capacity(chunk);
            for (start, out) in share {
                if cancelled.load(Ordering::Relaxed) || start >= failed_at.load(Ordering::Relaxed) {
                    break;
                }
                inputs.clear();
                inputs.extend((start..start + out.len()).map(|i| layout.grid_point(i)));
                match law(start, &inputs, out) {
                    Ok(()) => {
                        done.fetch_add(out.len(), Ordering::Relaxed);
                    }
                    Err(error) => {
                        let mut first = failure.lock().unwrap_or_else(|e| e.into_inner());
                        if first.as_ref().is_none_or(|(at, _)| start < *at) {
                            *first = Some((start, error));
                        }
                        failed_at.fetch_min(start, Ordering::Relaxed);
                    }
                }
                after_chunk();
            }
        };
        let work = &work;
        std::thread::scope(|scope| {
            let mut shares = shares.into_iter();
            let mine = shares.next().unwrap_or_default();
            for share in shares {
                scope.spawn(move || work(share, &mut || ()));
            }
            work(mine, &mut || {
                if !cancelled.load(Ordering::Relaxed) && !monitor(done.load(Ordering::Relaxed), total) {
                    cancelled.store(true, Ordering::Relaxed);
                }
            });
        });
        if let Some((_, error)) = failure.into_inner().unwrap_or_else(|e| e.into_inner()) {
            return Ok(BuildOutcome::LawFailed(error));
        }
        if cancelled.load(Ordering::Relaxed) || !monitor(done.load(Ordering::Relaxed), total) {
            return Ok(BuildOutcome::Cancelled);
        }
        Self::from_values(layout, &values, Storage::F64, info).map(BuildOutcome::Built)
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::super::fixtures::{info, law, small_layout};
    use super::super::LayoutKind;
    use super::*;

    #[test]
    fn build_is_deterministic_over_thread_counts_and_chunks() {
        let layout = small_layout(LayoutKind::Thesis);
        let one = Table::build_with_threads(layout.clone(), info(), law, 7, |_, _| (), 1).unwrap();
        let mut seen = Vec::new();
        let many = Table::build_with_threads(layout.clone(), info(), law, 5, |done, total| seen.push((done, total)), 4).unwrap();
        assert_eq!(one, many);
        assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0), "progress is monotone");
        assert_eq!(seen.last(), Some(&(layout.points(), layout.points())));
        for i in 0..layout.points() {
            let mut v = [0.0];
            law(&[layout.grid_point(i)], &mut v);
            assert_eq!(one.values().get(i), v[0]);
        }
        let bad = Table::build(layout, info(), |_: &[[f64; 4]], out: &mut [f64]| out.fill(f64::NAN), 64, |_, _| ());
        assert!(bad.unwrap_err().to_string().contains("must be finite"));
    }

    #[test]
    fn a_monitored_build_can_be_cancelled() {
        let layout = TableLayout::thesis();
        let evaluated = AtomicUsize::new(0);
        let slow = |q: &[[f64; 4]], out: &mut [f64]| {
            evaluated.fetch_add(q.len(), Ordering::Relaxed);
            std::thread::sleep(Duration::from_millis(5));
            law(q, out);
        };
        let mut calls = 0;
        let result = Table::build_monitored(layout.clone(), info(), slow, 1000, 2, |_, _| {
            calls += 1;
            calls < 3
        })
        .unwrap();
        assert!(result.is_none());
        assert!(evaluated.load(Ordering::Relaxed) < layout.points() / 2, "stopped early");
    }


    #[test]
    fn a_failing_law_reports_its_first_failing_chunk_in_grid_order() {
        let layout = small_layout(LayoutKind::Thesis);
        let failing = |start: usize, q: &[[f64; 4]], out: &mut [f64]| {
            if start >= 200 {
                return Err(start);
            }
            law(q, out);
            Ok(())
        };
        for threads in [1, 2, 4] {
            let outcome = Table::try_build_monitored(layout.clone(), info(), failing, 50, threads, |_, _| true).unwrap();
            assert!(matches!(outcome, BuildOutcome::LawFailed(200)), "{threads} threads: {outcome:?}");
        }
        let fine = |_: usize, q: &[[f64; 4]], out: &mut [f64]| -> std::result::Result<(), usize> {
            law(q, out);
            Ok(())
        };
        let BuildOutcome::Built(built) = Table::try_build_monitored(layout.clone(), info(), fine, 50, 2, |_, _| true).unwrap() else {
            panic!("a law that never fails builds");
        };
        assert_eq!(built, Table::build_with_threads(layout, info(), law, 50, |_, _| (), 2).unwrap());
    }
}
