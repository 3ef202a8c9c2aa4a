//! Progress on stderr for long runs. On a terminal, indicatif's bar; anywhere else (a log, CI,
//! a notebook), where a bar draws nothing, a plain line at a steady interval, e.g.
//! `[00:01:10] axial strain 0.00310 of 0.05 (6 %), q 7.100 MPa`, so a 13-minute run is not
//! silent. The interval is `DEM_PROGRESS_SECONDS` (default 10 s); `-q/--quiet` silences both.
//! An embedder (the Python package) can take the lines with [`set_sink`] instead of stderr.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

const SCALE: f64 = 1e6;

/// The environment variable that sets the interval of the plain lines, in seconds.
pub const INTERVAL_ENV: &str = "DEM_PROGRESS_SECONDS";

/// The interval of the plain lines when [`INTERVAL_ENV`] is unset or not a positive number.
pub const DEFAULT_INTERVAL_S: f64 = 10.0;

static QUIET: AtomicBool = AtomicBool::new(false);

/// Where plain lines go instead of stderr.
pub type Sink = Arc<dyn Fn(&str) + Send + Sync>;

static SINK: Mutex<Option<Sink>> = Mutex::new(None);

/// Silences all progress (bars and lines) from now on, or turns it back on (`-q/--quiet`).
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::SeqCst);
}

/// Sends the plain lines to `sink` (always lines, never a bar: the embedder's stream is not
/// the terminal), or back to stderr with `None`.
pub fn set_sink(sink: Option<Sink>) {
    *SINK.lock().unwrap_or_else(|p| p.into_inner()) = sink;
}

fn sink() -> Option<Sink> {
    SINK.lock().unwrap_or_else(|p| p.into_inner()).clone()
}

/// The interval of the plain lines: [`INTERVAL_ENV`] if it is a positive number of seconds,
/// else [`DEFAULT_INTERVAL_S`] (a malformed variable must not stop a 13-minute run).
pub fn interval() -> Duration {
    std::env::var(INTERVAL_ENV)
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s > 0.0 && *s < 1e9)
        .map(Duration::from_secs_f64)
        .unwrap_or(Duration::from_secs_f64(DEFAULT_INTERVAL_S))
}

/// A line saying where a long command stands ("start model: error 0.0312 on 2 tests", a stage
/// begun): on stderr, or to the embedder's sink, and nothing when quiet, as the progress lines
/// go, so that `-q` silences a command's progress whole and a notebook gets it too.
pub fn note(line: &str) {
    if QUIET.load(Ordering::SeqCst) {
        return;
    }
    match sink() {
        Some(f) => f(line),
        None => eprintln!("{line}"),
    }
}

/// A run's progress: a bar on a terminal, plain lines elsewhere, or nothing when quiet.
pub struct Progress(Inner);

enum Inner {
    Hidden,
    Bar(ProgressBar),
    Lines(Lines),
}

/// What a progress counts: a quantity up to `max`, or `n` whole items.
enum Kind {
    Amount(f64),
    Items(usize),
}

struct State {
    pos: f64,
    msg: String,
    done: bool,
}

struct Shared {
    kind: Kind,
    what: String,
    started: Instant,
    state: Mutex<State>,
    wake: Condvar,
}

/// The plain lines: a thread that prints the latest state every interval, so lines come at a
/// steady rate whether the run reports often (every output point) or rarely (a whole
/// comparison run per item).
struct Lines {
    shared: Arc<Shared>,
    ticker: Mutex<Option<JoinHandle<()>>>,
}

impl Shared {
    fn line(&self, st: &State) -> String {
        let t = self.started.elapsed().as_secs();
        let clock = format!("[{:02}:{:02}:{:02}]", t / 3600, t / 60 % 60, t % 60);
        let (done, of, frac) = match self.kind {
            Kind::Amount(max) => {
                // As many decimals as three significant digits of the maximum need.
                let decimals = if max > 0.0 {
                    (3.0 - max.log10().floor()).clamp(0.0, 12.0) as usize
                } else {
                    3
                };
                (
                    format!("{:.*}", decimals, st.pos),
                    format!("{max}"),
                    st.pos / max,
                )
            }
            Kind::Items(n) => (format!("{}", st.pos), format!("{n}"), st.pos / n as f64),
        };
        let pct = if frac.is_finite() {
            format!(" ({:.0} %)", (frac * 100.0).clamp(0.0, 100.0))
        } else {
            String::new()
        };
        let msg = if st.msg.is_empty() {
            String::new()
        } else {
            format!(", {}", st.msg)
        };
        format!("{clock} {} {done} of {of}{pct}{msg}", self.what)
    }
}

impl Lines {
    fn start(kind: Kind, what: &str) -> Self {
        let shared = Arc::new(Shared {
            kind,
            what: what.to_string(),
            started: Instant::now(),
            state: Mutex::new(State {
                pos: 0.0,
                msg: String::new(),
                done: false,
            }),
            wake: Condvar::new(),
        });
        let every = interval();
        let s = Arc::clone(&shared);
        let ticker = std::thread::spawn(move || {
            let out = sink();
            let mut k = 1u32;
            let mut st = s.state.lock().unwrap_or_else(|p| p.into_inner());
            loop {
                // Deadlines from the start, not from the last line, so the interval does not drift.
                let due = s.started + every * k;
                let now = Instant::now();
                if !st.done && now < due {
                    st = s
                        .wake
                        .wait_timeout(st, due - now)
                        .unwrap_or_else(|p| p.into_inner())
                        .0;
                    continue;
                }
                if st.done {
                    return;
                }
                let line = s.line(&st);
                drop(st);
                match &out {
                    Some(f) => f(&line),
                    None => eprintln!("{line}"),
                }
                k += 1;
                st = s.state.lock().unwrap_or_else(|p| p.into_inner());
            }
        });
        Lines {
            shared,
            ticker: Mutex::new(Some(ticker)),
        }
    }

    fn set(&self, f: impl FnOnce(&mut State)) {
        f(&mut self.shared.state.lock().unwrap_or_else(|p| p.into_inner()));
    }

    fn stop(&self) {
        self.set(|st| st.done = true);
        self.shared.wake.notify_all();
        let handle = self.ticker.lock().unwrap_or_else(|p| p.into_inner()).take();
        if let Some(h) = handle {
            let _ = h.join();
        }
    }
}

impl Drop for Lines {
    // A run that fails or is interrupted drops its progress without finishing it.
    fn drop(&mut self) {
        self.stop();
    }
}

impl Progress {
    fn new(kind: Kind, what: &str, bar: impl FnOnce() -> ProgressBar) -> Self {
        if QUIET.load(Ordering::SeqCst) {
            Progress(Inner::Hidden)
        } else if sink().is_none() && std::io::stderr().is_terminal() {
            Progress(Inner::Bar(bar()))
        } else {
            Progress(Inner::Lines(Lines::start(kind, what)))
        }
    }

    /// Advances a counter by `n` items (safe from several threads).
    pub fn inc(&self, n: u64) {
        match &self.0 {
            Inner::Hidden => {}
            Inner::Bar(b) => b.inc(n),
            Inner::Lines(l) => l.set(|st| st.pos += n as f64),
        }
    }

    /// Ends the progress: clears the bar, stops the lines.
    pub fn finish_and_clear(&self) {
        match &self.0 {
            Inner::Hidden => {}
            Inner::Bar(b) => b.finish_and_clear(),
            Inner::Lines(l) => l.stop(),
        }
    }
}

/// A bar running from 0 to `max` (in the run's own unit, e.g. axial strain).
pub fn bar(max: f64, what: &str) -> Progress {
    Progress::new(Kind::Amount(max), what, || {
        let b =
            ProgressBar::with_draw_target(Some((max * SCALE) as u64), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {what} {{msg}} (eta {{eta}})"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
        b.set_style(style);
        b
    })
}

/// Moves the bar to `value` with a message.
pub fn update(b: &Progress, value: f64, msg: &str) {
    match &b.0 {
        Inner::Hidden => {}
        Inner::Bar(b) => {
            b.set_position((value.max(0.0) * SCALE) as u64);
            b.set_message(msg.to_string());
        }
        Inner::Lines(l) => l.set(|st| {
            st.pos = value.max(0.0);
            if st.msg != msg {
                st.msg = msg.to_string();
            }
        }),
    }
}

/// A bar counting `n` items done (whole runs of a comparison), safe to advance from threads.
pub fn counter(n: usize, what: &str) -> Progress {
    Progress::new(Kind::Items(n), what, || {
        let b = ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {what} (eta {{eta}})"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
        b.set_style(style);
        b
    })
}
