//! `coeffs.body`: the wind-tunnel procedure of `paradyn coeffs` on any rigid surface mesh (a
//! payload, a rigid canopy model, a validation body) instead of the canopy.
//!
//! The body's triangles are held rigid in the mesh's axes (mesh axes are world axes) with the
//! mesh origin at O; as for the canopy, at `alpha = 0` the body moves along -z (the flow meets
//! the side facing -z) and at `alpha` along [`crate::fsi::FsiSystem::velocity_direction`].
//! The fluid is the same box as the canopy's ([`crate::fsi::tunnel_fluid`]), sized on the
//! body's lateral size (twice its largest distance from the z axis through the origin)
//! instead of Dc, and the coupling is the embedded sharp interface with an impermeable
//! surface (no fabric porosity). Loads are the walls' loads on the triangles; the moment is
//! about the mesh origin. Line elements in the mesh are ignored.
//!
//! Besides the canopy's columns, a body sweep writes `payload-coefficients.csv`
//! (`alpha_deg,cx,cy,cm`, readable as `flight.payload_table`) with the flight model's payload
//! conventions (body x along -z, the direction of travel at `alpha = 0`):
//! - `C_x = F_z / (q A)`, the axial force against the travel;
//! - `C_y = -F_x / (q A)`, the normal force against the cross-flow velocity (which is along
//!   +x for `alpha > 0`);
//! - `C_m = M_y / (q A L)` about the mesh origin, positive increasing alpha.
//!
//! With `coeffs.body.roll_rate_rad_s = p` the body turns rigidly about the mesh's z axis
//! through its origin at `p` about -z (the direction of travel at `alpha = 0`: the flight
//! model's payload x axis), each node moving at `v + omega x r`; the embedded walls see the
//! surface's normal velocity relative to the grid, so a fin pumps air and a surface of
//! revolution turning about its axis pumps none (the inviscid fluid has no skin friction).
//! The rolling moment's coefficient is `C_l = -M_z / (q A L)` (about -z, the same axis).
//!
//! Angles beyond 90 deg (a body flying tail first, up to 180 deg): the tunnel's box has its
//! long side behind the body along +z, so the body is run turned by half a turn about y
//! (`R = diag(-1, 1, -1)`: mesh, travel and box together) at `alpha - 180 deg` (sign kept in
//! [-90, 90]), where the flow again meets the side facing -z; the loads are turned back,
//! `F = R F'` and `M = R M'` (a rotation: the moment turns as the force), so the coefficients
//! are those of the body in the mesh's own axes at `alpha`. The body's snapshots show it as
//! run (turned).

use paradyn_canopy::{Loads, Mesh, State};
use paradyn_core::InputError;
use paradyn_coupling::{Embedded, NodeGeometry, Points};
use paradyn_fluid::Fluid;

use crate::fsi_out::FsiRow;
use crate::params::{BodyParams, FsiParams};

/// A body read and checked: its triangles (no segments) and references.
#[derive(Debug, Clone)]
pub struct Body {
    /// The surface (triangles only), mesh coordinates.
    pub mesh: Mesh,
    /// The mesh file, as read.
    pub source: String,
    /// Reference area, m^2.
    pub reference_area_m2: f64,
    /// Reference length, m.
    pub reference_length_m: f64,
    /// Roll rate about the mesh's -z axis through its origin, rad/s (`coeffs.body`).
    pub roll_rate_rad_s: f64,
}

impl Body {
    /// Read `coeffs.body.mesh` (resolved by `resolve`), drop its line elements and check that
    /// triangles remain (the readers refuse zero-area triangles, naming their line).
    pub fn read(
        p: &BodyParams,
        resolve: impl Fn(&str) -> std::path::PathBuf,
    ) -> Result<Self, InputError> {
        p.validate()?;
        let (source, mut mesh) =
            crate::setup::read_mesh_file("coeffs.body.mesh", &resolve(&p.mesh))?;
        mesh.segments.clear();
        mesh.segment_part.clear();
        if mesh.triangles.is_empty() {
            return Err(InputError::new(
                "coeffs.body.mesh",
                format!("`{source}` has no triangles (the body is its surface triangles)"),
            ));
        }
        // Keep only the nodes the triangles use.
        let n = mesh.nodes.len();
        let mut map = vec![u32::MAX; n];
        let mut kept = Vec::new();
        for t in &mut mesh.triangles {
            for v in t.iter_mut() {
                let i = *v as usize;
                if map[i] == u32::MAX {
                    map[i] = kept.len() as u32;
                    kept.push(i);
                }
                *v = map[i];
            }
        }
        let mut nodes = paradyn_canopy::Shape::zeros(kept.len());
        for (k, &i) in kept.iter().enumerate() {
            nodes.set(k, mesh.nodes.get(i));
        }
        mesh.nodes = nodes;
        Ok(Self {
            mesh,
            source,
            reference_area_m2: p.reference_area_m2,
            reference_length_m: p.reference_length_m,
            roll_rate_rad_s: p.roll_rate_rad_s,
        })
    }

    /// The bounding box of the nodes, mesh coordinates.
    pub fn extent(&self) -> ([f64; 3], [f64; 3]) {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for i in 0..self.mesh.nodes.len() {
            let p = self.mesh.nodes.get(i);
            for d in 0..3 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        (lo, hi)
    }

    /// Twice the largest distance of a node from the z axis through the origin, m: the
    /// lateral size the box is scaled on.
    pub fn lateral_size_m(&self) -> f64 {
        let mut r: f64 = 0.0;
        for i in 0..self.mesh.nodes.len() {
            let p = self.mesh.nodes.get(i);
            r = r.max(p[0].hypot(p[1]));
        }
        2.0 * r
    }
}

/// The body in its tunnel: the fluid box moving with it and the embedded walls.
pub struct BodyTunnel {
    /// The fluid.
    pub fluid: Fluid,
    mesh: Mesh,
    st: State,
    geom: NodeGeometry,
    emb: Embedded,
    loads: Loads,
    o_m: [f64; 3],
    v_mps: [f64; 3],
    alpha_deg: f64,
    area_m2: f64,
    length_m: f64,
    /// Run turned by half a turn about y (`|alpha| > 90 deg`, see the module docs).
    turned: bool,
    /// The body's angular velocity about world z as run, rad/s (the roll rate about -z in
    /// the mesh's axes; half a turn about y reverses it).
    spin_z: f64,
}

/// Half a turn about y: `(x, y, z) -> (-x, y, -z)`.
fn half_turn(v: [f64; 3]) -> [f64; 3] {
    [-v[0], v[1], -v[2]]
}

impl BodyTunnel {
    /// The body with its origin at `o_m` moving at `v_mps` (world) through still air, the
    /// box from `fsi` (see the module docs; beyond 90 deg the body and its travel are turned
    /// by half a turn about y).
    pub fn new(
        fsi: &FsiParams,
        body: &Body,
        alpha_deg: f64,
        o_m: [f64; 3],
        v_mps: [f64; 3],
    ) -> Result<Self, InputError> {
        let turned = alpha_deg.abs() > 90.0;
        let turned_body;
        let body = if turned {
            let mut b = body.clone();
            for i in 0..b.mesh.nodes.len() {
                b.mesh.nodes.set(i, half_turn(b.mesh.nodes.get(i)));
            }
            turned_body = b;
            &turned_body
        } else {
            body
        };
        let v_mps = if turned { half_turn(v_mps) } else { v_mps };
        let (lo, hi) = body.extent();
        let air = crate::fsi::ambient_at(o_m[2], [0.0; 3]);
        let (fluid, _) = crate::fsi::tunnel_fluid(fsi, lo, hi, body.lateral_size_m(), o_m, air)?;
        let st = State::at_rest(&body.mesh.nodes);
        let spin_z = if turned {
            body.roll_rate_rad_s
        } else {
            -body.roll_rate_rad_s
        };
        let n = st.len();
        let mut t = Self {
            fluid,
            mesh: body.mesh.clone(),
            st,
            geom: NodeGeometry::new(n),
            emb: Embedded::with_swept_cells(None, fsi.coupling.swept_cells.unwrap_or_default()),
            loads: Loads::sized(n, 0),
            o_m,
            v_mps,
            alpha_deg,
            area_m2: body.reference_area_m2,
            length_m: body.reference_length_m,
            turned,
            spin_z,
        };
        t.place();
        t.co_moving_inside();
        Ok(t)
    }

    /// The nodes' positions and velocities at the current time: the mesh (as run: turned or
    /// not, from its origin) turned by `spin_z t` about the z axis through O, moving with O
    /// at `v` (exact rotation, no accumulated drift); velocity `v + omega x r`.
    fn place(&mut self) {
        let th = self.spin_z * self.time_s();
        let (sn, cs) = th.sin_cos();
        let (o, v, w) = (self.o_m, self.v_mps, self.spin_z);
        for i in 0..self.st.len() {
            let p = self.mesh.nodes.get(i);
            let r = [cs * p[0] - sn * p[1], sn * p[0] + cs * p[1], p[2]];
            self.st.x[i] = o[0] + r[0];
            self.st.y[i] = o[1] + r[1];
            self.st.z[i] = o[2] + r[2];
            self.st.vx[i] = v[0] - w * r[1];
            self.st.vy[i] = v[1] + w * r[0];
            self.st.vz[i] = v[2];
        }
    }

    /// Block the fluid faces the surface crosses, the walls moving with the body.
    fn block(&mut self) {
        let tris = &self.mesh.triangles;
        let st = &self.st;
        self.geom.update(tris, &st.x, &st.y, &st.z);
        self.emb.block(
            &mut self.fluid,
            tris,
            &Points::from_state(st, &self.geom),
            self.v_mps,
        );
    }

    /// Start the air enclosed by a closed body moving with it (ambient density and pressure):
    /// air trapped at rest in the world would be struck by the walls at the body's speed and
    /// slosh inside it with pressures of `rho c V` (11 kPa at 30 m/s), weakly damped, a force
    /// oscillation 20 times the drag of a payload. The grid moves with the body, so this air
    /// stays at rest against the walls. Nothing changes for an open surface.
    fn co_moving_inside(&mut self) {
        self.block();
        let inside = self.fluid.enclosed_cells();
        let gamma = self.fluid.params().gamma;
        let amb = self.fluid.ambient();
        let v = self.v_mps;
        let u = paradyn_fluid::prim_to_cons(gamma, [amb.rho, v[0], v[1], v[2], amb.p]);
        let state = self.fluid.state_mut();
        for c in inside {
            for (uv, x) in state.u.iter_mut().zip(u) {
                uv[c] = x;
            }
        }
    }

    /// Time, s.
    pub fn time_s(&self) -> f64 {
        self.fluid.state().t_s
    }

    /// Area projected on the plane normal to the velocity, m^2: half the sum of
    /// `|a . v_hat|` over the triangles' area vectors, exact for a closed surface (an open
    /// sheet reports half its projected area).
    pub fn projected_area_m2(&self) -> f64 {
        let s = (self.v_mps[0].powi(2) + self.v_mps[1].powi(2) + self.v_mps[2].powi(2)).sqrt();
        let e = self.v_mps.map(|c| c / s);
        let mut a = 0.0;
        for t in &self.mesh.triangles {
            let p = t.map(|i| self.st.pos(i as usize));
            let c = paradyn_canopy::triangle_cross(p);
            a += 0.5 * (c[0] * e[0] + c[1] * e[1] + c[2] * e[2]).abs();
        }
        0.5 * a
    }

    /// One coupled step of at most `dt_max` (s): block the faces the surface crosses, step
    /// the fluid with the grid at the body's velocity, take the walls' loads, move the body.
    pub fn step(&mut self, dt_max: f64) -> Result<FsiRow, String> {
        self.block();
        let tris = &self.mesh.triangles;
        let fr = self.fluid.step_stable(self.v_mps, dt_max);
        if !fr.ok() {
            return Err(format!(
                "{} at t = {:.6} s (fluid cell {:?})",
                if fr.cfl_violation {
                    "fluid CFL violation"
                } else {
                    "fluid: non-finite or non-positive cell"
                },
                self.time_s(),
                fr.problem
            ));
        }
        self.loads.clear();
        let er = self.emb.loads(
            &self.fluid,
            tris,
            &Points::from_state(&self.st, &self.geom),
            &mut self.loads,
        );
        if er.non_finite > 0 {
            return Err(format!(
                "coupling: non-finite loads on {} triangles at t = {:.6} s",
                er.non_finite,
                self.time_s()
            ));
        }
        let fm = paradyn_coupling::loads::integrate_loads(&self.st, &self.loads, self.o_m);
        // In the mesh's own axes (turned back for a body run turned, see the module docs).
        let back = |v: [f64; 3]| if self.turned { half_turn(v) } else { v };
        let row = FsiRow {
            projected_area_m2: self.projected_area_m2(),
            max_pressure_pa: er.max_pressure_jump_pa,
            coupled_points: er.walls as f64,
            dt_s: fr.dt_s,
            ..FsiRow::of_loads(
                self.time_s(),
                self.alpha_deg,
                self.o_m,
                back(self.v_mps),
                &self.fluid.ambient(),
                (back(fm.force_n), back(fm.moment_nm)),
                self.area_m2,
                self.length_m,
            )
        };
        let dt = fr.dt_s;
        for d in 0..3 {
            self.o_m[d] += self.v_mps[d] * dt;
        }
        self.place();
        Ok(row)
    }

    /// The body's current surface as a VTK `.vtu` (triangles, part ids) with the air's force
    /// on each node of the last step, N (`air_force_n`: where the loads act).
    pub fn surface_vtu(&self) -> Result<String, crate::SimError> {
        let n = self.st.len();
        let (mut shape, mut force) = (
            paradyn_canopy::Shape::zeros(n),
            paradyn_canopy::Shape::zeros(n),
        );
        for i in 0..n {
            shape.set(i, self.st.pos(i));
            force.set(i, [self.loads.fx[i], self.loads.fy[i], self.loads.fz[i]]);
        }
        crate::snapshots::mesh_vtu(
            "body.vtu",
            &self.mesh,
            &shape,
            &[("air_force_n", &force)],
            &[],
        )
    }
}

/// The rows `(alpha_deg, C_x, C_y, C_m)` of a payload table from the body's force
/// coefficients: `C_x` along the travel at `alpha = 0` (even), `C_y` and `C_m` odd.
pub fn payload_rows(results: &[super::AngleResult]) -> Vec<[f64; 4]> {
    super::mirror_rows(results, |r| [r.cx, r.cy, r.cm], [false, true, true])
        .into_iter()
        .map(|(a, c)| [a, c[0], c[1], c[2]])
        .collect()
}
