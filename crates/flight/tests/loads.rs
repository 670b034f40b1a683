//! The LoadModel seam (an external canopy, as the FSI coupling will supply) and the response
//! to the paper's lateral gust.

use paradyn_core::Vec3;
use paradyn_flight::params::ApparentMassModel;
use paradyn_flight::wind::GustParams;
use paradyn_flight::{
    default_model, simulate, AeroInput, BodyLoads, Control, FlightParams, LoadModel, Model,
    ParachuteBody, PayloadParams, StopReason, WindField, WindParams,
};

/// A canopy whose (FEM-computed) pull on the joint is a given vertical force.
struct ExternalCanopy {
    pull_n: f64,
}

impl LoadModel for ExternalCanopy {
    fn canopy(&self, _: &AeroInput) -> BodyLoads {
        BodyLoads {
            force_w: Vec3::new(0.0, 0.0, self.pull_n),
            ..Default::default()
        }
    }
    fn payload(&self, _: &AeroInput) -> BodyLoads {
        BodyLoads::default()
    }
}

#[test]
fn external_canopy_mode_counts_the_canopy_mass_once() {
    let mut flight = FlightParams::default();
    flight.apparent_mass.model = ApparentMassModel::None;
    let payload = PayloadParams::default();
    let body = ParachuteBody::paper_default().massless();
    let g = 9.80665;
    for (pull, expect_az) in [
        (payload.mass_kg * g, 0.0),
        (0.5 * payload.mass_kg * g, -0.5 * g),
    ] {
        let model = Model::new(
            ExternalCanopy { pull_n: pull },
            WindField::calm(),
            &payload,
            &flight,
            &body,
        );
        assert!(model.external_canopy());
        let s = model.initial_state(&flight.initial);
        let mut dy = [0.0; paradyn_flight::model::N];
        let line = model.derivatives(0.0, &s.y, None, &mut dy);
        assert!((dy[5] - expect_az).abs() < 1e-12, "{}", dy[5]);
        // The line carries the canopy pull.
        assert!((line - pull).abs() < 1e-9 * pull, "{line} vs {pull}");
        assert!(dy.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn lateral_gust_excites_a_decaying_swing_and_the_system_drifts_with_the_wind() {
    let (mut model, flight) = default_model();
    let wind = WindParams {
        gust: Some(GustParams {
            amplitude_mps: 4.0,
            direction: [1.0, 0.0, 0.0],
            from_deg: None,
            start_time_s: Some(30.0),
            duration_s: Some(1.0),
            hold_s: None,
            start_altitude_m: None,
            length_m: None,
            hold_m: None,
        }),
        ..Default::default()
    };
    wind.validate().unwrap();
    model.wind = WindField::new(&wind, None, flight.max_time_s);
    let mut tilt: Vec<(f64, f64)> = Vec::new();
    let mut vx_end = 0.0;
    let out = simulate(&model, &flight, |s| {
        let ax = s.state.q_payload() * Vec3::x();
        tilt.push((s.t, ax.x.atan2(-ax.z).to_degrees()));
        vx_end = s.state.velocity().x;
        Control::Continue
    });
    assert_eq!(out.reason, StopReason::Landed);
    let max_in = |a: f64, b: f64| {
        tilt.iter()
            .filter(|p| p.0 >= a && p.0 < b)
            .map(|p| p.1.abs())
            .fold(0.0, f64::max)
    };
    let before = max_in(0.0, 30.0);
    let after = max_in(30.0, 45.0);
    let late = max_in(70.0, 100.0);
    eprintln!("payload tilt: before {before:.2e} deg, after gust {after:.2} deg, late {late:.3} deg; vx {vx_end:.3}");
    assert!(before < 1e-6);
    assert!(after > 1.0, "{after}");
    assert!(
        late < 0.2 * after,
        "swing does not decay: {late} vs {after}"
    );
    assert!((vx_end - 4.0).abs() < 0.05, "drift {vx_end}");
}

#[test]
fn single_steps_agree_with_the_driver() {
    // Stepping by hand with RK4 (the coupled-loop entry point) reproduces simulate's RK4 run
    // bit for bit up to a sample time.
    let (model, mut flight) = default_model();
    flight.integrator.method = paradyn_flight::params::IntegratorMethod::Rk4;
    flight.integrator.dt_s = 0.01;
    flight.max_time_s = 10.0;
    let ref_out = simulate(&model, &flight, |_| Control::Continue);
    let mut s = model.initial_state(&flight.initial);
    let mut stretched = false;
    while s.t < 10.0 - 1e-9 {
        let next = ((s.t / 0.01).round() + 1.0) * 0.01;
        let dt = next - s.t;
        let r = paradyn_flight::step(&model, &mut s, dt);
        assert!(r.finite && !r.below_ground);
        stretched |= r.line_stretch;
    }
    assert!(stretched);
    assert_eq!(s.line_stretch_time_s, ref_out.line_stretch_time_s);
    let d = (s.position() - ref_out.final_state.position()).norm();
    assert!(d < 1e-6, "{d}");
}
