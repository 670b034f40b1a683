//! `paradyn drop`: the table-driven 9DOF airdrop from release to landing (the main job).
//!
//! With `flight.fidelity = "hybrid"` or `"fsi"` the canopy is the coupled canopy-air model
//! from line stretch ([`crate::fsi`]): the 9DOF model flies from release to the first sample
//! after line stretch; the coupled system (canopy FEM from the folded cone placed along the
//! parachute's attitude, ALE fluid grid, the payload as the 9DOF model's rigid body
//! [`crate::fsi::RigidPayload`]) runs from that state, `hybrid` until the canopy's drag
//! coefficient is statistically steady (or `drop.max_coupled_s`), then the 9DOF table model
//! takes over from the coupled state (parachute attitude and rates from the canopy, payload
//! from its rigid body), fully inflated; `fsi` stays coupled to landing. The coupled phase is
//! in `inflation.csv`, `canopy.pvd` and `/fsi/state`, and in the trajectory.
//!
//! Outputs: `run.mcap` (`/flight/state`, `/flight/aero`, `/tf`, `/log`, config metadata),
//! `trajectory.csv`, `summary.json`, PNG plots (altitude, vertical velocity, lateral
//! displacement, Euler angles: the paper's Figs. 14-16 and 19-20).

use std::time::Instant;

use paradyn_core::{euler_from_quat, InputError, UnitQuat, Vec3};
use paradyn_flight::{
    simulate, simulate_resumed, Control, Fidelity, Integration, Outcome, RunSettings, Sample,
    StopReason,
};
use paradyn_planning::{classify, LandingBounds, LandingCheck, LandingStatus};
use paradyn_record::mcap::foxglove::LogLevel;
use paradyn_record::mcap::McapRecorder;
use serde::{Deserialize, Serialize};

use crate::flight_out::{row_of, write_flight_tables, FlightChannels, FlightSummary, Row};
use crate::params::{Config, DropParams};
use crate::setup::{read_flight_inputs, FlightInputs};
use crate::{Loaded, RunContext, Scenario, SimError};

/// The drop scenario.
pub struct DropScenario;

/// The observer of a flight run: every sample becomes a row, every `every`-th also goes to
/// MCAP; progress every 20 samples; stops on Ctrl-C, on a write error, and (when asked) at
/// the first sample after line stretch.
struct FlightObserver<'a> {
    ch: &'a FlightChannels,
    ctx: &'a RunContext,
    every: u64,
    n: u64,
    z0: f64,
    rows: Vec<Row>,
    write_error: Option<paradyn_record::Error>,
    stop_at_line_stretch: bool,
    at_line_stretch: bool,
    /// Checkpoints (`None`: none written).
    checkpoints: Option<Checkpoints<'a>>,
    /// After a hybrid drop's hand-off: the coupled phase's results, for the checkpoints.
    handed_off: Option<coupled::HandedOff>,
    /// The latest resumable sample, for the checkpoint written if the state turns
    /// non-finite.
    last_good: Option<LastGood>,
}

/// A sample's integration and the observer's counts there: the divergence checkpoint.
struct LastGood {
    integration: Integration,
    rows: usize,
    observed: u64,
    mcap_messages: u64,
    t_s: f64,
}

/// When and where a drop writes its checkpoints.
struct Checkpoints<'a> {
    /// The release phase of a coupled drop: a checkpoint says "fly again from release" (and
    /// none is periodic).
    release_only: bool,
    /// The resolved config the checkpoint belongs to.
    config_toml: &'a str,
    /// Simulated interval, s (0: only on a stop).
    every_s: f64,
    /// Simulated time of the next periodic checkpoint, s.
    next_s: f64,
    /// Pause (checkpoint and stop) at the first sample at or after this time, s.
    stop_after_s: Option<f64>,
    /// The run stopped at `stop_after_s`.
    paused: bool,
    /// A checkpoint write failed.
    error: Option<SimError>,
}

impl Checkpoints<'_> {
    /// Move the next periodic checkpoint past simulated time `t`.
    fn schedule_after(&mut self, t: f64) {
        while self.every_s > 0.0 && self.next_s <= t + 1e-9 {
            self.next_s += self.every_s;
        }
    }
}

/// What a drop's checkpoint holds (borrowed when written, owned when read: the same
/// bincode).
#[derive(Serialize)]
struct DropCheckpointRef<'a> {
    integration: Option<&'a Integration>,
    rows: &'a [Row],
    observed: u64,
    mcap_messages: u64,
    coupled: Option<&'a coupled::CoupledCheckpoint>,
    handed_off: Option<&'a coupled::HandedOff>,
}

/// A drop's checkpoint: the 9DOF integration at a sample (`None`: taken in the deployment
/// phase or a coupled drop's release phase, which a resumed run flies again from release, or
/// in the coupled phase), the trajectory rows so far, the observer's sample count and how
/// many MCAP messages the record held; a coupled drop's coupled phase (`coupled`) or, after
/// a hybrid hand-off, the coupled phase's results (`handed_off`).
#[derive(Deserialize)]
struct DropCheckpoint {
    integration: Option<Integration>,
    rows: Vec<Row>,
    observed: u64,
    mcap_messages: u64,
    coupled: Option<Box<coupled::CoupledCheckpoint>>,
    handed_off: Option<coupled::HandedOff>,
}

/// The record of a resumed run: the paused or interrupted run's record (finished,
/// `run.mcap`, or cut short by a kill, `run.mcap.partial`, flushed up to its last checkpoint)
/// moved aside to `run.mcap.resume` while a new `run.mcap` is written from its first
/// messages.
struct ResumedRecord {
    mcap: std::path::PathBuf,
    source: std::path::PathBuf,
    previous: std::path::PathBuf,
}

/// Create a drop's `run.mcap` ([`crate::recorder::create`]) on the clock of
/// `output.release_time_utc` (else the record being resumed's, else the wall clock now).
fn create_flight_record(
    ctx: &RunContext,
    loaded: &Loaded<Config>,
    resumed: Option<&ResumedRecord>,
) -> Result<McapRecorder, SimError> {
    let epoch_s = match loaded.config.output.release_time_s()? {
        Some(t) => t,
        None => match resumed {
            Some(r) => paradyn_record::mcap::inspect(&r.previous)
                .map(|s| s.epoch_ns() / 1_000_000_000)
                .unwrap_or(0),
            None => std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
        },
    };
    crate::recorder::create(ctx, &loaded.resolved_toml, Some(epoch_s))
}

impl ResumedRecord {
    fn move_aside(ctx: &RunContext) -> Result<Self, SimError> {
        let mcap = ctx.path("run.mcap");
        let source = if mcap.exists() {
            mcap.clone()
        } else {
            paradyn_record::rundir::partial_path(&mcap)
        };
        let previous = ctx.path("run.mcap.resume");
        std::fs::rename(&source, &previous).map_err(|e| {
            SimError::Output(format!("cannot move {} aside: {e}", source.display()))
        })?;
        Ok(Self {
            mcap,
            source,
            previous,
        })
    }

    /// Copy the first `n` messages of the old record into `rec` (its channels registered);
    /// on failure `rec` is dropped (finished) and the old record put back.
    fn copy(self, mut rec: McapRecorder, n: u64) -> Result<McapRecorder, SimError> {
        match rec.copy_messages(&self.previous, n) {
            Ok(()) => {
                let _ = std::fs::remove_file(&self.previous);
                Ok(rec)
            }
            Err(e) => {
                drop(rec);
                if self.source != self.mcap {
                    let _ = std::fs::remove_file(&self.mcap);
                }
                let _ = std::fs::rename(&self.previous, &self.source);
                Err(SimError::Output(format!("resume: {e}")))
            }
        }
    }
}

impl<'a> FlightObserver<'a> {
    fn new(ch: &'a FlightChannels, ctx: &'a RunContext, every: u32, z0: f64) -> Self {
        Self {
            ch,
            ctx,
            every: every as u64,
            n: 0,
            z0,
            rows: Vec::with_capacity(4096),
            write_error: None,
            stop_at_line_stretch: false,
            at_line_stretch: false,
            checkpoints: None,
            handed_off: None,
            last_good: None,
        }
    }

    /// Keep `integration` at `t_s` (the record holding `mcap_messages`) with the observer's
    /// counts as the last good state.
    fn keep_last_good(&mut self, integration: &Integration, mcap_messages: u64, t_s: f64) {
        self.last_good = Some(LastGood {
            integration: integration.clone(),
            rows: self.rows.len(),
            observed: self.n,
            mcap_messages,
            t_s,
        });
    }

    /// A run resumed from the checkpoint of `integration` (holding `mcap_messages`): until
    /// the next sample that checkpoint is the last good state.
    fn resumed_from(&mut self, integration: &Integration, mcap_messages: u64) {
        self.keep_last_good(integration, mcap_messages, integration.state.t);
    }

    /// After a non-finite stop: write the latest resumable sample (the last finite state the
    /// observer saw) as the checkpoint; its time, if there was one.
    fn write_last_good(&self) -> Result<Option<f64>, SimError> {
        let (Some(ck), Some(g)) = (&self.checkpoints, &self.last_good) else {
            return Ok(None);
        };
        let state = DropCheckpointRef {
            integration: Some(&g.integration),
            rows: &self.rows[..g.rows],
            observed: g.observed,
            mcap_messages: g.mcap_messages,
            coupled: None,
            handed_off: self.handed_off.as_ref(),
        };
        crate::checkpoint::write(self.ctx, "drop", ck.config_toml, g.t_s, &state)?;
        Ok(Some(g.t_s))
    }

    /// Write a checkpoint at sample `s` (flushing the record first, so the messages it counts
    /// are on disk even if the process is killed later).
    fn checkpoint(&mut self, rec: &mut McapRecorder, s: &Sample) -> Result<(), SimError> {
        let Some(ck) = &self.checkpoints else {
            return Ok(());
        };
        rec.flush().map_err(|e| SimError::Output(e.to_string()))?;
        let resumable = s.resume.is_some() && !ck.release_only;
        let state = DropCheckpointRef {
            integration: s.resume.filter(|_| resumable),
            rows: if resumable { &self.rows } else { &[] },
            observed: if resumable { self.n } else { 0 },
            mcap_messages: if resumable { rec.messages_written() } else { 0 },
            coupled: None,
            handed_off: self.handed_off.as_ref().filter(|_| resumable),
        };
        crate::checkpoint::write(self.ctx, "drop", ck.config_toml, s.t, &state)
    }

    /// Checkpoints due at sample `s`; `Stop` at `--stop-after` or on a failed write.
    fn checkpoints_due(&mut self, rec: &mut McapRecorder, s: &Sample) -> Control {
        let resumable = self.checkpoints.as_ref().is_some_and(|c| !c.release_only);
        if let Some(integration) = s.resume.filter(|_| resumable) {
            self.keep_last_good(integration, rec.messages_written(), s.t);
        }
        let Some(ck) = &mut self.checkpoints else {
            return Control::Continue;
        };
        // In the deployment phase (no resumable integration) the checkpoint says so and a
        // resumed run flies again from release.
        let pause = ck.stop_after_s.is_some_and(|t| s.t >= t - 1e-9);
        let periodic =
            s.resume.is_some() && !ck.release_only && ck.every_s > 0.0 && s.t >= ck.next_s - 1e-9;
        let stop = self.ctx.interrupted();
        if periodic {
            ck.schedule_after(s.t);
        }
        if pause {
            ck.paused = true;
        }
        if pause || periodic || stop {
            if let Err(e) = self.checkpoint(rec, s) {
                if let Some(ck) = &mut self.checkpoints {
                    ck.error = Some(e);
                }
                return Control::Stop;
            }
        }
        if pause {
            Control::Stop
        } else {
            Control::Continue
        }
    }

    fn observe(&mut self, rec: &mut McapRecorder, s: &Sample) -> Control {
        if self.n % self.every == 0 {
            match self.ch.write(rec, s) {
                Ok(row) => self.rows.push(row),
                Err(e) => {
                    self.write_error = Some(e);
                    return Control::Stop;
                }
            }
        } else {
            self.rows.push(row_of(s));
        }
        self.n += 1;
        if self.n % 20 == 0 {
            let z = s.state.position().z;
            self.ctx.progress.update(
                self.z0 - z,
                &format!("t = {:.1} s, altitude {:.0} m", s.t, z),
            );
        }
        if self.stop_at_line_stretch && s.state.line_stretch_time_s.is_some() {
            self.at_line_stretch = true;
            return Control::Stop;
        }
        if self.checkpoints_due(rec, s) == Control::Stop {
            return Control::Stop;
        }
        if self.ctx.interrupted() {
            Control::Stop
        } else {
            Control::Continue
        }
    }
}

/// What the message of a diverged run says of its divergence checkpoint at `t`.
fn fault_checkpoint_note(t: f64) -> String {
    format!(
        "; the state at t = {t:.4} s, before the fault, is in checkpoint.bin (`paradyn resume` continues from it)"
    )
}

/// The closing `/log` message of a flight outcome and whether the drop failed: it did not
/// land, or it reached the ground but not as a parachute does (`paradyn_planning::landing`:
/// canopy inverted, or a descent rate outside `[0.5, 2]` times the equilibrium rate).
fn stop_message(
    outcome: &Outcome,
    check: &LandingCheck,
    max_time_s: f64,
) -> (LogLevel, String, bool) {
    match outcome.reason {
        StopReason::Landed if check.status == LandingStatus::Landed => (
            LogLevel::Info,
            format!(
                "landed at t = {:.3} s",
                outcome.landing_time_s.unwrap_or(outcome.final_state.t)
            ),
            false,
        ),
        StopReason::Landed => (
            LogLevel::Error,
            format!("not a physical landing: {}", check.reason(outcome)),
            true,
        ),
        StopReason::MaxTime => (
            LogLevel::Error,
            format!(
                "did not land: still at {:.1} m at flight.max_time_s = {max_time_s} s",
                outcome.final_state.y[2]
            ),
            true,
        ),
        StopReason::Stopped => (
            LogLevel::Warning,
            "interrupted by the user".to_string(),
            false,
        ),
        StopReason::NonFinite { t_s } => {
            // What had grown: the last finite state and the largest line force so far.
            let f = &outcome.final_state;
            (
                LogLevel::Error,
                format!(
                    "state became non-finite after t = {t_s:.6} s; last finite state: altitude \
                     {:.1} m, joint speed {:.3e} m/s, parachute rate {:.3e} rad/s, payload rate \
                     {:.3e} rad/s; largest line force {:.3e} N at t = {:.3} s",
                    f.y[2],
                    f.velocity().norm(),
                    f.omega_parachute().norm(),
                    f.omega_payload().norm(),
                    outcome.max_line_force_n,
                    outcome.max_line_force_time_s
                ),
                true,
            )
        }
    }
}

/// `summary.json` of `paradyn drop` (docs/outputs.md).
#[derive(Debug, Clone, Serialize)]
pub struct DropSummary {
    /// The flight's figures.
    #[serde(flatten)]
    pub flight: FlightSummary,
    /// The landing verdict ([`LandingStatus::name`]).
    pub landing_status: &'static str,
    /// The canopy's angle of attack at landing, deg.
    pub landing_canopy_alpha_deg: Option<f64>,
    /// The drag-balance descent rate at landing, m/s.
    pub equilibrium_descent_velocity_mps: f64,
    /// A coupled (`hybrid` or `fsi`) drop's figures.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub coupled: Option<coupled::CoupledSummary>,
}

impl DropSummary {
    /// The summary of a flight with its landing verdict.
    fn of(flight: FlightSummary, check: &LandingCheck) -> Self {
        Self {
            flight,
            landing_status: check.status.name(),
            landing_canopy_alpha_deg: check.canopy_alpha_deg,
            equilibrium_descent_velocity_mps: check.equilibrium_descent_mps,
            coupled: None,
        }
    }
}

impl Scenario for DropScenario {
    const NAME: &'static str = "drop";
    const ABOUT: &'static str = "Table-driven 9DOF drop from release to landing (the main job).";
    const RESUMABLE: bool = true;
    type Summary = DropSummary;
    type Config = Config;
    type Prepared = FlightInputs;

    fn prepare(loaded: &Loaded<Config>) -> Result<FlightInputs, InputError> {
        read_flight_inputs(loaded)
    }

    fn run(
        inputs: FlightInputs,
        loaded: &Loaded<Config>,
        ctx: &RunContext,
    ) -> Result<DropSummary, SimError> {
        if loaded.config.flight.fidelity != Fidelity::Table {
            return run_fsi_drop(inputs, loaded, ctx);
        }
        let start = Instant::now();
        let model = inputs.model();
        // A resumed run: the checkpoint's state (None: from release).
        let resumed = match &ctx.resume {
            Some(env) => {
                let ck: DropCheckpoint = crate::checkpoint::state(env, &ctx.out_dir)?;
                ck.integration.is_some().then_some(ck)
            }
            None => None,
        };
        let moved = match &resumed {
            Some(_) => Some(ResumedRecord::move_aside(ctx)?),
            None => None,
        };
        let mut rec = create_flight_record(ctx, loaded, moved.as_ref())?;
        let geometry = crate::scene::SceneGeometry::of(&loaded.config, &inputs);
        let ch = FlightChannels::open(&mut rec, geometry)?;
        match (&resumed, moved) {
            (Some(ck), Some(moved)) => {
                // The record up to the checkpoint, as the first run wrote it.
                rec = moved.copy(rec, ck.mcap_messages)?;
                let t = ck.integration.as_ref().map_or(0.0, |i| i.state.t);
                ch.log(
                    &mut rec,
                    t,
                    LogLevel::Info,
                    &format!("resumed from the checkpoint at t = {t:.3} s"),
                );
            }
            _ => {
                ch.log(&mut rec, 0.0, LogLevel::Info, "drop started");
                let flight = &loaded.config.flight;
                for w in model.loads.warnings() {
                    // A built-in table's notes are documented with it (the default FSI
                    // table stops at 60 deg): logged, not printed.
                    let builtin = [
                        ("flight.canopy_table", &flight.canopy_table),
                        ("flight.payload_table", &flight.payload_table),
                    ]
                    .iter()
                    .any(|(k, v)| w.starts_with(k) && v.starts_with(crate::setup::BUILTIN));
                    if builtin {
                        ch.log(&mut rec, 0.0, LogLevel::Info, &w);
                    } else {
                        ch.log(&mut rec, 0.0, LogLevel::Warning, &w);
                        eprintln!("warning: {w}");
                    }
                }
            }
        }
        let z0 = inputs.flight.release_altitude_m();
        ctx.progress.start("drop", z0);
        let mut obs = FlightObserver::new(&ch, ctx, loaded.config.output.mcap_every, z0);
        let op = &loaded.config.output;
        obs.checkpoints = Some(Checkpoints {
            release_only: false,
            config_toml: &loaded.resolved_toml,
            every_s: op.checkpoint_interval_s,
            next_s: op.checkpoint_interval_s,
            stop_after_s: ctx.stop_after_s,
            paused: false,
            error: None,
        });
        let outcome = match resumed {
            Some(ck) => {
                let integ = ck.integration.expect("resumed from the 9DOF phase");
                obs.rows = ck.rows;
                obs.n = ck.observed;
                if let Some(c) = &mut obs.checkpoints {
                    c.schedule_after(integ.state.t);
                }
                obs.resumed_from(&integ, ck.mcap_messages);
                let settings = RunSettings::from_params(&inputs.flight);
                simulate_resumed(&model, &settings, integ, |s| obs.observe(&mut rec, s))
            }
            None => simulate(&model, &inputs.flight, |s| obs.observe(&mut rec, s)),
        };
        if let Some(e) = obs.write_error.take() {
            return Err(e.into());
        }
        let fault_checkpoint_t = match outcome.reason {
            StopReason::NonFinite { .. } => obs.write_last_good()?,
            _ => None,
        };
        let (paused, ck_error) = match obs.checkpoints.take() {
            Some(c) => (c.paused, c.error),
            None => (false, None),
        };
        if let Some(e) = ck_error {
            return Err(e);
        }
        let rows = obs.rows;
        let wall = start.elapsed().as_secs_f64();
        let check = classify(&outcome, &model, &LandingBounds::default());
        let summary = DropSummary::of(FlightSummary::of(&inputs, &outcome, wall), &check);
        let (level, mut msg, failed) = stop_message(&outcome, &check, inputs.flight.max_time_s);
        if let Some(t) = fault_checkpoint_t {
            msg.push_str(&fault_checkpoint_note(t));
        }
        if paused {
            msg = format!(
                "paused at t = {:.3} s (--stop-after): continue with `paradyn resume {}`",
                outcome.final_state.t,
                ctx.out_dir.display()
            );
        }
        ch.log(&mut rec, rows.last().map_or(0.0, |r| r.t_s), level, &msg);
        rec.finish()?;
        write_flight_tables(ctx, &rows, &loaded.config.output)?;
        ctx.write_json("summary.json", &summary)?;
        if !matches!(
            outcome.reason,
            StopReason::Stopped | StopReason::NonFinite { .. }
        ) {
            crate::checkpoint::remove(ctx)?;
        }
        match outcome.reason {
            StopReason::Stopped => Err(SimError::Interrupted),
            StopReason::NonFinite { .. } => Err(SimError::Diverged(msg)),
            _ if failed => Err(SimError::Failed(msg)),
            _ => Ok(summary),
        }
    }

    /// Every drop checkpoints, at every fidelity.
    fn checkpoints(_config: &Config) -> bool {
        true
    }

    fn describe(s: &DropSummary) -> String {
        let f = &s.flight;
        let pos = f
            .landing_position_m
            .map(|a| format!("[{:.1}, {:.1}]", a[0], a[1]));
        format!(
            "landed after {:.2} s at {} m (east, north)\nsteady descent velocity {:.2} m/s, max line load {:.0} N, total mass {:.1} kg\n{} steps in {:.3} s",
            f.landing_time_s.unwrap_or(f64::NAN),
            pos.unwrap_or_else(|| "-".into()),
            f.steady_descent_velocity_mps.unwrap_or(f64::NAN),
            f.max_line_load_n,
            f.total_mass_kg,
            f.steps,
            f.wall_time_s,
        )
    }
}

mod coupled;
use coupled::run_fsi_drop;
