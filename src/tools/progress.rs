//! Progress bars on stderr: shown only when stderr is a terminal and the run is not
//! `--quiet`; otherwise every call is a no-op. Update per work unit (row, chunk), never per
//! sample.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// A progress bar that may be hidden.
pub struct Progress(Option<ProgressBar>);

impl Progress {
    /// A bar over `total` units with a short label, unless `quiet` or stderr is not a terminal.
    pub fn new(total: u64, label: &str, quiet: bool) -> Progress {
        if quiet || !std::io::stderr().is_terminal() {
            return Progress(None);
        }
        let bar = ProgressBar::new(total);
        if let Ok(style) =
            ProgressStyle::with_template("{msg:>12} [{bar:40}] {percent:>3}% {elapsed_precise}")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(label.to_string());
        Progress(Some(bar))
    }
    /// A bar that never shows.
    pub fn hidden() -> Progress {
        Progress(None)
    }
    /// Whether the bar is drawn.
    pub fn is_visible(&self) -> bool {
        self.0.is_some()
    }
    #[inline]
    pub fn inc(&self, n: u64) {
        if let Some(b) = &self.0 {
            b.inc(n);
        }
    }
    /// A handle that advances the bar and sets its message from any thread (a no-op when the
    /// bar is hidden); dropping it does not finish the bar.
    pub fn ticker(&self) -> ProgressTicker {
        ProgressTicker(self.0.clone())
    }
    /// Remove the bar from the terminal.
    pub fn finish(&self) {
        if let Some(b) = &self.0 {
            b.finish_and_clear();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

/// See [`Progress::ticker`].
#[derive(Clone)]
pub struct ProgressTicker(Option<ProgressBar>);

impl ProgressTicker {
    #[inline]
    pub fn inc(&self, n: u64) {
        if let Some(b) = &self.0 {
            b.inc(n);
        }
    }
    /// Replace the label (e.g. with the current loss).
    pub fn set_message(&self, msg: String) {
        if let Some(b) = &self.0 {
            b.set_message(msg);
        }
    }
}
