//! Descent verification: terminal velocity against the closed form, the pendulum mode against
//! a numerical linearisation, step-size independence of the landing, determinism.

mod common;

use common::{dopri5, rk4};
use nalgebra::{DMatrix, DVector};
use paradyn_core::Vec3;
use paradyn_flight::linear::{jacobian, perturbed, reduced_rhs};
use paradyn_flight::model::{AirDensity, IR, IV, IWB, IWP};
use paradyn_flight::params::{IntegratorMethod, IntegratorParams};
use paradyn_flight::wind::{TurbulenceIntensity, TurbulenceParams};
use paradyn_flight::{
    atmosphere, default_model, simulate, simulate_from, CanopyTable, Control, FlightParams, Model,
    ParachuteBody, PayloadParams, PayloadTable, RunSettings, State, StopReason, TableLoads,
    WindField, WindParams,
};

fn constant_cd_model(flight: &FlightParams, payload: &PayloadParams) -> Model<TableLoads> {
    let body = ParachuteBody::paper_default();
    // Constant C_D; the only moment is that of the drag acting at the canopy cm, l above O:
    // C_m = -C_D (l / Dc) sin(alpha) (without it the canopy would fall over).
    let k = 0.62 * body.cm_distance_m / body.nominal_diameter_m;
    let mut csv = String::from("alpha_deg,cd,cm\n");
    for deg in (0..=180).step_by(5) {
        let a = (deg as f64).to_radians();
        csv.push_str(&format!("{deg},0.62,{}\n", -k * a.sin()));
    }
    let loads = TableLoads::new(
        CanopyTable::parse_csv(&csv, "constant-cd").unwrap(),
        PayloadTable::zero(),
        &body,
        payload,
        flight,
    );
    Model::new(loads, WindField::calm(), payload, flight, &body)
}

#[test]
fn terminal_velocity_matches_closed_form_at_three_altitudes() {
    let mut flight = FlightParams::default();
    flight.deployment.line_stretch_time_s = Some(0.0);
    flight.inflation.fill_time_s = 0.5;
    flight.initial.altitude_m = 3200.0;
    flight.initial.velocity_mps = [0.0, 0.0, -9.0];
    let payload = PayloadParams {
        roll_moment_coefficient: 0.0,
        ..Default::default()
    };
    let model = constant_cd_model(&flight, &payload);
    let body = ParachuteBody::paper_default();
    let m = payload.mass_kg + body.mass_kg;
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let settings = RunSettings {
        stop_at_ground: true,
        max_time_s: 1000.0,
        ..dopri5(1e-8, 1000.0, 0.1)
    };
    let out = simulate_from(
        &model,
        &settings,
        model.initial_state(&flight.initial),
        |s| {
            samples.push((s.state.y[IR + 2], -s.state.y[IV + 2]));
            Control::Continue
        },
    );
    assert_eq!(out.reason, StopReason::Landed, "{out:?}");
    for z in [2500.0, 1500.0, 500.0] {
        let &(zs, v) = samples
            .iter()
            .min_by(|a, b| (a.0 - z).abs().total_cmp(&(b.0 - z).abs()))
            .unwrap();
        // Airspeed (and so density) is taken at the canopy cm, cm_distance above O.
        let rho = atmosphere::density(zs + body.cm_distance_m);
        let v_th = (2.0 * m * 9.80665 / (rho * 0.62 * body.reference_area_m2)).sqrt();
        let err = (v - v_th).abs() / v_th;
        eprintln!("z {zs:.1} m: v {v:.5} m/s, closed form {v_th:.5}, rel err {err:e}");
        assert!(err < 0.005, "at {zs} m: {v} vs {v_th}");
    }
}

#[test]
fn pendulum_mode_of_the_nonlinear_run_matches_the_linearisation() {
    let mut flight = FlightParams::default();
    flight.deployment.line_stretch_time_s = Some(0.0);
    flight.inflation.fill_time_s = 0.5;
    flight.initial.velocity_mps = [0.0, 0.0, -8.0];
    // No spin drive: the trim is then a true equilibrium of the state.
    let payload = PayloadParams {
        roll_moment_coefficient: 0.0,
        ..Default::default()
    };
    let body = ParachuteBody::paper_default();
    // The synthetic table: its pendulum mode oscillates (the default FSI table's does not,
    // docs/flight-dynamics.md), which is what this check measures.
    let loads = TableLoads::new(
        CanopyTable::synthetic(),
        PayloadTable::paper_default(),
        &body,
        &payload,
        &flight,
    );
    let mut model = Model::new(loads, WindField::calm(), &payload, &flight, &body);
    model.air = AirDensity::Uniform(1.225);

    // Trim: fly the steady descent out.
    let settings = dopri5(1e-10, 400.0, 1.0);
    let out = simulate_from(
        &model,
        &settings,
        model.initial_state(&flight.initial),
        |_| Control::Continue,
    );
    let mut trim = out.final_state;
    trim.t = 400.0;
    for k in 0..3 {
        trim.y[IWP + k] = 0.0;
        trim.y[IWB + k] = 0.0;
    }
    trim.y[IV] = 0.0;
    trim.y[IV + 1] = 0.0;
    let x0 = DVector::zeros(15);
    let f0 = reduced_rhs(&model, &trim, &x0);
    assert!(f0.norm() < 1e-6, "not a trim: {f0}");

    let a = jacobian(&model, &trim, 1e-6);
    let eig = a.clone().complex_eigenvalues();
    let mut osc: Vec<_> = eig.iter().filter(|l| l.im > 1e-3).copied().collect();
    osc.sort_by(|p, q| p.im.total_cmp(&q.im));
    eprintln!("oscillatory eigenvalues: {osc:?}");
    assert!(osc.iter().all(|l| l.re < 0.0), "unstable mode: {osc:?}");
    let lam = osc[0]; // the slowest oscillation: the pendulum mode
    let period_lin = std::f64::consts::TAU / lam.im;
    let decay_lin = -lam.re;

    // Eigenvector of lam (null space of A - lam I via the SVD of the complex matrix).
    let ac = a.map(|v| nalgebra::Complex::new(v, 0.0));
    let shifted = ac - DMatrix::identity(15, 15) * lam;
    let svd = shifted.svd(false, true);
    let vt = svd.v_t.unwrap();
    let (imin, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|p, q| p.1.total_cmp(q.1))
        .unwrap();
    let v: DVector<f64> = vt.row(imin).transpose().map(|c| c.conj().re);
    // A small lateral disturbance in the shape of the mode: 0.5 deg of parachute tilt.
    let tilt = (v[3] * v[3] + v[4] * v[4] + v[5] * v[5]).sqrt();
    assert!(tilt > 0.0);
    let x_init = &v * (0.5f64.to_radians() / tilt);
    let mut s0 = perturbed(&trim, &x_init);
    s0.t = 0.0;
    s0.line_stretch_time_s = Some(-100.0);
    let mut sig: Vec<(f64, f64)> = Vec::new();
    let axis0 = trim.q_parachute() * Vec3::x();
    let (e1, e2) = {
        let a = axis0.cross(&Vec3::z()).normalize();
        (a, axis0.cross(&a))
    };
    let x_shape = trim.q_parachute() * Vec3::new(v[3], v[4], v[5]);
    let dir = {
        // Plane of the swing: the tilt axis of the mode, projected.
        let d = x_shape.cross(&axis0);
        let d = Vec3::new(d.dot(&e1), d.dot(&e2), 0.0);
        e1 * d.x + e2 * d.y
    }
    .normalize();
    let dur = 8.0 * period_lin;
    simulate_from(&model, &dopri5(1e-10, dur, 0.01), s0, |s| {
        let ax = s.state.q_parachute() * Vec3::x();
        sig.push((s.t, ax.dot(&dir)));
        Control::Continue
    });
    // Period from upward zero crossings, decay from the ratio of successive peaks, while the
    // amplitude is above 1e-3 of the initial one (below that the trim's residual shows).
    let a_max = sig.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    let t_last = sig
        .iter()
        .filter(|p| p.1.abs() > 1e-3 * a_max)
        .map(|p| p.0)
        .fold(0.0, f64::max);
    sig.retain(|p| p.0 <= t_last);
    let mut ups = Vec::new();
    let mut peaks = Vec::new();
    for w in sig.windows(3) {
        let (t0, a0) = w[0];
        let (t1, a1) = w[1];
        let (_, a2) = w[2];
        if a0 < 0.0 && a1 >= 0.0 {
            ups.push(t0 + (t1 - t0) * (-a0) / (a1 - a0));
        }
        if a1 > a0 && a1 >= a2 && a1 > 0.0 {
            peaks.push((t1, a1));
        }
    }
    eprintln!("ups {ups:?}\npeaks {peaks:?}");
    assert!(
        ups.len() >= 3 && peaks.len() >= 3,
        "{} {}",
        ups.len(),
        peaks.len()
    );
    let period_nl = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let (tp0, ap0) = peaks[0];
    let (tpn, apn) = peaks[peaks.len() - 1];
    let decay_nl = (ap0 / apn).ln() / (tpn - tp0);
    eprintln!(
        "pendulum: period lin {period_lin:.4} s, nonlinear {period_nl:.4} s; decay lin \
         {decay_lin:.5} 1/s, nonlinear {decay_nl:.5} 1/s"
    );
    assert!((period_nl / period_lin - 1.0).abs() < 0.03);
    assert!((decay_nl / decay_lin - 1.0).abs() < 0.05);
}

fn default_drop_with(method: IntegratorMethod, dt: f64) -> paradyn_flight::Outcome {
    let (model, mut flight) = default_model();
    flight.integrator = IntegratorParams {
        method,
        dt_s: dt,
        ..Default::default()
    };
    simulate(&model, &flight, |_| Control::Continue)
}

#[test]
fn landing_time_is_independent_of_the_step_size() {
    let a = default_drop_with(IntegratorMethod::Rk4, 0.01);
    let b = default_drop_with(IntegratorMethod::Rk4, 0.005);
    let c = default_drop_with(IntegratorMethod::Dopri5, 0.0);
    for o in [&a, &b, &c] {
        assert_eq!(o.reason, StopReason::Landed);
    }
    let (ta, tb, tc) = (
        a.landing_time_s.unwrap(),
        b.landing_time_s.unwrap(),
        c.landing_time_s.unwrap(),
    );
    eprintln!(
        "landing: rk4 0.01 {ta:.6} s, rk4 0.005 {tb:.6} s, dopri5 {tc:.6} s ({} steps)",
        c.steps
    );
    assert!((ta - tb).abs() < 1e-3);
    assert!((tc - tb).abs() < 1e-3);
    let (pa, pb) = (a.landing_position_m.unwrap(), b.landing_position_m.unwrap());
    assert!((pa[0] - pb[0]).abs() < 1e-3 && (pa[1] - pb[1]).abs() < 1e-3);
}

#[test]
fn identical_inputs_give_bit_identical_outputs_with_turbulence() {
    let run = || {
        let (mut model, flight) = default_model();
        let wind = WindParams {
            velocity_mps: [2.0, -1.0, 0.0],
            turbulence: Some(TurbulenceParams {
                intensity: TurbulenceIntensity::Moderate,
                w20_kt: None,
                seed: 42,
                reference_airspeed_mps: 9.0,
                min_airspeed_mps: 1.0,
                reference_altitude_m: 300.0,
                dt_s: 0.02,
            }),
            ..Default::default()
        };
        wind.validate().unwrap();
        model.wind = WindField::new(&wind, None, flight.max_time_s);
        let mut trace = Vec::new();
        let out = simulate(&model, &flight, |s| {
            trace.push(s.diagnostics.line_force_n.to_bits());
            Control::Continue
        });
        (out, trace)
    };
    let (a, ta) = run();
    let (b, tb) = run();
    assert_eq!(a.reason, StopReason::Landed);
    assert_eq!(ta, tb);
    let bits = |s: &State| s.y.map(f64::to_bits);
    assert_eq!(bits(&a.final_state), bits(&b.final_state));
    assert_eq!(
        a.landing_time_s.unwrap().to_bits(),
        b.landing_time_s.unwrap().to_bits()
    );
    // The wind actually moved it.
    assert!(a.landing_position_m.unwrap()[0] > 50.0);
}

#[test]
fn non_finite_state_is_reported_not_panicked() {
    let (model, flight) = default_model();
    let mut s = model.initial_state(&flight.initial);
    s.y[IV] = f64::NAN;
    let out = simulate_from(&model, &rk4(0.01, 10.0, 0.1), s, |_| Control::Continue);
    assert_eq!(out.reason, StopReason::NonFinite { t_s: 0.0 });
    // Non-finite mid-run: an absurd density makes the loads overflow.
    let (mut model, _) = default_model();
    model.air = AirDensity::Uniform(1e300);
    let mut s = model.initial_state(&flight.initial);
    s.line_stretch_time_s = Some(0.0);
    s.y[IV + 2] = -1e10;
    let out = simulate_from(&model, &rk4(0.01, 10.0, 0.1), s, |_| Control::Continue);
    assert!(
        matches!(out.reason, StopReason::NonFinite { .. }),
        "{:?}",
        out.reason
    );
}

#[test]
fn observer_can_stop_the_run() {
    let (model, flight) = default_model();
    let mut n = 0;
    let out = simulate(&model, &flight, |s| {
        n += 1;
        if s.t >= 5.0 {
            Control::Stop
        } else {
            Control::Continue
        }
    });
    assert_eq!(out.reason, StopReason::Stopped);
    // Sample times are put exactly on the grid `n sample_dt_s`: the 51st is 50 dt.
    assert_eq!(out.final_state.t, 50.0 * flight.sample_dt_s);
    assert_eq!(n, 51);
}
