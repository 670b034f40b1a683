//! The airdrop envelope (issue 11): passive canopy loads, Kirchhoff's energy identity, energy
//! that never grows in calm air, release from an aircraft with its snatch, strong winds.

mod common;

use common::rk4;
use paradyn_core::{UnitQuat, Vec3};
use paradyn_flight::params::{Deployment, ReleaseParams};
use paradyn_flight::{
    simulate, simulate_from, AirDensity, CanopyTable, Control, FlightParams, Model, NoLoads,
    ParachuteBody, PayloadParams, PayloadTable, State, TableLoads, WindField, WindParams,
};
use proptest::prelude::*;

/// A fully inflated state (line stretch long ago) at 500 m with the given attitudes and rates.
fn inflated(v: Vec3, qp: UnitQuat, qb: UnitQuat, wp: Vec3, wb: Vec3) -> State {
    let mut s = State::new(0.0, Vec3::new(0.0, 0.0, 500.0), v, qp, qb, wp, wb);
    s.line_stretch_time_s = Some(-100.0);
    s
}

fn energy(d: &paradyn_flight::Diagnostics) -> f64 {
    d.kinetic_energy_j + d.potential_energy_j + d.apparent_kinetic_energy_j
}

fn tumbling() -> State {
    inflated(
        Vec3::new(3.0, -2.0, -8.0),
        UnitQuat::from_scaled_axis(Vec3::new(0.6, -0.3, 0.2)),
        UnitQuat::from_scaled_axis(Vec3::new(-0.4, 0.9, 0.1)),
        Vec3::new(0.1, 0.6, -0.4),
        Vec3::new(2.0, 0.7, -0.5),
    )
}

/// Largest relative swing of body + air kinetic energy over 20 s, no loads, no gravity.
fn kirchhoff_swing(munk: bool) -> f64 {
    let mut f = FlightParams {
        gravity_mps2: 0.0,
        ..Default::default()
    };
    f.apparent_mass.munk_moment = munk;
    let mut model = Model::new(
        NoLoads,
        WindField::calm(),
        &PayloadParams::default(),
        &f,
        &ParachuteBody::paper_default(),
    );
    model.air = AirDensity::Uniform(1.1);
    let mut e = Vec::new();
    simulate_from(&model, &rk4(2e-3, 20.0, 0.1), tumbling(), |s| {
        e.push(s.diagnostics.kinetic_energy_j + s.diagnostics.apparent_kinetic_energy_j);
        Control::Continue
    });
    e.iter().map(|v| (v - e[0]).abs()).fold(0.0, f64::max) / e[0]
}

#[test]
fn kirchhoff_energy_is_conserved_with_the_munk_moment() {
    let with = kirchhoff_swing(true);
    let without = kirchhoff_swing(false);
    eprintln!("kinetic + apparent energy swing over 20 s: Munk on {with:e}, off {without:e}");
    assert!(with < 1e-6, "Kirchhoff identity broken: {with:e}");
    // The check can fail: dropping the Munk moment alone breaks it.
    assert!(without > 1e-2, "{without:e}");
}

fn canopy_csv(cd: &[f64], cl: &[f64]) -> String {
    let n = cd.len();
    let mut t = String::from("alpha_deg,cd,cl,cm_cp\n");
    for k in 0..n {
        let a = 180.0 * k as f64 / (n - 1) as f64;
        let l = if k == 0 || k == n - 1 { 0.0 } else { cl[k] };
        t.push_str(&format!("{a},{},{l},0\n", cd[k]));
    }
    t
}

/// A passive payload table from magnitudes: the body-axis force `-C_x x - C_y v_perp_hat`
/// has the power `-q S V (C_x cos(alpha) + C_y sin(alpha))`, never positive when C_x has the
/// sign of cos(alpha) (an axial force that opposes the motion, backwards too) and C_y >= 0,
/// between the nodes too (linear interpolation keeps the signs on [0, 90] and [90, 180]).
fn payload_csv(cx: &[f64], cy: &[f64]) -> String {
    let n = cx.len();
    let mut t = String::from("alpha_deg,cx,cy,cm\n");
    for k in 0..n {
        let a: f64 = 180.0 * k as f64 / (n - 1) as f64;
        let c = a.to_radians().cos();
        let x = if c.abs() < 1e-12 {
            0.0
        } else {
            cx[k].abs() * c.signum()
        };
        let y = if k == 0 || k == n - 1 {
            0.0
        } else {
            cy[k].abs()
        };
        t.push_str(&format!("{a},{x},{y},0\n"));
    }
    t
}

/// The default case with the given tables, no driving roll moment, uniform air (so that the
/// apparent mass does not change with height), calm.
fn passive_model(canopy: &str, payload: &str) -> Model<TableLoads> {
    let flight = FlightParams::default();
    let pp = PayloadParams {
        roll_moment_coefficient: 0.0,
        ..Default::default()
    };
    let body = ParachuteBody::paper_default();
    let loads = TableLoads::new(
        CanopyTable::parse_csv(canopy, "c").unwrap(),
        PayloadTable::parse_csv(payload, "p").unwrap(),
        &body,
        &pp,
        &flight,
    );
    let mut m = Model::new(loads, WindField::calm(), &pp, &flight, &body);
    m.air = AirDensity::Uniform(1.1);
    m
}

fn unit(v: [f64; 3]) -> UnitQuat {
    UnitQuat::from_scaled_axis(Vec3::from(v))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// The canopy's power `F . (V_O - w) + M_O . omega` is never positive without a couple, at
    /// any state (tumbling, inverted, fast swing) and for any drag and lift.
    #[test]
    fn canopy_power_is_never_positive_without_a_couple(
        cd in proptest::collection::vec(0.05f64..1.5, 7),
        cl in proptest::collection::vec(-0.5f64..0.5, 7),
        v in proptest::array::uniform3(-40.0f64..40.0),
        ap in proptest::array::uniform3(-3.2f64..3.2),
        ab in proptest::array::uniform3(-3.2f64..3.2),
        wp in proptest::array::uniform3(-4.0f64..4.0),
        wb in proptest::array::uniform3(-8.0f64..8.0),
    ) {
        let m = passive_model(&canopy_csv(&cd, &cl), &payload_csv(&cd, &cl));
        let s = inflated(Vec3::from(v), unit(ap), unit(ab), Vec3::from(wp), Vec3::from(wb));
        let e = m.evaluate(0.0, &s.y, s.line_stretch_time_s);
        let omega_w = s.q_parachute() * s.omega_parachute();
        let p = e.canopy.force_w.dot(&s.velocity()) + e.canopy.moment_o_w.dot(&omega_w);
        let scale = e.canopy.force_w.norm() * (s.velocity().norm() + omega_w.norm() * 20.0);
        prop_assert!(p <= 1e-12 * scale.max(1.0), "canopy power {p} W (scale {scale})");
    }

    /// In calm air after inflation, the system's energy (both bodies' kinetic energy, the air's
    /// kinetic energy, potential energy) never increases, for random attitudes, rates and
    /// passive tables (drag and lift, damping derivatives, no couples).
    #[test]
    fn energy_never_increases_in_calm_air(
        cd in proptest::collection::vec(0.1f64..1.2, 5),
        cl in proptest::collection::vec(-0.4f64..0.4, 5),
        v in proptest::array::uniform3(-15.0f64..15.0),
        ap in proptest::array::uniform3(-3.0f64..3.0),
        ab in proptest::array::uniform3(-3.0f64..3.0),
        wp in proptest::array::uniform3(-2.0f64..2.0),
        wb in proptest::array::uniform3(-3.0f64..3.0),
    ) {
        let m = passive_model(&canopy_csv(&cd, &cl), &payload_csv(&cd, &cl));
        let s = inflated(Vec3::from(v), unit(ap), unit(ab), Vec3::from(wp), Vec3::from(wb));
        let mut prev: Option<f64> = None;
        let mut worst = f64::NEG_INFINITY;
        let out = simulate_from(&m, &rk4(1e-3, 4.0, 0.02), s, |x| {
            let e = energy(x.diagnostics);
            if let Some(p) = prev {
                worst = worst.max(e - p);
            }
            prev = Some(e);
            Control::Continue
        });
        prop_assert!(out.final_state.is_finite());
        let e0 = prev.unwrap_or(1.0).abs();
        prop_assert!(worst <= 1e-9 * e0, "energy grew by {worst} J over one sample");
    }
}

fn default_parts() -> (TableLoads, PayloadParams, FlightParams, ParachuteBody) {
    paradyn_flight::default_inputs()
}

fn model_with(flight: &FlightParams, wind: &WindParams) -> Model<TableLoads> {
    let (loads, payload, _, body) = default_parts();
    Model::new(
        loads,
        WindField::new(wind, None, flight.max_time_s),
        &payload,
        flight,
        &body,
    )
}

fn vertical_descent() -> f64 {
    let f = FlightParams::default();
    let out = simulate(&model_with(&f, &WindParams::default()), &f, |_| {
        Control::Continue
    });
    out.steady_descent_velocity_mps.unwrap()
}

#[test]
fn aircraft_releases_land_with_the_vertical_steady_descent() {
    let v0 = vertical_descent();
    for (speed, how) in [
        (40.0, Deployment::StaticLine),
        (65.0, Deployment::StaticLine),
        (80.0, Deployment::StaticLine),
        (65.0, Deployment::PilotChute),
    ] {
        let f = FlightParams {
            release: Some(ReleaseParams {
                ground_speed_mps: speed,
                deployment: how,
                ..Default::default()
            }),
            ..Default::default()
        };
        let out = simulate(&model_with(&f, &WindParams::default()), &f, |_| {
            Control::Continue
        });
        assert!(out.landed, "{speed} m/s {how:?}: {:?}", out.reason);
        let v = out.steady_descent_velocity_mps.unwrap();
        let d = out.deployment.unwrap();
        let alpha = out.final_state.q_parachute() * Vec3::x();
        eprintln!(
            "release {speed} m/s {how:?}: line stretch {:.2} s, snatch {:.0} N, stream angle \
             {:.1} deg, lands {:.1} s at {:.2} m/s (vertical {v0:.2}), {:?}, canopy axis z {:.3}",
            d.line_stretch_time_s,
            d.snatch_force_n,
            d.stream_angle_deg,
            out.landing_time_s.unwrap(),
            v,
            out.landing_position_m.unwrap(),
            alpha.z
        );
        assert!((v / v0 - 1.0).abs() < 0.03, "{speed}: descent {v} vs {v0}");
        assert!(
            alpha.z < -0.9,
            "canopy not above the payload at landing: {alpha}"
        );
        if how == Deployment::PilotChute {
            // The pilot chute pulls the pack out along the relative wind.
            assert!(
                d.stream_angle_deg < 20.0,
                "canopy not streamed: {}",
                d.stream_angle_deg
            );
        }
        assert!(d.line_stretch_time_s > 0.0 && d.handover_time_s > d.line_stretch_time_s);
    }
}

#[test]
fn steady_winds_drift_with_the_wind_and_keep_the_descent_rate() {
    let f = FlightParams::default();
    let calm = simulate(&model_with(&f, &WindParams::default()), &f, |_| {
        Control::Continue
    });
    let v0 = calm.steady_descent_velocity_mps.unwrap();
    let x0 = calm.landing_position_m.unwrap()[0];
    for w in [10.0, 15.0, 20.0] {
        let wind = WindParams {
            velocity_mps: [w, 0.0, 0.0],
            ..Default::default()
        };
        let out = simulate(&model_with(&f, &wind), &f, |_| Control::Continue);
        assert!(out.landed, "{w} m/s: {:?}", out.reason);
        let v = out.steady_descent_velocity_mps.unwrap();
        let t = out.landing_time_s.unwrap();
        let drift = out.landing_position_m.unwrap()[0] - x0;
        eprintln!(
            "wind {w} m/s: descent {v:.3} m/s (calm {v0:.3}), drift {drift:.1} m vs {:.1}",
            w * t
        );
        assert!((v / v0 - 1.0).abs() < 0.03, "{w}: descent {v} vs {v0}");
        assert!(
            (drift / (w * t) - 1.0).abs() < 0.10,
            "{w}: drift {drift} vs {}",
            w * t
        );
        let axis = out.final_state.q_parachute() * Vec3::x();
        assert!(axis.z < -0.9, "{w}: canopy not above the payload: {axis}");
    }
}

#[test]
fn snatch_force_matches_the_two_mass_spring() {
    // Undamped lines: the peak of the snatch is dv sqrt(k m_eff), with dv the pack's speed away
    // from O at line stretch, k = EA / L and m_eff the reduced mass (gravity and drag act
    // over a few milliseconds only).
    let (loads, payload, mut f, mut body) = default_parts();
    body.lines_damping_n_s = 0.0;
    body.lines_ea_n = 2.0e6; // a softer, nylon-like rig: a 25 ms snatch
                             // Pilot chute: the pack leaves along the payload's axis, so the line pulls through the
                             // payload's cm and its rotation does not lower the effective mass.
    f.release = Some(ReleaseParams {
        deployment: Deployment::PilotChute,
        ..Default::default()
    });
    let m = Model::new(loads, WindField::calm(), &payload, &f, &body);
    f.max_time_s = 20.0;
    let out = simulate(&m, &f, |_| Control::Continue);
    let d = out.deployment.unwrap();
    let k = body.lines_ea_n / body.cm_distance_m;
    let m_eff = payload.mass_kg * body.mass_kg / (payload.mass_kg + body.mass_kg);
    let expect = d.line_stretch_relative_speed_mps * (k * m_eff).sqrt();
    eprintln!(
        "snatch {:.0} N vs two-mass spring {expect:.0} N (dv {:.2} m/s)",
        d.snatch_force_n, d.line_stretch_relative_speed_mps
    );
    assert!(d.line_stretch_relative_speed_mps > 1.0);
    assert!((d.snatch_force_n / expect - 1.0).abs() < 0.05);
}

#[test]
fn tables_that_need_care_are_reported() {
    let (_, payload, flight, body) = default_parts();
    let weak = "alpha_deg,cd,cm\n0,0.62,0\n20,0.62,-0.03\n40,0.62,-0.08\n90,0.62,-0.15\n";
    let loads = TableLoads::new(
        CanopyTable::parse_csv(weak, "weak.csv").unwrap(),
        PayloadTable::paper_default(),
        &body,
        &payload,
        &flight,
    );
    let w = loads.warnings();
    eprintln!("{w:#?}");
    assert!(w.iter().any(|m| m.contains("stops at 90 deg")));
    assert!(w
        .iter()
        .any(|m| m.contains("couple about the centre of pressure")));
    let synthetic = TableLoads::new(
        CanopyTable::synthetic(),
        PayloadTable::paper_default(),
        &body,
        &payload,
        &flight,
    );
    assert!(
        synthetic.warnings().is_empty(),
        "{:?}",
        synthetic.warnings()
    );
    // The default (FSI) table stops at 60 deg, where the folded canopy's couple about the
    // design shape's centre of pressure is 0.52 of its drag's moment: both documented
    // (solver-configs/canopy-dgb-fsi.csv), both reported.
    let (default, ..) = default_parts();
    let w = default.warnings();
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].contains("flight.canopy_table stops at 60 deg"),
        "{w:?}"
    );
    assert!(w[1].contains("at 60 deg the couple"), "{w:?}");
}
