//! The paper's default case: trim, linear models, mode matching, gust responses, decay fit.
//! One `analyse` run is shared by the checks (it is the expensive part).

use paradyn_stability::{
    analyse, default_inputs, linear_analysis, modes, StabilityParams, StabilityReport,
};
use std::sync::OnceLock;

mod common;

fn report() -> &'static StabilityReport {
    static R: OnceLock<StabilityReport> = OnceLock::new();
    R.get_or_init(|| {
        let (loads, payload, flight, body) = default_inputs();
        analyse(
            &loads,
            &payload,
            &flight,
            &body,
            &StabilityParams::default(),
        )
        .unwrap()
    })
}

/// The steady descent from the drag balance `m g = rho/2 V^2 (S_0 C_D + S_b C_x)` in US76 air
/// at the trim altitude, computed here from the standard's definition and the tables at the
/// trim's angles of attack, not taken from the analysis; the spin from the axial moment
/// balance `C_l0 + C_lp p d / (2 V) = 0`. Tolerance: Newton stops at a residual acceleration
/// below 1e-9 m/s^2, which moves V by about `1e-9 V / (2 g)` (5e-11 relative); 1e-9 leaves
/// room for roundoff, while an error of 1 m in the density's altitude would show as 5e-5.
#[test]
fn trim_is_the_drag_and_spin_balance_in_us76_air_at_the_trim_altitude() {
    let r = report();
    let (loads, payload, flight, body) = default_inputs();
    let params = StabilityParams::default();
    let t = &r.trim;
    eprintln!("trim: {t:?}");
    assert_eq!(t.altitude_m, params.altitude_m);
    let rho = common::us76_troposphere_density(params.altitude_m + flight.ground_elevation_m);
    // The printed US76 table: 1.1673 kg/m^3 at 500 m (5 digits).
    assert!((rho / 1.1673 - 1.0).abs() < 5e-5, "{rho}");
    assert!(
        (t.density_kg_m3 / rho - 1.0).abs() < 1e-12,
        "{} vs {rho}",
        t.density_kg_m3
    );
    let w = (payload.mass_kg + body.mass_kg) * flight.gravity_mps2;
    let area = loads.s0 * loads.canopy.eval(t.parachute_alpha_deg.to_radians()).cd
        + loads.sb * loads.payload.eval(t.payload_alpha_deg.to_radians()).cx;
    let v = (2.0 * w / (rho * area)).sqrt();
    let p = -2.0 * loads.cl0 * v / (loads.clp * loads.d);
    assert!(
        (t.descent_velocity_mps / v - 1.0).abs() < 1e-9,
        "trim {} m/s vs drag balance {v} m/s",
        t.descent_velocity_mps
    );
    assert!(
        (t.roll_rate_rad_s / p - 1.0).abs() < 1e-9,
        "{} vs {p}",
        t.roll_rate_rad_s
    );
    assert!(t.parachute_tilt_deg < 1e-6 && t.payload_tilt_deg < 1e-6);
    assert!(t.residual < 1e-9);
}

#[test]
fn default_case_is_stable_and_every_gust_response_decays() {
    let r = report();
    assert!(r.summary.statically_stable);
    assert!(r.summary.dynamically_stable, "{:?}", r.summary);
    assert!(r.summary.stable && r.summary.unstable_modes.is_empty());
    assert!(r
        .gust_responses
        .iter()
        .all(|g| g.status == paradyn_stability::GustStatus::Decayed));
}

/// a_sys as eq. 30 means it: identified from the envelope of the nonlinear payload pitch
/// after the largest gust, it is the decay of the pendulum mode (the mode carrying most of
/// the response), and the linear model's eigenvalue of that mode agrees with it.
#[test]
fn a_sys_is_the_envelope_decay_of_the_pendulum_mode() {
    let s = &report().summary;
    eprintln!(
        "a_sys {:?} 1/s (period {:?} s, {} m/s gust) vs the {:?} mode's {:?} 1/s; raw envelope \
         fit {:?}; slowest pitch mode {:?}",
        s.a_sys_per_s,
        s.a_sys_period_s,
        s.a_sys_gust_mps.unwrap(),
        s.a_sys_mode,
        s.a_sys_mode_decay_per_s,
        s.envelope_fit_decay_per_s,
        s.slowest_pitch_decay_per_s
    );
    assert_eq!(s.a_sys_mode.as_deref(), Some("pendulum"));
    let (a, lin) = (s.a_sys_per_s.unwrap(), s.a_sys_mode_decay_per_s.unwrap());
    assert!((a / lin - 1.0).abs() < 0.05, "{a} vs {lin}");
    assert!((s.a_sys_period_s.unwrap() / s.a_sys_mode_period_s.unwrap() - 1.0).abs() < 0.02);
    // It is not the slowest pitch mode (the payload's own swing, 0.9 s), which the paper's
    // a_sys is easily confused with: its period is the pendulum's (6.9 s). (With the default
    // FSI table the two decay at 0.11 and 0.085 /s; with the synthetic one at 0.23 and 0.06.)
    assert!(s.a_sys_period_s.unwrap() > 3.0 * s.slowest_pitch_period_s.unwrap());
}

#[test]
fn jacobian_is_step_size_independent() {
    let c = &report().jacobian_check;
    eprintln!("{c:?}");
    assert!(c.passed, "{c:?}");
}

#[test]
fn linear_and_nonlinear_agree_for_a_small_gust_and_part_for_large_ones() {
    let r = report();
    let s = &r.small_gust.comparison;
    eprintln!("0.5 m/s: {s:?}");
    assert!(s.max_pitch_difference_9dof_rel < 0.05, "{s:?}");
    for g in &r.gust_responses {
        eprintln!("{} m/s: {:?}", g.amplitude_mps, g.comparison);
    }
    let big = r
        .gust_responses
        .iter()
        .find(|g| g.amplitude_mps == 6.0)
        .unwrap();
    let b = &big.comparison;
    assert!(
        b.max_pitch_difference_9dof_rel > 2.0 * s.max_pitch_difference_9dof_rel,
        "6 m/s should part visibly: {b:?} vs {s:?}"
    );
}

#[test]
fn fitted_decay_matches_the_pitch_eigenvalue() {
    let r = report();
    let a_sys = r.summary.slowest_pitch_decay_per_s.unwrap();
    let slow = modes::slowest_pitch_mode(&r.nine_dof.modes).unwrap();
    for g in std::iter::once(&r.small_gust).chain(&r.gust_responses) {
        eprintln!(
            "{} m/s: identified {:?}",
            g.amplitude_mps,
            &g.identified_modes[..g.identified_modes.len().min(8)]
        );
        let f = g.decay_fit.as_ref().expect("enough peaks for a fit");
        eprintln!(
            "{} m/s: peak-envelope fit a = {} 1/s",
            g.amplitude_mps, f.a_per_s
        );
        // Every pitch mode is identified in the nonlinear response with its decay rate.
        for m in r.nine_dof.modes.iter().filter(|m| m.pitch) {
            if let Some(id) = g.identified_near(m.omega_rad_s) {
                let rel = (id.sigma_per_s - m.sigma_per_s).abs() / m.sigma_per_s.abs();
                eprintln!(
                    "  mode {:+.4}{:+.4}i: identified {:+.4}{:+.4}i amp {:.3e} deg, rel {rel:.4}",
                    m.sigma_per_s, m.omega_rad_s, id.sigma_per_s, id.omega_rad_s, id.amplitude
                );
            }
        }
        let id = g
            .identified_near(slow.omega_rad_s)
            .expect("slowest pitch mode identified");
        let rel = (-id.sigma_per_s - a_sys).abs() / a_sys;
        eprintln!(
            "{} m/s: identified a_sys {} vs {a_sys}: rel {rel:.4}",
            g.amplitude_mps, -id.sigma_per_s
        );
        assert!(
            rel < 0.10,
            "{} m/s: {id:?} vs a_sys {a_sys}",
            g.amplitude_mps
        );
    }
}

#[test]
fn five_and_nine_dof_pitch_modes_agree() {
    let r = report();
    for m in &r.mode_matching {
        eprintln!("{m:?}");
    }
    // Stated tolerances (docs/stability.md): the pendulum mode within 1 %, the payload swing
    // within 15 % (the gyroscopic coupling of the 2.4 rev/s spin splits it into a backward
    // and a forward whirl, 6.9 and 8.5 rad/s, about the planar 7.7 rad/s).
    let pitch: Vec<_> = r
        .mode_matching
        .iter()
        .filter(|m| m.five_dof_eigenvalue[1] > 0.0)
        .collect();
    assert!(pitch.len() >= 2, "{pitch:?}");
    let slow = pitch
        .iter()
        .min_by(|a, b| a.five_dof_eigenvalue[1].total_cmp(&b.five_dof_eigenvalue[1]))
        .unwrap();
    assert!(slow.relative_difference < 0.01, "{slow:?}");
    for m in &pitch {
        assert!(m.relative_difference < 0.15, "{m:?}");
    }
    // The real (overdamped payload swing) mode matches the 9DOF pair split off it, not heave.
    let real = r
        .mode_matching
        .iter()
        .find(|m| m.five_dof_eigenvalue[1] == 0.0)
        .unwrap();
    assert!(real.relative_difference < 0.01, "{real:?}");
}

#[test]
fn without_spin_the_5dof_model_is_the_exact_planar_linearisation() {
    let (loads, mut payload, flight, body) = default_inputs();
    payload.roll_moment_coefficient = 0.0;
    let loads = paradyn_flight::TableLoads { cl0: 0.0, ..loads };
    let la = linear_analysis(
        &loads,
        &payload,
        &flight,
        &body,
        &StabilityParams::default(),
    )
    .unwrap();
    assert_eq!(la.trim.roll_rate_rad_s, 0.0);
    for m in &la.matching {
        eprintln!("no spin: {m:?}");
        assert!(m.relative_difference < 1e-5, "{m:?}");
        assert!(m.overlap > 0.99, "{m:?}");
    }
    assert!(modes::max_real_part(&la.nine_report.modes) < 0.0);
}

#[test]
fn report_serialises_to_json() {
    let r = report();
    let s = serde_json::to_string(&r.summary).unwrap();
    assert!(s.contains("a_sys_per_s"), "{s}");
    let full = serde_json::to_string(r).unwrap();
    let back: StabilityReport = serde_json::from_str(&full).unwrap();
    let (a, b) = (
        back.summary.trim_descent_velocity_mps,
        r.summary.trim_descent_velocity_mps,
    );
    assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}");
    eprintln!("summary: {s}");
    for m in &r.nine_dof.modes {
        eprintln!(
            "9DOF mode {}: {:+.5} {:+.5}i {} pitch={} neutral={} T={:?}",
            m.index, m.sigma_per_s, m.omega_rad_s, m.kind, m.pitch, m.neutral, m.period_s
        );
    }
    for m in &r.five_dof.modes {
        eprintln!(
            "5DOF mode {}: {:+.5} {:+.5}i {} pitch={} T={:?}",
            m.index, m.sigma_per_s, m.omega_rad_s, m.kind, m.pitch, m.period_s
        );
    }
}

#[test]
fn scanning_distance_at_trim_is_height_times_tan_boresight() {
    let r = report();
    let g = &r.small_gust;
    let l_b = paradyn_flight::PayloadParams::default().cm_offset_m;
    let h = r.trim.altitude_m - l_b;
    let expected = h * 30f64.to_radians().tan();
    for s in [&g.nonlinear, &g.linear_9dof, &g.linear_5dof] {
        let d = s.scanning_distance_m[0].unwrap();
        assert!((d - expected).abs() < 1e-6 * expected, "{d} vs {expected}");
        assert_eq!(s.t_s.len(), g.nonlinear.t_s.len());
        assert_eq!(s.t_s[0], 0.0);
    }
    // The boresight turns with the payload: during the pitch oscillation the distance varies.
    let d: Vec<f64> = g
        .nonlinear
        .scanning_distance_m
        .iter()
        .flatten()
        .copied()
        .collect();
    let (lo, hi) = d
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(hi - lo > 1.0, "{lo} .. {hi}");
}

#[test]
fn step_gust_and_length_in_metres_run() {
    let (loads, payload, flight, body) = default_inputs();
    let p = StabilityParams {
        gust_amplitudes_mps: vec![0.3],
        gust_shape: paradyn_stability::GustShape::Step,
        duration_s: 12.0,
        ..Default::default()
    };
    let r = analyse(&loads, &payload, &flight, &body, &p).unwrap();
    let g = &r.gust_responses[0];
    // 0.3 m/s: the airspeed turns by 1.9 deg, inside the tables' first (linear) 5 deg interval; a
    // 2 m/s step (12.6 deg) already parts by 23 %.
    assert_eq!(g.ramp_s, 0.0);
    assert!(
        g.comparison.max_pitch_difference_9dof_rel < 0.05,
        "{:?}",
        g.comparison
    );
    let p = StabilityParams {
        gust_amplitudes_mps: vec![],
        gust_length_m: Some(17.8),
        duration_s: 12.0,
        ..Default::default()
    };
    let r = analyse(&loads, &payload, &flight, &body, &p).unwrap();
    let ramp = p.ramp_s(r.trim.descent_velocity_mps);
    assert!(
        (r.small_gust.ramp_s - ramp).abs() < 1e-12
            && (ramp - 17.8 / r.trim.descent_velocity_mps).abs() < 1e-9
    );
}
