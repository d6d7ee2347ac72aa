//! Messages and progress: tracing events go to stderr (filtered by `--quiet` / `-v`) and, once a
//! run has its output folder, to `run.log` there (always at least at info level, with UTC
//! timestamps). A progress bar is drawn on stderr only when it is a terminal; log lines are
//! printed above it without tearing it.

use std::fs::File;
use std::io::{IsTerminal, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::filter::{filter_fn, LevelFilter};
use tracing_subscriber::fmt::format::Writer;
use tracing_subscriber::fmt::{FmtContext, FormatEvent, FormatFields, MakeWriter};
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::registry::LookupSpan;
use tracing_subscriber::Layer;

/// Target of the periodic progress lines: shown on stderr only when no bar is drawn.
pub const PROGRESS: &str = "quicksand::progress";

/// Bytes of log kept before a log file is opened.
const PENDING_LIMIT: usize = 1 << 20;

static BAR: Mutex<Option<ProgressBar>> = Mutex::new(None);
static BAR_ACTIVE: AtomicBool = AtomicBool::new(false);
/// The log file, and what was logged before it was opened.
static FILE: Mutex<LogFile> = Mutex::new(LogFile {
    file: None,
    pending: Vec::new(),
});

struct LogFile {
    file: Option<File>,
    pending: Vec<u8>,
}

/// How much goes to stderr.
#[derive(Debug, Clone, Copy)]
pub struct Verbosity {
    /// `--quiet`: errors only.
    pub quiet: bool,
    /// Number of `-v`: 1 adds debug, 2 or more trace.
    pub verbose: u8,
}

impl Verbosity {
    fn stderr_level(self) -> LevelFilter {
        match (self.quiet, self.verbose) {
            (true, _) => LevelFilter::ERROR,
            (false, 0) => LevelFilter::INFO,
            (false, 1) => LevelFilter::DEBUG,
            _ => LevelFilter::TRACE,
        }
    }
    fn file_level(self) -> LevelFilter {
        self.stderr_level().max(LevelFilter::INFO)
    }
}

/// Installs the subscriber. Called once, first thing in `main`.
pub fn init(v: Verbosity) {
    let stderr_level = v.stderr_level();
    let stderr = tracing_subscriber::fmt::layer()
        .event_format(Plain)
        .with_writer(StderrWriter)
        .with_filter(filter_fn(move |m| {
            *m.level() <= stderr_level
                && !(m.target() == PROGRESS && BAR_ACTIVE.load(Ordering::Relaxed))
        }));
    let file = tracing_subscriber::fmt::layer()
        .with_ansi(false)
        .with_target(false)
        .with_writer(FileWriter)
        .with_filter(v.file_level());
    let subscriber = tracing_subscriber::registry().with(stderr).with(file);
    // Only fails if a subscriber is already installed, which main never does.
    let _ = tracing::subscriber::set_global_default(subscriber);
}

/// Starts writing the log to `path`, beginning with everything logged so far.
pub fn open_file(path: &Path) -> std::io::Result<()> {
    open_log(File::create(path)?)
}

/// As [`open_file`], appending to an existing log (a resumed run).
pub fn append_file(path: &Path) -> std::io::Result<()> {
    open_log(
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)?,
    )
}

fn open_log(mut f: File) -> std::io::Result<()> {
    let mut lf = FILE.lock().unwrap_or_else(|e| e.into_inner());
    f.write_all(&lf.pending)?;
    lf.pending.clear();
    lf.file = Some(f);
    Ok(())
}

/// Stops writing the log to a file (flushes and closes it).
pub fn close_file() {
    let mut lf = FILE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(f) = lf.file.as_mut() {
        let _ = f.flush();
    }
    lf.file = None;
}

/// `true` if a progress bar can be drawn: stderr is a terminal and not `--quiet`.
pub fn bar_possible(v: Verbosity) -> bool {
    !v.quiet && std::io::stderr().is_terminal()
}

/// Shows a progress bar over `total` steps on stderr.
pub fn start_bar(total: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{bar:40.cyan/blue} {pos}/{len} steps  {msg}  ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    *BAR.lock().unwrap_or_else(|e| e.into_inner()) = Some(bar.clone());
    BAR_ACTIVE.store(true, Ordering::Relaxed);
    bar
}

/// Shows a spinner with a message on stderr, for a phase of unknown length named `what`.
pub fn start_spinner(what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    let template = format!("{{spinner}} {what}: {{msg}}  ({{elapsed}})");
    bar.set_style(
        ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    *BAR.lock().unwrap_or_else(|e| e.into_inner()) = Some(bar.clone());
    BAR_ACTIVE.store(true, Ordering::Relaxed);
    bar
}

/// Removes the progress bar.
pub fn finish_bar() {
    BAR_ACTIVE.store(false, Ordering::Relaxed);
    if let Some(bar) = BAR.lock().unwrap_or_else(|e| e.into_inner()).take() {
        bar.finish_and_clear();
    }
}

/// stderr lines as a user reads them: `warning: ...`, `error: ...`, plain info lines.
struct Plain;

impl<S, N> FormatEvent<S, N> for Plain
where
    S: Subscriber + for<'a> LookupSpan<'a>,
    N: for<'a> FormatFields<'a> + 'static,
{
    fn format_event(
        &self,
        ctx: &FmtContext<'_, S, N>,
        mut writer: Writer<'_>,
        event: &Event<'_>,
    ) -> std::fmt::Result {
        match *event.metadata().level() {
            Level::ERROR => write!(writer, "error: ")?,
            Level::WARN => write!(writer, "warning: ")?,
            Level::DEBUG => write!(writer, "debug: ")?,
            Level::TRACE => write!(writer, "trace: ")?,
            Level::INFO => {}
        }
        ctx.field_format().format_fields(writer.by_ref(), event)?;
        writeln!(writer)
    }
}

struct StderrWriter;

impl<'a> MakeWriter<'a> for StderrWriter {
    type Writer = StderrWriter;
    fn make_writer(&'a self) -> Self::Writer {
        StderrWriter
    }
}

impl Write for StderrWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let bar = BAR.lock().unwrap_or_else(|e| e.into_inner()).clone();
        match bar {
            Some(b) => b.suspend(|| std::io::stderr().write_all(buf))?,
            None => std::io::stderr().write_all(buf)?,
        }
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        std::io::stderr().flush()
    }
}

struct FileWriter;

impl<'a> MakeWriter<'a> for FileWriter {
    type Writer = FileWriter;
    fn make_writer(&'a self) -> Self::Writer {
        FileWriter
    }
}

impl Write for FileWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let mut guard = FILE.lock().unwrap_or_else(|e| e.into_inner());
        let lf = &mut *guard;
        match lf.file.as_mut() {
            Some(f) => f.write_all(buf)?,
            // Kept for the log file a run opens later (bounded: commands that never open one
            // drop it on exit).
            None if lf.pending.len() < PENDING_LIMIT => lf.pending.extend_from_slice(buf),
            None => {}
        }
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match FILE.lock().unwrap_or_else(|e| e.into_inner()).file.as_mut() {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}
