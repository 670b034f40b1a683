//! Release from an aircraft and deployment to line stretch and snatch (`flight.release`).
//!
//! Before the canopy opens, the parachute is not a rigid body hinged at O: it is a pack that
//! leaves the payload and pays its lines out along the relative wind. This phase is flown by
//! its own small model, then handed to the 9DOF model with the canopy streaming behind the
//! payload along the line:
//!
//! - the payload is the 9DOF model's rigid body (its table loads, gravity, and the line force
//!   at O); the parachute is a point mass `m_c` (the whole parachute) with the drag area of
//!   the pack (`flight.deployment.packed_drag_area_m2`, plus the pilot chute's
//!   `pilot_chute_drag_area_m2` when deployed by pilot chute);
//! - the lines are one tension-only, damped elastic tie of rest length `L` (the distance from
//!   O of the parachute's cm, `parachute.cm_distance_m`, where the 9DOF model puts it):
//!   `T = max(0, EA eps + C deps/dt)` for `eps = (d - L)/L > 0`, `EA` and `C` summed over the
//!   lines ([`crate::ParachuteBody::lines_ea_n`], `lines_damping_n_s`);
//! - **static line**: the deployment bag stays tied to the aircraft, which flies on at its
//!   ground speed; line stretch is when O is `static_line_length_m + L` from the aircraft's
//!   static-line anchor, and the parachute then leaves the bag at the aircraft's velocity, `L`
//!   from O towards the aircraft;
//! - **pilot chute**: the pack leaves O with O's velocity at release and is pulled back by
//!   its pilot chute's drag; line stretch is when it is `L` from O;
//! - **snatch**: after line stretch the tie stretches and decelerates the parachute's mass
//!   relative to the payload; the peak tension is the snatch force. The phase ends at the
//!   first maximum of the stretch (the relative velocity along the line is then zero): the
//!   9DOF model takes over with the parachute axis along the line, its rate from the relative
//!   velocity across the line, O's velocity from the total momentum, and the inflation clock
//!   started at line stretch. The tie's elastic energy at that instant is dropped (reported).
//!
//! The step is fixed and resolves the tie's natural period: `dt = min(1 ms, 0.02 / omega)`
//! with `omega = sqrt(k / m_eff)`, `k = EA / L`, `m_eff = m_b m_c / (m_b + m_c)` (about 100
//! steps a period), so that the snatch and slack-taut transitions stay accurate and finite for
//! any line stiffness. Classical RK4, quaternion renormalised after each step.

use crate::loads::{AeroInput, LoadModel};
use crate::model::{Diagnostics, Model, State};
use crate::params::{Deployment, ReleaseParams};
use paradyn_core::{angle_of_attack, quat_derivative, Quat, UnitQuat, Vec3};
use serde::{Deserialize, Serialize};

/// What the deployment phase reports.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DeploymentReport {
    /// Time of line stretch, s.
    pub line_stretch_time_s: f64,
    /// Peak line tension during the snatch, N.
    pub snatch_force_n: f64,
    /// Time of the peak, s.
    pub snatch_time_s: f64,
    /// Time the 9DOF model took over (first maximum of the stretch), s.
    pub handover_time_s: f64,
    /// Elastic energy in the lines at the hand-over, dropped there, J.
    pub dropped_elastic_energy_j: f64,
    /// Airspeed of O at line stretch, m/s.
    pub line_stretch_airspeed_mps: f64,
    /// Speed of the pack away from O along the line at line stretch, m/s (what the snatch
    /// must take out).
    pub line_stretch_relative_speed_mps: f64,
    /// Angle between the line (from O to the pack) and O's air-relative velocity reversed at
    /// the hand-over, deg: 0 when the canopy streams straight behind the payload.
    pub stream_angle_deg: f64,
}

/// How the deployment phase ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DeploymentEnd {
    /// Snatch done: fly on with the 9DOF model from this state.
    Handover(State),
    /// The payload reached the ground during deployment at this state.
    Landed(State),
    /// Stopped by the observer, at max time, or non-finite: the last good state.
    Stopped(State, DeployStop),
}

/// Why a deployment stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeployStop {
    /// The observer asked to stop.
    Observer,
    /// `flight.max_time_s` reached.
    MaxTime,
    /// The state became non-finite.
    NonFinite,
}

const NY: usize = 19;
const IR: usize = 0;
const IV: usize = 3;
const IQ: usize = 6;
const IW: usize = 10;
const IRK: usize = 13;
const IVK: usize = 16;

#[inline]
fn v3(y: &[f64; NY], i: usize) -> Vec3 {
    Vec3::new(y[i], y[i + 1], y[i + 2])
}
#[inline]
fn put3(y: &mut [f64; NY], i: usize, v: &Vec3) {
    y[i] = v.x;
    y[i + 1] = v.y;
    y[i + 2] = v.z;
}

/// The aircraft's position (its static-line anchor) and velocity at `t`.
fn aircraft(rel: &ReleaseParams, t: f64) -> (Vec3, Vec3) {
    let v = rel.velocity();
    (rel.position() + v * t, v)
}

/// The deployment model, borrowed from the 9DOF model (mass properties, loads, wind).
struct Deploy<'a, L: LoadModel> {
    m: &'a Model<L>,
    rel: ReleaseParams,
    /// Pack attached (lines can pull) from this time on; before it (static line) the pack
    /// rides with the aircraft.
    attached: bool,
    ea: f64,
    c: f64,
    l: f64,
    drag_area: f64,
}

impl<L: LoadModel> Deploy<'_, L> {
    /// Line tension magnitude and the unit vector from O to the pack.
    fn tension(&self, y: &[f64; NY]) -> (f64, Vec3, f64) {
        let rel = v3(y, IRK) - v3(y, IR);
        let d = rel.norm();
        if !self.attached || d <= self.l || d == 0.0 {
            return (0.0, Vec3::zeros(), d);
        }
        let e = rel / d;
        let ddot = e.dot(&(v3(y, IVK) - v3(y, IV)));
        let eps = (d - self.l) / self.l;
        let t = (self.ea * eps + self.c * ddot / self.l).max(0.0);
        (t, e, d)
    }

    fn payload_input(&self, t: f64, y: &[f64; NY]) -> AeroInput {
        let qb = UnitQuat::new_normalize(Quat::new(y[IQ], y[IQ + 1], y[IQ + 2], y[IQ + 3]));
        let rb = qb.to_rotation_matrix();
        let wb = v3(y, IW);
        let arm = rb * self.m.payload_cm();
        let r_c = v3(y, IR) + arm;
        let v_c = v3(y, IV) + rb * wb.cross(&self.m.payload_cm());
        let vrel = v_c - self.m.wind.velocity(t, &r_c);
        let axis = rb * Vec3::x();
        AeroInput {
            t,
            v_rel_w: vrel,
            alpha: angle_of_attack(&axis, &vrel),
            axis_w: axis,
            omega_w: rb * wb,
            arm_w: arm,
            density: self.m.density(r_c.z),
            inflation: 1.0,
        }
    }

    fn pack_drag(&self, t: f64, y: &[f64; NY]) -> (Vec3, Vec3) {
        let rk = v3(y, IRK);
        let vrel = v3(y, IVK) - self.m.wind.velocity(t, &rk);
        let q = 0.5 * self.m.density(rk.z) * vrel.norm();
        (-q * self.drag_area * vrel, vrel)
    }

    fn rhs(&self, t: f64, y: &[f64; NY], dy: &mut [f64; NY]) {
        let g = self.m.gravity;
        let (mb, mk) = (self.m.payload_mass(), self.m.body.mass_kg);
        let (tmag, e, _) = self.tension(y);
        let tvec = e * tmag; // on the payload at O, towards the pack
        let pin = self.payload_input(t, y);
        let pl = self.m.loads.payload(&pin);
        let q = Quat::new(y[IQ], y[IQ + 1], y[IQ + 2], y[IQ + 3]);
        let qb = UnitQuat::new_normalize(q);
        let rb = qb.to_rotation_matrix();
        let wb = v3(y, IW);
        let cb = self.m.payload_cm();
        let i_bc = self.m.payload_inertia_cm();
        // Moment about the payload cm (body axes): aero about O moved to the cm, plus the line
        // force at O (arm -c_b from the cm).
        let m_cm_w = pl.moment_o_w - pin.arm_w.cross(&pl.force_w);
        let m_b = rb.transpose() * m_cm_w + (-cb).cross(&(rb.transpose() * tvec));
        let wdot = i_bc
            .try_inverse()
            .map_or(Vec3::from_element(f64::NAN), |inv| {
                inv * (m_b - wb.cross(&(i_bc * wb)))
            });
        let a_cm = (pl.force_w + tvec) / mb + g;
        let vdot = a_cm - rb * wdot.cross(&cb) - rb * wb.cross(&wb.cross(&cb));
        dy[IR..IR + 3].copy_from_slice(&y[IV..IV + 3]);
        put3(dy, IV, &vdot);
        let qd = quat_derivative(&q, &wb);
        dy[IQ] = qd.w;
        dy[IQ + 1] = qd.i;
        dy[IQ + 2] = qd.j;
        dy[IQ + 3] = qd.k;
        put3(dy, IW, &wdot);
        if self.attached {
            let (drag, _) = self.pack_drag(t, y);
            dy[IRK..IRK + 3].copy_from_slice(&y[IVK..IVK + 3]);
            put3(dy, IVK, &((drag - tvec) / mk + g));
        } else {
            let (_, va) = aircraft(&self.rel, t);
            put3(dy, IRK, &va);
            put3(dy, IVK, &Vec3::zeros());
        }
    }

    fn rk4(&self, t: f64, y: &[f64; NY], h: f64) -> [f64; NY] {
        let stage = |k: &[f64; NY], c: f64| -> [f64; NY] {
            let mut o = *y;
            o.iter_mut().zip(k).for_each(|(o, k)| *o += c * k);
            o
        };
        let mut k1 = [0.0; NY];
        let mut k2 = [0.0; NY];
        let mut k3 = [0.0; NY];
        let mut k4 = [0.0; NY];
        self.rhs(t, y, &mut k1);
        self.rhs(t + 0.5 * h, &stage(&k1, 0.5 * h), &mut k2);
        self.rhs(t + 0.5 * h, &stage(&k2, 0.5 * h), &mut k3);
        self.rhs(t + h, &stage(&k3, h), &mut k4);
        let mut out = *y;
        for (j, o) in out.iter_mut().enumerate() {
            *o += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        let n = (out[IQ..IQ + 4].iter().map(|v| v * v).sum::<f64>()).sqrt();
        if n > 0.0 && n.is_finite() {
            out[IQ..IQ + 4].iter_mut().for_each(|v| *v /= n);
        }
        out
    }

    /// The 9DOF state that describes a deployment state: parachute axis along the line from
    /// the pack to O, its rate from the relative velocity across the line.
    fn as_state(&self, t: f64, y: &[f64; NY], t_ls: Option<f64>) -> State {
        let r = v3(y, IR);
        let v = v3(y, IV);
        let qb = UnitQuat::new_normalize(Quat::new(y[IQ], y[IQ + 1], y[IQ + 2], y[IQ + 3]));
        let rel = v3(y, IRK) - r;
        let d = rel.norm();
        let (qp, wp) = if d > 1e-9 {
            let xp = -rel / d;
            let qp = UnitQuat::rotation_between(&Vec3::x(), &xp)
                .unwrap_or_else(|| UnitQuat::from_scaled_axis(Vec3::z() * std::f64::consts::PI));
            let w_world = rel.cross(&(v3(y, IVK) - v)) / (d * d);
            (qp, qp.inverse() * w_world)
        } else {
            // Pack still at O: the parachute points back along the payload.
            let xp = qb * Vec3::x();
            let qp = UnitQuat::rotation_between(&Vec3::x(), &xp).unwrap_or(qb);
            (qp, Vec3::zeros())
        };
        let mut s = State::new(t, r, v, qp, qb, wp, v3(y, IW));
        s.line_stretch_time_s = t_ls;
        s
    }

    /// Diagnostics of a deployment state, in the 9DOF model's record format.
    fn diagnostics(&self, t: f64, y: &[f64; NY], t_ls: Option<f64>) -> Diagnostics {
        let s = self.as_state(t, y, t_ls);
        let pin = self.payload_input(t, y);
        let pl = self.m.loads.payload(&pin);
        let (tmag, _, _) = self.tension(y);
        let (drag, vrel_k) = if self.attached {
            self.pack_drag(t, y)
        } else {
            (Vec3::zeros(), Vec3::zeros())
        };
        let (mb, mk) = (self.m.payload_mass(), self.m.body.mass_kg);
        let rb = s.q_payload().to_rotation_matrix();
        let cb = self.m.payload_cm();
        let wb = v3(y, IW);
        let r_bc = v3(y, IR) + rb * cb;
        let v_bc = v3(y, IV) + rb * wb.cross(&cb);
        let (rk, vk) = (v3(y, IRK), v3(y, IVK));
        let i_bc = self.m.payload_inertia_cm();
        let ke = 0.5 * mb * v_bc.norm_squared()
            + 0.5 * wb.dot(&(i_bc * wb))
            + 0.5 * mk * vk.norm_squared();
        let pe = -(self.m.gravity.dot(&r_bc) * mb + self.m.gravity.dot(&rk) * mk);
        let axis_p = s.q_parachute() * Vec3::x();
        Diagnostics {
            t,
            line_force_n: tmag,
            alpha_parachute_rad: angle_of_attack(&axis_p, &vrel_k),
            alpha_payload_rad: pin.alpha,
            airspeed_parachute_mps: vrel_k.norm(),
            airspeed_payload_mps: pin.v_rel_w.norm(),
            force_parachute_n: drag.into(),
            moment_parachute_nm: [0.0; 3],
            force_payload_n: pl.force_w.into(),
            moment_payload_nm: pl.moment_o_w.into(),
            coeffs_parachute: [0.0; 2],
            coeffs_payload: pl.coefficients,
            inflation: 0.0,
            linear_momentum: (v_bc * mb + vk * mk).into(),
            angular_momentum: (r_bc.cross(&(v_bc * mb)) + rb * (i_bc * wb) + rk.cross(&(vk * mk)))
                .into(),
            kinetic_energy_j: ke,
            potential_energy_j: pe,
            apparent_kinetic_energy_j: 0.0,
            nose_altitude_m: self.m.nose_altitude(&s.y),
            payload_spin_rad_s: wb.x,
        }
    }
}

impl<'a, L: LoadModel> Deploy<'a, L> {
    /// The phase for `model` released as `rel`: the pack is attached from the start with a
    /// pilot chute (its drag area added to the packed one), after the static line pays out
    /// otherwise.
    fn new(model: &'a Model<L>, rel: &ReleaseParams) -> Self {
        let body = &model.body;
        let dep = &model.deployment;
        Self {
            m: model,
            rel: *rel,
            attached: rel.deployment == Deployment::PilotChute,
            ea: body.lines_ea_n,
            c: body.lines_damping_n_s,
            l: body.cm_distance_m.max(1e-3),
            drag_area: dep.packed_drag_area_m2
                + if rel.deployment == Deployment::PilotChute {
                    dep.pilot_chute_drag_area_m2
                } else {
                    0.0
                },
        }
    }

    /// The step: `h = sample_dt / ceil(sample_dt / dt_max)` (whole steps per sample), with
    /// `dt_max = min(0.02 / omega, 1 ms)` and `omega = sqrt(k / m_eff)` the snatch frequency of
    /// the lines (`k = EA / L`, `m_eff = m_b m_k / (m_b + m_k)`).
    fn step(&self, sample_dt: f64) -> f64 {
        let (mb, mk) = (self.m.payload_mass(), self.m.body.mass_kg.max(1e-9));
        let k = self.m.body.lines_ea_n / self.l;
        let m_eff = mb * mk / (mb + mk);
        let omega = (k / m_eff).sqrt();
        let dt_max = if omega > 0.0 {
            (0.02 / omega).min(1e-3)
        } else {
            1e-3
        };
        let n_sub = (sample_dt / dt_max).ceil().max(1.0);
        sample_dt / n_sub
    }

    /// Static line at time `t`: the pack rides with the aircraft's anchor until O is the
    /// static line's length plus the lines' away from it; then the parachute leaves the bag,
    /// stretched along the line from O, at the anchor's velocity.
    fn follow_static_line(&mut self, y: &mut [f64; NY], t: f64) {
        if self.attached {
            return;
        }
        let (ra, va) = aircraft(&self.rel, t);
        let to_anchor = ra - v3(y, IR);
        if to_anchor.norm() >= self.m.deployment.static_line_length_m + self.l {
            let e = to_anchor / to_anchor.norm();
            let rk = v3(y, IR) + e * self.l;
            put3(y, IRK, &rk);
            put3(y, IVK, &va);
            self.attached = true;
        } else {
            put3(y, IRK, &ra);
            put3(y, IVK, &va);
        }
    }
}

/// Initial state: payload at the release point with the aircraft's velocity, nose forward;
/// the pack at O (pilot chute) or at the aircraft's anchor (static line, same point at 0).
fn release_state(rel: &ReleaseParams) -> [f64; NY] {
    let (r0, v0) = aircraft(rel, 0.0);
    let fwd = if v0.norm() > 0.0 {
        v0 / v0.norm()
    } else {
        -Vec3::z()
    };
    let qb = UnitQuat::rotation_between(&Vec3::x(), &fwd)
        .unwrap_or_else(|| UnitQuat::from_scaled_axis(Vec3::z() * std::f64::consts::PI));
    let mut y = [0.0; NY];
    put3(&mut y, IR, &r0);
    put3(&mut y, IV, &v0);
    let q = qb.quaternion();
    y[IQ] = q.w;
    y[IQ + 1] = q.i;
    y[IQ + 2] = q.j;
    y[IQ + 3] = q.k;
    put3(&mut y, IRK, &r0);
    put3(&mut y, IVK, &v0);
    y
}

/// Rate of separation of the pack from O, `d' = (r_k - r_O) . (v_k - v_O) / d` (0 at
/// `d = 0`).
fn separation_rate(y: &[f64; NY], dist: f64) -> f64 {
    if dist > 0.0 {
        (v3(y, IRK) - v3(y, IR)).dot(&(v3(y, IVK) - v3(y, IV))) / dist
    } else {
        0.0
    }
}

/// Fly the release and deployment phase from the aircraft to the end of the snatch. The
/// observer is called at every multiple of `sample_dt` (and at the end) with the state mapped
/// to the 9DOF form and the deployment diagnostics; it returns `false` to stop.
pub fn deploy<L: LoadModel>(
    model: &Model<L>,
    rel: &ReleaseParams,
    max_time_s: f64,
    sample_dt: f64,
    mut observer: impl FnMut(&State, &Diagnostics) -> bool,
) -> (DeploymentEnd, DeploymentReport) {
    let mut d = Deploy::new(model, rel);
    let (l, h) = (d.l, d.step(sample_dt));
    let mut y = release_state(rel);
    let mut t = 0.0;
    let mut report = DeploymentReport::default();
    let mut t_ls: Option<f64> = None;
    let mut taut_seen = false;
    let mut n_sample: u64 = 0;
    if !observer(&d.as_state(t, &y, t_ls), &d.diagnostics(t, &y, t_ls)) {
        return (
            DeploymentEnd::Stopped(d.as_state(t, &y, t_ls), DeployStop::Observer),
            report,
        );
    }
    n_sample += 1;
    loop {
        if t >= max_time_s - 1e-12 {
            return (
                DeploymentEnd::Stopped(d.as_state(t, &y, t_ls), DeployStop::MaxTime),
                report,
            );
        }
        let y_new = d.rk4(t, &y, h);
        if !y_new.iter().all(|v| v.is_finite()) {
            return (
                DeploymentEnd::Stopped(d.as_state(t, &y, t_ls), DeployStop::NonFinite),
                report,
            );
        }
        let t_new = if ((n_sample as f64 * sample_dt) - (t + h)).abs() < 1e-9 * h {
            n_sample as f64 * sample_dt
        } else {
            t + h
        };
        y = y_new;
        t = t_new;
        d.follow_static_line(&mut y, t);
        let (tmag, e, dist) = d.tension(&y);
        if t_ls.is_none() && d.attached && dist >= l - 1e-9 {
            t_ls = Some(t);
            report.line_stretch_time_s = t;
            report.line_stretch_airspeed_mps = model.joint_airspeed(t, &d.as_state(t, &y, None).y);
            if dist > 0.0 {
                report.line_stretch_relative_speed_mps = separation_rate(&y, dist);
            }
        }
        if tmag > report.snatch_force_n {
            report.snatch_force_n = tmag;
            report.snatch_time_s = t;
        }
        let at_sample = (t - n_sample as f64 * sample_dt).abs() <= 1e-9 * h;
        // Ground during deployment.
        let s = d.as_state(t, &y, t_ls);
        if model.nose_altitude(&s.y) <= 0.0 {
            let _ = observer(&s, &d.diagnostics(t, &y, t_ls));
            return (DeploymentEnd::Landed(s), report);
        }
        if tmag > 0.0 {
            taut_seen = true;
        }
        if taut_seen && separation_rate(&y, dist) <= 0.0 {
            // End of the snatch: hand over to the 9DOF model.
            let s = end_of_snatch(&d, &mut report, t, &y, t_ls.unwrap_or(t), e, dist);
            return (DeploymentEnd::Handover(s), report);
        }
        if at_sample {
            n_sample += 1;
            if !observer(&s, &d.diagnostics(t, &y, t_ls)) {
                return (DeploymentEnd::Stopped(s, DeployStop::Observer), report);
            }
        }
    }
}

/// The end of the snatch at `t` (the pack stops separating from O): the 9DOF hand-over state,
/// with the elastic energy left in the lines (`EA L eps^2 / 2`, `eps = (d - L) / L`) and the
/// angle between the lines (`e`, from O to the pack) and the oncoming air recorded. The 9DOF
/// run reports the hand-over state as its first sample.
fn end_of_snatch<L: LoadModel>(
    d: &Deploy<L>,
    report: &mut DeploymentReport,
    t: f64,
    y: &[f64; NY],
    t_ls: f64,
    e: Vec3,
    dist: f64,
) -> State {
    let model = d.m;
    let l = d.l;
    let eps = ((dist - l) / l).max(0.0);
    report.dropped_elastic_energy_j = 0.5 * model.body.lines_ea_n * l * eps * eps;
    report.handover_time_s = t;
    let s = handover(model, d, t, y, t_ls);
    let vrel = s.velocity() - model.wind.velocity(t, &s.position());
    report.stream_angle_deg = if vrel.norm() > 0.0 {
        e.dot(&(-vrel / vrel.norm()))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    } else {
        0.0
    };
    s
}

/// The 9DOF state at the end of the snatch: O where it is, the parachute's axis along the
/// line, its rate from the pack's velocity across the line, and O's velocity such that the
/// total linear momentum is that of payload and pack.
fn handover<L: LoadModel>(
    model: &Model<L>,
    d: &Deploy<'_, L>,
    t: f64,
    y: &[f64; NY],
    t_ls: f64,
) -> State {
    let s = d.as_state(t, y, Some(t_ls));
    let (mb, mk) = (model.payload_mass(), model.body.mass_kg);
    let rb = s.q_payload().to_rotation_matrix();
    let rp = s.q_parachute().to_rotation_matrix();
    let cb = model.payload_cm();
    let cp = Vec3::new(-model.body.cm_distance_m, 0.0, 0.0);
    let wb = s.omega_payload();
    let wp = s.omega_parachute();
    let v_bc = s.velocity() + rb * wb.cross(&cb);
    let p = v_bc * mb + v3(y, IVK) * mk;
    let v_o = (p - rb * wb.cross(&cb) * mb - rp * wp.cross(&cp) * mk) / (mb + mk);
    let mut out = State::new(t, s.position(), v_o, s.q_parachute(), s.q_payload(), wp, wb);
    out.line_stretch_time_s = Some(t_ls);
    out
}
