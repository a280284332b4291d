//! The terminal's view of long library work: [`Bars`] draws a
//! [`Progress`](deepwarp_fem::progress::Progress) sink's stages as indicatif bars (a spinner
//! when a stage's length is unknown) on stderr, and prints warnings above them. When stderr
//! is not a terminal indicatif draws nothing.

use deepwarp_fem::progress::Progress;
use indicatif::{ProgressBar, ProgressStyle};
use std::sync::Mutex;

/// indicatif bars for the library's progress reports; one stage at a time.
#[derive(Debug, Default)]
pub struct Bars {
    bar: Mutex<Option<ProgressBar>>,
}

impl Bars {
    /// No stage yet.
    pub fn new() -> Self {
        Self::default()
    }

    fn with(&self, f: impl FnOnce(&ProgressBar)) {
        if let Ok(bar) = self.bar.lock() {
            if let Some(b) = bar.as_ref() {
                f(b);
            }
        }
    }
}

impl Progress for Bars {
    fn start(&self, stage: &str, total: Option<u64>) {
        let bar = match total {
            Some(n) => ProgressBar::new(n).with_style(
                ProgressStyle::with_template("{msg:28} [{bar:30}] {pos}/{len} steps, eta {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            ),
            None => ProgressBar::new_spinner(),
        };
        bar.set_message(stage.to_string());
        if let Ok(mut slot) = self.bar.lock() {
            if let Some(old) = slot.replace(bar) {
                old.finish_and_clear();
            }
        }
    }

    fn advance(&self, steps: u64) {
        self.with(|b| b.inc(steps));
    }

    fn message(&self, text: &str) {
        self.with(|b| b.set_message(text.to_string()));
    }

    fn warn(&self, text: &str) {
        let shown = self.bar.lock().ok().and_then(|b| b.clone());
        match shown {
            Some(b) => b.suspend(|| eprintln!("warning: {text}")),
            None => eprintln!("warning: {text}"),
        }
    }

    fn finish(&self) {
        if let Ok(mut slot) = self.bar.lock() {
            if let Some(b) = slot.take() {
                b.finish_and_clear();
            }
        }
    }
}
