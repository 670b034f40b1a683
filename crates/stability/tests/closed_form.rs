//! Closed-form check: a point-mass payload hanging at l below a canopy whose mass sits at the
//! joint O (l_p = 0), drag only (constant C_D, no C_m, no apparent mass, no spin), in a steady
//! descent. Lateral dynamics of O (mass M = m_b + m_c, drag damping c = dF/dv = M g / V) and
//! the payload's swing about O:
//!
//!   (M s + c) v + m_b l s^2 theta = 0
//!   m_b l s v + (I_bO s^2 + m_b g l) theta = 0
//!
//! so `(M I_bO - m_b^2 l^2) s^3 + c I_bO s^2 + M m_b g l s + c m_b g l = 0`, solved here by
//! Cardano's formula; the heave mode is `s = -2 g / V`. In the limit m_c -> 0 with a point
//! mass this becomes `l s^2 + V s + g = 0`: a pendulum whose pivot is held by drag.

use paradyn_flight::params::ApparentMassModel;
use paradyn_flight::{
    CanopyTable, FlightParams, ParachuteBody, PayloadParams, PayloadTable, TableLoads,
};
use paradyn_stability::{linear_analysis, LinearAnalysis, StabilityParams};

mod common;

#[derive(Clone, Copy, Debug)]
struct C {
    re: f64,
    im: f64,
}

/// Roots of a s^3 + b s^2 + c s + d = 0 (Cardano, one real root and a complex pair, or the
/// trigonometric form for three real roots).
fn cubic(a: f64, b: f64, c: f64, d: f64) -> [C; 3] {
    let (b, c, d) = (b / a, c / a, d / a);
    let p = c - b * b / 3.0;
    let q = 2.0 * b * b * b / 27.0 - b * c / 3.0 + d;
    let disc = q * q / 4.0 + p * p * p / 27.0;
    let sh = -b / 3.0;
    if disc > 0.0 {
        let u = (-q / 2.0 + disc.sqrt()).cbrt();
        let v = (-q / 2.0 - disc.sqrt()).cbrt();
        let re = -(u + v) / 2.0 + sh;
        let im = (u - v) * 3f64.sqrt() / 2.0;
        [
            C {
                re: u + v + sh,
                im: 0.0,
            },
            C { re, im },
            C { re, im: -im },
        ]
    } else {
        let r = 2.0 * (-p / 3.0).sqrt();
        let phi = (3.0 * q / (p * r)).acos() / 3.0;
        let k = |j: f64| C {
            re: r * (phi - 2.0 * std::f64::consts::PI * j / 3.0).cos() + sh,
            im: 0.0,
        };
        [k(0.0), k(1.0), k(2.0)]
    }
}

/// Relative distance allowed between an eigenvalue of the linear models and its closed form.
/// The closed form is exact for this system (no approximation beyond the linearisation), so
/// the only difference is the central-difference Jacobian's error, about 1e-10 here; 1e-8
/// leaves a margin of 100 and still fails for any modelling difference (a 1 % error in the
/// drag damping or the swing's inertia moves the roots by about 1e-3).
const EIGEN_TOL: f64 = 1e-8;

fn nearest(list: &[[f64; 2]], z: C) -> f64 {
    list.iter()
        .map(|e| ((e[0] - z.re).powi(2) + (e[1] - z.im).powi(2)).sqrt())
        .fold(f64::INFINITY, f64::min)
        / (z.re * z.re + z.im * z.im).sqrt()
}

/// Check the linear models of the system against the closed form; returns the analysis and
/// the closed-form descent speed.
fn check(m_c: f64, l: f64) -> (LinearAnalysis, f64) {
    let mut flight = FlightParams::default();
    flight.apparent_mass.model = ApparentMassModel::None;
    flight.canopy_pitch_damping_derivative = 0.0;
    let payload = PayloadParams {
        mass_kg: 100.0,
        inertia_axial_kg_m2: 1e-6,
        inertia_transverse_kg_m2: 1e-6,
        cm_offset_m: l,
        roll_moment_coefficient: 0.0,
        roll_damping_derivative: 0.0,
        pitch_damping_derivative: 0.0,
        ..Default::default()
    };
    let body = ParachuteBody {
        mass_kg: m_c,
        inertia_o_kg_m2: [1.0, 1.0, 1.0],
        cm_distance_m: 0.0,
        cp_distance_m: 0.0,
        ..ParachuteBody::paper_default()
    };
    let loads = TableLoads::new(
        CanopyTable::constant(0.62),
        PayloadTable::zero(),
        &body,
        &payload,
        &flight,
    );
    let params = StabilityParams::default();
    let la = linear_analysis(&loads, &payload, &flight, &body, &params).unwrap();
    let g = flight.gravity_mps2;
    let rho = common::us76_troposphere_density(params.altitude_m + flight.ground_elevation_m);
    let mm = payload.mass_kg + m_c;
    let v_th = (2.0 * mm * g / (rho * body.reference_area_m2 * 0.62)).sqrt();
    let v = la.trim.descent_velocity_mps;
    assert!(
        (v - v_th).abs() < 1e-9 * v_th,
        "trim {v} vs closed form {v_th}"
    );
    let mu = payload.mass_kg;
    let i_bo = 1e-6 + mu * l * l;
    let c = mm * g / v_th;
    let roots = cubic(
        mm * i_bo - mu * mu * l * l,
        c * i_bo,
        mm * mu * g * l,
        c * mu * g * l,
    );
    let heave = C {
        re: -2.0 * g / v_th,
        im: 0.0,
    };
    for (name, eig) in [
        ("9DOF", &la.nine_report.eigenvalues),
        ("5DOF", &la.five_report.eigenvalues),
    ] {
        for r in roots {
            let e = nearest(eig, r);
            eprintln!("m_c {m_c} l {l}: {name} root {r:?}: relative distance {e:e}");
            assert!(
                e < EIGEN_TOL,
                "{name}: no eigenvalue within {EIGEN_TOL:e} of {r:?}: {eig:?}"
            );
        }
    }
    let e = nearest(&la.nine_report.eigenvalues, heave);
    eprintln!("m_c {m_c} l {l}: heave {heave:?}: relative distance {e:e}");
    assert!(e < EIGEN_TOL, "heave {heave:?}: {e}");
    // Both horizontal planes carry the swing pair: it is a double root of the 9DOF.
    let osc = roots.iter().find(|r| r.im > 0.0).copied().unwrap();
    let close = la
        .nine_report
        .eigenvalues
        .iter()
        .filter(|e| {
            ((e[0] - osc.re).powi(2) + (e[1] - osc.im).powi(2)).sqrt()
                < EIGEN_TOL * (osc.re.hypot(osc.im))
        })
        .count();
    assert_eq!(close, 2, "swing pair in both vertical planes");
    (la, v_th)
}

#[test]
fn point_mass_pendulum_under_drag_matches_cardano_roots() {
    // A long pendulum swings (complex pair); the canopy mass adds a fast real root.
    check(5.0, 5.0);
}

#[test]
fn light_canopy_approaches_the_drag_pivot_pendulum() {
    // m_c -> 0: l s^2 + V s + g = 0 up to O(m_c / M).
    let (m_c, l) = (0.5, 8.0);
    let (la, v) = check(m_c, l);
    let g = FlightParams::default().gravity_mps2;
    let disc = 4.0 * l * g - v * v;
    assert!(disc > 0.0, "the limit pendulum swings");
    let limit = C {
        re: -v / (2.0 * l),
        im: disc.sqrt() / (2.0 * l),
    };
    let e = nearest(&la.nine_report.eigenvalues, limit);
    let ratio = m_c / (100.0 + m_c);
    eprintln!("limit root {limit:?}: relative distance {e:e}, m_c / M = {ratio:e}");
    assert!(e < ratio, "{e} vs m_c / M = {ratio}");
}
