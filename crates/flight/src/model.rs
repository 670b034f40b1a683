//! The 9DOF parachute-payload model: two rigid bodies, the parachute `p` (canopy and lines,
//! with apparent mass) and the payload `b`, joined by a spherical joint at O (the paper's
//! sec. 3.1, re-derived; see docs/flight-dynamics.md for the derivation and for why the
//! paper's eqs. 3-12 were changed).
//!
//! Unknowns `x = [dV_O/dt (world); dOmega_p/dt (p axes); dOmega_b/dt (b axes)]`, from
//! `M x = b`, with `R_i` body-to-world, `c_p = (-l_p, 0, 0)` (parachute cm), `c_b = (l_b,
//! 0, 0)` (payload cm), `~c = skew(c)`, real masses `m_c`, `m_b`, inertias about O `I_pO`,
//! `I_bO`, apparent mass `A = f diag(a11, a33, a33)`, `J = f diag(a44, a66, a66)` acting at the
//! canopy's centre of pressure `c_a = (-l_cp, 0, 0)` on the airspeed
//! `u = R_p^T (V_O - w) + Omega_p x c_a` (the same point and airspeed as the canopy's loads):
//!
//! ```text
//! M = | (m_b + m_c) E + R_p A R_p^T          -R_p (m_c ~c_p + A ~c_a)   -m_b R_b ~c_b |
//!     | (m_c ~c_p + A ~c_a)^T R_p^T ...       I_pO + J + ~c_a^T A ~c_a   0            |
//!     | m_b ~c_b R_b^T                        0                          I_bO         |
//! b_1 = F_p + F_b + (m_b + m_c) g - m_b R_b (W_b x W_b x c_b) - m_c R_p (W_p x W_p x c_p)
//!       - R_p [A r_u + A' u + W_p x A u]
//! b_2 = R_p^T M_pO + ~c_p R_p^T m_c g - W_p x I_pO W_p - ~c_a [A r_u + A' u + W_p x A u]
//!       - J' W_p - W_p x J W_p - u x A u
//! b_3 = R_b^T M_bO + ~c_b R_b^T m_b g - W_b x I_bO W_b
//! ```
//! (the block (2,1) is the transpose of (1,2)). The Munk moment `- u x A u` (on by default,
//! `flight.apparent_mass.munk_moment`) completes Kirchhoff's equations: with it the kinetic
//! energy of the bodies and of the air they carry is conserved when no other load acts.
//! with `r_u = -W_p x R_p^T (V_O - w)` (the part of du/dt without unknowns) and `A' = df/dt A`.
//! Row 1 is the total linear momentum balance (the paper's eq. 6), row 2 the parachute's
//! moment balance about O (eq. 8), row 3 the payload's (eq. 7); `x = M^-1 b` is eq. 13.
//! Gravity acts on the real masses only. M is symmetric positive definite (the kinetic
//! energy's Hessian). Attitude: `q_dot = 1/2 q (x) (0, Omega)` (the paper's eq. 19 corrected).

use crate::atmosphere;
use crate::loads::{AeroInput, BodyLoads, LoadModel};
use crate::params::{
    ApparentMassParams, FlightParams, InitialParams, ParachuteBody, PayloadParams,
};
use crate::wind::WindField;
use nalgebra::{SMatrix, SVector};
use paradyn_core::{
    angle_of_attack, quat_derivative, quat_from_euler, skew, EulerAngles, Mat3, Quat, UnitQuat,
    Vec3,
};
use serde::{Deserialize, Serialize};

/// Length of the state vector.
pub const N: usize = 20;
/// Index of the joint position r_O (world, 3).
pub const IR: usize = 0;
/// Index of the joint velocity V_O (world, 3).
pub const IV: usize = 3;
/// Index of the parachute quaternion `[w, i, j, k]` (body to world, 4).
pub const IQP: usize = 6;
/// Index of the payload quaternion `[w, i, j, k]` (4).
pub const IQB: usize = 10;
/// Index of the parachute angular velocity (p axes, 3).
pub const IWP: usize = 14;
/// Index of the payload angular velocity (b axes, 3).
pub const IWB: usize = 17;

/// 9x9 generalized mass matrix.
pub type Mass9 = SMatrix<f64, 9, 9>;
/// 9-vector.
pub type Vec9 = SVector<f64, 9>;

/// The flight state: a flat vector with named indices, the time and the line-stretch time
/// (which selects the phase: packed, inflating, inflated).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Time, s.
    pub t: f64,
    /// `[r_O, V_O, q_p, q_b, Omega_p, Omega_b]`, see the `I*` indices.
    pub y: [f64; N],
    /// Time of line stretch, s (None: still packed).
    pub line_stretch_time_s: Option<f64>,
}

#[inline]
fn v3(y: &[f64; N], i: usize) -> Vec3 {
    Vec3::new(y[i], y[i + 1], y[i + 2])
}
#[inline]
fn q4(y: &[f64; N], i: usize) -> Quat {
    Quat::new(y[i], y[i + 1], y[i + 2], y[i + 3])
}
#[inline]
fn put3(y: &mut [f64; N], i: usize, v: &Vec3) {
    y[i] = v.x;
    y[i + 1] = v.y;
    y[i + 2] = v.z;
}
#[inline]
fn put4(y: &mut [f64; N], i: usize, q: &Quat) {
    y[i] = q.w;
    y[i + 1] = q.i;
    y[i + 2] = q.j;
    y[i + 3] = q.k;
}

impl State {
    /// Build from components.
    pub fn new(
        t: f64,
        r_o: Vec3,
        v_o: Vec3,
        q_p: UnitQuat,
        q_b: UnitQuat,
        omega_p: Vec3,
        omega_b: Vec3,
    ) -> Self {
        let mut y = [0.0; N];
        put3(&mut y, IR, &r_o);
        put3(&mut y, IV, &v_o);
        put4(&mut y, IQP, q_p.quaternion());
        put4(&mut y, IQB, q_b.quaternion());
        put3(&mut y, IWP, &omega_p);
        put3(&mut y, IWB, &omega_b);
        Self {
            t,
            y,
            line_stretch_time_s: None,
        }
    }
    /// Joint position (world), m.
    pub fn position(&self) -> Vec3 {
        v3(&self.y, IR)
    }
    /// Joint velocity (world), m/s.
    pub fn velocity(&self) -> Vec3 {
        v3(&self.y, IV)
    }
    /// Parachute attitude (body to world), normalised.
    pub fn q_parachute(&self) -> UnitQuat {
        UnitQuat::new_normalize(q4(&self.y, IQP))
    }
    /// Payload attitude (body to world), normalised.
    pub fn q_payload(&self) -> UnitQuat {
        UnitQuat::new_normalize(q4(&self.y, IQB))
    }
    /// Parachute angular velocity (body axes), rad/s.
    pub fn omega_parachute(&self) -> Vec3 {
        v3(&self.y, IWP)
    }
    /// Payload angular velocity (body axes), rad/s.
    pub fn omega_payload(&self) -> Vec3 {
        v3(&self.y, IWB)
    }
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.t.is_finite() && self.y.iter().all(|v| v.is_finite())
    }
    /// Renormalise both quaternions (after each integration step).
    pub fn renormalize(&mut self) {
        renormalize(&mut self.y);
    }
}

/// Renormalise both quaternions of a state vector.
#[inline]
pub fn renormalize(y: &mut [f64; N]) {
    for i in [IQP, IQB] {
        let n =
            (y[i] * y[i] + y[i + 1] * y[i + 1] + y[i + 2] * y[i + 2] + y[i + 3] * y[i + 3]).sqrt();
        if n > 0.0 && n.is_finite() {
            for k in 0..4 {
                y[i + k] /= n;
            }
        }
    }
}

/// Where the air density comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum AirDensity {
    /// US Standard Atmosphere 1976 at height above ground plus the ground elevation.
    Us76 {
        /// Ground elevation above mean sea level, m.
        ground_elevation_m: f64,
    },
    /// A sounding's atmosphere at height above ground plus the ground elevation.
    Sounding {
        /// Ground elevation above mean sea level, m.
        ground_elevation_m: f64,
        /// The sounding's levels.
        atmosphere: std::sync::Arc<crate::sounding::SoundingAtmosphere>,
    },
    /// Uniform density (verification), kg/m^3.
    Uniform(f64),
}

/// Everything the right-hand side computes at one state (also the diagnostics' source).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Eval {
    /// Canopy aerodynamic input (always `Some` from [`Model::evaluate`]).
    pub canopy_in: Option<AeroInput>,
    /// Payload aerodynamic input (always `Some` from [`Model::evaluate`]).
    pub payload_in: Option<AeroInput>,
    /// Canopy loads.
    pub canopy: BodyLoads,
    /// Payload loads.
    pub payload: BodyLoads,
    /// `[dV_O/dt, dOmega_p/dt, dOmega_b/dt]`.
    pub accel: [f64; 9],
    /// Force of the parachute on the payload at O (world), N: `m_b a_b - F_b - m_b g`.
    pub joint_force_w: Vec3,
    /// Inflation fraction f.
    pub inflation: f64,
    /// Apparent masses in effect (f times the inflated values).
    pub apparent_mass: crate::params::ApparentMass,
    /// Canopy airspeed vector in parachute axes (apparent-mass velocity u), m/s.
    pub u_canopy_p: Vec3,
}

/// Per-sample diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Time, s.
    pub t: f64,
    /// Magnitude of the joint (line) force between parachute and payload, N.
    pub line_force_n: f64,
    /// Canopy total angle of attack, rad.
    pub alpha_parachute_rad: f64,
    /// Payload total angle of attack, rad.
    pub alpha_payload_rad: f64,
    /// Canopy airspeed (at its centre of pressure), m/s.
    pub airspeed_parachute_mps: f64,
    /// Payload airspeed (at its cm), m/s.
    pub airspeed_payload_mps: f64,
    /// Canopy aerodynamic force (world), N.
    pub force_parachute_n: [f64; 3],
    /// Canopy aerodynamic moment about O (world), N m.
    pub moment_parachute_nm: [f64; 3],
    /// Payload aerodynamic force (world), N.
    pub force_payload_n: [f64; 3],
    /// Payload aerodynamic moment about O (world), N m.
    pub moment_payload_nm: [f64; 3],
    /// Canopy `[C_D, C_m]` (C_m as the table gives it).
    pub coeffs_parachute: [f64; 2],
    /// Payload `[C_x, C_y, C_m]`.
    pub coeffs_payload: [f64; 3],
    /// Inflation fraction.
    pub inflation: f64,
    /// Total linear momentum of the real masses (world), kg m/s.
    pub linear_momentum: [f64; 3],
    /// Total angular momentum of the real masses about the world origin, kg m^2/s.
    pub angular_momentum: [f64; 3],
    /// Kinetic energy of the real masses, J.
    pub kinetic_energy_j: f64,
    /// Potential energy of the real masses (zero at ground), J.
    pub potential_energy_j: f64,
    /// Kinetic energy of the apparent (air) mass, J.
    pub apparent_kinetic_energy_j: f64,
    /// Altitude of the payload nose, m.
    pub nose_altitude_m: f64,
    /// Payload spin rate about its axis, rad/s.
    pub payload_spin_rad_s: f64,
}

/// The model: mass properties, loads, wind and phase data. Immutable during a run.
#[derive(Debug, Clone)]
pub struct Model<L: LoadModel> {
    /// Aerodynamic loads.
    pub loads: L,
    /// Wind field.
    pub wind: WindField,
    /// Air density source.
    pub air: AirDensity,
    /// Gravity (world), m/s^2.
    pub gravity: Vec3,
    m_b: f64,
    i_bo: Mat3,
    i_bc: Mat3,
    c_b: Vec3,
    nose: f64,
    m_c: f64,
    i_po: Mat3,
    i_pc: Mat3,
    c_p: Vec3,
    c_a: Vec3,
    /// Parachute geometry and mass.
    pub body: ParachuteBody,
    /// Apparent-mass settings.
    pub apparent: ApparentMassParams,
    external_canopy: bool,
    fill_time: f64,
    fill_exponent: f64,
    /// Deployment settings (line stretch, pack and pilot-chute drag, static line).
    pub deployment: crate::params::DeploymentParams,
    /// Line-stretch speed, m/s.
    pub line_stretch_speed: f64,
    /// Fixed line-stretch time, s.
    pub line_stretch_time: Option<f64>,
}

impl<L: LoadModel> Model<L> {
    /// Assemble the model. Inputs must be validated.
    pub fn new(
        loads: L,
        wind: WindField,
        payload: &PayloadParams,
        flight: &FlightParams,
        body: &ParachuteBody,
    ) -> Self {
        let c_b = Vec3::new(payload.cm_offset_m, 0.0, 0.0);
        let m_b = payload.mass_kg;
        let i_bc = Mat3::from_diagonal(&Vec3::new(
            payload.inertia_axial_kg_m2,
            payload.inertia_transverse_kg_m2,
            payload.inertia_transverse_kg_m2,
        ));
        let i_bo = i_bc + parallel_axis(m_b, &c_b);
        let c_p = Vec3::new(-body.cm_distance_m, 0.0, 0.0);
        let c_a = Vec3::new(-body.cp_distance_m, 0.0, 0.0);
        let m_c = body.mass_kg;
        let i_po = Mat3::from_diagonal(&Vec3::from(body.inertia_o_kg_m2));
        let i_pc = i_po - parallel_axis(m_c, &c_p);
        let external_canopy = body.is_massless() && flight.apparent_mass.is_off();
        Self {
            loads,
            wind,
            air: AirDensity::Us76 {
                ground_elevation_m: flight.ground_elevation_m,
            },
            gravity: Vec3::new(0.0, 0.0, -flight.gravity_mps2),
            m_b,
            i_bo,
            i_bc,
            c_b,
            nose: payload.nose_distance_m(),
            m_c,
            i_po,
            i_pc,
            c_p,
            c_a,
            body: *body,
            apparent: flight.apparent_mass,
            external_canopy,
            fill_time: flight.inflation.fill_time_s,
            fill_exponent: flight.inflation.exponent,
            deployment: flight.deployment,
            line_stretch_speed: flight.deployment.line_stretch_speed_mps,
            line_stretch_time: flight.deployment.line_stretch_time_s,
        }
    }

    /// Payload mass, kg.
    pub fn payload_mass(&self) -> f64 {
        self.m_b
    }

    /// Payload cm in payload axes, m.
    pub fn payload_cm(&self) -> Vec3 {
        self.c_b
    }

    /// Payload inertia about its cm, payload axes, kg m^2.
    pub fn payload_inertia_cm(&self) -> Mat3 {
        self.i_bc
    }

    /// Canopy inflation fill time t_f, s.
    pub fn fill_time(&self) -> f64 {
        self.fill_time
    }

    /// True when the parachute is massless and kinematic (FSI mode).
    pub fn external_canopy(&self) -> bool {
        self.external_canopy
    }

    /// Initial state from `flight.initial`.
    pub fn initial_state(&self, init: &InitialParams) -> State {
        let e = |a: [f64; 3]| EulerAngles {
            roll: a[0].to_radians(),
            pitch: a[1].to_radians(),
            yaw: a[2].to_radians(),
        };
        let mut s = State::new(
            0.0,
            Vec3::new(init.position_m[0], init.position_m[1], init.altitude_m),
            Vec3::from(init.velocity_mps),
            quat_from_euler(e(init.parachute_euler_deg)),
            quat_from_euler(e(init.payload_euler_deg)),
            Vec3::from(init.parachute_rate_rad_s),
            Vec3::from(init.payload_rate_rad_s),
        );
        if let Some(t) = self.line_stretch_time {
            if t <= 0.0 {
                s.line_stretch_time_s = Some(0.0);
            }
        }
        s
    }

    /// Air density at height `z` above ground.
    #[inline]
    pub fn density(&self, z: f64) -> f64 {
        match &self.air {
            AirDensity::Us76 { ground_elevation_m } => {
                atmosphere::density((z + ground_elevation_m).min(atmosphere::MAX_ALTITUDE_M))
            }
            AirDensity::Sounding {
                ground_elevation_m,
                atmosphere,
            } => atmosphere.density(z + ground_elevation_m),
            AirDensity::Uniform(rho) => *rho,
        }
    }

    /// Inflation fraction f and df/dt at time `t`.
    #[inline]
    pub fn inflation(&self, t: f64, t_ls: Option<f64>) -> (f64, f64) {
        match t_ls {
            None => (0.0, 0.0),
            Some(ts) => {
                let tau = (t - ts) / self.fill_time;
                if tau <= 0.0 {
                    (0.0, 0.0)
                } else if tau >= 1.0 {
                    (1.0, 0.0)
                } else {
                    let n = self.fill_exponent;
                    (tau.powf(n), n * tau.powf(n - 1.0) / self.fill_time)
                }
            }
        }
    }

    /// Altitude of the payload nose (`O + R_b (cm_offset + length/2) x_b`), m: the ground
    /// event function.
    #[inline]
    pub fn nose_altitude(&self, y: &[f64; N]) -> f64 {
        let qb = UnitQuat::new_normalize(q4(y, IQB));
        y[IR + 2] + (qb * Vec3::new(self.nose, 0.0, 0.0)).z
    }

    /// Airspeed of the joint O, m/s (line-stretch event).
    #[inline]
    pub fn joint_airspeed(&self, t: f64, y: &[f64; N]) -> f64 {
        let r = v3(y, IR);
        (v3(y, IV) - self.wind.velocity(t, &r)).norm()
    }

    /// Evaluate loads, accelerations and the joint force at `(t, y)`.
    pub fn evaluate(&self, t: f64, y: &[f64; N], t_ls: Option<f64>) -> Eval {
        let r = v3(y, IR);
        let v = v3(y, IV);
        let qp = UnitQuat::new_normalize(q4(y, IQP));
        let qb = UnitQuat::new_normalize(q4(y, IQB));
        let rp: Mat3 = qp.to_rotation_matrix().into_inner();
        let rb: Mat3 = qb.to_rotation_matrix().into_inner();
        let wp = v3(y, IWP);
        let wb = v3(y, IWB);
        let (f, fdot) = self.inflation(t, t_ls);

        // Kinematics of the aerodynamic reference points (the canopy's centre of pressure,
        // the payload's cm).
        let arm_p = rp * self.c_a;
        let arm_b = rb * self.c_b;
        let r_pc = r + arm_p;
        let r_bc = r + arm_b;
        let wind_p = self.wind.velocity(t, &r_pc);
        let wind_b = self.wind.velocity(t, &r_bc);
        let v_pc = v + rp * wp.cross(&self.c_a);
        let v_bc = v + rb * wb.cross(&self.c_b);
        let rho_p = self.density(r_pc.z);
        let rho_b = self.density(r_bc.z);
        let axis_p = rp.column(0).into_owned();
        let axis_b = rb.column(0).into_owned();
        let vrel_p = v_pc - wind_p;
        let vrel_b = v_bc - wind_b;
        let canopy_in = AeroInput {
            t,
            v_rel_w: vrel_p,
            alpha: angle_of_attack(&axis_p, &vrel_p),
            axis_w: axis_p,
            omega_w: rp * wp,
            arm_w: arm_p,
            density: rho_p,
            inflation: f,
        };
        let payload_in = AeroInput {
            t,
            v_rel_w: vrel_b,
            alpha: angle_of_attack(&axis_b, &vrel_b),
            axis_w: axis_b,
            omega_w: rb * wb,
            arm_w: arm_b,
            density: rho_b,
            inflation: 1.0,
        };
        let canopy = self.loads.canopy(&canopy_in);
        let payload = self.loads.payload(&payload_in);

        // Apparent mass at the canopy's centre of pressure.
        let am_full = if self.apparent.is_off() {
            crate::params::ApparentMass::default()
        } else {
            self.apparent.at_density(&self.body, rho_p)
        };
        let a_full = Vec3::new(am_full.a11, am_full.a33, am_full.a33);
        let j_full = Vec3::new(am_full.a44, am_full.a66, am_full.a66);
        let a = a_full * f;
        let j = j_full * f;
        let adot = a_full * fdot;
        let jdot = j_full * fdot;
        let vrel_o_p = rp.transpose() * (v - wind_p);
        let u = vrel_o_p + wp.cross(&self.c_a);
        let r_u = -wp.cross(&vrel_o_p);
        let au = a.component_mul(&u);
        // d(A u)/dt without the unknowns, plus the Omega x (A u) of the rotating frame.
        let am_rate = a.component_mul(&r_u) + adot.component_mul(&u) + wp.cross(&au);

        let g = self.gravity;
        let cp = skew(&self.c_p);
        let ca = skew(&self.c_a);
        let cb = skew(&self.c_b);
        let mut m = self.assemble_mass(&rp, &rb, &a, &j);
        let mut b = Vec9::zeros();
        let cen_b = rb * wb.cross(&wb.cross(&self.c_b));
        let cen_p = rp * wp.cross(&wp.cross(&self.c_p));
        let b1 = canopy.force_w + payload.force_w + g * (self.m_b + self.m_c)
            - cen_b * self.m_b
            - cen_p * self.m_c
            - rp * am_rate;
        let mut b2 = rp.transpose() * canopy.moment_o_w + cp * (rp.transpose() * g) * self.m_c
            - wp.cross(&(self.i_po * wp))
            - ca * am_rate
            - jdot.component_mul(&wp)
            - wp.cross(&j.component_mul(&wp));
        if self.apparent.munk_moment {
            b2 -= u.cross(&au);
        }
        let b3 = rb.transpose() * payload.moment_o_w + cb * (rb.transpose() * g) * self.m_b
            - wb.cross(&(self.i_bo * wb));
        if self.external_canopy {
            // The FEM carries the canopy: its rotation is kinematic here.
            m.fixed_view_mut::<3, 3>(3, 3).copy_from(&Mat3::identity());
            b2 = Vec3::zeros();
        }
        b.fixed_rows_mut::<3>(0).copy_from(&b1);
        b.fixed_rows_mut::<3>(3).copy_from(&b2);
        b.fixed_rows_mut::<3>(6).copy_from(&b3);

        let x = match m.cholesky() {
            Some(ch) => ch.solve(&b),
            None => Vec9::from_element(f64::NAN),
        };
        let vdot = Vec3::new(x[0], x[1], x[2]);
        let wbdot = Vec3::new(x[6], x[7], x[8]);
        let a_b = vdot + rb * wbdot.cross(&self.c_b) + cen_b;
        let joint_force_w = a_b * self.m_b - payload.force_w - g * self.m_b;
        let mut accel = [0.0; 9];
        accel.copy_from_slice(x.as_slice());
        Eval {
            canopy_in: Some(canopy_in),
            payload_in: Some(payload_in),
            canopy,
            payload,
            accel,
            joint_force_w,
            inflation: f,
            apparent_mass: crate::params::ApparentMass {
                a11: a.x,
                a33: a.y,
                a44: j.x,
                a66: j.y,
            },
            u_canopy_p: u,
        }
    }

    /// Right-hand side `dy/dt` at `(t, y)`; returns the joint force magnitude (N) as a
    /// by-product. A singular or non-finite system yields NaN derivatives (reported by the
    /// integrator, never a panic).
    #[inline]
    pub fn derivatives(&self, t: f64, y: &[f64; N], t_ls: Option<f64>, dy: &mut [f64; N]) -> f64 {
        let e = self.evaluate(t, y, t_ls);
        dy[IR..IR + 3].copy_from_slice(&y[IV..IV + 3]);
        dy[IV..IV + 3].copy_from_slice(&e.accel[0..3]);
        let wp = v3(y, IWP);
        let wb = v3(y, IWB);
        put4(dy, IQP, &quat_derivative(&q4(y, IQP), &wp));
        put4(dy, IQB, &quat_derivative(&q4(y, IQB), &wb));
        dy[IWP..IWP + 3].copy_from_slice(&e.accel[3..6]);
        dy[IWB..IWB + 3].copy_from_slice(&e.accel[6..9]);
        e.joint_force_w.norm()
    }

    /// The 9x9 generalized mass matrix `M` from the attitudes and the apparent masses in
    /// effect (`a = f (a11, a33, a33)`, `j = f (a44, a66, a66)`).
    fn assemble_mass(&self, rp: &Mat3, rb: &Mat3, a: &Vec3, j: &Vec3) -> Mass9 {
        let am = Mat3::from_diagonal(a);
        let cp = skew(&self.c_p);
        let ca = skew(&self.c_a);
        let cb = skew(&self.c_b);
        let m11 = Mat3::identity() * (self.m_b + self.m_c) + rp * am * rp.transpose();
        let m12 = -(rp * (cp * self.m_c + am * ca));
        let m13 = -(rb * cb) * self.m_b;
        let m22 = self.i_po + Mat3::from_diagonal(j) + ca.transpose() * am * ca;
        let mut m = Mass9::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&m11);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&m12);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&m12.transpose());
        m.fixed_view_mut::<3, 3>(0, 6).copy_from(&m13);
        m.fixed_view_mut::<3, 3>(6, 0).copy_from(&m13.transpose());
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&m22);
        m.fixed_view_mut::<3, 3>(6, 6).copy_from(&self.i_bo);
        m
    }

    /// The generalized mass matrix at a state (for tests and analysis).
    pub fn mass_matrix(&self, t: f64, y: &[f64; N], t_ls: Option<f64>) -> Mass9 {
        let qp = UnitQuat::new_normalize(q4(y, IQP));
        let qb = UnitQuat::new_normalize(q4(y, IQB));
        let rp: Mat3 = qp.to_rotation_matrix().into_inner();
        let rb: Mat3 = qb.to_rotation_matrix().into_inner();
        let (f, _) = self.inflation(t, t_ls);
        let r_pc = v3(y, IR) + rp * self.c_a;
        let am = if self.apparent.is_off() {
            crate::params::ApparentMass::default()
        } else {
            self.apparent.at_density(&self.body, self.density(r_pc.z))
        };
        let a = Vec3::new(am.a11, am.a33, am.a33) * f;
        let j = Vec3::new(am.a44, am.a66, am.a66) * f;
        self.assemble_mass(&rp, &rb, &a, &j)
    }

    /// Diagnostics at a state.
    pub fn diagnostics(&self, s: &State) -> Diagnostics {
        let e = self.evaluate(s.t, &s.y, s.line_stretch_time_s);
        let y = &s.y;
        let r = v3(y, IR);
        let v = v3(y, IV);
        let qp = s.q_parachute();
        let qb = s.q_payload();
        let wp = v3(y, IWP);
        let wb = v3(y, IWB);
        let r_pc = r + qp * self.c_p;
        let r_bc = r + qb * self.c_b;
        let v_pc = v + qp * wp.cross(&self.c_p);
        let v_bc = v + qb * wb.cross(&self.c_b);
        let p = v_pc * self.m_c + v_bc * self.m_b;
        let h = r_pc.cross(&(v_pc * self.m_c))
            + r_bc.cross(&(v_bc * self.m_b))
            + qp * (self.i_pc * wp)
            + qb * (self.i_bc * wb);
        let ke = 0.5 * self.m_c * v_pc.norm_squared()
            + 0.5 * self.m_b * v_bc.norm_squared()
            + 0.5 * wp.dot(&(self.i_pc * wp))
            + 0.5 * wb.dot(&(self.i_bc * wb));
        let pe = -(self.gravity.dot(&r_pc) * self.m_c + self.gravity.dot(&r_bc) * self.m_b);
        let am = e.apparent_mass;
        let u = e.u_canopy_p;
        let ake = 0.5 * (am.a11 * u.x * u.x + am.a33 * (u.y * u.y + u.z * u.z))
            + 0.5 * (am.a44 * wp.x * wp.x + am.a66 * (wp.y * wp.y + wp.z * wp.z));
        let none = AeroInput {
            t: s.t,
            v_rel_w: Vec3::zeros(),
            alpha: 0.0,
            axis_w: Vec3::x(),
            omega_w: Vec3::zeros(),
            arm_w: Vec3::zeros(),
            density: 0.0,
            inflation: 0.0,
        };
        let (ci, pi) = (e.canopy_in.unwrap_or(none), e.payload_in.unwrap_or(none));
        Diagnostics {
            t: s.t,
            line_force_n: e.joint_force_w.norm(),
            alpha_parachute_rad: ci.alpha,
            alpha_payload_rad: pi.alpha,
            airspeed_parachute_mps: ci.v_rel_w.norm(),
            airspeed_payload_mps: pi.v_rel_w.norm(),
            force_parachute_n: e.canopy.force_w.into(),
            moment_parachute_nm: e.canopy.moment_o_w.into(),
            force_payload_n: e.payload.force_w.into(),
            moment_payload_nm: e.payload.moment_o_w.into(),
            coeffs_parachute: [e.canopy.coefficients[0], e.canopy.coefficients[1]],
            coeffs_payload: e.payload.coefficients,
            inflation: e.inflation,
            linear_momentum: p.into(),
            angular_momentum: h.into(),
            kinetic_energy_j: ke,
            potential_energy_j: pe,
            apparent_kinetic_energy_j: ake,
            nose_altitude_m: self.nose_altitude(y),
            payload_spin_rad_s: wb.x,
        }
    }
}

/// `m (|c|^2 E - c c^T)`: the parallel-axis term.
fn parallel_axis(m: f64, c: &Vec3) -> Mat3 {
    (Mat3::identity() * c.norm_squared() - c * c.transpose()) * m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loads::NoLoads;
    use crate::params::ApparentMassModel;

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_at_random_attitudes() {
        let flight = FlightParams::default();
        let model = Model::new(
            NoLoads,
            WindField::calm(),
            &PayloadParams::default(),
            &flight,
            &ParachuteBody::paper_default(),
        );
        assert_eq!(model.apparent.model, ApparentMassModel::Knacke);
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..50 {
            let qp = UnitQuat::from_scaled_axis(Vec3::new(rnd(), rnd(), rnd()) * 3.0);
            let qb = UnitQuat::from_scaled_axis(Vec3::new(rnd(), rnd(), rnd()) * 3.0);
            let s = State::new(
                5.0,
                Vec3::new(0.0, 0.0, 500.0),
                Vec3::new(rnd(), rnd(), rnd()) * 10.0,
                qp,
                qb,
                Vec3::zeros(),
                Vec3::zeros(),
            );
            let m = model.mass_matrix(5.0, &s.y, Some(4.0));
            let asym = (m - m.transpose()).abs().max();
            assert!(asym <= 1e-12 * m.abs().max(), "asymmetry {asym}");
            let eig = m.symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "not positive definite: {eig}");
        }
    }
}
