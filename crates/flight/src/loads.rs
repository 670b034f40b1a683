//! Aerodynamic loads on the two bodies, behind the [`LoadModel`] trait so that an FSI canopy
//! can supply the canopy loads instead of the tables.
//!
//! The model hands each body's kinematics to the load model ([`AeroInput`]: airspeed vector at
//! the body's aerodynamic reference point, angle of attack, attitude, rates, density,
//! inflation fraction) and takes back the resultant force (world) and the resultant moment
//! about the joint O (world), so the load model decides where its force acts.
//!
//! [`TableLoads`], with `q = rho V^2 / 2`, `v_hat = v_rel / V`, body axis `x`,
//! `e = (v_hat x x) / sin(alpha)` (the axis about which alpha grows):
//! - canopy, at its centre of pressure `r_cp` (arm `r_cp` from O), with that point's airspeed:
//!   `F_p = -q [(1 - f) (C_D S)_packed + f C_D(alpha) S0] v_hat + f q S0 C_L(alpha) l_hat`,
//!   `M_O = r_cp x F_p + f S0 Dc [q_O C_m,cp(alpha_O) e_O + q C_mq (Dc / 2V) omega_perp]`,
//!   the couple read at the joint's airspeed `V_O` (its dynamic pressure `q_O`, its angle of
//!   attack `alpha_O` and axis `e_O`): the canopy's own rotation changes neither, so the
//!   couple is conservative at a given `V_O` and cannot pump a swing or a tumble,
//!   with `l_hat = (x - (x . v_hat) v_hat) / sin(alpha)` (lift swings the canopy back towards
//!   the wind axis). For a legacy table (C_m about O, no lift) the couple is
//!   `C_m,cp = C_m + C_D (|r_cp| / Dc) sin(alpha)`, which keeps the table's moment about O.
//!   With no couple the canopy is passive: `F_p . (v_cp - w) + M_O . omega <= 0` for `C_mq <= 0`
//!   (drag opposes the airspeed of the point where it acts; lift is normal to it);
//! - payload (at its cm, `S_b = pi d^2/4`):
//!   `F_b = q S_b [-C_x x - C_y (v_perp / |v_perp|)]`,
//!   `M_cm = q S_b d [C_m e + C_mq (d / 2V) omega_perp + (C_l0 + C_lp p d / 2V) x]`,
//!   `M_O = M_cm + r_cm x F_b`.
//!
//! `omega_perp` is the body's angular velocity without its spin component (world).

use crate::params::{FlightParams, ParachuteBody, PayloadParams};
use crate::tables::{CanopyMoment, CanopyTable, PayloadTable};
use paradyn_core::Vec3;

/// Kinematics of one body at its aerodynamic reference point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AeroInput {
    /// Time, s.
    pub t: f64,
    /// Velocity of the reference point relative to the air (world), m/s.
    pub v_rel_w: Vec3,
    /// Total angle of attack between the body x axis and `v_rel_w`, rad, in [0, pi].
    pub alpha: f64,
    /// Body x axis (world, unit).
    pub axis_w: Vec3,
    /// Angular velocity (world), rad/s.
    pub omega_w: Vec3,
    /// Vector from O to the reference point (world), m.
    pub arm_w: Vec3,
    /// Air density at the reference point, kg/m^3.
    pub density: f64,
    /// Canopy inflation fraction f in [0, 1] (0 before line stretch; 1 for the payload).
    pub inflation: f64,
}

/// Resultant loads on one body.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyLoads {
    /// Aerodynamic force (world), N.
    pub force_w: Vec3,
    /// Aerodynamic moment about O (world), N m.
    pub moment_o_w: Vec3,
    /// Coefficients for the record: canopy `[C_D, C_m, C_L]`, payload `[C_x, C_y, C_m]`.
    pub coefficients: [f64; 3],
}

/// Source of aerodynamic loads. Implementations must be pure functions of their input (the
/// integrators evaluate them at trial states and rely on determinism).
pub trait LoadModel {
    /// Loads on the parachute (canopy and lines).
    fn canopy(&self, a: &AeroInput) -> BodyLoads;
    /// Loads on the payload.
    fn payload(&self, a: &AeroInput) -> BodyLoads;
}

/// No aerodynamic loads at all (verification).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoLoads;

impl LoadModel for NoLoads {
    fn canopy(&self, _: &AeroInput) -> BodyLoads {
        BodyLoads::default()
    }
    fn payload(&self, _: &AeroInput) -> BodyLoads {
        BodyLoads::default()
    }
}

/// Coefficient-table loads (the paper's approach after the FSI runs).
#[derive(Debug, Clone)]
pub struct TableLoads {
    /// Canopy table.
    pub canopy: CanopyTable,
    /// Payload table.
    pub payload: PayloadTable,
    /// S0, m^2.
    pub s0: f64,
    /// Dc, m.
    pub dc: f64,
    /// Packed drag area, m^2.
    pub packed_drag_area: f64,
    /// Canopy C_mq.
    pub canopy_cmq: f64,
    /// S_b, m^2.
    pub sb: f64,
    /// d, m.
    pub d: f64,
    /// Payload C_l0.
    pub cl0: f64,
    /// Payload C_lp.
    pub clp: f64,
    /// Payload C_mq.
    pub payload_cmq: f64,
    /// Distance of the canopy's centre of pressure from O, m (for the table warnings).
    pub cp_distance: f64,
}

impl TableLoads {
    /// Loads from the tables and the body/config data.
    pub fn new(
        canopy: CanopyTable,
        payload: PayloadTable,
        body: &ParachuteBody,
        payload_params: &PayloadParams,
        flight: &FlightParams,
    ) -> Self {
        Self {
            canopy,
            payload,
            s0: body.reference_area_m2,
            dc: body.nominal_diameter_m,
            packed_drag_area: flight.deployment.packed_drag_area_m2,
            canopy_cmq: flight.canopy_pitch_damping_derivative,
            sb: payload_params.reference_area_m2(),
            d: payload_params.diameter_m,
            cl0: payload_params.roll_moment_coefficient,
            clp: payload_params.roll_damping_derivative,
            payload_cmq: payload_params.pitch_damping_derivative,
            cp_distance: body.cp_distance_m,
        }
    }

    /// Warnings about the tables, for the caller to log: tables extended to 180 deg by the
    /// large-angle law, and a canopy whose couple about its centre of pressure is more than
    /// half the moment its drag has about O at some angle in [10, 170] deg (the table then
    /// implies a centre of pressure far from the canopy: a legacy `C_m about O` table whose
    /// moment is weaker than the drag's lever arm, say, which turns into a destabilising
    /// couple). Empty when all is well.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        for (name, t) in [
            ("flight.canopy_table", self.canopy.table()),
            ("flight.payload_table", self.payload.table()),
        ] {
            if let Some(a) = t.extended_from_deg() {
                w.push(format!(
                    "{name} stops at {a} deg; extended to 180 deg with even columns held and odd \
                     columns falling linearly to 0"
                ));
            }
        }
        let k = self.cp_distance / self.dc;
        let mut worst: Option<(f64, f64)> = None;
        for &a in self.canopy.table().alpha_rad() {
            if !(10f64.to_radians()..=170f64.to_radians()).contains(&a) {
                continue;
            }
            let c = self.canopy.eval(a);
            let drag_moment = c.cd * k * a.sin();
            let couple = self.couple(&c, a);
            if drag_moment > 0.0 && couple.abs() > 0.5 * drag_moment {
                let r = couple / drag_moment;
                if worst.is_none_or(|(_, wr)| r.abs() > wr.abs()) {
                    worst = Some((a.to_degrees(), r));
                }
            }
        }
        if let Some((a, r)) = worst {
            w.push(format!(
                "flight.canopy_table: at {a:.0} deg the couple about the centre of pressure \
                 ({:.2} m from O) is {r:.2} times the drag's moment about O; the table implies \
                 a centre of pressure far from the canopy, and a couple that large can feed \
                 the swing (a restoring table has C_m about O near -C_D (l_cp/Dc) \
                 sin(alpha))",
                self.cp_distance
            ));
        }
        w
    }

    /// The canopy's steady moment coefficient about O at `alpha` (rad, in [-pi, pi]), on
    /// q S0 Dc, positive increasing alpha: the couple less the lever arm of drag and lift at
    /// the centre of pressure, `C_m,O = C_m,cp - (l_cp / Dc) (C_D sin(alpha) + C_L cos(alpha))`
    /// (a legacy table's own C_m).
    pub fn canopy_cm_about_o(&self, alpha: f64) -> f64 {
        let c = self.canopy.eval(alpha);
        self.couple(&c, alpha)
            - self.cp_distance / self.dc * (c.cd * alpha.sin() + c.cl * alpha.cos())
    }

    /// The canopy table re-expressed about O (legacy form `alpha_deg,cd,cm`, every 0.5 deg
    /// from -180 to 180): what static-stability analyses read.
    pub fn canopy_table_about_o(&self) -> CanopyTable {
        let mut t = String::from("alpha_deg,cd,cm\n");
        for k in -360..=360 {
            let deg = 0.5 * k as f64;
            let a = deg.to_radians();
            let cm = self.canopy_cm_about_o(a);
            t.push_str(&format!("{deg:?},{:?},{cm:?}\n", self.canopy.eval(a).cd));
        }
        CanopyTable::parse_csv(&t, "canopy table about O").expect("a resampled table parses")
    }

    /// The canopy's couple coefficient about its centre of pressure at `alpha` (rad >= 0).
    #[inline]
    fn couple(&self, c: &crate::tables::CanopyCoefficients, alpha: f64) -> f64 {
        match self.canopy.moment() {
            CanopyMoment::CentreOfPressure => c.cm,
            CanopyMoment::Joint => c.cm + c.cd * self.cp_distance / self.dc * alpha.sin(),
        }
    }
}

/// `(v_hat x axis) / sin(alpha)` scaled by `odd / sin(alpha)` is what the loads need; this
/// returns `v_hat x axis` (length sin alpha).
#[inline]
fn lever(v_hat: &Vec3, axis: &Vec3) -> Vec3 {
    v_hat.cross(axis)
}

impl LoadModel for TableLoads {
    fn canopy(&self, a: &AeroInput) -> BodyLoads {
        let v = a.v_rel_w.norm();
        let c = self.canopy.eval(a.alpha);
        if v == 0.0 {
            return BodyLoads {
                coefficients: [c.cd, c.cm, c.cl],
                ..Default::default()
            };
        }
        let v_hat = a.v_rel_w / v;
        let q = 0.5 * a.density * v * v;
        let f = a.inflation;
        let x = a.axis_w;
        let tab = self.canopy.table();
        let area = (1.0 - f) * self.packed_drag_area + f * c.cd * self.s0;
        // Lift along x - (x . v_hat) v_hat (length sin alpha), scaled by C_L / sin alpha.
        let cl_over_sin = tab.odd_over_sin(CanopyTable::CL, a.alpha);
        let x_perp = x - v_hat * x.dot(&v_hat);
        let force_w = -q * area * v_hat + f * q * self.s0 * cl_over_sin * x_perp;
        let omega_perp = a.omega_w - x * a.omega_w.dot(&x);
        // The couple about the centre of pressure is read at the joint's airspeed: its
        // dynamic pressure q_O and its angle of attack alpha_O, along v_O x axis (length
        // sin alpha_O). The canopy's own rotation changes neither, so at a given V_O the couple
        // is the gradient of a potential in the attitude and cannot pump a swing or a tumble
        // (read at the centre of pressure, whose airspeed turns with the canopy, a couple keeps
        // pushing a rotating canopy the same way and feeds it; docs/flight-dynamics.md).
        let v_o = a.v_rel_w - a.omega_w.cross(&a.arm_w);
        let q_o = 0.5 * a.density * v_o.norm_squared();
        let couple_w = if q_o > 0.0 {
            let vo_hat = v_o / v_o.norm();
            let alpha_o = x.dot(&vo_hat).clamp(-1.0, 1.0).acos();
            let couple_over_sin = match self.canopy.moment() {
                CanopyMoment::CentreOfPressure => tab.odd_over_sin(CanopyTable::CM, alpha_o),
                CanopyMoment::Joint => {
                    tab.odd_over_sin(CanopyTable::CM, alpha_o)
                        + self.canopy.eval(alpha_o).cd * a.arm_w.norm() / self.dc
                }
            };
            q_o * couple_over_sin * lever(&vo_hat, &x)
        } else {
            Vec3::zeros()
        };
        let moment_o_w = a.arm_w.cross(&force_w)
            + f * self.s0
                * self.dc
                * (couple_w + q * self.canopy_cmq * self.dc / (2.0 * v) * omega_perp);
        BodyLoads {
            force_w,
            moment_o_w,
            coefficients: [c.cd, c.cm, c.cl],
        }
    }

    fn payload(&self, a: &AeroInput) -> BodyLoads {
        let v = a.v_rel_w.norm();
        let c = self.payload.eval(a.alpha);
        if v == 0.0 {
            return BodyLoads {
                coefficients: [c.cx, c.cy, c.cm],
                ..Default::default()
            };
        }
        let v_hat = a.v_rel_w / v;
        let q = 0.5 * a.density * v * v;
        let x = a.axis_w;
        let v_perp_hat_sin = v_hat - x * v_hat.dot(&x); // length sin(alpha)
        let tab = self.payload.table();
        let cy_over_sin = tab.odd_over_sin(PayloadTable::CY, a.alpha);
        let cm_over_sin = tab.odd_over_sin(PayloadTable::CM, a.alpha);
        let force_w = q * self.sb * (-c.cx * x - cy_over_sin * v_perp_hat_sin);
        let spin = a.omega_w.dot(&x);
        let omega_perp = a.omega_w - x * spin;
        let k = self.d / (2.0 * v);
        let m_cm = q
            * self.sb
            * self.d
            * (cm_over_sin * lever(&v_hat, &x)
                + self.payload_cmq * k * omega_perp
                + (self.cl0 + self.clp * spin * k) * x);
        BodyLoads {
            force_w,
            moment_o_w: m_cm + a.arm_w.cross(&force_w),
            coefficients: [c.cx, c.cy, c.cm],
        }
    }
}
