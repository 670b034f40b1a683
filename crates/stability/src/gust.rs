//! Gust response: the nonlinear 9DOF model (`paradyn_flight::simulate_from` from the trim,
//! with a time-based gust in the wind field) against the two linear models integrated with
//! classical RK4 (`x' = A x + B u(t)`), all started from the trim. Every time series is built
//! by the same output function from a full flight state, so linear and nonlinear series are
//! directly comparable: the linear states are mapped back to attitudes with
//! `q = exp(phi) q0(t)` (`crate::reduced`).
//!
//! Scanning distance (Fig. 18): the sensor boresight is the payload body direction
//! `(cos beta, sin beta, 0)` (it turns with the payload's spin); the distance is the
//! horizontal distance from the point below the payload cm to where the ray from the cm along
//! the boresight meets the ground (none when the ray does not point down).

use crate::five::{self, FiveDofModel};
use crate::params::StabilityParams;
use crate::reduced::{Reference, NX, XPB, XPP, XV, XWB, XWP};
use nalgebra::{DMatrix, DVector};
use paradyn_core::{euler_from_quat, Vec3};
use paradyn_flight::params::{IntegratorMethod, IntegratorParams};
use paradyn_flight::wind::{one_minus_cosine_shape, GustParams};
use paradyn_flight::{
    simulate_from, Control, Model, RunSettings, State, StopReason, TableLoads, WindField,
    WindParams,
};
use serde::{Deserialize, Serialize};

/// Time series of one run (structure of arrays; angles in degrees).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GustSeries {
    /// Time, s.
    pub t_s: Vec<f64>,
    /// Gust speed along the gust direction, m/s.
    pub wind_mps: Vec<f64>,
    /// Payload Euler roll (spin angle, wrapped to +-180), deg.
    pub payload_roll_deg: Vec<f64>,
    /// Payload roll minus the trim spin angle p t (wrapped), deg.
    pub payload_roll_deviation_deg: Vec<f64>,
    /// Payload Euler pitch (swing towards west), deg (Fig. 17).
    pub payload_pitch_deg: Vec<f64>,
    /// Payload Euler yaw (swing towards north), deg.
    pub payload_yaw_deg: Vec<f64>,
    /// Parachute Euler roll, deg.
    pub parachute_roll_deg: Vec<f64>,
    /// Parachute Euler pitch, deg.
    pub parachute_pitch_deg: Vec<f64>,
    /// Parachute Euler yaw, deg.
    pub parachute_yaw_deg: Vec<f64>,
    /// Payload tilt from the downward vertical, deg.
    pub payload_tilt_deg: Vec<f64>,
    /// Scanning distance, m (Fig. 18); none when the boresight does not meet the ground.
    pub scanning_distance_m: Vec<Option<f64>>,
    /// Joint displacement along the gust direction relative to the trim path, m.
    pub joint_lateral_m: Vec<f64>,
}

impl GustSeries {
    fn push(&mut self, s: &State, wind: f64, c: &OutputContext) {
        let (spin, boresight, gust_dir) = (c.spin, c.boresight, &c.dir);
        let trim_r = c.reference.r0 + c.reference.v0 * s.t;
        let qb = s.q_payload();
        let qp = s.q_parachute();
        let eb = euler_from_quat(&qb);
        let ep = euler_from_quat(&qp);
        let wrap = |a: f64| {
            let t = std::f64::consts::TAU;
            a - t * ((a + std::f64::consts::PI) / t).floor()
        };
        self.t_s.push(s.t);
        self.wind_mps.push(wind);
        self.payload_roll_deg.push(eb.roll.to_degrees());
        self.payload_roll_deviation_deg
            .push(wrap(eb.roll - spin * s.t).to_degrees());
        self.payload_pitch_deg.push(eb.pitch.to_degrees());
        self.payload_yaw_deg.push(eb.yaw.to_degrees());
        self.parachute_roll_deg.push(ep.roll.to_degrees());
        self.parachute_pitch_deg.push(ep.pitch.to_degrees());
        self.parachute_yaw_deg.push(ep.yaw.to_degrees());
        let axis = qb * Vec3::x();
        self.payload_tilt_deg
            .push(axis.angle(&Vec3::new(0.0, 0.0, -1.0)).to_degrees());
        self.scanning_distance_m
            .push(scanning_distance(s, boresight, c.l_b));
        self.joint_lateral_m
            .push((s.position() - trim_r).dot(gust_dir));
    }
}

/// What the output function needs besides the state.
struct OutputContext<'a> {
    reference: &'a Reference,
    spin: f64,
    boresight: f64,
    dir: Vec3,
    l_b: f64,
    /// Payload tilt at trim, deg.
    tilt0_deg: f64,
}

/// Scanning distance of a state, m: boresight at `boresight` rad from the payload axis, in the
/// payload's body x-y plane; the ray starts at the payload cm, `l_b` below O on the axis.
pub fn scanning_distance(s: &State, boresight: f64, l_b: f64) -> Option<f64> {
    let qb = s.q_payload();
    let cm = s.position() + qb * Vec3::new(l_b, 0.0, 0.0);
    let b = qb * Vec3::new(boresight.cos(), boresight.sin(), 0.0);
    if b.z >= -1e-12 || cm.z <= 0.0 {
        return None;
    }
    let k = -cm.z / b.z;
    Some((b * k).xy().norm())
}

/// Peak-pitch comparison of the linear runs with the nonlinear one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GustComparison {
    /// Largest |payload pitch| of the nonlinear run, deg.
    pub peak_pitch_nonlinear_deg: f64,
    /// Largest |payload pitch| of the linearised 9DOF run, deg.
    pub peak_pitch_linear_9dof_deg: f64,
    /// Largest |payload pitch| of the 5DOF run, deg.
    pub peak_pitch_linear_5dof_deg: f64,
    /// `max_t |pitch_nl - pitch_lin9|`, deg.
    pub max_pitch_difference_9dof_deg: f64,
    /// `max_t |pitch_nl - pitch_lin9| / max_t |pitch_nl|`.
    pub max_pitch_difference_9dof_rel: f64,
    /// `max_t |pitch_nl - pitch_5dof|`, deg.
    pub max_pitch_difference_5dof_deg: f64,
    /// `max_t |pitch_nl - pitch_5dof| / max_t |pitch_nl|`.
    pub max_pitch_difference_5dof_rel: f64,
}

/// Fit of `theta0 exp(-a (t - t_ref))` to the peaks of |payload pitch| (eq. 30).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecayFit {
    /// Fitted decay rate a, 1/s.
    pub a_per_s: f64,
    /// Fitted amplitude at `t_ref_s`, deg.
    pub theta0_deg: f64,
    /// Reference time (start of the fit window), s.
    pub t_ref_s: f64,
    /// Times of the peaks used, s.
    pub peak_times_s: Vec<f64>,
    /// |pitch| at the peaks, deg.
    pub peak_values_deg: Vec<f64>,
    /// RMS residual of ln|theta| about the fitted line.
    pub log_rms_residual: f64,
}

/// What the nonlinear response to a gust did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GustStatus {
    /// The payload pitch envelope decays after the gust (fitted decay rate > 0).
    Decayed,
    /// It ran to the end but the envelope grows (or no decay could be fitted).
    Grew,
    /// It settled away from the trim attitude (more than 1 deg and a quarter of its largest
    /// excursion, averaged over the last 2 s): a static divergence to another equilibrium.
    Departed,
    /// The state left the bounds (`max_attitude_error_deg`, `max_airspeed_ratio`) or became
    /// non-finite: the run stopped there and its series end early.
    Diverged,
}

impl GustStatus {
    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            GustStatus::Decayed => "decayed",
            GustStatus::Grew => "grew",
            GustStatus::Departed => "departed",
            GustStatus::Diverged => "diverged",
        }
    }
}

/// Response to one gust amplitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GustResponse {
    /// Gust amplitude, m/s.
    pub amplitude_mps: f64,
    /// What the nonlinear response did.
    pub status: GustStatus,
    /// Why a diverged run stopped, and when (none otherwise).
    pub stop_reason: Option<String>,
    /// Ramp time of the gust, s.
    pub ramp_s: f64,
    /// Nonlinear 9DOF run.
    pub nonlinear: GustSeries,
    /// Linearised 9DOF (Jacobian) run.
    pub linear_9dof: GustSeries,
    /// Linear 5DOF run.
    pub linear_5dof: GustSeries,
    /// Peak comparison.
    pub comparison: GustComparison,
    /// Decay fit to the nonlinear pitch peaks (none with fewer than 3 peaks).
    pub decay_fit: Option<DecayFit>,
    /// Modes identified in the nonlinear payload pitch over the fit window (matrix pencil),
    /// largest amplitude (deg) first.
    pub identified_modes: Vec<IdentifiedMode>,
    /// Right-hand-side evaluations of the nonlinear run.
    pub nonlinear_rhs_evaluations: u64,
}

/// Everything the gust runs need.
pub struct GustSetup<'a> {
    /// The analysis model (uniform density, calm wind).
    pub model: &'a Model<TableLoads>,
    /// Reference trajectory.
    pub reference: &'a Reference,
    /// 9DOF Jacobian.
    pub a9: &'a DMatrix<f64>,
    /// 9DOF gust input.
    pub b9: &'a DVector<f64>,
    /// 5DOF model.
    pub five: &'a FiveDofModel,
    /// Parameters.
    pub params: &'a StabilityParams,
    /// Ramp time, s.
    pub ramp_s: f64,
    /// Payload cm offset from O, m.
    pub l_b: f64,
}

impl GustSetup<'_> {
    fn shape(&self, t: f64) -> f64 {
        one_minus_cosine_shape(
            t - self.params.gust_onset_s,
            self.ramp_s,
            self.params.gust_hold_s,
        )
    }

    fn dir(&self) -> Vec3 {
        let d = self.params.gust_direction;
        Vec3::new(d[0], d[1], 0.0).normalize()
    }

    /// Run all three models for one amplitude.
    pub fn run(&self, amplitude: f64) -> Result<GustResponse, crate::StabilityError> {
        let p = self.params;
        let dir = self.dir();
        let ctx = OutputContext {
            reference: self.reference,
            spin: self.reference.omega_b0.x,
            boresight: p.boresight_deg.to_radians(),
            dir,
            l_b: self.l_b,
            tilt0_deg: (self.reference.trim.q_payload() * Vec3::x())
                .angle(&Vec3::new(0.0, 0.0, -1.0))
                .to_degrees(),
        };
        let n_samples = (p.duration_s / p.sample_dt_s).round() as usize;
        let nonlinear = self.nonlinear(amplitude, &ctx)?;
        let lin9 = self.linear_9dof(amplitude, &ctx, n_samples);
        let lin5 = self.linear_5dof(amplitude, &ctx, n_samples);
        let nl = nonlinear.series;
        let comparison = compare(&nl, &lin9, &lin5);
        let gust_end =
            p.gust_onset_s + self.ramp_s + p.gust_hold_s.map_or(0.0, |h| h + self.ramp_s);
        let t_fit = gust_end + p.fit_delay_s;
        let decay_fit = fit_decay(&nl.t_s, &nl.payload_pitch_deg, t_fit);
        let identified_modes = identify(&nl.t_s, &nl.payload_pitch_deg, t_fit, p.sample_dt_s);
        let status = gust_status(
            nonlinear.stop_reason.is_some(),
            decay_fit.as_ref(),
            &nonlinear.tilt_change_deg,
            p.sample_dt_s,
        );
        Ok(GustResponse {
            amplitude_mps: amplitude,
            status,
            stop_reason: nonlinear.stop_reason,
            ramp_s: self.ramp_s,
            nonlinear: nl,
            linear_9dof: lin9,
            linear_5dof: lin5,
            comparison,
            decay_fit,
            identified_modes,
            nonlinear_rhs_evaluations: nonlinear.rhs_evaluations,
        })
    }

    /// The nonlinear 9DOF model from the trim through the 1-cosine gust (dopri5), stopped when
    /// the payload tilt leaves the trim's by more than `max_attitude_error_deg` or the joint
    /// speed exceeds `max_airspeed_ratio` times the trim's (an unstable system's response is a
    /// result).
    fn nonlinear(
        &self,
        amplitude: f64,
        ctx: &OutputContext,
    ) -> Result<NonlinearRun, crate::StabilityError> {
        let p = self.params;
        let dir = ctx.dir;
        let mut m = self.model.clone();
        m.wind = WindField::new(
            &WindParams {
                gust: Some(GustParams {
                    amplitude_mps: amplitude,
                    direction: [dir.x, dir.y, 0.0],
                    from_deg: None,
                    start_time_s: Some(p.gust_onset_s),
                    duration_s: Some(self.ramp_s),
                    hold_s: p.gust_hold_s,
                    start_altitude_m: None,
                    length_m: None,
                    hold_m: None,
                }),
                ..Default::default()
            },
            None,
            p.duration_s,
        );
        let settings = RunSettings {
            integrator: IntegratorParams {
                method: IntegratorMethod::Dopri5,
                rtol: p.integrator_rtol,
                atol: p.integrator_rtol,
                dt_max_s: 0.05,
                dt_initial_s: 1e-3,
                ..Default::default()
            },
            max_time_s: p.duration_s,
            sample_dt_s: p.sample_dt_s,
            stop_at_ground: true,
        };
        let mut nl = GustSeries::default();
        // Bounds: an unstable system's response is a result; it stops when it leaves them.
        let v_trim = self.reference.trim.velocity().norm().max(1e-9);
        let mut bound: Option<String> = None;
        let down = Vec3::new(0.0, 0.0, -1.0);
        let tilt_of = |q: paradyn_core::UnitQuat| (q * Vec3::x()).angle(&down).to_degrees();
        let ptilt0 = tilt_of(self.reference.trim.q_parachute());
        // Largest tilt change of either body from the trim, deg, per sample.
        let mut dev: Vec<f64> = Vec::new();
        let out = simulate_from(&m, &settings, self.reference.trim, |s| {
            nl.push(s.state, amplitude * self.shape(s.t), ctx);
            dev.push(
                (tilt_of(s.state.q_payload()) - ctx.tilt0_deg)
                    .abs()
                    .max((tilt_of(s.state.q_parachute()) - ptilt0).abs()),
            );
            let tilt = nl.payload_tilt_deg.last().copied().unwrap_or(0.0);
            let v = s.state.velocity().norm();
            if (tilt - ctx.tilt0_deg).abs() > p.max_attitude_error_deg {
                bound = Some(format!(
                    "payload tilt {tilt:.1} deg from the trim's {:.1} deg at t = {:.2} s \
                     (stability.max_attitude_error_deg = {})",
                    ctx.tilt0_deg, s.t, p.max_attitude_error_deg
                ));
                return Control::Stop;
            }
            if v > p.max_airspeed_ratio * v_trim {
                bound = Some(format!(
                    "joint speed {v:.1} m/s, {:.1} times the trim's, at t = {:.2} s \
                     (stability.max_airspeed_ratio = {})",
                    v / v_trim,
                    s.t,
                    p.max_airspeed_ratio
                ));
                return Control::Stop;
            }
            Control::Continue
        });
        let stop_reason = match (out.reason, bound) {
            (StopReason::MaxTime, _) => None,
            (StopReason::Stopped, Some(b)) => Some(b),
            (StopReason::NonFinite { t_s }, _) => {
                Some(format!("the state became non-finite after t = {t_s:.3} s"))
            }
            (reason, _) => {
                return Err(crate::StabilityError::Simulation {
                    amplitude_mps: amplitude,
                    reason: format!(
                        "{reason} at t = {} s (raise stability.altitude_m above the \
                         descent of duration_s)",
                        out.final_state.t
                    ),
                });
            }
        };
        Ok(NonlinearRun {
            series: nl,
            tilt_change_deg: dev,
            stop_reason,
            rhs_evaluations: out.rhs_evaluations,
        })
    }

    /// The linearised 9DOF model, `x' = A x + B u` with the joint's position `r' = dV`
    /// appended, by RK4 from the trim.
    fn linear_9dof(&self, amplitude: f64, ctx: &OutputContext, n_samples: usize) -> GustSeries {
        let n = NX + 3;
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (NX, NX)).copy_from(self.a9);
        for k in 0..3 {
            a[(NX + k, XV + k)] = 1.0;
        }
        let mut b = DVector::zeros(n);
        b.rows_mut(0, NX).copy_from(self.b9);
        let mut lin9 = GustSeries::default();
        rk4_linear(
            &a,
            &b,
            |t| amplitude * self.shape(t),
            self.params,
            n_samples,
            |t, x| {
                let dr = Vec3::new(x[NX], x[NX + 1], x[NX + 2]);
                let s = self.reference.state(x.as_slice(), t, &dr);
                lin9.push(&s, amplitude * self.shape(t), ctx);
            },
        );
        lin9
    }

    /// The linear 5DOF model in the gust's vertical plane, with the lateral position
    /// `y' = v_y` appended, by RK4 from the trim; its states are mapped back to 9DOF states
    /// (the payload keeps spinning about its tilted axis: `w = E(phi) w0 + swing rate`).
    fn linear_5dof(&self, amplitude: f64, ctx: &OutputContext, n_samples: usize) -> GustSeries {
        let (ey, en) = five::plane_axes(&self.params.gust_direction);
        let a5m = self.five.a_matrix();
        let mut a5 = DMatrix::zeros(6, 6);
        for i in 0..5 {
            for j in 0..5 {
                a5[(i, j)] = a5m[(i, j)];
            }
        }
        a5[(5, five::VY)] = 1.0;
        let mut b5 = DVector::zeros(6);
        for i in 0..5 {
            b5[i] = self.five.b[i];
        }
        let mut lin5 = GustSeries::default();
        let wb0 = self.reference.wb0;
        rk4_linear(
            &a5,
            &b5,
            |t| amplitude * self.shape(t),
            self.params,
            n_samples,
            |t, x| {
                let mut x15 = [0.0; NX];
                let pb = en * x[five::TB];
                let pp = en * x[five::TP];
                let wb = en * x[five::WB] + pb.cross(&wb0);
                let wp = en * x[five::WP];
                let v = ey * x[five::VY];
                for k in 0..3 {
                    x15[XV + k] = v[k];
                    x15[XPB + k] = pb[k];
                    x15[XPP + k] = pp[k];
                    x15[XWB + k] = wb[k];
                    x15[XWP + k] = wp[k];
                }
                let s = self.reference.state(&x15, t, &(ey * x[5]));
                lin5.push(&s, amplitude * self.shape(t), ctx);
            },
        );
        lin5
    }
}

/// The nonlinear run of one gust.
struct NonlinearRun {
    /// Sampled response.
    series: GustSeries,
    /// Largest tilt change of either body from the trim, deg, per sample.
    tilt_change_deg: Vec<f64>,
    /// Why it stopped early (a bound or a non-finite state), if it did.
    stop_reason: Option<String>,
    /// Right-hand-side evaluations.
    rhs_evaluations: u64,
}

/// What the nonlinear response did. Where the bodies end up: in a steady wind a stable system
/// returns to its trim attitudes (it drifts with the air); one that diverged statically
/// settles elsewhere, `departed` when the mean tilt change over the last 2 s exceeds 1 deg and
/// a quarter of the peak change and it did not come back within half of that in the last
/// third of the run (a swing still ringing at the end of a short run did). A response with too few extrema for the envelope fit (an
/// overdamped return, as the default FSI canopy's strong restoring moment gives) has
/// `decayed` when its mean tilt change over the last 2 s is below 1 % of the peak's.
fn gust_status(
    diverged: bool,
    decay_fit: Option<&DecayFit>,
    dev: &[f64],
    sample_dt_s: f64,
) -> GustStatus {
    let peak_dev = dev.iter().fold(0.0f64, |m, d| m.max(*d));
    let tail = ((2.0 / sample_dt_s).round() as usize).clamp(1, dev.len().max(1));
    let end_dev = dev.iter().rev().take(tail).sum::<f64>() / tail.min(dev.len()).max(1) as f64;
    // A static departure stays away from the trim; a swing still ringing at the end of a
    // short run came back towards it within the last third of the run.
    let last_third = dev.len().div_ceil(3).max(1);
    let recent_min = dev
        .iter()
        .rev()
        .take(last_third)
        .fold(f64::INFINITY, |m, d| m.min(*d));
    let stays_away = recent_min > 0.5 * end_dev;
    match (diverged, decay_fit) {
        (true, _) => GustStatus::Diverged,
        _ if end_dev > 1.0 && end_dev > 0.25 * peak_dev && stays_away => GustStatus::Departed,
        (false, Some(f)) if f.a_per_s > 0.0 => GustStatus::Decayed,
        (false, None) if peak_dev > 0.0 && end_dev < 0.01 * peak_dev => GustStatus::Decayed,
        _ => GustStatus::Grew,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An overdamped return (no extrema to fit) is `decayed`; a response that holds half its
    /// peak without a fit is `grew` below the departure threshold and `departed` above it; a
    /// fitted envelope decides by its sign.
    #[test]
    fn an_overdamped_return_has_decayed() {
        let dt = 0.02;
        let t: Vec<f64> = (0..2000).map(|k| k as f64 * dt).collect();
        let over: Vec<f64> = t.iter().map(|t| 10.0 * t * (-t).exp()).collect();
        assert!(fit_decay(&t, &over, 2.0).is_none());
        assert_eq!(gust_status(false, None, &over, dt), GustStatus::Decayed);
        let held: Vec<f64> = t.iter().map(|t| 0.8 * (1.0 - (-t).exp())).collect();
        assert_eq!(gust_status(false, None, &held, dt), GustStatus::Grew);
        let far: Vec<f64> = held.iter().map(|v| 5.0 * v).collect();
        assert_eq!(gust_status(false, None, &far, dt), GustStatus::Departed);
        let ring: Vec<f64> = t
            .iter()
            .map(|t| (-0.3 * t).exp() * (3.0 * t).sin())
            .collect();
        let fit = fit_decay(&t, &ring, 1.0).unwrap();
        assert!((fit.a_per_s - 0.3).abs() < 0.01, "{}", fit.a_per_s);
        let dev: Vec<f64> = ring.iter().map(|v| v.abs()).collect();
        assert_eq!(
            gust_status(false, Some(&fit), &dev, dt),
            GustStatus::Decayed
        );
        assert_eq!(
            gust_status(true, Some(&fit), &dev, dt),
            GustStatus::Diverged
        );
        // A slow swing cut short at one of its peaks (over the last 2 s a mean of 40 % of its
        // largest, past the departure threshold) is still decaying, not departed.
        let t15: Vec<f64> = (0..770).map(|k| k as f64 * dt).collect();
        let slow: Vec<f64> = t15
            .iter()
            .map(|t| 10.0 * (-0.05 * t).exp() * (0.92 * t).sin())
            .collect();
        let fit = fit_decay(&t15, &slow, 1.0).unwrap();
        let dev: Vec<f64> = slow.iter().map(|v| v.abs()).collect();
        assert_eq!(
            gust_status(false, Some(&fit), &dev, dt),
            GustStatus::Decayed
        );
    }
}

impl GustResponse {
    /// The identified mode nearest in frequency to `omega` (within 10 %), if any.
    pub fn identified_near(&self, omega: f64) -> Option<IdentifiedMode> {
        self.identified_modes
            .iter()
            .filter(|m| (m.omega_rad_s - omega).abs() <= 0.1 * omega)
            .min_by(|a, b| {
                (a.omega_rad_s - omega)
                    .abs()
                    .total_cmp(&(b.omega_rad_s - omega).abs())
            })
            .copied()
    }
}

/// Matrix-pencil identification of `theta(t)` from `t_start` on, decimated to about 0.04 s
/// (ample for the modes of interest, and it keeps the Hankel matrix small).
fn identify(t: &[f64], theta: &[f64], t_start: f64, dt: f64) -> Vec<IdentifiedMode> {
    let step = ((0.04 / dt).round() as usize).max(1);
    let y: Vec<f64> = t
        .iter()
        .zip(theta)
        .filter(|(ti, _)| **ti >= t_start)
        .map(|(_, v)| *v)
        .step_by(step)
        .collect();
    matrix_pencil(&y, dt * step as f64, 24, 1e-7)
}

/// Classical RK4 of `x' = A x + B u(t)` from `x = 0`, with steps no longer than
/// `linear_dt_s` that end on every output sample; `observe(t, x)` at each sample.
fn rk4_linear<U: Fn(f64) -> f64, O: FnMut(f64, &DVector<f64>)>(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    u: U,
    p: &StabilityParams,
    n_samples: usize,
    mut observe: O,
) {
    let n = a.nrows();
    let mut x = DVector::zeros(n);
    let f = |t: f64, x: &DVector<f64>| a * x + b * u(t);
    let sub = (p.sample_dt_s / p.linear_dt_s).ceil().max(1.0) as usize;
    let h = p.sample_dt_s / sub as f64;
    observe(0.0, &x);
    for k in 0..n_samples {
        let t0 = k as f64 * p.sample_dt_s;
        for j in 0..sub {
            let t = t0 + j as f64 * h;
            let k1 = f(t, &x);
            let k2 = f(t + 0.5 * h, &(&x + &k1 * (0.5 * h)));
            let k3 = f(t + 0.5 * h, &(&x + &k2 * (0.5 * h)));
            let k4 = f(t + h, &(&x + &k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        observe((k + 1) as f64 * p.sample_dt_s, &x);
    }
}

fn compare(nl: &GustSeries, l9: &GustSeries, l5: &GustSeries) -> GustComparison {
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let maxdiff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
    };
    let pn = peak(&nl.payload_pitch_deg);
    let d9 = maxdiff(&nl.payload_pitch_deg, &l9.payload_pitch_deg);
    let d5 = maxdiff(&nl.payload_pitch_deg, &l5.payload_pitch_deg);
    GustComparison {
        peak_pitch_nonlinear_deg: pn,
        peak_pitch_linear_9dof_deg: peak(&l9.payload_pitch_deg),
        peak_pitch_linear_5dof_deg: peak(&l5.payload_pitch_deg),
        max_pitch_difference_9dof_deg: d9,
        max_pitch_difference_9dof_rel: d9 / pn.max(1e-300),
        max_pitch_difference_5dof_deg: d5,
        max_pitch_difference_5dof_rel: d5 / pn.max(1e-300),
    }
}

/// Fit `ln|theta_k| = ln theta0 - a (t_k - t_ref)` by least squares to the extrema of
/// `theta(t)` after `t_start` (refined by a parabola through the three samples around each).
pub fn fit_decay(t: &[f64], theta: &[f64], t_start: f64) -> Option<DecayFit> {
    let amax = theta.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut pt = Vec::new();
    let mut pv = Vec::new();
    for i in 1..theta.len().saturating_sub(1) {
        if t[i] < t_start {
            continue;
        }
        let (a, b, c) = (theta[i - 1], theta[i], theta[i + 1]);
        let is_max = b > a && b >= c;
        let is_min = b < a && b <= c;
        if !(is_max || is_min) || b.abs() < 1e-9 * amax.max(1e-300) {
            continue;
        }
        // Parabola through (-1, a), (0, b), (1, c).
        let den = a - 2.0 * b + c;
        let (dx, val) = if den != 0.0 {
            let dx = 0.5 * (a - c) / den;
            (dx, b - 0.25 * (a - c) * dx)
        } else {
            (0.0, b)
        };
        let dt = t[i + 1] - t[i];
        pt.push(t[i] + dx * dt);
        pv.push(val.abs());
    }
    if pt.len() < 3 {
        return None;
    }
    let t_ref = t_start;
    let n = pt.len() as f64;
    let xs: Vec<f64> = pt.iter().map(|v| v - t_ref).collect();
    let ys: Vec<f64> = pv.iter().map(|v| v.ln()).collect();
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let icpt = my - slope * mx;
    let rms = (xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (y - icpt - slope * x).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    Some(DecayFit {
        a_per_s: -slope,
        theta0_deg: icpt.exp(),
        t_ref_s: t_ref,
        peak_times_s: pt,
        peak_values_deg: pv,
        log_rms_residual: rms,
    })
}

/// A damped mode identified in a time series: `sigma + i omega` and its amplitude.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IdentifiedMode {
    /// Damping rate sigma, 1/s.
    pub sigma_per_s: f64,
    /// Angular frequency omega >= 0, rad/s.
    pub omega_rad_s: f64,
    /// Amplitude (of the pair, for oscillatory modes) at the window start, in the signal's
    /// units.
    pub amplitude: f64,
}

/// Modal identification by the matrix-pencil method (Hua and Sarkar, IEEE Trans. ASSP 38,
/// 1990): the signal `y_k = sum_i a_i z_i^k` sampled at `dt` gives a Hankel matrix whose
/// leading right singular vectors are shift-invariant, `V[1..] = V[..L] Psi`, and the
/// eigenvalues of `Psi` are `z_i = exp(lambda_i dt)`. The model order is the number of
/// singular values above `rel_tol` times the largest (at most `max_order`). Returns the modes
/// with `omega >= 0`, largest amplitude first.
pub fn matrix_pencil(y: &[f64], dt: f64, max_order: usize, rel_tol: f64) -> Vec<IdentifiedMode> {
    let n = y.len();
    if n < 12 {
        return Vec::new();
    }
    let l = n / 3;
    let rows = n - l;
    let h = DMatrix::from_fn(rows, l + 1, |i, j| y[i + j]);
    let svd = h.svd(false, true);
    let Some(vt) = svd.v_t else {
        return Vec::new();
    };
    let s = &svd.singular_values;
    // nalgebra does not sort the singular values: order them.
    let mut idx: Vec<usize> = (0..s.len()).collect();
    idx.sort_by(|&a, &b| s[b].total_cmp(&s[a]));
    let s0 = s[idx[0]];
    if s0 <= 0.0 {
        return Vec::new();
    }
    let m = idx
        .iter()
        .take_while(|&&k| s[k] > rel_tol * s0)
        .count()
        .clamp(1, max_order.min(l - 1));
    // V' = leading right singular vectors as columns, (l+1) x m.
    let v = DMatrix::from_fn(l + 1, m, |i, j| vt[(idx[j], i)]);
    let v1 = v.rows(0, l).into_owned();
    let v2 = v.rows(1, l).into_owned();
    let Ok(p1) = v1.pseudo_inverse(1e-12) else {
        return Vec::new();
    };
    let psi = p1 * v2;
    let Ok(eig) = crate::modes::eigen(&psi) else {
        return Vec::new();
    };
    let z: Vec<faer::c64> = eig.iter().map(|(l, _)| *l).collect();
    // Amplitudes by least squares on y_k = sum a_i z_i^k (complex; real and imaginary
    // parts stacked).
    let mm = z.len();
    let mut a_re = DMatrix::zeros(2 * n, 2 * mm);
    let mut b = DVector::zeros(2 * n);
    for (k, &yk) in y.iter().enumerate() {
        b[k] = yk;
        for (i, zi) in z.iter().enumerate() {
            let p = zi.powf(k as f64);
            // (ar + i ai)(pr + i pi) = (ar pr - ai pi) + i (ar pi + ai pr)
            a_re[(k, 2 * i)] = p.re;
            a_re[(k, 2 * i + 1)] = -p.im;
            a_re[(n + k, 2 * i)] = p.im;
            a_re[(n + k, 2 * i + 1)] = p.re;
        }
    }
    let amps = a_re
        .svd(true, true)
        .solve(&b, 1e-12)
        .unwrap_or_else(|_| DVector::zeros(2 * mm));
    let mut out: Vec<IdentifiedMode> = z
        .iter()
        .enumerate()
        .filter(|(_, zi)| zi.im >= -1e-12 && zi.norm() > 0.0)
        .map(|(i, zi)| {
            let lam_re = zi.norm().ln() / dt;
            let lam_im = zi.im.atan2(zi.re) / dt;
            let a = (amps[2 * i].powi(2) + amps[2 * i + 1].powi(2)).sqrt();
            IdentifiedMode {
                sigma_per_s: lam_re,
                omega_rad_s: lam_im.abs(),
                amplitude: if lam_im.abs() > 1e-9 { 2.0 * a } else { a },
            }
        })
        .collect();
    out.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
    out
}
