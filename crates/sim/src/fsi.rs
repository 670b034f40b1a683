//! The coupled canopy-air system: the paper's integration loop (its Fig. 3) for the canopy
//! FEM, the ALE fluid grid and the coupling (penalty or embedded, `fsi.coupling.method`),
//! with the confluence point O either
//! carried by a point-mass payload or moving at a prescribed velocity.
//!
//! # One coupled step
//! 1. fluid step with grid velocity `w = V_O` (stable step from the CFL condition, capped by
//!    `dt_max`); the grid origin and O move by `V_O dt` together, so O keeps its place in the
//!    grid exactly;
//! 2. coupling: node normals and areas from the current shape, penalty and porous forces at
//!    every membrane node from the fluid sampled there; the opposite forces go into the
//!    fluid's sources, applied in the next fluid step (embedded: the faces the membrane
//!    crosses are blocked before step 1 and their wall pressures read after it);
//! 3. canopy: `ceil(dt / dt_structure)` equal substeps under those forces and gravity, O
//!    prescribed (position along `V_O`, velocity `V_O`); lines subcycled inside
//!    ([`paradyn_canopy::fem`]);
//! 4. loads: the aerodynamic force and moment about O are the sums of the coupling forces on
//!    the canopy; the line force on the payload is the mean force the structure exerted on O;
//! 5. payload (`free` mode): `m dV_O/dt = m g + F_lines + F_drag`, the payload's own drag
//!    `-q S_b C_x(0) v_hat` from its table; `fixed` mode keeps `V_O` (an infinite-mass
//!    inflation, or a wind tunnel when the air moves instead);
//! 6. the caller records (throttled).
//!
//! The canopy's mass lives only in the FEM. The payload is a point mass at O (`inflate`,
//! `coeffs`), or, in the coupled drop, the 9DOF model's rigid payload ([`RigidPayload`]:
//! attitude, rates and its own table loads under the line force at O).
//!
//! # Checkpoints
//! Between two steps the system's whole dynamic state is [`FsiSnapshot`]: the fluid state and
//! the coupling's sources waiting for the next fluid step, the structure's nodes, the penalty
//! state, O and the payload body. Everything else (workspaces, node geometry, embedded walls,
//! loads) is rebuilt inside each step, so a system built again with the same arguments and
//! given a snapshot ([`FsiSystem::restore`]) steps on bit for bit.
//!
//! # The box
//! The grid is a box around the canopy, centred on the O-apex axis of the starting shape, from
//! `upstream_dc Dc` below the lowest canopy node to `downstream_dc Dc` above the highest
//! (along the canopy axis, which is world z for the vertical start used here) and
//! `lateral_dc Dc` wide. The suspension lines are outside the coupling (cables carry no
//! coupling area). Far-field (characteristic) boundaries on every face with the ambient air at
//! rest in the world (or the configured wind).

#![allow(clippy::needless_range_loop)]

use paradyn_canopy::{CanopyMesh, Loads, Shape, State, StepInput, Structure, Workspace};
use paradyn_core::{InputError, Vec3};
use paradyn_coupling::{CouplingReport, Embedded, Method, NodeGeometry, Penalty, Points};
use paradyn_fluid::{Ambient, Fluid};
use serde::{Deserialize, Serialize};

use crate::params::{Config, FsiParams, PayloadMode};
use crate::setup::FlightInputs;

/// What one coupled step did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct FsiStep {
    /// Time at the end of the step, s.
    pub t_s: f64,
    /// Coupled step, s.
    pub dt_s: f64,
    /// Structural substeps in it.
    pub substeps: usize,
    /// Aerodynamic force on the canopy (sum of the coupling forces), N, world.
    pub aero_force_n: [f64; 3],
    /// Its moment about O, N m, world.
    pub aero_moment_o_nm: [f64; 3],
    /// Mean force of the lines on the payload at O over the step, N, world.
    pub line_force_n: [f64; 3],
    /// The coupling's report.
    pub coupling: CouplingReport,
    /// A fault: non-finite structure, fluid fault, non-finite coupling.
    pub fault: Option<&'static str>,
    /// The fluid's first faulty cell, if any.
    pub fluid_problem: Option<paradyn_fluid::CellProblem>,
    /// First non-finite structure node, if any.
    pub structure_node: Option<usize>,
}

/// The coupled system.
pub struct FsiSystem {
    /// The canopy mesh (connectivity, node sets).
    pub mesh: CanopyMesh,
    /// The assembled structure.
    pub structure: Structure,
    /// Structure state (world frame).
    pub state: State,
    /// The fluid.
    pub fluid: Fluid,
    /// The coupling (penalty method; holds the coupling params for both methods).
    pub penalty: Penalty,
    /// The embedded coupling (used with `coupling.method = "embedded"`).
    pub embedded: Embedded,
    /// Position of O, m (world).
    pub o_m: [f64; 3],
    /// Velocity of O, m/s (world).
    pub v_o_mps: [f64; 3],
    /// How O moves.
    pub mode: PayloadMode,
    /// Reference area for coefficients (S0), m^2.
    pub reference_area_m2: f64,
    /// Reference length for moments (Dc), m.
    pub reference_length_m: f64,
    ws: Workspace,
    loads: Loads,
    geom: NodeGeometry,
    gravity: [f64; 3],
    payload_mass_kg: f64,
    /// The payload as a rigid body (attitude, rates, table loads) instead of a point mass
    /// (`drop` with `flight.fidelity` hybrid or fsi); see [`RigidPayload`].
    pub payload_body: Option<RigidPayload>,
    payload_drag_area_m2: f64,
    started: bool,
    /// The held nodes (they move with O).
    held: Vec<u32>,
    /// The membrane nodes (those with triangles), ascending: the canopy of
    /// [`FsiSystem::parachute_rate_w`].
    membrane_nodes: Vec<u32>,
    /// Remove the canopy's rigid rotation about O from the node velocities after every
    /// coupled step (`coeffs.hold = "attitude"`): the best-fit rotation of
    /// [`FsiSystem::parachute_rate_w`], so the fabric deforms freely and the canopy keeps its
    /// attitude, the reaction to the aerodynamic moment spread over the nodes in proportion
    /// to `m r`.
    pub hold_attitude: bool,
    /// With [`FsiSystem::hold_attitude`], also remove the canopy's mean (mass-weighted)
    /// velocity relative to O from the node velocities (`coeffs.hold = "position"`): its
    /// place is held as well as its attitude.
    pub hold_position: bool,
    /// The projected area at which the penalty coupling hands over to the embedded one
    /// (`fsi.handover_area_ratio` times the design shape's), m^2.
    handover_area_m2: Option<f64>,
    /// When it handed over, s.
    handover_t_s: Option<f64>,
    /// Over how long the hand-over blends the two couplings, s (`fsi.handover_ramp_s`).
    handover_ramp_s: f64,
    /// The projected area of the mesh's inflated design shape, m^2.
    pub design_projected_area_m2: f64,
}

/// The air of a flight case at height `z_m` above its ground, with a wind: the sounding's
/// atmosphere when the case has one, else US76, at `z_m` plus `flight.ground_elevation_m`.
pub fn case_ambient(inputs: &FlightInputs, z_m: f64, wind_mps: [f64; 3]) -> Ambient {
    let h = z_m + inputs.flight.ground_elevation_m;
    let a = match &inputs.atmosphere {
        Some(a) => a.state(h),
        None => paradyn_flight::atmosphere::us76(h),
    };
    air_of(&a, wind_mps)
}

/// The wind of a coupled phase starting with O at `o_m` (z above ground) at time `t_s`: the
/// case's mean wind there (constant + shear + tabulated or sounding profile, as the flight
/// model sums them), without the gust and the turbulence. The fluid's far field is one
/// uniform stream fixed when the coupled system is built (its density is the air's at the
/// start too), so neither a gust nor turbulence, nor the change of the mean wind with
/// altitude during the coupled phase, reaches the canopy; [`coupled_wind_note`] says so when
/// the case has them.
pub fn coupled_wind(inputs: &FlightInputs, t_s: f64, o_m: [f64; 3]) -> [f64; 3] {
    let mut mean = inputs.wind.clone();
    mean.gust = None;
    mean.turbulence = None;
    let field = paradyn_flight::WindField::new(&mean, inputs.wind_profile.clone(), 0.0);
    field.velocity(t_s, &Vec3::from(o_m)).into()
}

/// The warning for a coupled phase whose case has a gust or turbulence (which it does not
/// apply, [`coupled_wind`]); `None` when it has neither.
pub fn coupled_wind_note(inputs: &FlightInputs) -> Option<String> {
    let w = &inputs.wind;
    let parts: Vec<&str> = [
        (w.gust.is_some(), "wind.gust"),
        (w.turbulence.is_some(), "wind.turbulence"),
    ]
    .into_iter()
    .filter_map(|(on, k)| on.then_some(k))
    .collect();
    (!parts.is_empty()).then(|| {
        format!(
            "the coupled phase does not apply {} (its far field is the mean wind at its start)",
            parts.join(" and ")
        )
    })
}

/// How the relaxation of [`relaxed_shape`] went.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Relaxation {
    /// Uniform pressure jump, Pa.
    pub pressure_pa: f64,
    /// Simulated time, s.
    pub time_s: f64,
    /// Kinetic energy at the end over its peak.
    pub kinetic_energy_ratio: f64,
    /// Pull of the lines on O at the end, N (along the axis).
    pub pull_n: f64,
    /// Projected area normal to the axis, design shape and relaxed, m^2.
    pub projected_area_m2: [f64; 2],
    /// Largest engineering strain of a membrane edge against the stress-free (constructed)
    /// geometry, design shape and relaxed.
    pub max_edge_strain: [f64; 2],
}

/// The canopy's static shape under a uniform pressure jump `pressure_pa` (inside to
/// outside), O held, from the inflated design shape: the structure alone with mass damping
/// (60 / s) until its kinetic energy has fallen below 1e-8 of its peak (at least 0.3 s, at
/// most 1.5 s; 0.83 s on the coarse mesh; the default mesh reaches the 1.5 s cap at 1.2e-5
/// of its peak), without gravity. The lines' pull on O then balances the net pressure force
/// to 1 % (tested on the coarse mesh).
///
/// The design shape wraps the flat-pattern gores onto a sphere and bulges them between the
/// seams at constant height, which keeps the seams' and the hoops' lengths but stretches the
/// fabric across the gores by up to 19 % near the disk edge (measured on the default
/// mesh): released as it is, it springs (nodes at 30-45 m/s within 2 ms, 5 kJ of kinetic
/// energy on the coarse mesh with no load at all). The relaxed shape is the start of the
/// flexible `coeffs` runs (docs/fsi.md).
pub fn relaxed_shape(
    cfg: &Config,
    mesh: &CanopyMesh,
    pressure_pa: f64,
) -> Result<(Shape, Relaxation), InputError> {
    let mut canopy = cfg.canopy.clone();
    canopy.solver.mass_damping_per_s = 60.0;
    let s = Structure::dgb(mesh, &canopy, &cfg.lines)?;
    let mut st = State::at_rest(&mesh.inflated);
    let mut loads = Loads::zeros(&s);
    loads.pressure.iter_mut().for_each(|v| *v = pressure_pa);
    let mut ws = s.workspace();
    let input = StepInput {
        dt: s.stable_dt(),
        gravity: [0.0; 3],
        attachment: Some(([0.0; 3], [0.0; 3])),
    };
    let axis = [0.0, 0.0, 1.0];
    // Largest engineering strain of a membrane edge of `sh` against the pattern.
    let strain = |sh: &Shape| {
        let m = &mesh.mesh;
        let mut worst: f64 = 0.0;
        for t in &m.triangles {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                let l0 = m.nodes.dist(a, b);
                worst = worst.max((sh.dist(a, b) - l0) / l0);
            }
        }
        worst
    };
    let (a0, e0) = (s.projected_area(&st, axis), strain(&mesh.inflated));
    s.start(&mut st, &loads, &input, &mut ws);
    let (mut t, mut peak, mut ke, mut pull) = (0.0, 0.0f64, 0.0, 0.0);
    while t < 1.5 {
        let r = s.step(&mut st, &loads, &input, &mut ws);
        t += input.dt;
        if r.non_finite_node.is_some() {
            return Err(InputError::new(
                "canopy",
                "the canopy's relaxation under the dynamic pressure diverged",
            ));
        }
        ke = r.kinetic_energy_j;
        peak = peak.max(ke);
        pull = r.attachment_force_n[2];
        if t >= 0.3 && ke <= 1e-8 * peak {
            break;
        }
    }
    let mut shape = mesh.inflated.clone();
    for i in 0..shape.len() {
        shape.set(i, st.pos(i));
    }
    let rel = Relaxation {
        pressure_pa,
        time_s: t,
        kinetic_energy_ratio: if peak > 0.0 { ke / peak } else { 0.0 },
        pull_n: pull,
        projected_area_m2: [a0, s.projected_area(&st, axis)],
        max_edge_strain: [e0, strain(&shape)],
    };
    Ok((shape, rel))
}

/// Atmosphere at a geometric altitude as the fluid's ambient air with a wind.
pub fn ambient_at(altitude_m: f64, wind_mps: [f64; 3]) -> Ambient {
    air_of(&paradyn_flight::atmosphere::us76(altitude_m), wind_mps)
}

/// An atmospheric state as the fluid's ambient air moving at `wind_mps`.
fn air_of(a: &paradyn_flight::atmosphere::AtmosphereState, wind_mps: [f64; 3]) -> Ambient {
    Ambient {
        rho: a.density_kg_m3,
        p: a.pressure_pa,
        velocity: wind_mps,
    }
}

/// The fluid of a wind-tunnel box around a body that spans `lo..hi` (grid-local: the grid
/// origin at `o_m`, world axes), its lateral size `scale` (Dc for the canopy): the box is
/// `fsi.lateral_dc * scale` wide, centred on the axis through the origin, and reaches
/// `fsi.upstream_dc * scale` below `lo` and `fsi.downstream_dc * scale` above `hi`; the air
/// is `ambient` (with `fsi.ambient_pressure_pa` if set).
pub fn tunnel_fluid(
    fsi: &FsiParams,
    lo: [f64; 3],
    hi: [f64; 3],
    scale: f64,
    o_m: [f64; 3],
    ambient: Ambient,
) -> Result<(Fluid, Ambient), InputError> {
    let half = 0.5 * fsi.lateral_dc * scale;
    let z0 = lo[2] - fsi.upstream_dc * scale;
    let z1 = hi[2] + fsi.downstream_dc * scale;
    let mut fp = fsi.fluid.clone();
    fp.length_m = Some([2.0 * half, 2.0 * half, z1 - z0]);
    fp.lower_m = Some([-half, -half, z0]);
    let mut ambient = ambient;
    if let Some(p) = fsi.ambient_pressure_pa {
        ambient.p = p;
    }
    let fluid = Fluid::new(&fp, ambient, o_m).map_err(|e| e.within("fluid").within("fsi"))?;
    Ok((fluid, ambient))
}

/// The canopy axis from `o_m` towards the apex (unit): the mean direction of the membrane
/// nodes from it.
fn axis_from(mesh: &CanopyMesh, st: &State, o_m: [f64; 3]) -> [f64; 3] {
    let mut s = Vec3::zeros();
    for t in &mesh.mesh.triangles {
        for &v in t {
            let v = v as usize;
            s += Vec3::new(st.x[v], st.y[v], st.z[v]) - Vec3::from(o_m);
        }
    }
    let s = s.normalize();
    [s.x, s.y, s.z]
}

/// The canopy axis of a state from its confluence node.
fn membrane_axis(mesh: &CanopyMesh, st: &State) -> [f64; 3] {
    axis_from(mesh, st, st.pos(mesh.confluence as usize))
}

/// The canopy nodes' (those with triangles) bounding box relative to `o_m`, world axes, as
/// placed in `state`.
fn placed_extent(mesh: &CanopyMesh, state: &State, o_m: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for t in &mesh.mesh.triangles {
        for &v in t {
            let p = state.pos(v as usize);
            for d in 0..3 {
                lo[d] = lo[d].min(p[d] - o_m[d]);
                hi[d] = hi[d].max(p[d] - o_m[d]);
            }
        }
    }
    (lo, hi)
}

/// The canopy nodes' (those with triangles) bounding box in mesh coordinates.
fn canopy_extent(mesh: &CanopyMesh, shape: &Shape) -> ([f64; 3], [f64; 3]) {
    let mut on = vec![false; shape.len()];
    for t in &mesh.mesh.triangles {
        for &v in t {
            on[v as usize] = true;
        }
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for (i, _) in on.iter().enumerate().filter(|(_, &b)| b) {
        let p = shape.get(i);
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    (lo, hi)
}

/// The dynamic state of an [`FsiSystem`] between two steps (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FsiSnapshot {
    fluid: paradyn_fluid::State,
    sources: paradyn_fluid::Sources,
    structure: State,
    penalty: paradyn_coupling::State,
    o_m: [f64; 3],
    v_o_mps: [f64; 3],
    started: bool,
    /// The rigid payload's attitude (body to world) and body rates, rad/s.
    payload: Option<(paradyn_core::UnitQuat, Vec3)>,
    /// When the penalty coupling handed over to the embedded one, s.
    handover_t_s: Option<f64>,
    /// The faces the embedded coupling blocked last (its swept cells are found against them).
    embedded_faces: Vec<paradyn_coupling::embedded::FaceKey>,
}

impl FsiSystem {
    /// The dynamic state, for a checkpoint.
    pub fn snapshot(&self) -> FsiSnapshot {
        FsiSnapshot {
            fluid: self.fluid.state().clone(),
            sources: self.fluid.sources().clone(),
            structure: self.state.clone(),
            penalty: self.penalty.state().clone(),
            o_m: self.o_m,
            v_o_mps: self.v_o_mps,
            started: self.started,
            payload: self.payload_body.as_ref().map(|b| (b.q, b.omega_b)),
            handover_t_s: self.handover_t_s,
            embedded_faces: self.embedded.blocked_faces().to_vec(),
        }
    }

    /// Continue from a snapshot of a system built with the same arguments; a snapshot of
    /// another grid, mesh or payload is refused (its sizes differ).
    pub fn restore(&mut self, s: FsiSnapshot) -> Result<(), String> {
        let cells = self.fluid.grid().n_cells();
        let nodes = self.structure.nodes();
        let sizes_ok = s.fluid.u.iter().all(|a| a.len() == cells)
            && s.sources.power_w.len() == cells
            && s.sources.force_n.iter().all(|a| a.len() == cells)
            && s.structure.len() == nodes
            && s.penalty.d.len() == self.penalty.state().d.len()
            && s.payload.is_some() == self.payload_body.is_some();
        if !sizes_ok {
            return Err(format!(
                "the coupled system's snapshot does not fit this system ({cells} fluid cells, \
                 {nodes} structure nodes)"
            ));
        }
        self.fluid.set_state(s.fluid);
        *self.fluid.sources_mut() = s.sources;
        self.state = s.structure;
        self.penalty.set_state(s.penalty);
        self.o_m = s.o_m;
        self.v_o_mps = s.v_o_mps;
        self.started = s.started;
        self.handover_t_s = s.handover_t_s;
        self.embedded.set_blocked_faces(s.embedded_faces);
        if let (Some(b), Some((q, w))) = (self.payload_body.as_mut(), s.payload) {
            b.q = q;
            b.omega_b = w;
        }
        Ok(())
    }
}

impl FsiSystem {
    /// Build the system with O at `o_m` moving at `v_o_mps` (world), the canopy in `shape`
    /// (mesh coordinates, axis vertical: mesh axes are world axes) moving with O, the air of
    /// O's altitude with `wind_mps`. `fixed_nodes` are held (they move with O at `V_O`).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        cfg: &Config,
        fsi: &FsiParams,
        inputs: &FlightInputs,
        mesh: CanopyMesh,
        shape: &Shape,
        o_m: [f64; 3],
        v_o_mps: [f64; 3],
        wind_mps: [f64; 3],
        mode: PayloadMode,
        fixed_nodes: &[u32],
        attitude: &paradyn_core::UnitQuat,
    ) -> Result<Self, InputError> {
        let dc = cfg.canopy.dc();
        let mut structure = Structure::dgb(&mesh, &cfg.canopy, &cfg.lines)?;
        for &i in fixed_nodes {
            structure.fix_node(i as usize);
        }
        let vertical = paradyn_core::frames::world_from_descent();
        let state = State::placed(shape, &Vec3::from(o_m), attitude, &Vec3::from(v_o_mps));
        // The box, in grid-local coordinates (grid origin at O): the mesh's extent when the
        // canopy is vertical (mesh axes are world axes), else the placed nodes'.
        let (lo, hi) = if *attitude == vertical {
            canopy_extent(&mesh, shape)
        } else {
            placed_extent(&mesh, &state, o_m)
        };
        let air = case_ambient(inputs, o_m[2], wind_mps);
        let (fluid, ambient) = tunnel_fluid(fsi, lo, hi, dc, o_m, air)?;
        let n = structure.nodes();
        let penalty = Penalty::new(fsi.coupling, n)?;
        let cp = fsi.coupling;
        let embedded = Embedded::with_swept_cells(
            cp.porosity.law(cp.air_viscosity_pa_s, ambient.rho),
            cp.swept_cells.unwrap_or_default(),
        );
        let loads = Loads::zeros(&structure);
        let ws = structure.workspace();
        let pt = &inputs.payload_table;
        let d = inputs.payload.diameter_m;
        let cx0 = pt.eval(0.0).cx;
        let mut on = vec![false; n];
        for t in &mesh.mesh.triangles {
            for &v in t {
                on[v as usize] = true;
            }
        }
        let membrane_nodes = (0..n as u32).filter(|&i| on[i as usize]).collect();
        let design = State::placed(&mesh.inflated, &Vec3::zeros(), &vertical, &Vec3::zeros());
        let design_projected_area_m2 =
            structure.projected_area(&design, membrane_axis(&mesh, &design));
        let handover_area_m2 = match (fsi.handover_area_ratio, cp.method) {
            (Some(r), None | Some(Method::Penalty)) => Some(r * design_projected_area_m2),
            _ => None,
        };
        Ok(Self {
            mesh,
            structure,
            state,
            fluid,
            penalty,
            embedded,
            o_m,
            v_o_mps,
            mode,
            reference_area_m2: cfg.canopy.nominal_area_m2(),
            reference_length_m: dc,
            ws,
            loads,
            geom: NodeGeometry::new(n),
            gravity: [0.0, 0.0, -inputs.flight.gravity_mps2],
            payload_mass_kg: inputs.payload.mass_kg,
            payload_drag_area_m2: cx0 * std::f64::consts::PI * d * d / 4.0,
            payload_body: None,
            started: false,
            held: fixed_nodes.to_vec(),
            membrane_nodes,
            hold_attitude: false,
            hold_position: false,
            handover_area_m2,
            handover_t_s: None,
            handover_ramp_s: fsi.handover_ramp_s,
            design_projected_area_m2,
        })
    }

    /// Time, s.
    pub fn time_s(&self) -> f64 {
        self.fluid.state().t_s
    }

    /// The canopy axis from O towards the apex (world, unit): the mean direction of the
    /// membrane nodes from O.
    pub fn canopy_axis(&self) -> [f64; 3] {
        axis_from(&self.mesh, &self.state, self.o_m)
    }

    /// When the penalty coupling handed over to the embedded interface
    /// (`fsi.handover_area_ratio`), s; none before (or without a hand-over).
    pub fn handover_time_s(&self) -> Option<f64> {
        self.handover_t_s
    }

    /// The coupling method of the next step (embedded from the start of a hand-over on).
    pub fn method(&self) -> Method {
        if self.handover_t_s.is_some() {
            Method::Embedded
        } else {
            self.penalty.params().method_or(Method::Penalty)
        }
    }

    /// The embedded coupling's weight in the next step: 0 with the penalty method alone, 1
    /// with the embedded one alone, in between during a hand-over's ramp (a smoothstep over
    /// `fsi.handover_ramp_s`; the penalty's loads scaled by `1 - s`, the walls' resistance by
    /// `s`, [`Embedded::set_ramp`]).
    fn embedded_weight(&self) -> f64 {
        match (self.method(), self.handover_t_s) {
            (Method::Penalty, _) => 0.0,
            (Method::Embedded, None) => 1.0,
            (Method::Embedded, Some(t0)) => {
                if self.handover_ramp_s <= 0.0 {
                    return 1.0;
                }
                let x = ((self.time_s() - t0) / self.handover_ramp_s).clamp(0.0, 1.0);
                (x * x * (3.0 - 2.0 * x)).max(1e-3)
            }
        }
    }

    /// Projected area of the canopy normal to its axis, m^2.
    pub fn projected_area_m2(&self) -> f64 {
        self.structure
            .projected_area(&self.state, self.canopy_axis())
    }

    /// Release every held node but `keep` (they move under their loads from now on; `coeffs`
    /// holds the canopy rigid while the flow starts).
    pub fn release(&mut self, keep: &[u32]) {
        let keep: std::collections::BTreeSet<u32> = keep.iter().copied().collect();
        for &i in &self.held {
            if !keep.contains(&i) {
                self.structure.release_node(i as usize);
            }
        }
        self.held.retain(|i| keep.contains(i));
    }

    /// Advance one coupled step of at most `dt_max` (s). Never fails; faults are reported.
    pub fn step(&mut self, dt_max: f64) -> FsiStep {
        let w = self.v_o_mps;
        if let (Some(a), None) = (self.handover_area_m2, self.handover_t_s) {
            if self.projected_area_m2() >= a {
                self.handover_t_s = Some(self.time_s());
            }
        }
        let weight = self.embedded_weight();
        let embedded = weight > 0.0;
        let penalty = weight < 1.0;
        let tris = &self.mesh.mesh.triangles;
        if embedded {
            // 1'. The embedded walls from the current shape, for this fluid step.
            let st = &self.state;
            self.geom.update(tris, &st.x, &st.y, &st.z);
            self.embedded.set_ramp(Some(weight));
            self.embedded.block(
                &mut self.fluid,
                tris,
                &Points::from_state(st, &self.geom),
                w,
            );
        }
        let fr = self.fluid.step_stable(w, dt_max);
        let dt = fr.dt_s;
        let mut out = FsiStep {
            dt_s: dt,
            ..FsiStep::default()
        };
        if !fr.ok() {
            out.fault = Some(if fr.cfl_violation {
                "fluid CFL violation"
            } else {
                "fluid: non-finite or non-positive cell"
            });
            out.fluid_problem = fr.problem;
        }
        self.loads.clear();
        self.fluid.sources_mut().clear();
        if penalty {
            // 2. Coupling against the new fluid state (during a hand-over's ramp its loads on
            // both sides are scaled by 1 - weight, so momentum stays exact). The node geometry
            // is the one the walls were built from when they are on (the structure has not
            // moved since).
            if !embedded {
                let st = &self.state;
                self.geom.update(tris, &st.x, &st.y, &st.z);
            }
            let mut rep = self.penalty.couple(
                &mut self.fluid,
                &Points::from_state(&self.state, &self.geom),
                dt,
                &mut self.loads,
            );
            if !rep.ok() && out.fault.is_none() {
                out.fault = Some("coupling: non-finite point");
            }
            if embedded {
                let k = 1.0 - weight;
                let l = &mut self.loads;
                for v in l.fx.iter_mut().chain(&mut l.fy).chain(&mut l.fz) {
                    *v *= k;
                }
                let src = self.fluid.sources_mut();
                for v in src.force_n.iter_mut().flatten().chain(&mut src.power_w) {
                    *v *= k;
                }
                for d in 0..3 {
                    rep.force_on_structure_n[d] *= k;
                    rep.force_on_fluid_n[d] *= k;
                }
                rep.power_to_fluid_w *= k;
            }
            out.coupling = rep;
        }
        if embedded {
            // 2'. The walls' loads on the structure (the fluid has taken their reaction),
            // added to the penalty's during a hand-over.
            let er = self.embedded.loads(
                &self.fluid,
                tris,
                &Points::from_state(&self.state, &self.geom),
                &mut self.loads,
            );
            if er.non_finite > 0 && out.fault.is_none() {
                out.fault = Some("coupling: non-finite triangle");
            }
            let f = er.force_on_structure_n;
            let c = &mut out.coupling;
            c.active += er.walls;
            c.non_finite += er.non_finite;
            c.max_pressure_pa = c.max_pressure_pa.max(er.max_pressure_jump_pa);
            for d in 0..3 {
                c.force_on_structure_n[d] += f[d];
                c.force_on_fluid_n[d] -= f[d];
            }
        }
        let fm = paradyn_coupling::loads::integrate_loads(&self.state, &self.loads, self.o_m);
        out.aero_force_n = fm.force_n;
        out.aero_moment_o_nm = fm.moment_nm;
        // 3. Structure substeps with O prescribed.
        let dts = self.structure.stable_dt();
        let nsub = ((dt / dts).ceil() as usize).max(1);
        let h = dt / nsub as f64;
        let mut input = StepInput {
            dt: h,
            gravity: self.gravity,
            attachment: Some((self.o_m, w)),
        };
        if !self.started {
            self.structure
                .start(&mut self.state, &self.loads, &input, &mut self.ws);
            self.started = true;
        }
        let mut fline = [0.0; 3];
        for k in 0..nsub {
            let s = (k + 1) as f64 * h;
            input.attachment = Some((
                [
                    self.o_m[0] + w[0] * s,
                    self.o_m[1] + w[1] * s,
                    self.o_m[2] + w[2] * s,
                ],
                w,
            ));
            let r = self
                .structure
                .step(&mut self.state, &self.loads, &input, &mut self.ws);
            for d in 0..3 {
                fline[d] += r.attachment_force_n[d] / nsub as f64;
            }
            if let (Some(i), None) = (r.non_finite_node, out.structure_node) {
                out.structure_node = Some(i);
                if out.fault.is_none() {
                    out.fault = Some("structure: non-finite node");
                }
            }
        }
        out.substeps = nsub;
        out.line_force_n = fline;
        if self.hold_attitude {
            // O has moved by w dt in the substeps' attachment; measure about its new place.
            let o_new = Vec3::new(
                self.o_m[0] + w[0] * dt,
                self.o_m[1] + w[1] * dt,
                self.o_m[2] + w[2] * dt,
            );
            let om = self.rigid_rate_about(o_new);
            let drift = if self.hold_position {
                self.mean_velocity_from_o()
            } else {
                Vec3::zeros()
            };
            let masses = self.structure.masses();
            let st = &mut self.state;
            for k in 0..st.len() {
                if masses[k] <= 0.0 {
                    continue;
                }
                let r = Vec3::new(st.x[k], st.y[k], st.z[k]) - o_new;
                let dv = om.cross(&r) + drift;
                st.vx[k] -= dv.x;
                st.vy[k] -= dv.y;
                st.vz[k] -= dv.z;
            }
        }
        // 5. O moves with the grid; then the payload's velocity.
        for d in 0..3 {
            self.o_m[d] += w[d] * dt;
        }
        if let (PayloadMode::Free, Some(body)) = (self.mode, self.payload_body.as_mut()) {
            let amb = self.fluid.ambient();
            let t = self.fluid.state().t_s;
            self.v_o_mps = body.step(t, dt, w, fline, &amb, self.gravity);
        } else if self.mode == PayloadMode::Free {
            let amb = self.fluid.ambient();
            let vr = Vec3::from(w) - Vec3::from(amb.velocity);
            let drag = -0.5 * amb.rho * vr.norm() * self.payload_drag_area_m2 * vr;
            let m = self.payload_mass_kg;
            for d in 0..3 {
                self.v_o_mps[d] += dt * (self.gravity[d] + (fline[d] + drag[d]) / m);
            }
        }
        out.t_s = self.time_s();
        out
    }

    /// The parachute's attitude (body to world) from the canopy: body x from the canopy's
    /// apex towards O (minus [`canopy_axis`](Self::canopy_axis)), reached from `reference`
    /// (its attitude at line stretch) by the shortest rotation, so roll about the axis, which
    /// an axisymmetric canopy does not define, is kept.
    pub fn parachute_attitude(&self, reference: &paradyn_core::UnitQuat) -> paradyn_core::UnitQuat {
        let a = self.canopy_axis();
        let x_new = -Vec3::from(a);
        let x_ref = reference * Vec3::x();
        match paradyn_core::UnitQuat::rotation_between(&x_ref, &x_new) {
            Some(r) => r * reference,
            // Exactly reversed: turn about the reference's body y.
            None => {
                paradyn_core::UnitQuat::from_axis_angle(
                    &nalgebra::Unit::new_normalize(reference * Vec3::y()),
                    std::f64::consts::PI,
                ) * reference
            }
        }
    }

    /// The canopy's angular velocity (world, rad/s): the rigid rotation about O that best
    /// fits the membrane nodes' velocities relative to O, mass-weighted (least squares:
    /// `I w = sum m r x (v - v_O)` with `I = sum m (|r|^2 1 - r r^T)`).
    pub fn parachute_rate_w(&self) -> Vec3 {
        self.rigid_rate_about(Vec3::from(self.o_m))
    }

    /// The membrane nodes' mass-weighted mean velocity relative to O, m/s (world): the
    /// canopy's rigid translation relative to O.
    fn mean_velocity_from_o(&self) -> Vec3 {
        let st = &self.state;
        let masses = self.structure.masses();
        let vo = Vec3::from(self.v_o_mps);
        let (mut p, mut m) = (Vec3::zeros(), 0.0);
        for &k in &self.membrane_nodes {
            let k = k as usize;
            p += masses[k] * (Vec3::new(st.vx[k], st.vy[k], st.vz[k]) - vo);
            m += masses[k];
        }
        if m > 0.0 {
            p / m
        } else {
            Vec3::zeros()
        }
    }

    /// [`FsiSystem::parachute_rate_w`] about the point `o` (world) moving with O.
    fn rigid_rate_about(&self, o: Vec3) -> Vec3 {
        let st = &self.state;
        let masses = self.structure.masses();
        let vo = Vec3::from(self.v_o_mps);
        let mut i = paradyn_core::Mat3::zeros();
        let mut l = Vec3::zeros();
        for &k in &self.membrane_nodes {
            let k = k as usize;
            let r = Vec3::from(st.pos(k)) - o;
            let v = Vec3::new(st.vx[k], st.vy[k], st.vz[k]) - vo;
            let m = masses[k];
            i += m * (r.norm_squared() * paradyn_core::Mat3::identity() - r * r.transpose());
            l += m * r.cross(&v);
        }
        i.try_inverse().map_or(Vec3::zeros(), |inv| inv * l)
    }

    /// Where the fabric is: the fraction of the membrane nodes outside the fluid box (the air
    /// does not see them: a canopy blown out of the tunnel), and the distance of their
    /// centroid from O, m (a canopy whose lines went slack comes towards O).
    pub fn membrane_placement(&self) -> (f64, f64) {
        let axes = &self.fluid.grid().axes;
        let org = self.fluid.state().origin_m;
        let o = Vec3::from(self.o_m);
        let (mut outside, mut c) = (0usize, Vec3::zeros());
        for &k in &self.membrane_nodes {
            let p = self.state.pos(k as usize);
            if (0..3).any(|d| {
                let x = p[d] - org[d];
                !(x >= axes[d].lower() && x <= axes[d].upper())
            }) {
                outside += 1;
            }
            c += Vec3::from(p);
        }
        let n = self.membrane_nodes.len().max(1) as f64;
        (outside as f64 / n, (c / n - o).norm())
    }

    /// The unit vector of O's velocity for angle of attack `alpha` (rad): the canopy stays
    /// vertical (body x, from the apex towards O, is world -z) and the system moves at
    /// `alpha` from it towards +x.
    pub fn velocity_direction(alpha: f64) -> [f64; 3] {
        [alpha.sin(), 0.0, -alpha.cos()]
    }
}

/// The payload as the 9DOF model's rigid body inside the coupled loop (issue 12): its
/// attitude and body rates are integrated with the mean line force of each coupled step
/// acting at O, gravity at the cm and the payload table's aerodynamic force and moment
/// ([`paradyn_flight::TableLoads::payload`], at the cm's airspeed through the box's ambient
/// air). O is the payload's attachment point: its velocity follows from the cm's and the
/// rotation, `v_O = v_cm + w x (O - cm)`. Semi-implicit Euler per coupled step (about 0.3 ms,
/// three orders below the payload's pendulum period). The canopy's mass stays in the FEM
/// alone; its apparent mass is the fluid's.
#[derive(Debug, Clone)]
pub struct RigidPayload {
    /// Attitude, body to world.
    pub q: paradyn_core::UnitQuat,
    /// Angular velocity in body axes, rad/s.
    pub omega_b: Vec3,
    mass_kg: f64,
    inertia_cm: paradyn_core::Mat3,
    inertia_inv: paradyn_core::Mat3,
    /// O to cm, body axes, m.
    cm_b: Vec3,
    loads: paradyn_flight::TableLoads,
}

impl RigidPayload {
    /// The payload of `model` at attitude `q` (body to world) turning at `omega_b` (body).
    pub fn new(
        model: &paradyn_flight::Model<paradyn_flight::TableLoads>,
        q: paradyn_core::UnitQuat,
        omega_b: Vec3,
    ) -> Self {
        let inertia_cm = model.payload_inertia_cm();
        Self {
            q,
            omega_b,
            mass_kg: model.payload_mass(),
            inertia_cm,
            inertia_inv: inertia_cm
                .try_inverse()
                .unwrap_or_else(paradyn_core::Mat3::zeros),
            cm_b: model.payload_cm(),
            loads: model.loads.clone(),
        }
    }

    /// The payload's aerodynamic loads with O moving at `v_o` through `amb` (force at the cm,
    /// moment about O, world) and the cm's arm from O.
    fn aero(&self, t: f64, v_o: Vec3, amb: &Ambient) -> (paradyn_flight::BodyLoads, Vec3) {
        use paradyn_flight::LoadModel;
        let arm = self.q * self.cm_b;
        let omega_w = self.q * self.omega_b;
        let v_rel = v_o + omega_w.cross(&arm) - Vec3::from(amb.velocity);
        let axis = self.q * Vec3::x();
        let speed = v_rel.norm();
        let alpha = if speed > 0.0 {
            axis.dot(&(v_rel / speed)).clamp(-1.0, 1.0).acos()
        } else {
            0.0
        };
        let input = paradyn_flight::AeroInput {
            t,
            v_rel_w: v_rel,
            alpha,
            axis_w: axis,
            omega_w,
            arm_w: arm,
            density: amb.rho,
            inflation: 1.0,
        };
        (self.loads.payload(&input), arm)
    }

    /// Advance by `dt` with O moving at `v_o` (world, m/s) at the step's start, the lines
    /// pulling O with `f_line` (world, N); returns O's new velocity.
    pub fn step(
        &mut self,
        t: f64,
        dt: f64,
        v_o: [f64; 3],
        f_line: [f64; 3],
        amb: &Ambient,
        gravity: [f64; 3],
    ) -> [f64; 3] {
        let v_o = Vec3::from(v_o);
        let (aero, arm) = self.aero(t, v_o, amb);
        let f_line = Vec3::from(f_line);
        let m = self.mass_kg;
        let a_cm = Vec3::from(gravity) + (aero.force_w + f_line) / m;
        // Moments about the cm: the aerodynamic moment about O moved to the cm, and the line
        // force at O (arm -arm from the cm).
        let m_cm = aero.moment_o_w - arm.cross(&aero.force_w) + (-arm).cross(&f_line);
        let w = self.omega_b;
        let m_b = self.q.inverse() * m_cm;
        let w_dot = self.inertia_inv * (m_b - w.cross(&(self.inertia_cm * w)));
        let omega_w = self.q * w;
        let w_dot_w = self.q * w_dot;
        // O relative to the cm is -arm.
        let a_o = a_cm + w_dot_w.cross(&(-arm)) + omega_w.cross(&omega_w.cross(&(-arm)));
        self.omega_b = w + dt * w_dot;
        let rot = paradyn_core::UnitQuat::from_scaled_axis(self.omega_b * dt);
        self.q = paradyn_core::UnitQuat::new_normalize((self.q * rot).into_inner());
        let v = v_o + dt * a_o;
        [v.x, v.y, v.z]
    }

    /// The payload's angular velocity in world axes, rad/s.
    pub fn omega_w(&self) -> Vec3 {
        self.q * self.omega_b
    }
}

#[cfg(test)]
mod wind_tests {
    use super::*;

    /// Regression (issue 14): the coupled runs took only `wind.velocity_mps` and silently
    /// dropped the shear (and a profile or sounding). The coupled phase's stream is the mean
    /// wind at O: constant plus the power law `V_ref (z / z_ref)^p` at O's height, and not
    /// the gust, which a warning names.
    #[test]
    fn the_coupled_wind_is_the_mean_wind_at_o_with_its_shear() {
        let mut case = paradyn_planning::DropCase::paper_default();
        case.wind = toml::from_str(
            "velocity_mps = [1.0, 2.0, 0.0]\n\
             [shear]\nlaw = \"power\"\nreference_velocity_mps = [5.0, -3.0]\n\
             reference_height_m = 10.0\nexponent = 0.2\n\
             [gust]\namplitude_mps = 4.0\nstart_time_s = 0.0\nduration_s = 2.0\n",
        )
        .unwrap();
        case.wind.validate().unwrap();
        let z = 950.0;
        let w = coupled_wind(&case, 1.0, [3.0, -4.0, z]);
        let f = (z / 10.0f64).powf(0.2);
        let expected = [1.0 + 5.0 * f, 2.0 - 3.0 * f, 0.0];
        for d in 0..3 {
            assert!(
                (w[d] - expected[d]).abs() <= 1e-12 * expected[d].abs().max(1.0),
                "component {d}: {w:?} vs {expected:?}"
            );
        }
        // The full field at that instant has the gust on top: the coupled wind leaves it out.
        let full = paradyn_flight::WindField::new(&case.wind, None, 10.0)
            .velocity(1.0, &Vec3::new(3.0, -4.0, z));
        assert!((full - Vec3::from(w)).norm() > 1.0, "{full:?} vs {w:?}");
        let note = coupled_wind_note(&case).expect("a gust is named");
        assert!(
            note.contains("wind.gust") && !note.contains("turbulence"),
            "{note}"
        );
        assert_eq!(
            coupled_wind_note(&paradyn_planning::DropCase::paper_default()),
            None
        );
        // Still air stays exactly still (the default case's numbers are unchanged).
        let calm = coupled_wind(
            &paradyn_planning::DropCase::paper_default(),
            0.0,
            [0.0, 0.0, z],
        );
        assert_eq!(calm, [0.0; 3]);
    }
}

#[cfg(test)]
mod relax_tests {
    use super::*;

    /// The design shape is far from equilibrium (the gores' bulge stretches the fabric by
    /// more than 10 %); relaxed under a uniform pressure with O held it comes to rest with the
    /// fabric's strain a few per cent and the lines' pull on O equal to the net pressure
    /// force on the relaxed shape (a static equilibrium, which can fail if the relaxation
    /// stops early or the loads are misapplied).
    #[test]
    fn the_relaxed_shape_is_a_static_equilibrium_under_the_pressure() {
        let mut cfg = Config::default();
        cfg.canopy.mesh.disk_radial_divisions = 10;
        cfg.canopy.mesh.band_divisions = 4;
        cfg.canopy.mesh.hoop_divisions = 3;
        cfg.canopy.mesh.line_divisions = 8;
        let mesh = CanopyMesh::generate(&cfg.canopy, &cfg.lines);
        let p = 500.0;
        let (shape, r) = relaxed_shape(&cfg, &mesh, p).unwrap();
        eprintln!("{r:?}");
        assert!(r.max_edge_strain[0] > 0.10, "design shape: {r:?}");
        assert!(r.max_edge_strain[1] < 0.05, "relaxed: {r:?}");
        assert!(r.kinetic_energy_ratio <= 1e-5 && r.time_s < 1.5, "{r:?}");
        // Net pressure force along the axis on the relaxed triangles.
        let mut fz = 0.0;
        for t in &mesh.mesh.triangles {
            let x = t.map(|v| shape.get(v as usize));
            fz += 0.5 * p * paradyn_canopy::triangle_cross(x)[2];
        }
        assert!(
            (r.pull_n - fz).abs() < 0.01 * fz.abs(),
            "pull {} N against the pressure force {fz} N",
            r.pull_n
        );
        // The relaxed canopy is open: its projected area within 20 % of the design shape's.
        let [a0, a1] = r.projected_area_m2;
        assert!((a1 - a0).abs() < 0.2 * a0, "{a0} -> {a1}");
    }
}
