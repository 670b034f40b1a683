//! Steady descent (trim) by Newton's method on the reduced equilibrium equations of the 9DOF
//! model, and the static stability of the canopy table.
//!
//! Unknowns `z = [V_O (world, 3), phi_p (2), phi_b (2), p]`: the joint velocity, the horizontal
//! components of the world-frame rotation vectors that tilt each body from hanging straight
//! down, and the payload spin rate about its own axis. The parachute does not rotate
//! (`Omega_p = 0`) and the payload spins about its axis (`Omega_b = (p, 0, 0)`). Equations: the
//! joint acceleration `dV_O/dt = 0` (3), the parachute's swing accelerations `dOmega_p,y/dt =
//! dOmega_p,z/dt = 0` (2) and the payload's angular acceleration `dOmega_b/dt = 0` (3; the
//! axial one fixes the spin rate, `C_l0 + C_lp p d / 2V = 0`). The Jacobian is taken by
//! central differences of `Model::derivatives` and solved by SVD, so that an undetermined
//! unknown (no spin drive and no roll damping) keeps its initial value.

use crate::error::StabilityError;
use nalgebra::{SMatrix, SVector};
use paradyn_core::{quat_from_euler, EulerAngles, InputError, UnitQuat, Vec3};
use paradyn_flight::model::{IV, IWB, IWP, N};
use paradyn_flight::{CanopyTable, LoadModel, Model, PayloadTable, State, TableLoads};
use serde::{Deserialize, Serialize};

/// Line-stretch time put into analysis states: far enough in the past that the canopy is
/// fully inflated (`f = 1`, `df/dt = 0`) at any time of the analysis.
pub const INFLATED_LINE_STRETCH_S: f64 = -1.0e6;

/// The steady descent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trim {
    /// Descent velocity of the joint O (positive down), m/s.
    pub descent_velocity_mps: f64,
    /// Joint velocity (world ENU), m/s.
    pub velocity_mps: [f64; 3],
    /// Payload spin (roll) rate about its axis, rad/s.
    pub roll_rate_rad_s: f64,
    /// Tilt of the parachute axis from the downward vertical, deg.
    pub parachute_tilt_deg: f64,
    /// Tilt of the payload axis from the downward vertical, deg.
    pub payload_tilt_deg: f64,
    /// Canopy total angle of attack at trim, deg.
    pub parachute_alpha_deg: f64,
    /// Payload total angle of attack at trim, deg.
    pub payload_alpha_deg: f64,
    /// Altitude of the joint O, m.
    pub altitude_m: f64,
    /// Air density used throughout the analysis, kg/m^3.
    pub density_kg_m3: f64,
    /// Largest residual acceleration at the solution, m/s^2 or rad/s^2.
    pub residual: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// The trim state (t = 0) of the flight model.
    pub state: State,
}

/// One angle of attack where the canopy C_m vanishes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrimAngle {
    /// Angle of attack, deg.
    pub alpha_deg: f64,
    /// dC_m/dalpha there (central difference of the table), 1/rad.
    pub dcm_dalpha_per_rad: f64,
    /// dC_m/dalpha < 0: statically stable.
    pub stable: bool,
}

/// Static stability of the canopy (and, for information, the payload).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StaticStability {
    /// Every angle in [0, 180] deg (within the table) where the canopy C_m is zero.
    pub trim_angles: Vec<TrimAngle>,
    /// The trim angle the system settles at (nearest to the Newton trim's canopy alpha).
    pub system_trim_alpha_deg: f64,
    /// Canopy dC_m/dalpha at the system trim, 1/rad.
    pub canopy_dcm_dalpha_per_rad: f64,
    /// Canopy dC_D/dalpha at the system trim, 1/rad.
    pub canopy_dcd_dalpha_per_rad: f64,
    /// Payload dC_m/dalpha (about its cm) at its trim angle, 1/rad.
    pub payload_dcm_dalpha_per_rad: f64,
    /// The canopy is statically stable at the system trim (dC_m/dalpha < 0).
    pub statically_stable: bool,
}

/// Half step of the central differences of the tables, rad (0.1 deg: inside the 5 deg
/// intervals of the default tables, so it returns the slope of the interval at the trim).
pub const TABLE_DIFF_STEP_RAD: f64 = 0.1 * std::f64::consts::PI / 180.0;

/// Central difference of a canopy column at `alpha`.
pub fn canopy_slope(t: &CanopyTable, col: usize, alpha: f64) -> f64 {
    let h = TABLE_DIFF_STEP_RAD;
    let f = |a: f64| {
        let c = t.eval(a);
        match col {
            CanopyTable::CD => c.cd,
            CanopyTable::CL => c.cl,
            _ => c.cm,
        }
    };
    (f(alpha + h) - f(alpha - h)) / (2.0 * h)
}

/// Central difference of a payload column at `alpha`.
pub fn payload_slope(t: &PayloadTable, col: usize, alpha: f64) -> f64 {
    let h = TABLE_DIFF_STEP_RAD;
    let f = |a: f64| {
        let c = t.eval(a);
        match col {
            PayloadTable::CX => c.cx,
            PayloadTable::CY => c.cy,
            _ => c.cm,
        }
    };
    (f(alpha + h) - f(alpha - h)) / (2.0 * h)
}

/// Zeros of the canopy C_m over [0, 180] deg (linear interpolation between table nodes).
/// Fails with an [`InputError`] on `flight.canopy_table` when there is none.
pub fn canopy_trim_angles(t: &CanopyTable) -> Result<Vec<TrimAngle>, InputError> {
    let tab = t.table();
    let a = tab.alpha_rad();
    // Values at round-off of the column's scale are zeros (a table converted about O leaves
    // 1e-28 where the couple cancels the drag's moment), and a run of zero nodes is one trim
    // angle (neutral over the run), reported at its start.
    let scale = tab
        .column(CanopyTable::CM)
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    // (The end node keeps its value: 180 deg counts only where the table itself is zero.)
    let raw = tab.column(CanopyTable::CM);
    let c: Vec<f64> = raw
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if i + 1 < raw.len() && v.abs() <= 1e-12 * scale {
                0.0
            } else {
                v
            }
        })
        .collect();
    let mut roots: Vec<f64> = Vec::new();
    let push = |roots: &mut Vec<f64>, r: f64| {
        if roots.last().is_none_or(|&l| (r - l).abs() > 1e-9) {
            roots.push(r);
        }
    };
    if a.len() == 1 {
        if c[0] == 0.0 {
            push(&mut roots, 0.0);
        }
    } else {
        for i in 0..a.len() - 1 {
            let (a0, a1, c0, c1) = (a[i], a[i + 1], c[i], c[i + 1]);
            if a1 < 0.0 {
                continue;
            }
            let r = if c0 == 0.0 {
                (i == 0 || c[i - 1] != 0.0 || a[i - 1] < 0.0).then_some(a0)
            } else if c0 * c1 < 0.0 {
                Some(a0 + (a1 - a0) * c0 / (c0 - c1))
            } else if c1 == 0.0 && i + 2 == a.len() && c0 != 0.0 {
                Some(a1)
            } else {
                None
            };
            if let Some(r) = r {
                if (0.0..=std::f64::consts::PI).contains(&r) {
                    push(&mut roots, r);
                }
            }
        }
    }
    if roots.is_empty() {
        return Err(InputError::new(
            "flight.canopy_table",
            "the canopy C_m has no zero in [0, 180] deg: there is no trim angle",
        ));
    }
    Ok(roots
        .into_iter()
        .map(|r| {
            let s = canopy_slope(t, CanopyTable::CM, r);
            TrimAngle {
                alpha_deg: r.to_degrees(),
                dcm_dalpha_per_rad: s,
                stable: s < 0.0,
            }
        })
        .collect())
}

/// Static stability report at the system trim.
pub fn static_stability(loads: &TableLoads, trim: &Trim) -> Result<StaticStability, InputError> {
    // The canopy's moment about O: its couple and the lever arm of its force at the centre of
    // pressure (docs/flight-dynamics.md, sec. 5).
    let about_o = loads.canopy_table_about_o();
    let angles = canopy_trim_angles(&about_o)?;
    let a_trim = trim.parachute_alpha_deg;
    let nearest = angles
        .iter()
        .min_by(|x, y| {
            (x.alpha_deg - a_trim)
                .abs()
                .total_cmp(&(y.alpha_deg - a_trim).abs())
        })
        .copied()
        .expect("at least one trim angle");
    let ar = nearest.alpha_deg.to_radians();
    Ok(StaticStability {
        system_trim_alpha_deg: nearest.alpha_deg,
        canopy_dcm_dalpha_per_rad: nearest.dcm_dalpha_per_rad,
        canopy_dcd_dalpha_per_rad: canopy_slope(&loads.canopy, CanopyTable::CD, ar),
        payload_dcm_dalpha_per_rad: payload_slope(
            &loads.payload,
            PayloadTable::CM,
            trim.payload_alpha_deg.to_radians(),
        ),
        statically_stable: nearest.stable,
        trim_angles: angles,
    })
}

fn state_of(z: &SVector<f64, 8>, altitude: f64) -> State {
    let q0 = quat_from_euler(EulerAngles::default());
    let qp = UnitQuat::from_scaled_axis(Vec3::new(z[3], z[4], 0.0)) * q0;
    let qb = UnitQuat::from_scaled_axis(Vec3::new(z[5], z[6], 0.0)) * q0;
    let mut s = State::new(
        0.0,
        Vec3::new(0.0, 0.0, altitude),
        Vec3::new(z[0], z[1], z[2]),
        qp,
        qb,
        Vec3::zeros(),
        Vec3::new(z[7], 0.0, 0.0),
    );
    s.line_stretch_time_s = Some(INFLATED_LINE_STRETCH_S);
    s
}

fn residual<L: LoadModel>(model: &Model<L>, s: &State) -> SVector<f64, 8> {
    let mut dy = [0.0; N];
    model.derivatives(s.t, &s.y, s.line_stretch_time_s, &mut dy);
    SVector::<f64, 8>::from_column_slice(&[
        dy[IV],
        dy[IV + 1],
        dy[IV + 2],
        dy[IWP + 1],
        dy[IWP + 2],
        dy[IWB],
        dy[IWB + 1],
        dy[IWB + 2],
    ])
}

/// Initial guess of the trim: weight = axial drag of both bodies, spin from the roll balance.
#[derive(Debug, Clone, Copy)]
pub struct TrimGuess {
    /// Descent velocity, m/s.
    pub descent_velocity_mps: f64,
    /// Spin rate, rad/s.
    pub roll_rate_rad_s: f64,
    /// Initial tilt of both bodies (about the world east axis), rad.
    pub tilt_rad: f64,
}

/// Solve for the trim of `model` (uniform density expected) at `altitude`.
pub fn solve_trim<L: LoadModel>(
    model: &Model<L>,
    altitude: f64,
    guess: TrimGuess,
    tolerance: f64,
) -> Result<Trim, StabilityError> {
    let mut z = SVector::<f64, 8>::zeros();
    z[2] = -guess.descent_velocity_mps;
    z[7] = guess.roll_rate_rad_s;
    z[3] = guess.tilt_rad;
    z[5] = guess.tilt_rad;
    let vscale = guess.descent_velocity_mps.abs().max(1.0);
    let mut r = residual(model, &state_of(&z, altitude));
    let norm = |r: &SVector<f64, 8>| r.amax();
    let mut it = 0;
    while norm(&r) > tolerance && it < 60 {
        it += 1;
        let mut jac = SMatrix::<f64, 8, 8>::zeros();
        for j in 0..8 {
            let h = 1e-6
                * match j {
                    0..=2 => vscale,
                    7 => z[7].abs().max(1.0),
                    _ => 1.0,
                };
            let mut zp = z;
            let mut zm = z;
            zp[j] += h;
            zm[j] -= h;
            let d = (residual(model, &state_of(&zp, altitude))
                - residual(model, &state_of(&zm, altitude)))
                / (2.0 * h);
            jac.set_column(j, &d);
        }
        let svd = jac.svd(true, true);
        let smax = svd.singular_values.max();
        let dz = svd
            .solve(&(-r), 1e-12 * smax.max(1e-300))
            .map_err(|e| StabilityError::Trim(e.to_string()))?;
        // Damped step: halve until the residual decreases.
        let mut lam = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            let zn = z + dz * lam;
            let rn = residual(model, &state_of(&zn, altitude));
            if rn.iter().all(|v| v.is_finite()) && norm(&rn) < norm(&r) {
                z = zn;
                r = rn;
                accepted = true;
                break;
            }
            lam *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    let res = norm(&r);
    if !res.is_finite() || res > tolerance.max(1e-7) {
        return Err(StabilityError::Trim(format!(
            "Newton's method stalled after {it} iterations with residual {res:e} \
             (trim_tolerance {tolerance:e}): no steady descent with a constant spin"
        )));
    }
    let s = state_of(&z, altitude);
    let e = model.evaluate(s.t, &s.y, s.line_stretch_time_s);
    let down = Vec3::new(0.0, 0.0, -1.0);
    let tilt = |q: UnitQuat| (q * Vec3::x()).angle(&down).to_degrees();
    Ok(Trim {
        descent_velocity_mps: -z[2],
        velocity_mps: [z[0], z[1], z[2]],
        roll_rate_rad_s: z[7],
        parachute_tilt_deg: tilt(s.q_parachute()),
        payload_tilt_deg: tilt(s.q_payload()),
        parachute_alpha_deg: e.canopy_in.map_or(0.0, |a| a.alpha.to_degrees()),
        payload_alpha_deg: e.payload_in.map_or(0.0, |a| a.alpha.to_degrees()),
        altitude_m: altitude,
        density_kg_m3: model.density(altitude),
        residual: res,
        iterations: it,
        state: s,
    })
}
