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
use paradyn_record::csv::TableRow;
use paradyn_record::mcap::foxglove::{self, Log, LogLevel};
use paradyn_record::mcap::{ns_from_secs, schema_from_example, ChannelId, McapRecorder};
use paradyn_record::plot::PlotSpec;
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::setup::{read_flight_inputs, total_mass_kg, Config, FlightInputs};
use crate::{Loaded, RunContext, Scenario, SimError};

/// The drop scenario.
pub struct DropScenario;

/// Config section `drop`: the coupled phase of `flight.fidelity = "hybrid"` and `"fsi"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DropParams {
    /// `hybrid` hands over to the table model once the canopy's drag coefficient (on the
    /// airspeed of O) is statistically steady: its means over the last two windows of this
    /// length, both after the peak line force, differ by at most `handoff_tolerance` of it.
    /// Default 0.2 s.
    pub handoff_window_s: f64,
    /// See `handoff_window_s`. Default 0.03 (the flexible canopy's drag fluctuates by about
    /// 15 % from step to step).
    pub handoff_tolerance: f64,
    /// `hybrid`: the longest coupled phase, s; the table model takes over then, steady or
    /// not (`handoff_steady = false` in the summary). Default 3.
    pub max_coupled_s: f64,
}

impl Default for DropParams {
    fn default() -> Self {
        Self {
            handoff_window_s: 0.2,
            handoff_tolerance: 0.03,
            max_coupled_s: 3.0,
        }
    }
}

impl DropParams {
    /// Check every key; errors name `drop.<key>`.
    pub fn validate(&self) -> Result<(), InputError> {
        use paradyn_core::error::check;
        let w = |e: InputError| e.within("drop");
        check::in_range("handoff_window_s", self.handoff_window_s, 1e-3, 10.0).map_err(w)?;
        check::in_range("handoff_tolerance", self.handoff_tolerance, 0.0, 1.0).map_err(w)?;
        check::in_range("max_coupled_s", self.max_coupled_s, 1e-3, 600.0).map_err(w)?;
        Ok(())
    }
}

paradyn_record::table_row! {
    /// One row of `trajectory.csv` and one `/flight/state` + `/flight/aero` pair.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Row {
        pub t_s: f64,
        pub x_m: f64,
        pub y_m: f64,
        pub z_m: f64,
        pub vx_mps: f64,
        pub vy_mps: f64,
        pub vz_mps: f64,
        pub parachute_roll_deg: f64,
        pub parachute_pitch_deg: f64,
        pub parachute_yaw_deg: f64,
        pub payload_roll_deg: f64,
        pub payload_pitch_deg: f64,
        pub payload_yaw_deg: f64,
        pub parachute_p_rad_s: f64,
        pub parachute_q_rad_s: f64,
        pub parachute_r_rad_s: f64,
        pub payload_p_rad_s: f64,
        pub payload_q_rad_s: f64,
        pub payload_r_rad_s: f64,
        pub alpha_parachute_deg: f64,
        pub alpha_payload_deg: f64,
        pub airspeed_mps: f64,
        pub line_force_n: f64,
        pub canopy_force_n: f64,
        pub payload_force_n: f64,
        pub canopy_cd: f64,
        pub canopy_cm: f64,
        pub inflation: f64,
    }
}

/// `/flight/state`: plain numbers for Foxglove's Plot panel.
#[derive(Debug, Clone, Copy, Default, Serialize)]
struct StateMsg {
    t_s: f64,
    position_m: [f64; 3],
    velocity_mps: [f64; 3],
    altitude_m: f64,
    parachute_euler_deg: [f64; 3],
    payload_euler_deg: [f64; 3],
    parachute_rate_rad_s: [f64; 3],
    payload_rate_rad_s: [f64; 3],
    payload_spin_rev_s: f64,
}

/// `/flight/aero`.
#[derive(Debug, Clone, Copy, Default, Serialize)]
struct AeroMsg {
    t_s: f64,
    alpha_parachute_deg: f64,
    alpha_payload_deg: f64,
    airspeed_parachute_mps: f64,
    airspeed_payload_mps: f64,
    canopy_cd: f64,
    canopy_cm: f64,
    payload_cx: f64,
    payload_cy: f64,
    payload_cm: f64,
    force_parachute_n: [f64; 3],
    moment_parachute_nm: [f64; 3],
    force_payload_n: [f64; 3],
    moment_payload_nm: [f64; 3],
    line_force_n: f64,
    inflation: f64,
}

fn deg3(e: paradyn_core::EulerAngles) -> [f64; 3] {
    [
        e.roll.to_degrees(),
        e.pitch.to_degrees(),
        e.yaw.to_degrees(),
    ]
}

/// The MCAP channels of a flight record.
pub struct FlightChannels {
    state: ChannelId,
    aero: ChannelId,
    tf: ChannelId,
    log: ChannelId,
    scene: crate::scene::SceneChannels,
}

impl FlightChannels {
    /// Register the flight channels (with the 3D scene of `geometry`) and store the
    /// resolved config.
    pub fn open(
        rec: &mut McapRecorder,
        config_toml: &str,
        geometry: crate::scene::SceneGeometry,
    ) -> Result<Self, SimError> {
        let out = |e: paradyn_record::Error| SimError::Output(e.to_string());
        rec.config_toml(config_toml).map_err(out)?;
        let state_schema =
            schema_from_example("paradyn.FlightState", &StateMsg::default()).map_err(out)?;
        let aero_schema =
            schema_from_example("paradyn.FlightAero", &AeroMsg::default()).map_err(out)?;
        Ok(Self {
            state: rec
                .add_channel("/flight/state", "paradyn.FlightState", &state_schema)
                .map_err(out)?,
            aero: rec
                .add_channel("/flight/aero", "paradyn.FlightAero", &aero_schema)
                .map_err(out)?,
            tf: rec
                .add_foxglove_channel("/tf", foxglove::FRAME_TRANSFORM)
                .map_err(out)?,
            log: rec
                .add_foxglove_channel("/log", foxglove::LOG)
                .map_err(out)?,
            scene: crate::scene::SceneChannels::open(rec, geometry).map_err(out)?,
        })
    }

    /// Record one flight sample; returns the CSV row.
    pub fn write(&self, rec: &mut McapRecorder, s: &Sample) -> Result<Row, paradyn_record::Error> {
        let row = row_of(s);
        let ns = ns_from_secs(s.t);
        let st = s.state;
        let d = s.diagnostics;
        let qp = st.q_parachute();
        let qb = st.q_payload();
        let r = st.position();
        let v = st.velocity();
        rec.write(
            self.state,
            ns,
            &StateMsg {
                t_s: s.t,
                position_m: r.into(),
                velocity_mps: v.into(),
                altitude_m: r.z,
                parachute_euler_deg: deg3(euler_from_quat(&qp)),
                payload_euler_deg: deg3(euler_from_quat(&qb)),
                parachute_rate_rad_s: st.omega_parachute().into(),
                payload_rate_rad_s: st.omega_payload().into(),
                payload_spin_rev_s: d.payload_spin_rad_s / std::f64::consts::TAU,
            },
        )?;
        rec.write(
            self.aero,
            ns,
            &AeroMsg {
                t_s: s.t,
                alpha_parachute_deg: d.alpha_parachute_rad.to_degrees(),
                alpha_payload_deg: d.alpha_payload_rad.to_degrees(),
                airspeed_parachute_mps: d.airspeed_parachute_mps,
                airspeed_payload_mps: d.airspeed_payload_mps,
                canopy_cd: d.coeffs_parachute[0],
                canopy_cm: d.coeffs_parachute[1],
                payload_cx: d.coeffs_payload[0],
                payload_cy: d.coeffs_payload[1],
                payload_cm: d.coeffs_payload[2],
                force_parachute_n: d.force_parachute_n,
                moment_parachute_nm: d.moment_parachute_nm,
                force_payload_n: d.force_payload_n,
                moment_payload_nm: d.moment_payload_nm,
                line_force_n: d.line_force_n,
                inflation: d.inflation,
            },
        )?;
        for tf in self.scene.frames(rec.stamp(s.t), &r, &qp, &qb) {
            rec.write(self.tf, ns, &tf)?;
        }
        self.scene.write(rec, s.t, &r, &qb)?;
        Ok(row)
    }

    /// The `/log` channel.
    pub fn log_channel(&self) -> ChannelId {
        self.log
    }

    /// Write a `/log` message.
    pub fn log(&self, rec: &mut McapRecorder, t: f64, level: LogLevel, msg: &str) {
        let _ = rec.write(
            self.log,
            ns_from_secs(t),
            &Log::new(rec.stamp(t), level, "paradyn", msg),
        );
    }
}

/// The CSV/plot row of a sample.
pub fn row_of(s: &Sample) -> Row {
    let st = s.state;
    let d = s.diagnostics;
    let r = st.position();
    let v = st.velocity();
    let ep = euler_from_quat(&st.q_parachute());
    let eb = euler_from_quat(&st.q_payload());
    let wp = st.omega_parachute();
    let wb = st.omega_payload();
    let norm = |f: [f64; 3]| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
    Row {
        t_s: s.t,
        x_m: r.x,
        y_m: r.y,
        z_m: r.z,
        vx_mps: v.x,
        vy_mps: v.y,
        vz_mps: v.z,
        parachute_roll_deg: ep.roll.to_degrees(),
        parachute_pitch_deg: ep.pitch.to_degrees(),
        parachute_yaw_deg: ep.yaw.to_degrees(),
        payload_roll_deg: eb.roll.to_degrees(),
        payload_pitch_deg: eb.pitch.to_degrees(),
        payload_yaw_deg: eb.yaw.to_degrees(),
        parachute_p_rad_s: wp.x,
        parachute_q_rad_s: wp.y,
        parachute_r_rad_s: wp.z,
        payload_p_rad_s: wb.x,
        payload_q_rad_s: wb.y,
        payload_r_rad_s: wb.z,
        alpha_parachute_deg: d.alpha_parachute_rad.to_degrees(),
        alpha_payload_deg: d.alpha_payload_rad.to_degrees(),
        airspeed_mps: d.airspeed_parachute_mps,
        line_force_n: d.line_force_n,
        canopy_force_n: norm(d.force_parachute_n),
        payload_force_n: norm(d.force_payload_n),
        canopy_cd: d.coeffs_parachute[0],
        canopy_cm: d.coeffs_parachute[1],
        inflation: d.inflation,
    }
}

/// An angle series in (-180, 180] deg broken (a NaN point) where it wraps, so a spinning
/// body's roll is drawn as a sawtooth inside the axes instead of lines across them.
fn wrapped(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(points.len());
    for (i, &(t, a)) in points.iter().enumerate() {
        if i > 0 && (a - points[i - 1].1).abs() > 180.0 {
            out.push((t, f64::NAN));
        }
        out.push((t, a));
    }
    out
}

/// Most points of the trajectory line in `trajectory.kml`.
const KML_TRACK_POINTS: usize = 2000;

/// `trajectory.kml` (Google Earth): the path of the joint O as a 3D line (absolute heights:
/// ellipsoidal, which Google Earth takes as above mean sea level, tens of metres off the
/// geoid), the release and the landing point.
fn write_trajectory_kml(
    ctx: &RunContext,
    rows: &[Row],
    origin: &paradyn_planning::GeodeticOrigin,
) -> Result<(), SimError> {
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        return Ok(());
    };
    let at = |r: &Row| {
        let (lat, lon, h) = origin.enu_to_geodetic([r.x_m, r.y_m, r.z_m]);
        serde_json::json!([lon, lat, h])
    };
    let step = rows.len().div_ceil(KML_TRACK_POINTS).max(1);
    let mut line: Vec<serde_json::Value> = rows.iter().step_by(step).map(at).collect();
    if (rows.len() - 1) % step != 0 {
        line.push(at(last));
    }
    let point = |kind: &str, r: &Row| {
        serde_json::json!({"type": "Feature", "properties": {"kind": kind, "t_s": r.t_s},
            "geometry": {"type": "Point", "coordinates": at(r)}})
    };
    let fc = serde_json::json!({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"kind": "path"},
         "geometry": {"type": "LineString", "coordinates": line}},
        point("release", first),
        point("landing", last),
    ]});
    paradyn_record::kml::write_geojson_as_kml(ctx.path("trajectory.kml"), "paradyn drop", &fc)
        .map_err(|e| SimError::Output(e.to_string()))
}

/// Write `trajectory.csv`, the plots of a flight and, with `output.geodetic_origin`,
/// `trajectory.kml`.
pub fn write_flight_tables(
    ctx: &RunContext,
    rows: &[Row],
    output: &crate::setup::OutputParams,
) -> Result<(), SimError> {
    let out = |e: paradyn_record::Error| SimError::Output(e.to_string());
    let table: Vec<Vec<f64>> = rows.iter().map(TableRow::cells).collect();
    paradyn_record::csv::write_table(ctx.path("trajectory.csv"), Row::COLUMNS, &table)
        .map_err(out)?;
    if let Some(o) = &output.geodetic_origin {
        write_trajectory_kml(ctx, rows, o)?;
    }
    if !output.plots || rows.len() < 2 {
        return Ok(());
    }
    for p in flight_plots(rows) {
        p.render(&ctx.out_dir).map_err(out)?;
    }
    Ok(())
}

/// The plots of a flight (the paper's Figs. 14-16 and 19-20, and the line force).
pub fn flight_plots(rows: &[Row]) -> Vec<PlotSpec> {
    let pts = |f: &dyn Fn(&Row) -> f64| rows.iter().map(|r| (r.t_s, f(r))).collect::<Vec<_>>();
    let plot =
        |file: &str, title: &str, y_label: &str, series: Vec<(&str, Vec<(f64, f64)>)>| PlotSpec {
            file: file.into(),
            title: title.into(),
            x_label: "time [s]".into(),
            y_label: y_label.into(),
            series: series.into_iter().map(|(n, p)| (n.into(), p)).collect(),
        };
    let mut plots = vec![
        plot(
            "altitude.png",
            "Altitude of joint O",
            "altitude [m]",
            vec![("altitude", pts(&|r| r.z_m))],
        ),
        plot(
            "vertical_velocity.png",
            "Vertical velocity of joint O (positive down)",
            "descent velocity [m/s]",
            vec![("descent velocity", pts(&|r| -r.vz_mps))],
        ),
        plot(
            "lateral_displacement.png",
            "Lateral displacement of joint O",
            "displacement [m]",
            vec![
                ("east", pts(&|r| r.x_m)),
                ("north", pts(&|r| r.y_m)),
                ("horizontal distance", pts(&|r| r.x_m.hypot(r.y_m))),
            ],
        ),
    ];
    for (body, file, pitch, yaw, roll) in [
        (
            "parachute",
            "euler_parachute.png",
            pts(&|r| r.parachute_pitch_deg),
            pts(&|r| r.parachute_yaw_deg),
            wrapped(pts(&|r| r.parachute_roll_deg)),
        ),
        (
            "payload",
            "euler_payload.png",
            pts(&|r| r.payload_pitch_deg),
            pts(&|r| r.payload_yaw_deg),
            wrapped(pts(&|r| r.payload_roll_deg)),
        ),
    ] {
        plots.push(plot(
            file,
            &format!("Euler angles of the {body} (descent frame, Z-Y-X)"),
            "angle [deg]",
            vec![("pitch", pitch), ("yaw", yaw), ("roll", roll)],
        ));
    }
    plots.push(plot(
        "line_force.png",
        "Suspension line force (total)",
        "force [N]",
        vec![("line force", pts(&|r| r.line_force_n))],
    ));
    plots
}

/// The summary of a flight outcome (keys documented in docs/outputs.md).
pub fn flight_summary(
    inputs: &FlightInputs,
    outcome: &Outcome,
    wall_time_s: f64,
) -> serde_json::Value {
    json!({
        "stop_reason": outcome.reason,
        "landed": outcome.landed,
        "landing_time_s": outcome.landing_time_s,
        "landing_position_m": outcome.landing_position_m,
        "steady_descent_velocity_mps": outcome.steady_descent_velocity_mps,
        "total_mass_kg": total_mass_kg(inputs),
        "payload_mass_kg": inputs.payload.mass_kg,
        "parachute_mass_kg": inputs.body.mass_kg,
        "reference_area_m2": inputs.body.reference_area_m2,
        "max_line_load_n": outcome.max_line_force_n,
        "max_line_load_time_s": outcome.max_line_force_time_s,
        "line_stretch_time_s": outcome.line_stretch_time_s,
        "release_altitude_m": inputs.flight.release_altitude_m(),
        "deployment": outcome.deployment,
        "steps": outcome.steps,
        "rejected_steps": outcome.rejected_steps,
        "rhs_evaluations": outcome.rhs_evaluations,
        "wall_time_s": wall_time_s,
    })
}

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

/// Create a drop's `run.mcap` on the clock of `output.release_time_utc` (else the record
/// being resumed's, else the wall clock now).
fn create_flight_record(
    ctx: &RunContext,
    output: &crate::setup::OutputParams,
    resumed: Option<&ResumedRecord>,
) -> Result<McapRecorder, SimError> {
    let out = |e: paradyn_record::Error| SimError::Output(e.to_string());
    let epoch_s = match output.release_time_s()? {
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
    let mut rec = McapRecorder::create(ctx.path("run.mcap")).map_err(out)?;
    rec.set_epoch(epoch_s).map_err(out)?;
    Ok(rec)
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

/// The landing verdict in the summary.
fn add_landing_check(summary: &mut serde_json::Value, check: &LandingCheck) {
    if let serde_json::Value::Object(m) = summary {
        m.insert("landing_status".into(), json!(check.status.name()));
        m.insert(
            "landing_canopy_alpha_deg".into(),
            json!(check.canopy_alpha_deg),
        );
        m.insert(
            "equilibrium_descent_velocity_mps".into(),
            json!(check.equilibrium_descent_mps),
        );
    }
}

impl Scenario for DropScenario {
    type Config = Config;
    type Prepared = FlightInputs;

    fn prepare(loaded: &Loaded<Config>) -> Result<FlightInputs, InputError> {
        read_flight_inputs(loaded)
    }

    fn run(
        inputs: FlightInputs,
        loaded: &Loaded<Config>,
        ctx: &RunContext,
    ) -> Result<serde_json::Value, SimError> {
        if loaded.config.flight.fidelity != Fidelity::Table {
            return run_fsi_drop(inputs, loaded, ctx);
        }
        let start = Instant::now();
        let out = |e: paradyn_record::Error| SimError::Output(e.to_string());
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
        let mut rec = create_flight_record(ctx, &loaded.config.output, moved.as_ref())?;
        let geometry = crate::scene::SceneGeometry::of(&loaded.config, &inputs);
        let ch = FlightChannels::open(&mut rec, &loaded.resolved_toml, geometry)?;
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
                for w in model.loads.warnings() {
                    ch.log(&mut rec, 0.0, LogLevel::Warning, &w);
                    eprintln!("warning: {w}");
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
            return Err(out(e));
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
        let mut summary = flight_summary(&inputs, &outcome, wall);
        let check = classify(&outcome, &model, &LandingBounds::default());
        add_landing_check(&mut summary, &check);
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
        rec.finish().map_err(out)?;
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

    fn describe(s: &serde_json::Value) -> String {
        let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
        let pos = s["landing_position_m"].as_array().map(|a| {
            format!(
                "[{:.1}, {:.1}]",
                a[0].as_f64().unwrap_or(f64::NAN),
                a[1].as_f64().unwrap_or(f64::NAN)
            )
        });
        format!(
            "landed after {:.2} s at {} m (east, north)\nsteady descent velocity {:.2} m/s, max line load {:.0} N, total mass {:.1} kg\n{} steps in {:.3} s",
            f("landing_time_s"),
            pos.unwrap_or_else(|| "-".into()),
            f("steady_descent_velocity_mps"),
            f("max_line_load_n"),
            f("total_mass_kg"),
            s["steps"],
            f("wall_time_s"),
        )
    }
}

mod coupled;
use coupled::run_fsi_drop;

#[cfg(test)]
mod tests {
    use super::*;

    /// Every plot of a still-air drop has at least three distinct tick labels on each axis
    /// (issue 15: the parachute's Euler angles and the lateral displacement, round-off about
    /// zero, had every tick reading "0.0" / "-0.0"; the payload's spin ran outside the axes).
    #[test]
    fn the_plots_of_a_symmetric_drop_are_not_degenerate() {
        let (model, mut flight) = paradyn_flight::default_model();
        flight.initial.altitude_m = 200.0;
        let mut rows = Vec::new();
        paradyn_flight::simulate(&model, &flight, |s| {
            rows.push(row_of(s));
            paradyn_flight::Control::Continue
        });
        let lateral = rows.iter().map(|r| r.x_m.abs()).fold(0.0, f64::max);
        assert!(lateral < 1e-6, "a symmetric drop: {lateral}");
        let plots = flight_plots(&rows);
        assert_eq!(plots.len(), 6);
        for p in &plots {
            let (x, y) = p.ticks();
            for (axis, t) in [("x", &x), ("y", &y)] {
                let distinct: std::collections::BTreeSet<&String> = t.iter().collect();
                assert!(
                    t.len() >= 3 && distinct.len() == t.len(),
                    "{}: {axis} ticks {t:?}",
                    p.file
                );
                assert!(t
                    .iter()
                    .all(|l| !l.starts_with("-0") || l.parse::<f64>() != Ok(0.0)));
            }
        }
    }

    /// Regression: `trajectory.csv` came out with its columns sorted by name (through a
    /// `serde_json::Map`), `t_s` at column 22; they follow the row's fields, as
    /// docs/outputs.md lists them.
    #[test]
    fn trajectory_columns_are_not_sorted_by_name() {
        assert_eq!(
            Row::COLUMNS[..7],
            ["t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"]
        );
        assert_eq!(Row::COLUMNS.last(), Some(&"inflation"));
        let r = Row {
            t_s: 1.5,
            z_m: 7.0,
            inflation: 0.25,
            ..Row::default()
        };
        let c = r.cells();
        assert_eq!((c[0], c[3], c[c.len() - 1]), (1.5, 7.0, 0.25));
        assert_eq!(c.len(), Row::COLUMNS.len());
    }

    /// Regression: the payload's spin (its roll) was drawn with lines across the whole axis
    /// at every wrap from +180 to -180 deg.
    #[test]
    fn a_wrapping_angle_is_broken_at_the_wrap() {
        let p = vec![(0.0, 170.0), (1.0, 179.0), (2.0, -172.0), (3.0, -160.0)];
        let w = wrapped(p);
        assert_eq!(w.len(), 5);
        assert!(w[2].1.is_nan() && w[2].0 == 2.0);
        assert_eq!((w[1].1, w[3].1), (179.0, -172.0));
        // A series that does not wrap is unchanged.
        let q = vec![(0.0, -10.0), (1.0, 10.0), (2.0, 120.0)];
        assert_eq!(wrapped(q.clone()), q);
    }
}
