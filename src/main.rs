//! The `paradyn` command line: parses arguments, loads and validates the configuration, creates
//! the run directory, runs a scenario from `paradyn-sim` and maps failures to exit codes
//! (0 ok, 2 bad input, 3 diverged, 130 interrupted, 1 other).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use clap::{Args, FromArgMatches, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use paradyn_core::InputError;
use paradyn_sim::commands::{self, Command};
use paradyn_sim::scenario::Host;
use paradyn_sim::{ConfigSource, Progress, RunContext, SimError};

/// The commands the binary itself owns; every other command comes from the registry
/// ([`paradyn_sim::commands::ALL`]) with the [`Common`] options.
#[derive(Subcommand)]
enum Own {
    /// Continue an interrupted or paused run from its checkpoint, into the same outputs.
    Resume {
        /// The run directory (holding `config.toml` and `checkpoint.bin`).
        dir: PathBuf,
        /// No progress bar and no summary on the terminal.
        #[arg(long)]
        quiet: bool,
        /// Worker threads (default: all cores; at most 4 per core).
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
        /// Pause again at this simulated time (s).
        #[arg(long, value_name = "SECONDS")]
        stop_after: Option<f64>,
    },
    /// Summarise an MCAP record, or export one topic as CSV.
    Inspect {
        /// The `.mcap` file.
        file: PathBuf,
        /// Export this topic (with `--csv`).
        #[arg(long, requires = "csv")]
        topic: Option<String>,
        /// Write the topic as CSV to standard output.
        #[arg(long, requires = "topic")]
        csv: bool,
        /// Accept a damaged file (CRC mismatch): report or export what can be read, exit 0.
        #[arg(long)]
        lenient: bool,
    },
}

#[derive(Args, Clone)]
struct Common {
    /// Scenario file (TOML). Without it the built-in default (the paper's case) runs.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override a key by dotted TOML path, e.g. `payload.mass_kg=120`. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Output directory (default `runs/<command>-<UTC timestamp>`).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores; at most 4 per core).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// No progress bar and no summary on the terminal.
    #[arg(long)]
    quiet: bool,
    /// Replace a previous run in `--out` (a directory holding a run's `config.toml`);
    /// without it a non-empty `--out` is refused.
    #[arg(long)]
    force: bool,
    /// Pause at this simulated time (s): write a checkpoint and stop as Ctrl-C does (exit
    /// 130); `paradyn resume DIR` continues. Resumable commands only (drop).
    #[arg(long, value_name = "SECONDS")]
    stop_after: Option<f64>,
}

/// The command line: the registry's commands (each with [`Common`]), then [`Own`].
fn cli() -> clap::Command {
    let mut cmd = clap::Command::new("paradyn")
        .version(env!("CARGO_PKG_VERSION"))
        .subcommand_required(true)
        .arg_required_else_help(true);
    for c in commands::ALL {
        // Help lines without a final period, as clap writes the doc-comment ones.
        let about = c.about.trim_end_matches('.').to_string();
        cmd = cmd.subcommand(Common::augment_args(
            clap::Command::new(c.name).about(about),
        ));
    }
    // After `augment_subcommands`, which would take the enum's doc comment as the about.
    Own::augment_subcommands(cmd).about("Parachute-payload airdrop simulator")
}

fn main() -> ExitCode {
    let matches = match cli().try_get_matches() {
        Ok(m) => m,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let (name, sub) = matches.subcommand().expect("a subcommand is required");
    let code = if let Some(c) = commands::find(name) {
        match Common::from_arg_matches(sub) {
            Ok(common) => run_command(c, &common),
            Err(e) => {
                let _ = e.print();
                2
            }
        }
    } else {
        match Own::from_arg_matches(&matches) {
            Ok(Own::Inspect {
                file,
                topic,
                csv,
                lenient,
            }) => inspect(&file, topic.as_deref(), csv, lenient),
            Ok(Own::Resume {
                dir,
                quiet,
                threads,
                stop_after,
            }) => resume(&dir, quiet, threads, stop_after),
            Err(e) => {
                let _ = e.print();
                2
            }
        }
    };
    ExitCode::from(code)
}

/// Terminal progress: a bar on stderr when it is a terminal.
struct Bar(Mutex<Option<ProgressBar>>);

impl Progress for Bar {
    fn start(&self, label: &str, total: f64) {
        let pb = ProgressBar::new(total.max(1.0).round() as u64);
        pb.set_style(
            ProgressStyle::with_template(
                "{prefix:>8} [{bar:40}] {percent:>3}% {msg} ({elapsed}, about {eta} left)",
            )
            .unwrap()
            .progress_chars("=> "),
        );
        pb.set_prefix(label.to_string());
        *self.0.lock().unwrap() = Some(pb);
    }
    fn update(&self, done: f64, msg: &str) {
        if let Some(pb) = self.0.lock().unwrap().as_ref() {
            pb.set_position(done.max(0.0).round() as u64);
            pb.set_message(msg.to_string());
        }
    }
    fn finish(&self) {
        if let Some(pb) = self.0.lock().unwrap().take() {
            pb.finish_and_clear();
        }
    }
}

/// `--threads` may ask for at most this many worker threads per core.
const MAX_THREADS_PER_CORE: usize = 4;

/// Size the global thread pool from `--threads`; `Err(exit code)` on a bad count.
fn set_threads(threads: Option<usize>) -> Result<(), u8> {
    let Some(n) = threads else { return Ok(()) };
    // More workers than cores only adds scheduling; 100000 threads hang the machine.
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let limit = MAX_THREADS_PER_CORE * cores;
    if n == 0 || n > limit {
        eprintln!(
            "error: --threads: must be within [1, {limit}] ({MAX_THREADS_PER_CORE} per core \
             on this machine's {cores}), got {n}"
        );
        return Err(2);
    }
    if let Err(e) = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
    {
        eprintln!("error: --threads: {e}");
        return Err(2);
    }
    Ok(())
}

/// Check `--stop-after` for `command`; `Err(exit code)` when refused.
fn check_stop_after(command: &Command, stop_after: Option<f64>) -> Result<(), u8> {
    let Some(t) = stop_after else { return Ok(()) };
    if !command.resumable {
        eprintln!(
            "error: --stop-after: `{}` does not write checkpoints (resumable: {})",
            command.name,
            commands::resumable().join(", ")
        );
        return Err(2);
    }
    if !(t.is_finite() && t >= 0.0) {
        eprintln!("error: --stop-after: must be a time >= 0 s, got {t}");
        return Err(2);
    }
    Ok(())
}

/// The binary's outputs: `--out` (or `runs/<command>-<time>`) opened with [`open_out_dir`]
/// and locked, or the run directory of `paradyn resume`; the SIGINT / SIGTERM / SIGHUP flag
/// and the progress bar.
struct Terminal {
    /// Where the outputs go (`None`: the default directory of the command).
    out: Option<PathBuf>,
    /// `--force`.
    force: bool,
    /// `--quiet`.
    quiet: bool,
    /// `--stop-after`.
    stop_after_s: Option<f64>,
    /// The checkpoint a resumed run continues from (its directory is `out`, already locked).
    resume: Option<Arc<paradyn_sim::checkpoint::Envelope>>,
    /// The run directory's lock, held until the run ends.
    lock: Option<OutLock>,
    /// The output directory once opened.
    out_dir: Option<PathBuf>,
}

impl Host for Terminal {
    fn open(
        &mut self,
        command: &'static str,
        resolved_toml: &str,
        checkpoints: bool,
    ) -> Result<RunContext, SimError> {
        if self.stop_after_s.is_some() && !checkpoints {
            return Err(InputError::new(
                "--stop-after",
                format!("this `{command}` configuration writes no checkpoints"),
            )
            .into());
        }
        let out_dir = self.out.clone().unwrap_or_else(|| default_out_dir(command));
        if self.resume.is_none() {
            let lock = open_out_dir(&out_dir, self.force)
                .map_err(|e| InputError::new(format!("--out {}", out_dir.display()), e))?;
            self.lock = Some(lock);
            paradyn_sim::api::write_config(&out_dir, resolved_toml)?;
        }
        self.out_dir = Some(out_dir.clone());
        let interrupt = Arc::new(AtomicBool::new(false));
        {
            let flag = interrupt.clone();
            // A second Ctrl-C while finalising is ignored: outputs must be complete.
            let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
        }
        let show = !self.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr());
        let progress: Arc<dyn Progress> = if show {
            Arc::new(Bar(Mutex::new(None)))
        } else {
            Arc::new(paradyn_sim::context::Silent)
        };
        Ok(RunContext {
            out_dir,
            interrupt,
            progress,
            stop_after_s: self.stop_after_s,
            resume: self.resume.clone(),
        })
    }
}

/// `paradyn <command> [options]`.
fn run_command(command: &Command, c: &Common) -> u8 {
    if let Err(code) = set_threads(c.threads).and_then(|()| check_stop_after(command, c.stop_after))
    {
        return code;
    }
    let src = ConfigSource {
        file: c.config.clone(),
        sets: c.sets.clone(),
    };
    let mut host = Terminal {
        out: c.out.clone(),
        force: c.force,
        quiet: c.quiet,
        stop_after_s: c.stop_after,
        resume: None,
        lock: None,
        out_dir: None,
    };
    execute(command, &src, &mut host)
}

/// `paradyn resume DIR`: lock the run directory, read and check its checkpoint against its
/// `config.toml`, and continue the run's command from it.
fn resume(dir: &Path, quiet: bool, threads: Option<usize>, stop_after: Option<f64>) -> u8 {
    if let Err(code) = set_threads(threads) {
        return code;
    }
    let config = dir.join("config.toml");
    let text = match std::fs::read_to_string(&config) {
        Ok(t) => t,
        Err(e) => {
            eprintln!(
                "error: {}: not a paradyn run directory ({}: {e})",
                dir.display(),
                config.display()
            );
            return 2;
        }
    };
    let lock = match lock_run_dir(dir) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {}: {e}", dir.display());
            return 2;
        }
    };
    let env = match paradyn_sim::checkpoint::read(dir, &text, &commands::resumable()) {
        Ok(env) => env,
        Err(e) => return input_error(&e),
    };
    let Some(command) = commands::find(&env.command).filter(|c| c.resumable) else {
        eprintln!(
            "error: a checkpoint of `{}`, which does not resume",
            env.command
        );
        return 2;
    };
    if let Err(code) = check_stop_after(command, stop_after) {
        return code;
    }
    let src = ConfigSource {
        file: Some(config),
        sets: Vec::new(),
    };
    let mut host = Terminal {
        out: Some(dir.to_path_buf()),
        force: false,
        quiet,
        stop_after_s: stop_after,
        resume: Some(Arc::new(env)),
        lock: Some(lock),
        out_dir: None,
    };
    execute(command, &src, &mut host)
}

/// Write `text` and a newline to standard output; a reader that has closed the pipe
/// (`paradyn inspect run.mcap | head -1`) has what it wanted, so a broken pipe is not an
/// error (`println!` panics on it).
fn print_out(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{text}").and_then(|()| out.flush()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("error: standard output: {e}");
        }
    }
}

/// Launch `command` into `host`, print its summary and map the outcome to the exit code.
fn execute(command: &Command, src: &ConfigSource, host: &mut Terminal) -> u8 {
    let result = command.launch(src, host);
    let out_dir = host.out_dir.clone().unwrap_or_default();
    match result {
        Ok(done) => {
            if !host.quiet {
                print_out(&format!(
                    "{}\noutputs: {}",
                    done.description,
                    out_dir.display()
                ));
            }
            0
        }
        Err(e) => {
            match &e {
                SimError::Input(ie) => eprintln!("error: {ie}"),
                SimError::Interrupted => {
                    eprintln!("interrupted: outputs finalised in {}", out_dir.display());
                    if out_dir.join(paradyn_sim::checkpoint::FILE).is_file() {
                        eprintln!("continue with: paradyn resume {}", out_dir.display());
                    }
                }
                other => eprintln!("error: {other} (outputs in {})", out_dir.display()),
            }
            e.exit_code() as u8
        }
    }
}

/// The lock file of a run directory, removed when the run ends.
struct OutLock(PathBuf);

impl Drop for OutLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Name of the lock file a run holds in its output directory.
const LOCK_FILE: &str = ".paradyn-run.lock";

/// Open the output directory for one run (issue 13): refuse a non-empty directory unless
/// `force` and it holds a previous run (its `config.toml`), which is then removed whole;
/// check that it is writable; take its lock (a second run into the same directory is
/// refused while the first holds it).
fn open_out_dir(dir: &Path, force: bool) -> Result<OutLock, String> {
    if let Ok(entries) = std::fs::read_dir(dir) {
        let n = entries.count();
        if n > 0 {
            if dir.join(LOCK_FILE).exists() && !lock_is_stale(&dir.join(LOCK_FILE)) {
                return Err(
                    "another run is writing into it (its lock file is there; remove \
                     it if that run was killed)"
                        .into(),
                );
            }
            if !force {
                return Err(format!(
                    "holds {n} entries (a previous run?); choose a new or empty directory, \
                     or pass --force to replace a previous run"
                ));
            }
            if !dir.join("config.toml").is_file() {
                return Err("is not a paradyn run directory (no config.toml): --force \
                     replaces only a previous run"
                    .into());
            }
            std::fs::remove_dir_all(dir)
                .map_err(|e| format!("cannot remove the previous run: {e}"))?;
        }
    }
    paradyn_record::rundir::RunDir::create(dir).map_err(|e| e.to_string())?;
    lock_run_dir(dir)
}

/// A lock left by a run that no longer exists (killed outright): the lock names its process
/// id and `/proc` has no such process. A lock without a readable id (or a system without
/// `/proc`) is taken as held.
fn lock_is_stale(lock: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(lock) else {
        return false;
    };
    let Ok(pid) = text.trim().parse::<u32>() else {
        return false;
    };
    let proc = Path::new("/proc");
    pid != std::process::id() && proc.join("self").exists() && !proc.join(pid.to_string()).exists()
}

/// Take the lock of an existing run directory (writing this process's id into it); a stale
/// lock ([`lock_is_stale`]) is replaced.
fn lock_run_dir(dir: &Path) -> Result<OutLock, String> {
    use std::io::Write;
    let lock = dir.join(LOCK_FILE);
    for attempt in 0..2 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&lock)
        {
            Ok(mut f) => {
                let _ = write!(f, "{}", std::process::id());
                return Ok(OutLock(lock));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                if attempt == 0 && lock_is_stale(&lock) {
                    eprintln!(
                        "warning: {}: removing the lock of a run that no longer exists",
                        lock.display()
                    );
                    let _ = std::fs::remove_file(&lock);
                    continue;
                }
                return Err("another run is writing into it".into());
            }
            Err(e) => return Err(format!("not writable: {e}")),
        }
    }
    Err("another run is writing into it".into())
}

fn input_error(e: &paradyn_core::InputError) -> u8 {
    eprintln!("error: {e}");
    2
}

fn default_out_dir(command: &str) -> PathBuf {
    Path::new("runs").join(format!(
        "{command}-{}",
        paradyn_record::rundir::utc_timestamp(std::time::SystemTime::now())
    ))
}

/// `inspect`: a damaged file (CRC mismatch, or unreadable in a finished file) exits 2 unless
/// `lenient`, after reporting what could be read; a file cut short by a killed run is a state,
/// not an error (exit 0, with a warning on export).
fn inspect(file: &Path, topic: Option<&str>, csv: bool, lenient: bool) -> u8 {
    let name = file.display();
    match topic {
        Some(t) if csv => {
            let stdout = std::io::stdout();
            match paradyn_record::mcap::export_topic_csv_lenient(file, t, &mut stdout.lock()) {
                Ok((rows, None)) => {
                    let _ = rows;
                    0
                }
                Ok((rows, Some(why))) => {
                    let corrupt = paradyn_record::mcap::is_corrupt(&why);
                    if corrupt && !lenient {
                        eprintln!(
                            "error: {name}: {why}; the export stopped after {rows} rows \
                             (--lenient accepts them)"
                        );
                        2
                    } else if rows == 0 && !lenient {
                        eprintln!("error: {name}: {why}; no rows could be read");
                        2
                    } else {
                        eprintln!("warning: {name}: {why}; the export is partial ({rows} rows)");
                        0
                    }
                }
                // `inspect --topic T --csv | head`: the reader has what it wanted.
                Err(e) if e.is_broken_pipe() => 0,
                Err(e) => {
                    eprintln!("error: {name}: {e}");
                    2
                }
            }
        }
        _ => match paradyn_record::mcap::inspect(file) {
            Ok(s) => {
                print_out(&s.to_string());
                if s.is_corrupt() && !lenient {
                    eprintln!(
                        "error: {name}: {} (--lenient accepts what could be read)",
                        s.truncated.as_deref().unwrap_or("corrupt")
                    );
                    2
                } else {
                    0
                }
            }
            Err(e) => {
                eprintln!("error: {name}: {e}");
                2
            }
        },
    }
}
