//! `paradyn stability`: trim, static and dynamic stability (linear 5DOF model and the full
//! 9DOF Jacobian), and the response to lateral gusts (the paper's sec. 5.5, Figs. 17-20).
//! The analysis runs in `prepare` (it is pure computation), so a configuration without a trim
//! is bad input (exit 2) and leaves no output directory.

use paradyn_core::InputError;
use paradyn_flight::TableLoads;
use paradyn_record::csv::{Cell, CsvWriter};
use paradyn_record::mcap::foxglove::LogLevel;
use paradyn_record::mcap::{ns_from_secs, schema_for_numbers};
use paradyn_record::plot::{line_plot, Series};
use paradyn_stability::{GustSeries, StabilityError, StabilityReport};
use serde::Serialize;
use serde_json::json;

use crate::params::Config;
use crate::recorder::{self, RunLog};
use crate::setup::read_flight_inputs;
use crate::{Loaded, RunContext, Scenario, SimError};

/// The stability scenario.
pub struct StabilityScenario;

/// The finished analysis, or the reason it failed (not an input error).
pub struct StabilityRun {
    result: Result<StabilityReport, StabilityError>,
    wall_time_s: f64,
}

const COLUMNS: [&str; 13] = [
    "gust_mps",
    "model",
    "t_s",
    "wind_mps",
    "payload_pitch_deg",
    "payload_yaw_deg",
    "payload_roll_deviation_deg",
    "payload_tilt_deg",
    "parachute_roll_deg",
    "parachute_pitch_deg",
    "parachute_yaw_deg",
    "scanning_distance_m",
    "joint_lateral_m",
];

fn row(s: &GustSeries, i: usize) -> [f64; 11] {
    [
        s.t_s[i],
        s.wind_mps[i],
        s.payload_pitch_deg[i],
        s.payload_yaw_deg[i],
        s.payload_roll_deviation_deg[i],
        s.payload_tilt_deg[i],
        s.parachute_roll_deg[i],
        s.parachute_pitch_deg[i],
        s.parachute_yaw_deg[i],
        s.scanning_distance_m[i].unwrap_or(f64::NAN),
        s.joint_lateral_m[i],
    ]
}

fn label(a: f64) -> String {
    format!("{a}").replace('.', "p").replace('-', "m")
}

fn pts(s: &GustSeries, f: impl Fn(&GustSeries, usize) -> f64) -> Vec<(f64, f64)> {
    (0..s.t_s.len())
        .map(|i| (s.t_s[i], f(s, i)))
        .filter(|p| p.1.is_finite())
        .collect()
}

/// `summary.json` of `paradyn stability` (docs/outputs.md).
#[derive(Debug, Clone, Serialize)]
pub struct StabilityRunSummary {
    /// The analysis' figures.
    #[serde(flatten)]
    pub analysis: paradyn_stability::Summary,
    /// Tilt of the parachute at trim, deg.
    pub trim_parachute_tilt_deg: f64,
    /// Tilt of the payload at trim, deg.
    pub trim_payload_tilt_deg: f64,
    /// Altitude of the trim, m.
    pub trim_altitude_m: f64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Gust amplitudes, m/s.
    pub gust_amplitudes_mps: Vec<f64>,
    /// Peak payload pitch of the nonlinear response to each gust, deg.
    pub gust_peak_pitch_nonlinear_deg: Vec<f64>,
    /// Largest relative pitch difference of the linear 9DOF response to each gust.
    pub gust_pitch_difference_9dof_rel: Vec<f64>,
}

impl Scenario for StabilityScenario {
    const NAME: &'static str = "stability";
    const ABOUT: &'static str = "Trim, 5DOF and 9DOF eigen-analysis, and gust response.";
    type Summary = StabilityRunSummary;
    type Config = Config;
    type Prepared = StabilityRun;

    fn prepare(loaded: &Loaded<Config>) -> Result<StabilityRun, InputError> {
        let inputs = read_flight_inputs(loaded)?;
        loaded.config.stability.validate()?;
        let loads = TableLoads::new(
            inputs.canopy_table.clone(),
            inputs.payload_table.clone(),
            &inputs.body,
            &inputs.payload,
            &inputs.flight,
        );
        let start = std::time::Instant::now();
        let result = paradyn_stability::analyse(
            &loads,
            &inputs.payload,
            &inputs.flight,
            &inputs.body,
            &loaded.config.stability,
        );
        let wall_time_s = start.elapsed().as_secs_f64();
        match result {
            Err(StabilityError::Input(e)) => Err(e),
            result => Ok(StabilityRun {
                result,
                wall_time_s,
            }),
        }
    }

    fn run(
        run: StabilityRun,
        loaded: &Loaded<Config>,
        ctx: &RunContext,
    ) -> Result<StabilityRunSummary, SimError> {
        let mut rec = recorder::create(ctx, &loaded.resolved_toml, None)?;
        let log = RunLog::open(&mut rec, "paradyn.stability")?;
        let report = match run.result {
            Ok(r) => r,
            Err(e) => {
                let msg = e.to_string();
                log.write(&mut rec, 0.0, LogLevel::Error, &msg);
                rec.finish()?;
                let summary = json!({ "error": msg, "wall_time_s": run.wall_time_s });
                ctx.write_json("summary.json", &summary)?;
                return Err(SimError::Failed(msg));
            }
        };
        // Time series: CSV, MCAP (one channel per gust and model) and plots.
        let mut csv = CsvWriter::create(ctx.path("gust_response.csv"), &COLUMNS)?;
        let fields: Vec<&str> = COLUMNS[2..].to_vec();
        let schema = schema_for_numbers("paradyn.GustResponse", &fields);
        let plots = loaded.config.output.plots;
        for g in &report.gust_responses {
            let a = g.amplitude_mps;
            for (model, s) in [
                ("nonlinear", &g.nonlinear),
                ("linear_9dof", &g.linear_9dof),
                ("linear_5dof", &g.linear_5dof),
            ] {
                let topic = format!("/stability/gust_{}mps/{model}", label(a));
                let ch = rec.add_channel(&topic, "paradyn.GustResponse", &schema)?;
                for i in 0..s.t_s.len() {
                    let r = row(s, i);
                    let mut cells = vec![Cell::Num(a), Cell::Str(model)];
                    cells.extend(r.iter().map(|&x| Cell::Num(x)));
                    csv.write_cells(&cells)?;
                    let msg: serde_json::Map<String, serde_json::Value> = fields
                        .iter()
                        .zip(r.iter())
                        .map(|(k, v)| (k.to_string(), json!(v)))
                        .collect();
                    rec.write(ch, ns_from_secs(s.t_s[i]), &msg)?;
                }
            }
            if !plots {
                continue;
            }
            let l = label(a);
            let p = |s: &GustSeries| pts(s, |s, i| s.payload_pitch_deg[i]);
            let (pn, p9, p5) = (p(&g.nonlinear), p(&g.linear_9dof), p(&g.linear_5dof));
            line_plot(
                ctx.path(&format!("gust_{l}mps_payload_pitch.png")),
                &format!("Payload pitch after a {a} m/s lateral gust (Fig. 17)"),
                "time [s]",
                "pitch [deg]",
                &[
                    Series {
                        name: "nonlinear 9DOF",
                        points: &pn,
                    },
                    Series {
                        name: "linearised 9DOF",
                        points: &p9,
                    },
                    Series {
                        name: "linear 5DOF",
                        points: &p5,
                    },
                ],
            )?;
            let sd = |s: &GustSeries| pts(s, |s, i| s.scanning_distance_m[i].unwrap_or(f64::NAN));
            let (sn, s5) = (sd(&g.nonlinear), sd(&g.linear_5dof));
            line_plot(
                ctx.path(&format!("gust_{l}mps_scanning_distance.png")),
                &format!("Scanning distance after a {a} m/s gust (Fig. 18)"),
                "time [s]",
                "scanning distance [m]",
                &[
                    Series {
                        name: "nonlinear 9DOF",
                        points: &sn,
                    },
                    Series {
                        name: "linear 5DOF",
                        points: &s5,
                    },
                ],
            )?;
            for (body, f) in [("parachute", 0usize), ("payload", 1usize)] {
                let get = |series: &GustSeries, k: usize| {
                    pts(series, |s, i| match (f, k) {
                        (0, 0) => s.parachute_roll_deg[i],
                        (0, 1) => s.parachute_pitch_deg[i],
                        (0, _) => s.parachute_yaw_deg[i],
                        (_, 0) => s.payload_roll_deviation_deg[i],
                        (_, 1) => s.payload_pitch_deg[i],
                        _ => s.payload_yaw_deg[i],
                    })
                };
                let roll = if f == 0 { "roll" } else { "roll - trim spin" };
                let names = [
                    format!("{roll} (nonlinear)"),
                    "pitch (nonlinear)".to_string(),
                    "yaw (nonlinear)".to_string(),
                    format!("{roll} (linearised)"),
                    "pitch (linearised)".to_string(),
                    "yaw (linearised)".to_string(),
                ];
                let data: Vec<Vec<(f64, f64)>> = (0..6)
                    .map(|c| get(if c < 3 { &g.nonlinear } else { &g.linear_9dof }, c % 3))
                    .collect();
                let series: Vec<Series> = names
                    .iter()
                    .zip(&data)
                    .map(|(name, points)| Series { name, points })
                    .collect();
                line_plot(
                    ctx.path(&format!("gust_{l}mps_euler_{body}.png")),
                    &format!("Euler angles of the {body}, {a} m/s gust (Figs. 19-20)"),
                    "time [s]",
                    "angle [deg]",
                    &series,
                )?;
            }
        }
        csv.finish()?;
        let sm = &report.summary;
        let (level, msg) = if sm.stable {
            (
                LogLevel::Info,
                "analysis complete: the system is stable".to_string(),
            )
        } else {
            let modes: Vec<String> = sm
                .unstable_modes
                .iter()
                .map(|m| format!("{} (growth {:.4} 1/s)", m.kind, m.growth_per_s))
                .collect();
            let gusts: Vec<String> = report
                .gust_responses
                .iter()
                .map(|g| {
                    format!(
                        "{} m/s {}{}",
                        g.amplitude_mps,
                        g.status.name(),
                        g.stop_reason
                            .as_ref()
                            .map(|r| format!(" ({r})"))
                            .unwrap_or_default()
                    )
                })
                .collect();
            (
                LogLevel::Warning,
                format!(
                    "analysis complete: the system is NOT stable; growing modes: [{}]; gust \
                     responses: [{}]",
                    modes.join(", "),
                    gusts.join(", ")
                ),
            )
        };
        log.write(&mut rec, 0.0, level, &msg);
        rec.finish()?;
        paradyn_record::rundir::write_atomic(
            &ctx.path("stability.json"),
            serde_json::to_string_pretty(&report).unwrap().as_bytes(),
        )?;
        let gusts = |f: &dyn Fn(&paradyn_stability::GustResponse) -> f64| {
            report.gust_responses.iter().map(f).collect::<Vec<_>>()
        };
        let summary = StabilityRunSummary {
            analysis: report.summary.clone(),
            trim_parachute_tilt_deg: report.trim.parachute_tilt_deg,
            trim_payload_tilt_deg: report.trim.payload_tilt_deg,
            trim_altitude_m: report.trim.altitude_m,
            wall_time_s: run.wall_time_s,
            gust_amplitudes_mps: gusts(&|g| g.amplitude_mps),
            gust_peak_pitch_nonlinear_deg: gusts(&|g| g.comparison.peak_pitch_nonlinear_deg),
            gust_pitch_difference_9dof_rel: gusts(&|g| g.comparison.max_pitch_difference_9dof_rel),
        };
        ctx.write_json("summary.json", &summary)?;
        Ok(summary)
    }

    fn describe(s: &StabilityRunSummary) -> String {
        let a = &s.analysis;
        let f = |x: Option<f64>| x.unwrap_or(f64::NAN);
        format!(
            "trim: descent {:.3} m/s, payload spin {:.3} rad/s ({:.2} rev/s); statically stable: {}; stable: {}\na_sys {:.4} 1/s (period {:.3} s, the {} mode: {:.4} 1/s linear); slowest pitch mode decay {:.4} 1/s; max eigenvalue real part {:.4} 1/s; gusts {}",
            a.trim_descent_velocity_mps,
            a.trim_roll_rate_rad_s,
            a.trim_roll_rate_rad_s / std::f64::consts::TAU,
            a.statically_stable,
            a.stable,
            f(a.a_sys_per_s),
            f(a.a_sys_period_s),
            a.a_sys_mode.as_deref().unwrap_or("-"),
            f(a.a_sys_mode_decay_per_s),
            f(a.slowest_pitch_decay_per_s),
            a.max_eigen_real_part_per_s,
            serde_json::to_string(&a.gust_status).unwrap_or_default(),
        )
    }
}
