//! Progress on stderr for long runs; hidden when stderr is not a terminal.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

const SCALE: f64 = 1e6;

/// A bar running from 0 to `max` (in the run's own unit, e.g. axial strain).
pub fn bar(max: f64, what: &str) -> ProgressBar {
    let b = ProgressBar::with_draw_target(Some((max * SCALE) as u64), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(&format!(
        "{{elapsed_precise}} [{{bar:40}}] {what} {{msg}} (eta {{eta}})"
    ))
    .unwrap_or_else(|_| ProgressStyle::default_bar())
    .progress_chars("=> ");
    b.set_style(style);
    b
}

/// Moves the bar to `value` with a message.
pub fn update(b: &ProgressBar, value: f64, msg: &str) {
    b.set_position((value.max(0.0) * SCALE) as u64);
    b.set_message(msg.to_string());
}

/// A bar counting `n` items done (whole runs of a comparison), safe to advance from threads.
pub fn counter(n: usize, what: &str) -> ProgressBar {
    let b = ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(&format!(
        "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {what} (eta {{eta}})"
    ))
    .unwrap_or_else(|_| ProgressStyle::default_bar())
    .progress_chars("=> ");
    b.set_style(style);
    b
}
