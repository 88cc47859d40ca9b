//! How a long run tells its user where it is: the library reports, the command line
//! shows. `omninav-lab` never writes to the terminal itself; whoever drives it (xtask's
//! progress bars, a test's [`Quiet`]) decides what a report looks like.

/// One counted task: episodes of one evaluation, updates of one training run.
pub trait Task: Send + Sync {
    /// `n` more units done.
    fn inc(&self, n: u64);
    /// The units already done (a resumed training run starts part-way).
    fn set_position(&self, pos: u64);
    /// The live metrics shown beside the count.
    fn set_message(&self, msg: String);
    fn finish(&self);
}

/// What a run reports to its user.
pub trait Progress: Send + Sync {
    /// A task of `len` episodes, shown as `label`.
    fn episodes(&self, label: &str, len: u64) -> Box<dyn Task>;
    /// A training run of `len` updates.
    fn updates(&self, len: u64) -> Box<dyn Task>;
    /// A line for the user: what is reused or trained, where outputs went.
    fn note(&self, line: &str);
}

/// Reports nothing: for tests and for callers that print their own summary.
#[derive(Clone, Copy, Debug, Default)]
pub struct Quiet;

impl Task for Quiet {
    fn inc(&self, _: u64) {}
    fn set_position(&self, _: u64) {}
    fn set_message(&self, _: String) {}
    fn finish(&self) {}
}

impl Progress for Quiet {
    fn episodes(&self, _: &str, _: u64) -> Box<dyn Task> {
        Box::new(Quiet)
    }
    fn updates(&self, _: u64) -> Box<dyn Task> {
        Box::new(Quiet)
    }
    fn note(&self, _: &str) {}
}
