//! The multi-rate scheduler: a composed system's tasks run at whole multiples of its base period,
//! in a fixed order when due together, their outputs held in between (zero-order hold), the
//! continuous part advanced in blocks up to the next due task; any length of run in chunks.

use super::columns::Columns;
use super::rates::whole_multiple;
use super::resources::{check_rows, never, Poll, POLL_EVERY};
use crate::error::Result;

/// A system the [`Scheduler`] advances: sampled tasks and a continuous part between them.
pub trait System {
    /// What the system does at a sample instant (one value per rate).
    type Task: Copy;

    /// The base period [s]: the step of the continuous part (the current loop, or one sample).
    fn base_period(&self) -> f64;

    /// Each task with its period as a number of base periods, in the order tasks run when due at
    /// the same instant. Read once, when the scheduler is made.
    fn tasks(&self) -> Vec<(Self::Task, u64)>;

    /// The names of the recorded columns.
    fn column_names(&self) -> &'static [&'static str];

    /// Rows that `periods` more base periods record at most.
    fn rows_in(&self, periods: u64) -> u64;

    /// Run `task`, due at base period `step` (time `time` [s]); record tasks append to `out`.
    fn run_task(&mut self, task: Self::Task, step: u64, time: f64, out: &mut Columns) -> Result<()>;

    /// Advance `periods` base periods with every task's output held, calling `poll` in long blocks.
    fn advance(&mut self, periods: u64, poll: &mut Poll<'_>) -> Result<()>;

    /// Append the present state as the row a record instant at `time` would give (the final row
    /// of a run or chunk).
    fn record(&mut self, time: f64, out: &mut Columns) -> Result<()>;

    /// Whether the run's end at base period `step` is a record instant (then a whole run ends
    /// with its row).
    fn records_at(&self, step: u64) -> bool;
}

/// A [`System`] in progress: its clock, advanced chunk by chunk.
#[derive(Debug, Clone)]
pub struct Scheduler<S: System> {
    system: S,
    tasks: Vec<(S::Task, u64)>,
    base: f64,
    step: u64,
}

impl<S: System> Scheduler<S> {
    pub fn new(system: S) -> Self {
        let tasks = system.tasks();
        debug_assert!(tasks.iter().all(|(_, every)| *every >= 1));
        let base = system.base_period();
        Self { system, tasks, base, step: 0 }
    }

    pub fn system(&self) -> &S {
        &self.system
    }

    /// The system, to change its settings between chunks.
    pub fn system_mut(&mut self) -> &mut S {
        &mut self.system
    }

    /// Simulated time so far [s].
    pub fn time(&self) -> f64 {
        self.step as f64 * self.base
    }

    /// Number of base periods in `duration` [s] (a whole number of them).
    pub fn periods_in(&self, duration: f64) -> Result<u64> {
        whole_multiple("duration", duration, self.base)
    }

    /// Rows that `periods` more base periods record, checked against the memory available.
    pub fn rows_for(&self, periods: u64) -> Result<usize> {
        check_rows("duration", self.system.rows_in(periods), 8 * self.system.column_names().len() as u64)
    }

    /// Advance `periods` base periods, running each task where it is due; `poll` is called every
    /// [`POLL_EVERY`] base periods.
    pub fn run(&mut self, periods: u64, out: &mut Columns, poll: &mut Poll<'_>) -> Result<()> {
        let end = self.step + periods;
        while self.step < end {
            let k = self.step;
            let time = self.time();
            let mut block = end - k;
            for &(task, every) in &self.tasks {
                if k % every == 0 {
                    self.system.run_task(task, k, time, out)?;
                }
                block = block.min(every - k % every);
            }
            self.system.advance(block, poll)?;
            if k / POLL_EVERY != (k + block) / POLL_EVERY {
                poll()?;
            }
            self.step += block;
        }
        Ok(())
    }

    /// One chunk of `duration` [s]: its rows.
    pub fn chunk(&mut self, duration: f64, poll: &mut Poll<'_>) -> Result<Columns> {
        let periods = self.periods_in(duration)?;
        let mut out = Columns::new(self.system.column_names(), self.rows_for(periods)?);
        self.run(periods, &mut out, poll)?;
        Ok(out)
    }

    /// Append the row of the present state (a chunk's final row: the next chunk starts from this
    /// state and repeats the row only if it is a record instant).
    pub fn record_now(&mut self, out: &mut Columns) -> Result<()> {
        let time = self.time();
        self.system.record(time, out)
    }

    /// A whole run of `duration` [s]; it ends with the row of its end when that is a record instant.
    pub fn simulate(&mut self, duration: f64) -> Result<Columns> {
        let periods = self.periods_in(duration)?;
        let mut out = Columns::new(self.system.column_names(), self.rows_for(periods)?);
        self.run(periods, &mut out, &mut never())?;
        if self.system.records_at(self.step) {
            self.record_now(&mut out)?;
        }
        Ok(out)
    }
}
