//! Progress reporting for long host work (eigensolves, data generation, training, evaluation).
//!
//! Library code never prints: a long routine takes a `&dyn Progress` and reports stages and
//! steps through it. The `deepwarp` CLI draws them with indicatif; tests and library users who
//! want quiet pass [`Silent`]. Implementations must be `Sync`, because the work that reports
//! runs on rayon's threads.

/// A sink for progress reports. Every method has a do-nothing default, so an implementation
/// overrides only what it shows.
pub trait Progress: Sync {
    /// A stage named `stage` starts, with `total` steps if the count is known.
    fn start(&self, stage: &str, total: Option<u64>) {
        let _ = (stage, total);
    }

    /// `steps` more steps of the current stage are done.
    fn advance(&self, steps: u64) {
        let _ = steps;
    }

    /// A short status line for the current stage (a residual, an error figure).
    fn message(&self, text: &str) {
        let _ = text;
    }

    /// A non-fatal warning the caller should see (a mesh file's odd but readable content).
    fn warn(&self, text: &str) {
        let _ = text;
    }

    /// The current stage is over.
    fn finish(&self) {}
}

/// Reports nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {}
