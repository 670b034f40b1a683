//! The linear 5DOF model of the paper's sec. 5.5 (its missing eq. 29), derived from the 9DOF
//! model with the small-angle assumptions of eq. 28 (`sin theta ~ theta`, `cos theta ~ 1`),
//! the descent velocity `V` and the payload spin held constant, in the vertical plane that
//! contains the gust direction `y`. The derivation, term by term, is in docs/stability.md.
//!
//! State `x = [theta_b, omega_b, theta_p, omega_p, v_y]`: the swing of each body's axis from
//! the downward vertical towards `+y` (a positive rotation about `n = y x z`), its rate, and
//! the lateral velocity of the joint O. With `U = v_y - w_y` (lateral airspeed of O):
//!
//! ```text
//! | m_b + m_c + a33               -(m_c l_p + a33 l_a)    m_b l_b | | v_y'     |   | f_1 |
//! | -(m_c l_p + a33 l_a)    I_pO + a66 + a33 l_a^2        0       | | omega_p' | = | f_2 |
//! | m_b l_b             0                          I_bO    | | omega_b' |   | f_3 |
//!
//! f_1 = F_py + F_by + (a33 - a11) V omega_p
//! f_2 = M_pO + m_c g l_p theta_p - (a33 - a11) V l_a omega_p  [- (a33 - a11) V u_t, Munk]
//! f_3 = M_bO - m_b g l_b theta_b
//! F_py = -(q S0 C_D0 / V) (U - l_a omega_p) + q S0 C_La alpha_p   (at the centre of
//!        pressure, l_a from O; C_La the lift's slope, which the paper's model neglects)
//! M_pO = -q S0 (C_D0 + C_La) l_a alpha_p + q S0 Dc [C_ma,cp alpha_O + C_mq,p (Dc / 2V) omega_p],
//! alpha_p = theta_p - (U - l_a omega_p) / V,  alpha_O = theta_p - U / V
//! (C_ma,cp the couple's slope, read at the joint's airspeed as the 9DOF model reads it)
//! beta_b = theta_b - (U + l_b omega_b) / V
//! F_by = q S_b [-C_x0 theta_b + C_ya beta_b]
//! M_bO = q S_b d [C_ma,b beta_b + C_mq,b (d / 2V) omega_b] + l_b q S_b C_ya beta_b
//! ```
//! (`u_t = U - V theta_p - l_a omega_p`; apparent mass at the centre of pressure.) The wind enters only through the airspeed, so
//! `B = -A[:, v_y]` (the 9DOF model also neglects dw/dt in the apparent-mass terms).

use crate::trim::{canopy_slope, payload_slope, Trim};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use paradyn_flight::{
    CanopyTable, FlightParams, ParachuteBody, PayloadParams, PayloadTable, TableLoads,
};
use serde::{Deserialize, Serialize};

/// Names of the 5DOF state components.
pub const STATE_NAMES: [&str; 5] = [
    "theta_b_rad",
    "omega_b_rad_s",
    "theta_p_rad",
    "omega_p_rad_s",
    "v_y_mps",
];
/// Index of theta_b.
pub const TB: usize = 0;
/// Index of omega_b.
pub const WB: usize = 1;
/// Index of theta_p.
pub const TP: usize = 2;
/// Index of omega_p.
pub const WP: usize = 3;
/// Index of v_y.
pub const VY: usize = 4;

/// Every coefficient that enters the 5DOF model (SI units, slopes per rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FiveDofCoefficients {
    /// Payload mass m_b, kg.
    pub m_b: f64,
    /// Parachute real mass m_c, kg.
    pub m_c: f64,
    /// Axial apparent mass a11, kg.
    pub a11: f64,
    /// Transverse apparent mass a33, kg.
    pub a33: f64,
    /// Pitch apparent inertia a66 (about the canopy cm), kg m^2.
    pub a66: f64,
    /// Joint to parachute cm l_p, m.
    pub l_p: f64,
    /// Joint to the canopy's centre of pressure l_a (loads and apparent mass), m.
    pub l_a: f64,
    /// Joint to payload cm l_b, m.
    pub l_b: f64,
    /// Parachute transverse inertia about O, kg m^2.
    pub i_po: f64,
    /// Payload transverse inertia about O, kg m^2.
    pub i_bo: f64,
    /// Gravity, m/s^2.
    pub g: f64,
    /// Descent velocity V, m/s.
    pub v: f64,
    /// Air density, kg/m^3.
    pub rho: f64,
    /// Dynamic pressure q = rho V^2 / 2, Pa.
    pub q: f64,
    /// Canopy reference area S0, m^2.
    pub s0: f64,
    /// Canopy reference length Dc, m.
    pub dc: f64,
    /// Payload reference area S_b, m^2.
    pub sb: f64,
    /// Payload reference length d, m.
    pub d: f64,
    /// Canopy C_D at trim.
    pub cd0: f64,
    /// Canopy dC_D/dalpha at trim (enters only at second order about a vertical trim), 1/rad.
    pub cd_alpha: f64,
    /// Canopy dC_L/dalpha at trim (the lift along the axis' part normal to the airspeed,
    /// acting at the centre of pressure), 1/rad.
    pub cl_alpha: f64,
    /// Canopy dC_m/dalpha at trim (the couple about the centre of pressure), 1/rad.
    pub cm_alpha_p: f64,
    /// Canopy C_mq.
    pub cmq_p: f64,
    /// Payload C_x at trim.
    pub cx0: f64,
    /// Payload dC_y/dalpha at trim, 1/rad.
    pub cy_alpha: f64,
    /// Payload dC_m/dalpha at trim, 1/rad.
    pub cm_alpha_b: f64,
    /// Payload C_mq.
    pub cmq_b: f64,
    /// Munk moment included (flight.apparent_mass.munk_moment).
    pub munk_moment: bool,
}

impl FiveDofCoefficients {
    /// Gather the coefficients from the same inputs as the 9DOF model.
    pub fn new(
        loads: &TableLoads,
        payload: &PayloadParams,
        flight: &FlightParams,
        body: &ParachuteBody,
        trim: &Trim,
    ) -> Self {
        let rho = trim.density_kg_m3;
        let am = if flight.apparent_mass.is_off() {
            Default::default()
        } else {
            flight.apparent_mass.at_density(body, rho)
        };
        let v = trim.descent_velocity_mps;
        let ap = trim.parachute_alpha_deg.to_radians();
        let ab = trim.payload_alpha_deg.to_radians();
        let l_b = payload.cm_offset_m;
        Self {
            m_b: payload.mass_kg,
            m_c: body.mass_kg,
            a11: am.a11,
            a33: am.a33,
            a66: am.a66,
            l_p: body.cm_distance_m,
            l_a: body.cp_distance_m,
            l_b,
            i_po: body.inertia_o_kg_m2[1],
            i_bo: payload.inertia_transverse_kg_m2 + payload.mass_kg * l_b * l_b,
            g: flight.gravity_mps2,
            v,
            rho,
            q: 0.5 * rho * v * v,
            s0: loads.s0,
            dc: loads.dc,
            sb: loads.sb,
            d: loads.d,
            cd0: loads.canopy.eval(ap).cd,
            cd_alpha: canopy_slope(&loads.canopy, CanopyTable::CD, ap),
            cl_alpha: canopy_slope(&loads.canopy, CanopyTable::CL, ap),
            // The couple about the centre of pressure (a legacy table's C_m about O less the
            // drag's lever arm).
            cm_alpha_p: canopy_slope(&loads.canopy, CanopyTable::CM, ap)
                + match loads.canopy.moment() {
                    paradyn_flight::tables::CanopyMoment::CentreOfPressure => 0.0,
                    paradyn_flight::tables::CanopyMoment::Joint => {
                        loads.canopy.eval(ap).cd * body.cp_distance_m / loads.dc
                    }
                },
            cmq_p: loads.canopy_cmq,
            cx0: loads.payload.eval(ab).cx,
            cy_alpha: payload_slope(&loads.payload, PayloadTable::CY, ab),
            cm_alpha_b: payload_slope(&loads.payload, PayloadTable::CM, ab),
            cmq_b: loads.payload_cmq,
            munk_moment: flight.apparent_mass.munk_moment,
        }
    }
}

/// The 5DOF linear model `x' = A x + B w_y`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FiveDofModel {
    /// Coefficients.
    pub coefficients: FiveDofCoefficients,
    /// State matrix, row-major.
    pub a: [[f64; 5]; 5],
    /// Input vector for the lateral wind w_y, per (m/s).
    pub b: [f64; 5],
}

impl FiveDofModel {
    /// Build A and B from the coefficients.
    pub fn new(c: FiveDofCoefficients) -> Self {
        let m = Matrix3::new(
            c.m_b + c.m_c + c.a33,
            -(c.m_c * c.l_p + c.a33 * c.l_a),
            c.m_b * c.l_b,
            -(c.m_c * c.l_p + c.a33 * c.l_a),
            c.i_po + c.a66 + c.a33 * c.l_a * c.l_a,
            0.0,
            c.m_b * c.l_b,
            0.0,
            c.i_bo,
        );
        // Generalized forces as linear functions of the state: f = F x (rows v_y', omega_p',
        // omega_b'; columns the 5 states), with U = v_y (the wind enters as -v_y).
        let mut f = SMatrix::<f64, 3, 5>::zeros();
        let v = c.v;
        let q = c.q;
        let da = c.a33 - c.a11;
        // Canopy lateral force at the centre of pressure F_py = -(q S0 C_D0 / V)(v_y - l_a
        // omega_p).
        let kp = q * c.s0 * c.cd0 / v;
        f[(0, VY)] += -kp;
        f[(0, WP)] += kp * c.l_a;
        // Payload lateral force, beta_b = theta_b - (v_y + l_b omega_b) / V.
        let nb = q * c.sb;
        let beta = |row: &mut [f64; 5], k: f64| {
            row[TB] += k;
            row[VY] += -k / v;
            row[WB] += -k * c.l_b / v;
        };
        let mut r0 = [0.0; 5];
        r0[TB] += -nb * c.cx0;
        beta(&mut r0, nb * c.cy_alpha);
        // Apparent-mass lift (a33 - a11) V omega_p.
        r0[WP] += da * v;
        // Canopy moment about O.
        let mp = q * c.s0 * c.dc;
        let mut r1 = [0.0; 5];
        // The drag's moment about O: its lateral part at the arm l_a, and its axial part
        // (q S0 C_D0 along the axis) displaced by the tilt: -q S0 C_D0 l_a alpha_p in all.
        r1[VY] += kp * c.l_a;
        r1[WP] += -kp * c.l_a * c.l_a;
        r1[TP] += -kp * v * c.l_a;
        // The lift at the centre of pressure, q S0 C_La alpha_p along +y (towards the wind
        // axis), and its moment about O, -l_a times it.
        let kl = q * c.s0 * c.cl_alpha;
        for (row, k) in [(&mut r0, kl), (&mut r1, -kl * c.l_a)] {
            row[TP] += k;
            row[VY] += -k / v;
            row[WP] += k * c.l_a / v;
        }
        // The couple about the centre of pressure, read at the joint's airspeed as the 9DOF
        // model reads it (the canopy's rotation does not change it): alpha_O = theta_p -
        // v_y / V.
        r1[TP] += mp * c.cm_alpha_p;
        r1[VY] += -mp * c.cm_alpha_p / v;
        r1[WP] += mp * c.cmq_p * c.dc / (2.0 * v);
        r1[TP] += c.m_c * c.g * c.l_p;
        r1[WP] += -da * v * c.l_a;
        if c.munk_moment {
            // -(a33 - a11) V u_t with u_t = v_y - V theta_p - l_a omega_p.
            r1[VY] += -da * v;
            r1[TP] += da * v * v;
            r1[WP] += da * v * c.l_a;
        }
        // Payload moment about O.
        let mut r2 = [0.0; 5];
        beta(&mut r2, nb * c.d * c.cm_alpha_b + c.l_b * nb * c.cy_alpha);
        r2[WB] += nb * c.d * c.cmq_b * c.d / (2.0 * v);
        r2[TB] += -c.m_b * c.g * c.l_b;
        for k in 0..5 {
            f[(0, k)] += r0[k];
            f[(1, k)] += r1[k];
            f[(2, k)] += r2[k];
        }
        let minv = m
            .try_inverse()
            .unwrap_or_else(|| Matrix3::from_element(f64::NAN));
        let acc = minv * f; // rows: v_y', omega_p', omega_b'
        let mut a = [[0.0; 5]; 5];
        a[TB][WB] = 1.0;
        a[TP][WP] = 1.0;
        for k in 0..5 {
            a[VY][k] = acc[(0, k)];
            a[WP][k] = acc[(1, k)];
            a[WB][k] = acc[(2, k)];
        }
        let mut b = [0.0; 5];
        for (i, bi) in b.iter_mut().enumerate() {
            *bi = -a[i][VY];
        }
        Self {
            coefficients: c,
            a,
            b,
        }
    }

    /// A as a nalgebra matrix.
    pub fn a_matrix(&self) -> SMatrix<f64, 5, 5> {
        SMatrix::<f64, 5, 5>::from_fn(|i, j| self.a[i][j])
    }

    /// B as a nalgebra vector.
    pub fn b_vector(&self) -> SVector<f64, 5> {
        SVector::<f64, 5>::from_column_slice(&self.b)
    }
}

/// Unit vectors of the 5DOF plane: the gust direction `y` (horizontal, unit) and the rotation
/// axis `n = y x z` about which a positive theta swings a body's axis towards `+y`.
pub fn plane_axes(dir: &[f64; 3]) -> (Vector3<f64>, Vector3<f64>) {
    let y = Vector3::new(dir[0], dir[1], 0.0).normalize();
    let n = y.cross(&Vector3::z());
    (y, n)
}
