//! The record of a table-driven flight, shared by `drop`, `carp` and `dispersion`: the
//! `trajectory.csv` row, the MCAP flight channels, the plots, `trajectory.kml` and the
//! summary of an outcome.

use paradyn_core::euler_from_quat;
use paradyn_flight::{DeploymentReport, Outcome, Sample, StopReason};
use paradyn_record::csv::TableRow;
use paradyn_record::mcap::foxglove::{self, LogLevel};
use paradyn_record::mcap::{ns_from_secs, schema_from_example, ChannelId, McapRecorder};
use paradyn_record::plot::PlotSpec;
use serde::{Deserialize, Serialize};

use crate::params::OutputParams;
use crate::recorder::RunLog;
use crate::setup::{total_mass_kg, FlightInputs};
use crate::{RunContext, SimError};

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
    log: RunLog,
    scene: crate::scene::SceneChannels,
}

impl FlightChannels {
    /// Register the flight channels (with the 3D scene of `geometry`) in a record made by
    /// [`crate::recorder::create`].
    pub fn open(
        rec: &mut McapRecorder,
        geometry: crate::scene::SceneGeometry,
    ) -> Result<Self, SimError> {
        let state_schema = schema_from_example("paradyn.FlightState", &StateMsg::default())?;
        let aero_schema = schema_from_example("paradyn.FlightAero", &AeroMsg::default())?;
        Ok(Self {
            state: rec.add_channel("/flight/state", "paradyn.FlightState", &state_schema)?,
            aero: rec.add_channel("/flight/aero", "paradyn.FlightAero", &aero_schema)?,
            tf: rec.add_foxglove_channel("/tf", foxglove::FRAME_TRANSFORM)?,
            log: RunLog::open(rec, "paradyn")?,
            scene: crate::scene::SceneChannels::open(rec, geometry)?,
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
        self.log.channel()
    }

    /// Write a `/log` message.
    pub fn log(&self, rec: &mut McapRecorder, t: f64, level: LogLevel, msg: &str) {
        self.log.write(rec, t, level, msg);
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
    output: &OutputParams,
) -> Result<(), SimError> {
    let table: Vec<Vec<f64>> = rows.iter().map(TableRow::cells).collect();
    paradyn_record::csv::write_table(ctx.path("trajectory.csv"), Row::COLUMNS, &table)?;
    if let Some(o) = &output.geodetic_origin {
        write_trajectory_kml(ctx, rows, o)?;
    }
    if !output.plots || rows.len() < 2 {
        return Ok(());
    }
    for p in flight_plots(rows) {
        p.render(&ctx.out_dir)?;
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

/// The figures of a flight outcome in `summary.json` (docs/outputs.md).
#[derive(Debug, Clone, Serialize)]
pub struct FlightSummary {
    /// Why the flight ended.
    pub stop_reason: StopReason,
    /// It landed.
    pub landed: bool,
    /// Landing time, s.
    pub landing_time_s: Option<f64>,
    /// Landing position of O, m (east, north).
    pub landing_position_m: Option<[f64; 2]>,
    /// Mean descent rate over the last 50 m, m/s.
    pub steady_descent_velocity_mps: Option<f64>,
    /// Payload, canopy and lines, kg.
    pub total_mass_kg: f64,
    /// Payload mass, kg.
    pub payload_mass_kg: f64,
    /// Canopy and lines, kg.
    pub parachute_mass_kg: f64,
    /// Nominal area S0, m^2.
    pub reference_area_m2: f64,
    /// Largest line force, N.
    pub max_line_load_n: f64,
    /// Its time, s.
    pub max_line_load_time_s: f64,
    /// Line stretch, s.
    pub line_stretch_time_s: Option<f64>,
    /// Release altitude, m.
    pub release_altitude_m: f64,
    /// The release and deployment phase, when the run started from `flight.release`.
    pub deployment: Option<DeploymentReport>,
    /// Accepted integrator steps.
    pub steps: u64,
    /// Rejected integrator steps.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Wall time, s.
    pub wall_time_s: f64,
}

impl FlightSummary {
    /// The summary of `outcome`, a flight of `inputs`.
    pub fn of(inputs: &FlightInputs, outcome: &Outcome, wall_time_s: f64) -> Self {
        Self {
            stop_reason: outcome.reason,
            landed: outcome.landed,
            landing_time_s: outcome.landing_time_s,
            landing_position_m: outcome.landing_position_m,
            steady_descent_velocity_mps: outcome.steady_descent_velocity_mps,
            total_mass_kg: total_mass_kg(inputs),
            payload_mass_kg: inputs.payload.mass_kg,
            parachute_mass_kg: inputs.body.mass_kg,
            reference_area_m2: inputs.body.reference_area_m2,
            max_line_load_n: outcome.max_line_force_n,
            max_line_load_time_s: outcome.max_line_force_time_s,
            line_stretch_time_s: outcome.line_stretch_time_s,
            release_altitude_m: inputs.flight.release_altitude_m(),
            deployment: outcome.deployment,
            steps: outcome.steps,
            rejected_steps: outcome.rejected_steps,
            rhs_evaluations: outcome.rhs_evaluations,
            wall_time_s,
        }
    }
}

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
