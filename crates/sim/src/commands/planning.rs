//! `paradyn carp` (computed air release point) and `paradyn dispersion` (Monte Carlo landing
//! scatter), on the table-driven 9DOF model.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use paradyn_core::InputError;
use paradyn_flight::{simulate, Control};
use paradyn_planning::{
    classify, failure_message, run_dispersion_planned, solve_carp, DropCase, LandingStatus,
    PlanningError, RunRecord,
};
use paradyn_record::mcap::foxglove::LogLevel;
use paradyn_record::mcap::{ns_from_secs, schema_for_numbers, ChannelId, McapRecorder};
use paradyn_record::plot::{scatter_plot, Ellipse, ScatterPlot, Series};
use serde::Serialize;
use serde_json::json;

use crate::flight_out::{write_flight_tables, FlightChannels};
use crate::params::Config;
use crate::recorder::{self, RunLog};
use crate::setup::read_flight_inputs;
use crate::{Loaded, RunContext, Scenario, SimError};

/// `status` codes of `/dispersion/landing`.
const STATUS_CODES: [LandingStatus; 6] = [
    LandingStatus::Landed,
    LandingStatus::Inverted,
    LandingStatus::DescentRateOutOfBand,
    LandingStatus::Diverged,
    LandingStatus::MaxTime,
    LandingStatus::Stopped,
];

fn planning_error(e: PlanningError) -> SimError {
    match e {
        PlanningError::Input(e) => SimError::Input(e),
        PlanningError::Interrupted => SimError::Interrupted,
        e @ PlanningError::Diverged { .. } => SimError::Diverged(e.to_string()),
        other => SimError::Failed(other.to_string()),
    }
}

/// Finalise the record and the summary of a failed planning run, and map the error.
fn fail(ctx: &RunContext, mut rec: McapRecorder, log: ChannelId, e: PlanningError) -> SimError {
    let msg = e.to_string();
    RunLog::shared(log, "paradyn.planning").write(&mut rec, 0.0, LogLevel::Error, &msg);
    if let Err(e) = rec.finish() {
        return e.into();
    }
    if let Err(e) = ctx.write_json("summary.json", &json!({ "error": msg })) {
        return e;
    }
    planning_error(e)
}

/// `summary.json` of `paradyn carp` (docs/outputs.md).
#[derive(Debug, Clone, Serialize)]
pub struct CarpRunSummary {
    /// The release point and its drift.
    #[serde(flatten)]
    pub carp: paradyn_planning::CarpSummary,
    /// Where the recorded flight from the release point landed, m (east, north).
    pub recorded_flight_landing_m: Option<[f64; 2]>,
    /// Its landing verdict.
    pub recorded_flight_status: &'static str,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Why the recorded flight failed, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// `summary.json` of `paradyn dispersion` (docs/outputs.md).
#[derive(Debug, Clone, Serialize)]
pub struct DispersionRunSummary {
    /// The landing statistics.
    #[serde(flatten)]
    pub dispersion: paradyn_planning::DispersionSummary,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Worker threads.
    pub threads: usize,
}

/// The CARP scenario.
pub struct CarpScenario;

impl Scenario for CarpScenario {
    const NAME: &'static str = "carp";
    const ABOUT: &'static str =
        "Computed air release point: where to release so the nominal drop lands on a target.";
    type Summary = CarpRunSummary;
    type Config = Config;
    type Prepared = DropCase;

    fn prepare(loaded: &Loaded<Config>) -> Result<DropCase, InputError> {
        let case = read_flight_inputs(loaded)?;
        loaded.config.carp.validate()?;
        Ok(case)
    }

    fn run(
        case: DropCase,
        loaded: &Loaded<Config>,
        ctx: &RunContext,
    ) -> Result<CarpRunSummary, SimError> {
        let start = Instant::now();
        let params = &loaded.config.carp;
        ctx.progress.start("carp", params.max_iterations as f64);
        let progress = |n: usize| ctx.progress.update(n as f64, &format!("{n} flights"));
        let mut rec = recorder::create(ctx, &loaded.resolved_toml, None)?;
        let geometry = crate::scene::SceneGeometry::of(&loaded.config, &case);
        let ch = FlightChannels::open(&mut rec, geometry)?;
        let report = match solve_carp(&case, params, &progress, &ctx.interrupt) {
            Ok(r) => r,
            Err(e) => return Err(fail(ctx, rec, ch.log_channel(), e)),
        };
        // Fly the solution once more with the configured flight settings and record it.
        let flown = case.with_release(
            [
                report.release_point_m[0],
                report.release_point_m[1],
                report.release_altitude_m,
            ],
            report.release_velocity_mps,
        );
        let model = flown.model();
        let mut rows = Vec::new();
        let mut werr = None;
        let outcome = simulate(&model, &flown.flight, |s| {
            match ch.write(&mut rec, s) {
                Ok(r) => rows.push(r),
                Err(e) => {
                    werr = Some(e);
                    return Control::Stop;
                }
            }
            if ctx.interrupted() {
                Control::Stop
            } else {
                Control::Continue
            }
        });
        if let Some(e) = werr {
            return Err(e.into());
        }
        let msg = format!(
            "release point [{:.2}, {:.2}] m, miss {:.3} m after {} iterations",
            report.release_point_m[0], report.release_point_m[1], report.miss_m, report.iterations
        );
        ch.log(&mut rec, 0.0, LogLevel::Info, &msg);
        // The recorded flight (the configured integrator) must land physically too.
        let check = classify(&outcome, &model, &params.landing);
        let failure = (!ctx.interrupted() && check.status != LandingStatus::Landed).then(|| {
            format!(
                "the recorded flight from the CARP did not land physically: {}",
                check.reason(&outcome)
            )
        });
        if let Some(f) = &failure {
            ch.log(&mut rec, outcome.final_state.t, LogLevel::Error, f);
        }
        rec.finish()?;
        write_flight_tables(ctx, &rows, &loaded.config.output)?;
        ctx.write_json("carp.json", &report)?;
        let summary = CarpRunSummary {
            carp: report.summary(),
            recorded_flight_landing_m: outcome.landing_position_m,
            recorded_flight_status: check.status.name(),
            wall_time_s: start.elapsed().as_secs_f64(),
            error: failure.clone(),
        };
        ctx.write_json("summary.json", &summary)?;
        if ctx.interrupted() {
            return Err(SimError::Interrupted);
        }
        if let Some(f) = failure {
            return Err(SimError::Failed(f));
        }
        Ok(summary)
    }

    fn describe(s: &CarpRunSummary) -> String {
        let c = &s.carp;
        format!(
            "release at [{:.1}, {:.1}] m (east, north), {:.0} m altitude, to land on [{:.1}, {:.1}] m\ndrift {:.1} m towards {:.0} deg over {:.1} s; miss {:.3} m after {} iterations (converged: {})",
            c.release_east_m,
            c.release_north_m,
            c.release_altitude_m,
            c.target_east_m,
            c.target_north_m,
            c.drift_distance_m,
            c.drift_bearing_deg,
            c.descent_time_s,
            c.miss_m,
            c.iterations,
            c.converged,
        )
    }
}

/// The Monte Carlo dispersion scenario.
pub struct DispersionScenario;

impl Scenario for DispersionScenario {
    const NAME: &'static str = "dispersion";
    const ABOUT: &'static str = "Monte Carlo landing dispersion (CEP, sigma ellipses).";
    type Summary = DispersionRunSummary;
    type Config = Config;
    type Prepared = DropCase;

    fn prepare(loaded: &Loaded<Config>) -> Result<DropCase, InputError> {
        let case = read_flight_inputs(loaded)?;
        loaded.config.dispersion.validate_for(&case)?;
        Ok(case)
    }

    fn run(
        case: DropCase,
        loaded: &Loaded<Config>,
        ctx: &RunContext,
    ) -> Result<DispersionRunSummary, SimError> {
        let start = Instant::now();
        let params = &loaded.config.dispersion;
        ctx.progress.start("runs", params.runs as f64);
        let done = AtomicUsize::new(0);
        let progress = |_n: usize| {
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if n % 16 == 0 || n == params.runs {
                ctx.progress
                    .update(n as f64, &format!("{n}/{} drops", params.runs));
            }
        };
        let mut rec = recorder::create(ctx, &loaded.resolved_toml, None)?;
        let log = RunLog::open(&mut rec, "paradyn.dispersion")?;
        let report = match run_dispersion_planned(
            &case,
            params,
            &loaded.config.carp,
            &progress,
            &ctx.interrupt,
        ) {
            Ok(r) => r,
            Err(e) => return Err(fail(ctx, rec, log.channel(), e)),
        };
        // Every failed run at WARNING, with its reason and inputs.
        for r in report.records.iter().filter(|r| r.status.is_failure()) {
            log.write(
                &mut rec,
                r.end_time_s,
                LogLevel::Warning,
                &failure_message(r),
            );
        }
        // One message per run on /dispersion/landing, stamped with its end time; `status` is
        // the index in STATUS_CODES (0 landed).
        let fields = [
            "index",
            "status",
            "landing_east_m",
            "landing_north_m",
            "landing_time_s",
            "canopy_alpha_deg",
            "descent_rate_mps",
            "end_time_s",
        ];
        let ch = rec.add_channel(
            "/dispersion/landing",
            "paradyn.Landing",
            &schema_for_numbers("paradyn.Landing", &fields),
        )?;
        let mut csv = String::from(RunRecord::CSV_HEADER);
        csv.push('\n');
        let mut pts = Vec::new();
        for r in &report.records {
            csv.push_str(&r.csv_fields().join(","));
            csv.push('\n');
            if r.status == LandingStatus::Stopped {
                continue;
            }
            if let (true, Some(p)) = (r.status.is_landed(), r.landing_m) {
                pts.push((p[0], p[1]));
            }
            let code = STATUS_CODES
                .iter()
                .position(|s| *s == r.status)
                .unwrap_or(STATUS_CODES.len());
            // Absent figures are left out (the schema's fields are optional numbers).
            let mut m = serde_json::Map::new();
            m.insert("index".into(), json!(r.index));
            m.insert("status".into(), json!(code));
            m.insert("end_time_s".into(), json!(r.end_time_s));
            let optional = [
                ("landing_east_m", r.landing_m.map(|p| p[0])),
                ("landing_north_m", r.landing_m.map(|p| p[1])),
                ("landing_time_s", r.landing_time_s),
                ("canopy_alpha_deg", r.canopy_alpha_deg),
                ("descent_rate_mps", r.descent_rate_mps),
            ];
            for (k, v) in optional {
                if let Some(v) = v.filter(|v| v.is_finite()) {
                    m.insert(k.into(), json!(v));
                }
            }
            rec.write(
                ch,
                ns_from_secs(r.end_time_s),
                &serde_json::Value::Object(m),
            )?;
        }
        paradyn_record::rundir::write_atomic(&ctx.path("landings.csv"), csv.as_bytes())?;
        let msg = format!(
            "{} of {} runs landed; failed: {} inverted, {} out of the descent-rate band, {} \
             diverged, {} at max time ({:.2} % of the completed runs; at most {:.2} % allowed)",
            report.runs_landed,
            report.runs,
            report.runs_inverted,
            report.runs_descent_rate_out_of_band,
            report.runs_diverged,
            report.runs_max_time,
            100.0 * report.failed_fraction,
            100.0 * params.max_failed_fraction
        );
        let level = if report.too_many_failures {
            LogLevel::Error
        } else if report.runs_failed > 0 {
            LogLevel::Warning
        } else {
            LogLevel::Info
        };
        log.write(&mut rec, 0.0, level, &msg);
        rec.finish()?;
        if let Some(g) = &report.geojson {
            ctx.write_json("landings.geojson", g)?;
            paradyn_record::kml::write_geojson_as_kml(
                ctx.path("landings.kml"),
                "paradyn dispersion: landings, mean, target, 1-2-3 sigma ellipses",
                g,
            )?;
        }
        if loaded.config.output.plots && !pts.is_empty() {
            let labels: Vec<String> = report
                .stats
                .iter()
                .flat_map(|s| s.ellipses.iter())
                .map(|e| format!("{} sigma", e.sigma))
                .collect();
            let mut ellipses: Vec<Ellipse> = report
                .stats
                .iter()
                .flat_map(|s| s.ellipses.iter())
                .zip(labels.iter())
                .map(|(e, l)| Ellipse {
                    label: l,
                    center: (e.center_m[0], e.center_m[1]),
                    semi_axes: (e.semi_major_m, e.semi_minor_m),
                    angle_rad: e.angle_from_east_deg.to_radians(),
                })
                .collect();
            // The circular error probables about the mean landing point.
            let ceps: Vec<(String, f64, [f64; 2])> = report
                .stats
                .iter()
                .flat_map(|s| [("CEP50", s.cep50_m), ("CEP90", s.cep90_m)].map(|c| (c, s.mean_m)))
                .map(|((n, r), m)| (format!("{n} {r:.0} m"), r, m))
                .collect();
            ellipses.extend(ceps.iter().map(|(l, r, m)| Ellipse {
                label: l,
                center: (m[0], m[1]),
                semi_axes: (*r, *r),
                angle_rad: 0.0,
            }));
            let release = report.carp_release_m.unwrap_or(report.nominal_release_m);
            let release_pt = [(release[0], release[1])];
            let series = [
                Series {
                    name: "landing points",
                    points: &pts,
                },
                Series {
                    name: "release point",
                    points: &release_pt,
                },
            ];
            scatter_plot(
                ctx.path("landings.png"),
                &ScatterPlot {
                    title: &format!("Landing dispersion, {} runs", report.runs_landed),
                    x_label: "east [m]",
                    y_label: "north [m]",
                    points: &series,
                    ellipses: &ellipses,
                    polylines: &[],
                    target: report.target_m.map(|t| (t[0], t[1])),
                    equal_aspect: true,
                    size: paradyn_record::plot::DEFAULT_SIZE,
                },
            )?;
        }
        let summary = DispersionRunSummary {
            dispersion: report.summary(),
            wall_time_s: start.elapsed().as_secs_f64(),
            threads: rayon::current_num_threads(),
        };
        ctx.write_json("summary.json", &summary)?;
        if report.interrupted {
            return Err(SimError::Interrupted);
        }
        if report.too_many_failures {
            return Err(SimError::Failed(format!(
                "too many runs failed (dispersion.max_failed_fraction): {msg}"
            )));
        }
        Ok(summary)
    }

    fn describe(s: &DispersionRunSummary) -> String {
        let d = &s.dispersion;
        let f = |x: Option<f64>| x.unwrap_or(f64::NAN);
        format!(
            "{} runs ({} landed, {} failed): mean landing [{:.1}, {:.1}] m, CEP50 {:.2} m, CEP90 {:.2} m, in {:.2} s",
            d.runs,
            d.runs_landed,
            d.runs_failed,
            f(d.mean_east_m),
            f(d.mean_north_m),
            f(d.cep50_m),
            f(d.cep90_m),
            s.wall_time_s,
        )
    }
}
