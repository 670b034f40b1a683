//! The `paradyn` command line: parses arguments, loads and validates the configuration, creates
//! the run directory, runs a scenario from `paradyn-sim` and maps failures to exit codes
//! (0 ok, 2 bad input, 3 diverged, 130 interrupted, 1 other).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use paradyn_sim::{config, ConfigSource, Progress, RunContext, Scenario, SimError};

#[derive(Parser)]
#[command(name = "paradyn", version, about = "Parachute-payload airdrop simulator", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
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

#[derive(Subcommand)]
enum Command {
    /// Table-driven 9DOF drop from release to landing (the main job).
    Drop(Common),
    /// Canopy inflation from the folded cone, fully coupled (canopy FEM, fluid, penalty).
    Inflate(Common),
    /// Canopy drag and moment coefficients against angle of attack from coupled runs.
    Coeffs(Common),
    /// Fluid-only verification problem (Riemann, blast, vortex, uniform stream).
    Fluid(Common),
    /// Generate the DGB canopy meshes (reference, inflated, folded) as VTK and Gmsh.
    Mesh(Common),
    /// Trim, 5DOF and 9DOF eigen-analysis, and gust response.
    Stability(Common),
    /// Computed air release point: where to release so the nominal drop lands on a target.
    Carp(Common),
    /// Monte Carlo landing dispersion (CEP, sigma ellipses).
    Dispersion(Common),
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

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let code = match cli.command {
        Command::Drop(c) => run_scenario::<paradyn_sim::drop::DropScenario>("drop", &c),
        Command::Inflate(c) => {
            run_scenario::<paradyn_sim::inflate_cmd::InflateScenario>("inflate", &c)
        }
        Command::Coeffs(c) => run_scenario::<paradyn_sim::coeffs_cmd::CoeffsScenario>("coeffs", &c),
        Command::Fluid(c) => run_scenario::<paradyn_sim::fluid_cmd::FluidScenario>("fluid", &c),
        Command::Mesh(c) => run_scenario::<paradyn_sim::mesh_cmd::MeshScenario>("mesh", &c),
        Command::Stability(c) => {
            run_scenario::<paradyn_sim::stability_cmd::StabilityScenario>("stability", &c)
        }
        Command::Carp(c) => run_scenario::<paradyn_sim::planning_cmd::CarpScenario>("carp", &c),
        Command::Dispersion(c) => {
            run_scenario::<paradyn_sim::planning_cmd::DispersionScenario>("dispersion", &c)
        }
        Command::Inspect {
            file,
            topic,
            csv,
            lenient,
        } => inspect(&file, topic.as_deref(), csv, lenient),
        Command::Resume {
            dir,
            quiet,
            threads,
            stop_after,
        } => resume(&dir, quiet, threads, stop_after),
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
fn check_stop_after(command: &str, stop_after: Option<f64>) -> Result<(), u8> {
    let Some(t) = stop_after else { return Ok(()) };
    if !paradyn_sim::checkpoint::RESUMABLE.contains(&command) {
        eprintln!(
            "error: --stop-after: `{command}` does not write checkpoints (resumable: {})",
            paradyn_sim::checkpoint::RESUMABLE.join(", ")
        );
        return Err(2);
    }
    if !(t.is_finite() && t >= 0.0) {
        eprintln!("error: --stop-after: must be a time >= 0 s, got {t}");
        return Err(2);
    }
    Ok(())
}

/// Load and validate the config, read the scenario's inputs; `Err(exit code)` on bad input.
fn load_and_prepare<S: Scenario>(
    src: &ConfigSource,
) -> Result<(paradyn_sim::Loaded<S::Config>, S::Prepared), u8> {
    let loaded = config::load::<S::Config>(src).map_err(|e| input_error(&e))?;
    let prepared = S::prepare(&loaded).map_err(|e| input_error(&e))?;
    Ok((loaded, prepared))
}

fn run_scenario<S: Scenario>(command: &str, c: &Common) -> u8 {
    if let Err(code) = set_threads(c.threads).and_then(|()| check_stop_after(command, c.stop_after))
    {
        return code;
    }
    let src = ConfigSource {
        file: c.config.clone(),
        sets: c.sets.clone(),
    };
    let (loaded, prepared) = match load_and_prepare::<S>(&src) {
        Ok(x) => x,
        Err(code) => return code,
    };
    if c.stop_after.is_some() && !S::checkpoints(&loaded.config) {
        eprintln!("error: --stop-after: this `{command}` configuration writes no checkpoints");
        return 2;
    }
    let out_dir = c.out.clone().unwrap_or_else(|| default_out_dir(command));
    let _lock = match open_out_dir(&out_dir, c.force) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: --out {}: {e}", out_dir.display());
            return 2;
        }
    };
    if let Err(e) = std::fs::write(out_dir.join("config.toml"), &loaded.resolved_toml) {
        eprintln!(
            "error: cannot write {}: {e}",
            out_dir.join("config.toml").display()
        );
        return 1;
    }
    execute::<S>(
        command,
        prepared,
        &loaded,
        &out_dir,
        c.quiet,
        c.stop_after,
        None,
    )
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
    let _lock = match lock_run_dir(dir) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {}: {e}", dir.display());
            return 2;
        }
    };
    let env = match paradyn_sim::checkpoint::read(dir, &text) {
        Ok(env) => env,
        Err(e) => return input_error(&e),
    };
    if let Err(code) = check_stop_after(&env.command, stop_after) {
        return code;
    }
    match env.command.as_str() {
        "drop" => resume_as::<paradyn_sim::drop::DropScenario>("drop", dir, env, quiet, stop_after),
        other => {
            eprintln!("error: a checkpoint of `{other}`, which does not resume");
            2
        }
    }
}

fn resume_as<S: Scenario>(
    command: &str,
    dir: &Path,
    env: paradyn_sim::checkpoint::Envelope,
    quiet: bool,
    stop_after: Option<f64>,
) -> u8 {
    let src = ConfigSource {
        file: Some(dir.join("config.toml")),
        sets: Vec::new(),
    };
    let (loaded, prepared) = match load_and_prepare::<S>(&src) {
        Ok(x) => x,
        Err(code) => return code,
    };
    execute::<S>(
        command,
        prepared,
        &loaded,
        dir,
        quiet,
        stop_after,
        Some(Arc::new(env)),
    )
}

/// Run a prepared scenario into `out_dir` (created and locked) with the SIGINT / SIGTERM /
/// SIGHUP flag and a progress bar, print its summary and map the outcome to the exit code.
fn execute<S: Scenario>(
    command: &str,
    prepared: S::Prepared,
    loaded: &paradyn_sim::Loaded<S::Config>,
    out_dir: &Path,
    quiet: bool,
    stop_after_s: Option<f64>,
    resume: Option<Arc<paradyn_sim::checkpoint::Envelope>>,
) -> u8 {
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second Ctrl-C while finalising is ignored: outputs must be complete.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let show = !quiet && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let progress: Arc<dyn Progress> = if show {
        Arc::new(Bar(Mutex::new(None)))
    } else {
        Arc::new(paradyn_sim::context::Silent)
    };
    let ctx = RunContext {
        out_dir: out_dir.to_path_buf(),
        interrupt,
        progress: progress.clone(),
        stop_after_s,
        resume,
    };
    let result = S::run(prepared, loaded, &ctx).and_then(|summary| {
        paradyn_sim::api::write_report(out_dir, command, &summary, &loaded.resolved_toml)?;
        Ok(summary)
    });
    progress.finish();
    match result {
        Ok(summary) => {
            if !quiet {
                println!("{}", S::describe(&summary));
                println!("outputs: {}", out_dir.display());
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
                println!("{s}");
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
