//! The CLI's progress sink: the stages a library routine reports through
//! [`deepwarp_fem::progress::Progress`], drawn with indicatif on stderr.

use deepwarp_fem::progress::Progress;
use indicatif::{ProgressBar, ProgressStyle};
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

/// One bar per stage: a bar with a count and an ETA when the stage knows its total, a spinner
/// with the elapsed time when it does not. indicatif hides both when stderr is not a terminal,
/// so scripted runs see only the warnings, printed as `warning: TEXT`.
#[derive(Debug, Default)]
pub struct Bars {
    current: Mutex<Option<ProgressBar>>,
}

impl Bars {
    /// No stage yet.
    pub fn new() -> Self {
        Self::default()
    }

    fn current(&self) -> MutexGuard<'_, Option<ProgressBar>> {
        // A panic while drawing leaves nothing inconsistent behind: keep drawing.
        self.current.lock().unwrap_or_else(|e| e.into_inner())
    }
}

fn style(template: &str, fallback: fn() -> ProgressStyle) -> ProgressStyle {
    ProgressStyle::with_template(template).unwrap_or_else(|_| fallback())
}

impl Progress for Bars {
    fn start(&self, stage: &str, total: Option<u64>) {
        let bar = match total {
            Some(n) => ProgressBar::new(n).with_style(style(
                "{prefix} [{bar:30}] {pos}/{len}, {per_sec}, eta {eta} {msg}",
                ProgressStyle::default_bar,
            )),
            None => ProgressBar::new_spinner().with_style(style(
                "{spinner} {prefix}: {msg} [{elapsed}] {pos}",
                ProgressStyle::default_spinner,
            )),
        };
        bar.set_prefix(stage.to_string());
        bar.enable_steady_tick(Duration::from_millis(200));
        if let Some(old) = self.current().replace(bar) {
            old.finish_and_clear();
        }
    }

    fn advance(&self, steps: u64) {
        if let Some(bar) = self.current().as_ref() {
            bar.inc(steps);
        }
    }

    fn message(&self, text: &str) {
        if let Some(bar) = self.current().as_ref() {
            bar.set_message(text.to_string());
        }
    }

    fn warn(&self, text: &str) {
        match self.current().as_ref() {
            // Printed above the bar, which is redrawn below it.
            Some(bar) => bar.suspend(|| eprintln!("warning: {text}")),
            None => eprintln!("warning: {text}"),
        }
    }

    fn finish(&self) {
        if let Some(bar) = self.current().take() {
            bar.finish_and_clear();
        }
    }
}
