//! Explicit structural dynamics of the canopy: membrane triangles ([`membrane`]) and
//! tension-only cables ([`cable`]) with lumped masses, central differences and subcycled lines.
//!
//! # Time integration
//! Leapfrog central differences. [`State`] holds positions `x_n` and half-step velocities
//! `v_{n-1/2}`; one [`Structure::step`] computes forces at `x_n` (damping with the lagged
//! velocity), `v_{n+1/2} = (v_{n-1/2} (1 - a dt/2) + dt f / m) / (1 + a dt/2)` (`a` the optional
//! mass-proportional damping) and `x_{n+1} = x_n + dt v_{n+1/2}`.
//!
//! # Subcycling
//! Cables whose stable step is under half the smallest membrane (or other cable) step are
//! "fast" (with the paper's line modulus: the suspension lines, 14 km/s). Their nodes advance in
//! `k = ceil(dt / dt_fast)` substeps within each step with the fast cables' forces re-evaluated
//! every substep and all other forces on those nodes held at their value at `x_n`. With `k = 1`
//! this is the plain scheme.
//!
//! # Stable step
//! Membrane: `dt = h / c` with `h = 2 A / l_max` (smallest altitude) and
//! `c = sqrt(max(C11, C22, G12) (1 + liner) / rho)`; cable: `dt = L0 / sqrt(k_max / m')` with
//! `m'` the mass per length; both times `sqrt(1 + z^2) - z` for stiffness-proportional damping
//! with `z = beta c / h` (`beta` = damping time, `C / k_max` for cables) and by `dt_safety`.
//! Mass scaling (`mass_scaling_dt_s`) is off by default; when set, elements whose step is below
//! the target get their density scaled by `(target / dt)^2`; the added mass is reported.
//!
//! # Loads (the coupling interface)
//! [`Loads`]: a force per node (world components, N) and a pressure per triangle (Pa, positive
//! along the triangle's normal, which points out of the canopy: an internal overpressure is
//! positive). The pressure acts on the current area along the current normal (follower load),
//! one third to each node. Gravity comes with [`StepInput`]. One node (the confluence point)
//! can follow a prescribed motion ([`StepInput::attachment`]); the force the structure then
//! exerts on it is reported as [`StepReport::attachment_force_n`].
//!
//! # Determinism and threads
//! Element forces are computed in parallel (rayon) into per-element buffers, then gathered per
//! node in parallel in a fixed order through a node -> element incidence list; reductions use
//! fixed chunks. The result does not depend on the number of threads. `step` does not allocate.

pub mod cable;
pub mod membrane;

use paradyn_core::{InputError, UnitQuat, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::frame::mesh_to_body;
use crate::material::{FabricParams, StiffnessDamping};
use crate::mesh::{Mesh, Shape};
pub use crate::solver::SolverParams;
use cable::{cable_force, CableMat};
use membrane::{membrane_force, tri_ref, MembraneMat, TriRef};

/// Material of a part.
#[derive(Debug, Clone, PartialEq)]
pub enum PartMaterial {
    /// Membrane.
    Membrane {
        /// The fabric law with its layers.
        law: MembraneMat,
        /// Thickness, m.
        thickness_m: f64,
        /// Density, kg/m^3.
        density_kg_m3: f64,
    },
    /// Cable.
    Cable(CableMat),
}

impl PartMaterial {
    /// The membrane of a fabric, with or without the wrinkling law.
    pub fn fabric(f: &FabricParams, wrinkling: bool) -> Self {
        PartMaterial::Membrane {
            law: MembraneMat::from_fabric(f, wrinkling),
            thickness_m: f.thickness_m,
            density_kg_m3: f.density_kg_m3,
        }
    }
}

/// Material per part id.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PartMaterials {
    /// `(part id, material)`.
    pub parts: Vec<(u32, PartMaterial)>,
}

impl PartMaterials {
    fn get(&self, id: u32) -> Option<&PartMaterial> {
        self.parts.iter().find(|(i, _)| *i == id).map(|(_, m)| m)
    }
}

/// Structural state: positions `x_n` and half-step velocities `v_{n-1/2}`, SoA, SI.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    /// Time, s.
    pub time_s: f64,
    /// Positions, m.
    pub x: Vec<f64>,
    /// Positions, m.
    pub y: Vec<f64>,
    /// Positions, m.
    pub z: Vec<f64>,
    /// Velocities at `t - dt/2` (half a step behind the positions), m/s.
    pub vx: Vec<f64>,
    /// Velocities, m/s.
    pub vy: Vec<f64>,
    /// Velocities, m/s.
    pub vz: Vec<f64>,
}

impl State {
    /// At rest in the given shape (mesh frame).
    pub fn at_rest(shape: &Shape) -> Self {
        let n = shape.len();
        Self {
            time_s: 0.0,
            x: shape.x.clone(),
            y: shape.y.clone(),
            z: shape.z.clone(),
            vx: vec![0.0; n],
            vy: vec![0.0; n],
            vz: vec![0.0; n],
        }
    }

    /// A mesh-frame shape placed in the world: O at `origin`, parachute attitude `q` (body to
    /// world, `paradyn_core::frames`), all nodes moving with `velocity`.
    pub fn placed(shape: &Shape, origin: &Vec3, q: &UnitQuat, velocity: &Vec3) -> Self {
        let mut s = Self::at_rest(shape);
        for i in 0..shape.len() {
            let p = origin + q * mesh_to_body(shape.get(i));
            s.x[i] = p.x;
            s.y[i] = p.y;
            s.z[i] = p.z;
            s.vx[i] = velocity.x;
            s.vy[i] = velocity.y;
            s.vz[i] = velocity.z;
        }
        s
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True without nodes.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Position of node `i`.
    pub fn pos(&self, i: usize) -> [f64; 3] {
        [self.x[i], self.y[i], self.z[i]]
    }

    /// Velocity of node `i`.
    pub fn vel(&self, i: usize) -> [f64; 3] {
        [self.vx[i], self.vy[i], self.vz[i]]
    }
}

/// External loads (filled by the coupling).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Loads {
    /// Force per node, N.
    pub fx: Vec<f64>,
    /// Force per node, N.
    pub fy: Vec<f64>,
    /// Force per node, N.
    pub fz: Vec<f64>,
    /// Pressure per triangle, Pa (positive along the outward normal).
    pub pressure: Vec<f64>,
    /// Implicit normal damping per node, N s/m (empty, or one per node): the load on node
    /// `i` is `f_i + c_i n_i (v_ref,i - n_i . v_i)` with `v_i` the node's new velocity,
    /// solved implicitly in each step (the air's acoustic stiffness on the membrane, which
    /// an explicit treatment makes unstable for light fabric; see paradyn-coupling's
    /// embedded method). Zero or empty: none.
    pub damping: Vec<f64>,
    /// The unit direction `n_i` of each node's damping.
    pub damping_normal: Vec<[f64; 3]>,
    /// The reference normal velocity `v_ref,i` at which `f_i` was evaluated, m/s.
    pub damping_velocity: Vec<f64>,
}

impl Loads {
    /// Zero loads sized for `s`.
    pub fn zeros(s: &Structure) -> Self {
        Self::sized(s.nodes(), s.triangles())
    }

    /// Zero loads for `nodes` nodes and `triangles` triangles (no damping).
    pub fn sized(nodes: usize, triangles: usize) -> Self {
        Self {
            fx: vec![0.0; nodes],
            fy: vec![0.0; nodes],
            fz: vec![0.0; nodes],
            pressure: vec![0.0; triangles],
            damping: Vec::new(),
            damping_normal: Vec::new(),
            damping_velocity: Vec::new(),
        }
    }

    /// Size the implicit damping arrays (zero) for `n` nodes.
    pub fn enable_damping(&mut self, n: usize) {
        self.damping.resize(n, 0.0);
        self.damping_normal.resize(n, [0.0; 3]);
        self.damping_velocity.resize(n, 0.0);
    }

    /// Set every load to zero.
    pub fn clear(&mut self) {
        for a in [
            &mut self.fx,
            &mut self.fy,
            &mut self.fz,
            &mut self.pressure,
            &mut self.damping,
            &mut self.damping_velocity,
        ] {
            a.iter_mut().for_each(|v| *v = 0.0);
        }
    }
}

/// Per-step input.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInput {
    /// Time step, s.
    pub dt: f64,
    /// Gravity, m/s^2 (world).
    pub gravity: [f64; 3],
    /// Prescribed motion of the attachment node: position at the end of the step and velocity.
    pub attachment: Option<([f64; 3], [f64; 3])>,
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StepReport {
    /// Time at the end of the step, s.
    pub time_s: f64,
    /// Line substeps taken.
    pub substeps: usize,
    /// `dt` exceeded the stable step.
    pub dt_exceeded: bool,
    /// First node with a non-finite position or velocity after the step.
    pub non_finite_node: Option<usize>,
    /// Kinetic energy at `t_n` with `v_n = (v_{n-1/2} + v_{n+1/2}) / 2`, J.
    pub kinetic_energy_j: f64,
    /// Strain energy at `x_n`, J.
    pub strain_energy_j: f64,
    /// Largest membrane principal stress (second Piola-Kirchhoff), Pa.
    pub max_membrane_stress_pa: f64,
    /// Largest cable tension, N.
    pub max_cable_tension_n: f64,
    /// Wrinkled triangles (uniaxial tension along the wrinkles).
    pub wrinkled: usize,
    /// Slack triangles.
    pub slack: usize,
    /// Mean force of the structure on the attachment node over the step, N.
    pub attachment_force_n: [f64; 3],
}

/// Scratch data of [`Structure::step`]; nothing here is state, so it is not serialisable.
#[derive(Debug, Clone)]
pub struct Workspace {
    tri_buf: Vec<[f64; 12]>,
    seg_buf: Vec<[f64; 8]>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    fz: Vec<f64>,
    v0: Vec<[f64; 3]>,
    partial: Vec<[f64; 2]>,
}

const CHUNK: usize = 512;

/// Incidence lists: for each node the buffer slots (element * stride + corner) to sum.
#[derive(Debug, Clone, Default)]
struct Csr {
    start: Vec<u32>,
    slot: Vec<u32>,
}

impl Csr {
    fn build(n: usize, items: impl Iterator<Item = (usize, u32)> + Clone) -> Self {
        let mut count = vec![0u32; n + 1];
        for (node, _) in items.clone() {
            count[node + 1] += 1;
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut slot = vec![0u32; count[n] as usize];
        for (node, s) in items {
            slot[fill[node] as usize] = s;
            fill[node] += 1;
        }
        Self { start: count, slot }
    }
    #[inline]
    fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.start[i] as usize..self.start[i + 1] as usize
    }
}

/// The mesh is valid, has one warp direction per triangle and the attachment node exists.
fn check_inputs(mesh: &Mesh, warp: &[[f64; 3]], attachment: Option<u32>) -> Result<(), InputError> {
    mesh.check().map_err(|e| InputError::new("mesh", e))?;
    if warp.len() != mesh.triangles.len() {
        return Err(InputError::new(
            "mesh",
            "one warp direction per triangle needed",
        ));
    }
    if let Some(a) = attachment {
        if a as usize >= mesh.nodes.len() {
            return Err(InputError::new(
                "mesh",
                format!("attachment node {a} out of range"),
            ));
        }
    }
    Ok(())
}

/// The part materials split by kind: membrane laws with their thickness and density, cable
/// laws, each with the part ids in the same order (an element's material is its index here).
struct MaterialTable {
    mem_ids: Vec<u32>,
    mem_mats: Vec<MembraneMat>,
    /// `(thickness m, density kg/m^3)` per membrane material.
    mem_td: Vec<(f64, f64)>,
    cab_ids: Vec<u32>,
    cab_mats: Vec<CableMat>,
}

impl MaterialTable {
    fn new(mats: &PartMaterials) -> Self {
        let mut t = Self {
            mem_ids: Vec::new(),
            mem_mats: Vec::new(),
            mem_td: Vec::new(),
            cab_ids: Vec::new(),
            cab_mats: Vec::new(),
        };
        for (id, m) in &mats.parts {
            match m {
                PartMaterial::Membrane {
                    law,
                    thickness_m,
                    density_kg_m3,
                } => {
                    t.mem_ids.push(*id);
                    t.mem_mats.push(*law);
                    t.mem_td.push((*thickness_m, *density_kg_m3));
                }
                PartMaterial::Cable(c) => {
                    t.cab_ids.push(*id);
                    t.cab_mats.push(c.clone());
                }
            }
        }
        t
    }

    /// The index of part `id` among the membrane (`membrane`) or cable materials; the error
    /// names element `e` (a triangle or a segment) and says whether the part is of the other
    /// kind or has no material.
    fn index(
        &self,
        mats: &PartMaterials,
        id: u32,
        membrane: bool,
        e: usize,
    ) -> Result<usize, InputError> {
        let ids = if membrane {
            &self.mem_ids
        } else {
            &self.cab_ids
        };
        ids.iter().position(|&i| i == id).ok_or_else(|| {
            let (what, why) = match (membrane, mats.get(id).is_some()) {
                (true, true) => ("triangle", "is not a membrane"),
                (false, true) => ("segment", "is not a cable"),
                (true, false) => ("triangle", "has no material"),
                (false, false) => ("segment", "has no material"),
            };
            InputError::new("mesh", format!("{what} {e}: part {id} {why}"))
        })
    }
}

/// Lumped nodal masses being assembled, with the mass scaling: an element whose stable step
/// `dt` is under the target gets its density times `(target / dt)^2`; the added mass is summed.
struct Lumped {
    mass: Vec<f64>,
    added_mass: f64,
    target: Option<f64>,
}

impl Lumped {
    /// Mass scaling of an element of stable step `dt`: the target step and the density factor
    /// `(target / dt)^2` when `dt` is under the target.
    fn scaling(&self, dt: f64) -> Option<(f64, f64)> {
        self.target
            .filter(|&tg| dt < tg)
            .map(|tg| (tg, (tg / dt).powi(2)))
    }
}

/// The reduction of the stable step by stiffness-proportional damping, `sqrt(1 + z^2) - z` with
/// `z = beta c / h`.
fn damp_factor(z: f64) -> f64 {
    (1.0 + z * z).sqrt() - z
}

/// The triangles' element constants and material indices, and their smallest stable step.
struct Triangles {
    refs: Vec<TriRef>,
    mat: Vec<u16>,
    dt: f64,
}

/// Element constants, stable steps and lumped masses of the triangles (see the module docs).
fn assemble_triangles(
    mesh: &Mesh,
    warp: &[[f64; 3]],
    mats: &PartMaterials,
    parts: &MaterialTable,
    lumped: &mut Lumped,
) -> Result<Triangles, InputError> {
    let mut out = Triangles {
        refs: Vec::with_capacity(mesh.triangles.len()),
        mat: Vec::with_capacity(mesh.triangles.len()),
        dt: f64::INFINITY,
    };
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let k = parts.index(mats, mesh.triangle_part[t], true, t)?;
        let (th, rho) = parts.mem_td[k];
        let x = [
            mesh.nodes.get(tri[0] as usize),
            mesh.nodes.get(tri[1] as usize),
            mesh.nodes.get(tri[2] as usize),
        ];
        let r = tri_ref(x, warp[t], th)
            .ok_or_else(|| InputError::new("mesh", format!("triangle {t} is degenerate")))?;
        let area = r.a0t / th;
        let lmax = (0..3)
            .map(|e| mesh.nodes.dist(tri[e], tri[(e + 1) % 3]))
            .fold(0.0, f64::max);
        let h = 2.0 * area / lmax;
        let mm = &parts.mem_mats[k];
        let c = (mm.wave_modulus() / rho).sqrt();
        let mut dt = h / c * damp_factor(mm.damping.time_s * c / h);
        let mut rho_eff = rho;
        if let Some((tg, f)) = lumped.scaling(dt) {
            lumped.added_mass += (f - 1.0) * rho * area * th;
            rho_eff *= f;
            dt = tg;
        }
        out.dt = out.dt.min(dt);
        for &v in tri {
            lumped.mass[v as usize] += rho_eff * area * th / 3.0;
        }
        out.refs.push(r);
        out.mat.push(k as u16);
    }
    Ok(out)
}

/// The segments' reference lengths, material indices and stable steps.
struct Segments {
    l0: Vec<f64>,
    mat: Vec<u16>,
    dt: Vec<f64>,
}

/// Reference lengths, stable steps and lumped masses of the two-node elements.
fn assemble_segments(
    mesh: &Mesh,
    mats: &PartMaterials,
    parts: &MaterialTable,
    lumped: &mut Lumped,
) -> Result<Segments, InputError> {
    let ns = mesh.segments.len();
    let mut out = Segments {
        l0: Vec::with_capacity(ns),
        mat: Vec::with_capacity(ns),
        dt: Vec::with_capacity(ns),
    };
    for (s, e) in mesh.segments.iter().enumerate() {
        let k = parts.index(mats, mesh.segment_part[s], false, s)?;
        let l0 = mesh.nodes.dist(e[0], e[1]);
        if l0 <= 0.0 || !l0.is_finite() {
            return Err(InputError::new(
                "mesh",
                format!("segment {s} has zero length"),
            ));
        }
        let cm = &parts.cab_mats[k];
        let kmax = cm.max_stiffness();
        let mut mpl = cm.mass_per_length;
        let c = (kmax / mpl).sqrt();
        let beta = if kmax > 0.0 { cm.damping / kmax } else { 0.0 };
        let mut dt = l0 / c * damp_factor(beta * c / l0);
        if let Some((tg, f)) = lumped.scaling(dt) {
            lumped.added_mass += (f - 1.0) * mpl * l0;
            mpl *= f;
            dt = tg;
        }
        lumped.mass[e[0] as usize] += 0.5 * mpl * l0;
        lumped.mass[e[1] as usize] += 0.5 * mpl * l0;
        out.l0.push(l0);
        out.mat.push(k as u16);
        out.dt.push(dt);
    }
    Ok(out)
}

/// Which cables are subcycled, and the stable steps of the slow and the fast parts.
struct Subcycling {
    is_fast_seg: Vec<bool>,
    dt_slow: f64,
    dt_fast: f64,
}

impl Subcycling {
    /// Fast cables: stable step under half of everything else's (`dt_tri` the triangles'
    /// smallest; without triangles the slowest cable's), when `subcycle` is on.
    fn new(seg_dt: &[f64], dt_tri: f64, subcycle: bool) -> Self {
        let slow_limit = if dt_tri.is_finite() {
            dt_tri
        } else {
            seg_dt.iter().cloned().fold(0.0, f64::max)
        };
        let mut is_fast_seg: Vec<bool> = seg_dt
            .iter()
            .map(|&d| subcycle && d < 0.5 * slow_limit)
            .collect();
        let mut dt_slow = dt_tri;
        let mut dt_fast = f64::INFINITY;
        for (s, &d) in seg_dt.iter().enumerate() {
            if is_fast_seg[s] {
                dt_fast = dt_fast.min(d);
            } else {
                dt_slow = dt_slow.min(d);
            }
        }
        if !dt_slow.is_finite() {
            // Nothing slow to subcycle against: one plain step.
            dt_slow = dt_fast;
            dt_fast = f64::INFINITY;
        }
        if !dt_fast.is_finite() {
            is_fast_seg.iter_mut().for_each(|f| *f = false);
        }
        Self {
            is_fast_seg,
            dt_slow,
            dt_fast,
        }
    }
    /// The fast and the slow segments, the fast nodes (those of a fast segment) and the
    /// per-node flag.
    fn lists(&self, mesh: &Mesh) -> (Vec<u32>, Vec<u32>, Vec<u32>, Vec<bool>) {
        let n = mesh.nodes.len();
        let mut is_fast = vec![false; n];
        let mut fast_segs = Vec::new();
        let mut slow_segs = Vec::new();
        for (s, e) in mesh.segments.iter().enumerate() {
            if self.is_fast_seg[s] {
                fast_segs.push(s as u32);
                is_fast[e[0] as usize] = true;
                is_fast[e[1] as usize] = true;
            } else {
                slow_segs.push(s as u32);
            }
        }
        let fast_nodes = (0..n as u32).filter(|&i| is_fast[i as usize]).collect();
        (fast_segs, slow_segs, fast_nodes, is_fast)
    }
}

/// The node -> buffer-slot incidence of the triangles, the slow and the fast segments.
fn incidence(mesh: &Mesh, is_fast_seg: &[bool]) -> (Csr, Csr, Csr) {
    let n = mesh.nodes.len();
    let tri_csr = Csr::build(
        n,
        mesh.triangles
            .iter()
            .enumerate()
            .flat_map(|(t, tri)| (0..3).map(move |c| (tri[c] as usize, (t * 12 + c * 3) as u32))),
    );
    let seg_items = |fast: bool| {
        mesh.segments
            .iter()
            .enumerate()
            .filter(move |(s, _)| is_fast_seg[*s] == fast)
            .flat_map(|(s, e)| (0..2).map(move |c| (e[c] as usize, (s * 8 + c * 3) as u32)))
    };
    (
        tri_csr,
        Csr::build(n, seg_items(false)),
        Csr::build(n, seg_items(true)),
    )
}

/// Strain energy and extremes of the membranes and slow cables in one step.
#[derive(Debug, Clone, Copy, Default)]
struct Summary {
    strain_energy: f64,
    max_stress: f64,
    max_tension: f64,
    wrinkled: usize,
    slack: usize,
}

/// What the substeps of the fast cables add to a step's report.
#[derive(Debug, Clone, Copy, Default)]
struct FastSummary {
    strain_energy: f64,
    max_tension: f64,
    /// Mean force of the fast cables on the attachment, N.
    attachment_force: [f64; 3],
}

/// The assembled structure: element data, lumped masses and incidence lists. Immutable in a
/// run; build once from a mesh.
#[derive(Debug, Clone)]
pub struct Structure {
    n: usize,
    mass: Vec<f64>,
    inv_mass: Vec<f64>,
    tri: Vec<[u32; 3]>,
    tri_ref: Vec<TriRef>,
    tri_mat: Vec<u16>,
    mem_mats: Vec<MembraneMat>,
    seg: Vec<[u32; 2]>,
    seg_l0: Vec<f64>,
    seg_mat: Vec<u16>,
    cab_mats: Vec<CableMat>,
    /// Segments evaluated every substep (fast) / once per step (slow).
    fast_segs: Vec<u32>,
    slow_segs: Vec<u32>,
    fast_nodes: Vec<u32>,
    is_fast: Vec<bool>,
    tri_csr: Csr,
    seg_csr: Csr,
    fast_csr: Csr,
    dt_slow: f64,
    dt_fast: f64,
    added_mass: f64,
    attachment: Option<u32>,
    mass_damping: f64,
}

impl Structure {
    /// Assemble from a mesh (reference geometry = `mesh.nodes`, stress-free), warp directions
    /// per triangle, part materials and solver knobs. `attachment` is the node that may follow
    /// a prescribed motion. Errors name the element or part.
    pub fn new(
        mesh: &Mesh,
        warp: &[[f64; 3]],
        mats: &PartMaterials,
        solver: &SolverParams,
        attachment: Option<u32>,
    ) -> Result<Self, InputError> {
        check_inputs(mesh, warp, attachment)?;
        let n = mesh.nodes.len();
        let parts = MaterialTable::new(mats);
        let mut lumped = Lumped {
            mass: vec![0.0; n],
            added_mass: 0.0,
            target: solver.mass_scaling_dt_s,
        };
        let tris = assemble_triangles(mesh, warp, mats, &parts, &mut lumped)?;
        let segs = assemble_segments(mesh, mats, &parts, &mut lumped)?;
        let split = Subcycling::new(&segs.dt, tris.dt, solver.subcycle_lines);
        let (fast_segs, slow_segs, fast_nodes, is_fast) = split.lists(mesh);
        let mass = lumped.mass;
        let inv_mass = mass
            .iter()
            .map(|&m| if m > 0.0 { 1.0 / m } else { 0.0 })
            .collect();
        let (tri_csr, seg_csr, fast_csr) = incidence(mesh, &split.is_fast_seg);
        Ok(Self {
            n,
            mass,
            inv_mass,
            tri: mesh.triangles.clone(),
            tri_ref: tris.refs,
            tri_mat: tris.mat,
            mem_mats: parts.mem_mats,
            seg: mesh.segments.clone(),
            seg_l0: segs.l0,
            seg_mat: segs.mat,
            cab_mats: parts.cab_mats,
            fast_segs,
            slow_segs,
            fast_nodes,
            is_fast,
            tri_csr,
            seg_csr,
            fast_csr,
            dt_slow: split.dt_slow * solver.dt_safety,
            dt_fast: split.dt_fast * solver.dt_safety,
            added_mass: lumped.added_mass,
            attachment,
            mass_damping: solver.mass_damping_per_s,
        })
    }

    /// Nodes.
    pub fn nodes(&self) -> usize {
        self.n
    }
    /// Triangles.
    pub fn triangles(&self) -> usize {
        self.tri.len()
    }
    /// Two-node elements.
    pub fn segments(&self) -> usize {
        self.seg.len()
    }
    /// Lumped nodal masses, kg.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }
    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
    /// Mass added by mass scaling, kg.
    pub fn added_mass(&self) -> f64 {
        self.added_mass
    }
    /// Stable step of everything but the subcycled cables (times `dt_safety`), s.
    pub fn stable_dt(&self) -> f64 {
        self.dt_slow
    }
    /// Stable step of the subcycled cables (infinite when none), s.
    pub fn fast_dt(&self) -> f64 {
        self.dt_fast
    }
    /// Number of subcycled cable elements.
    pub fn fast_segments(&self) -> usize {
        self.fast_segs.len()
    }
    /// Hold node `i` fixed (infinite mass: its velocity never changes; give it zero velocity).
    pub fn fix_node(&mut self, i: usize) {
        self.inv_mass[i] = 0.0;
    }

    /// Let a node held by [`Structure::fix_node`] move again with its lumped mass.
    pub fn release_node(&mut self, i: usize) {
        let m = self.mass[i];
        self.inv_mass[i] = if m > 0.0 { 1.0 / m } else { 0.0 };
    }

    /// A workspace for this structure.
    pub fn workspace(&self) -> Workspace {
        Workspace {
            tri_buf: vec![[0.0; 12]; self.tri.len()],
            seg_buf: vec![[0.0; 8]; self.seg.len()],
            fx: vec![0.0; self.n],
            fy: vec![0.0; self.n],
            fz: vec![0.0; self.n],
            v0: vec![[0.0; 3]; self.fast_nodes.len()],
            partial: vec![[0.0; 2]; self.n.div_ceil(CHUNK).max(1)],
        }
    }

    /// Evaluate all membrane elements into the workspace buffer (the benchmarked kernel).
    pub fn membrane_forces(&self, st: &State, loads: &Loads, ws: &mut Workspace) {
        let tri = &self.tri;
        let refs = &self.tri_ref;
        let mats = &self.tri_mat;
        let mm = &self.mem_mats;
        let pr = &loads.pressure;
        ws.tri_buf
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, buf)| {
                let base = c * CHUNK;
                for (k, out) in buf.iter_mut().enumerate() {
                    let e = base + k;
                    let [a, b, d] = tri[e];
                    let (a, b, d) = (a as usize, b as usize, d as usize);
                    let x = [st.pos(a), st.pos(b), st.pos(d)];
                    let v = [st.vel(a), st.vel(b), st.vel(d)];
                    let o = membrane_force(x, v, &refs[e], &mm[mats[e] as usize], pr[e]);
                    *out = [
                        o.f[0][0],
                        o.f[0][1],
                        o.f[0][2],
                        o.f[1][0],
                        o.f[1][1],
                        o.f[1][2],
                        o.f[2][0],
                        o.f[2][1],
                        o.f[2][2],
                        o.energy,
                        o.s_max,
                        o.state as f64,
                    ];
                }
            });
    }

    #[inline]
    fn seg_eval(&self, s: usize, st: &State, out: &mut [f64; 8]) {
        self.seg_eval_opt(s, st, out, true)
    }

    #[inline]
    fn seg_eval_opt(&self, s: usize, st: &State, out: &mut [f64; 8], with_energy: bool) {
        let [a, b] = self.seg[s];
        let (a, b) = (a as usize, b as usize);
        let o = cable::cable_force_opt(
            st.pos(a),
            st.pos(b),
            st.vel(a),
            st.vel(b),
            self.seg_l0[s],
            &self.cab_mats[self.seg_mat[s] as usize],
            with_energy,
        );
        *out = [
            o.f1[0], o.f1[1], o.f1[2], -o.f1[0], -o.f1[1], -o.f1[2], o.energy, o.tension,
        ];
    }

    /// Start the leapfrog: turn velocities given at `t_n` (at rest, or a uniform velocity)
    /// into the half-step velocities `v_{n-1/2} = v_n - dt/2 a_n` that [`Structure::step`]
    /// expects. Call once before the first step; skipping it shifts the motion by `dt/2`.
    pub fn start(&self, st: &mut State, loads: &Loads, input: &StepInput, ws: &mut Workspace) {
        self.membrane_forces(st, loads, ws);
        for s in 0..self.seg.len() {
            let mut o = [0.0; 8];
            self.seg_eval(s, st, &mut o);
            ws.seg_buf[s] = o;
        }
        let tri_flat: &[f64] = ws.tri_buf.as_flattened();
        let seg_flat: &[f64] = ws.seg_buf.as_flattened();
        let h = 0.5 * input.dt;
        let g = input.gravity;
        for i in 0..self.n {
            if Some(i as u32) == self.attachment && input.attachment.is_some() {
                continue;
            }
            let m = self.mass[i];
            let mut f = [
                loads.fx[i] + m * g[0] - self.mass_damping * m * st.vx[i],
                loads.fy[i] + m * g[1] - self.mass_damping * m * st.vy[i],
                loads.fz[i] + m * g[2] - self.mass_damping * m * st.vz[i],
            ];
            for j in self.tri_csr.range(i) {
                let o = self.tri_csr.slot[j] as usize;
                (0..3).for_each(|d| f[d] += tri_flat[o + d]);
            }
            for csr in [&self.seg_csr, &self.fast_csr] {
                for j in csr.range(i) {
                    let o = csr.slot[j] as usize;
                    (0..3).for_each(|d| f[d] += seg_flat[o + d]);
                }
            }
            let im = self.inv_mass[i];
            st.vx[i] -= h * f[0] * im;
            st.vy[i] -= h * f[1] * im;
            st.vz[i] -= h * f[2] * im;
        }
    }

    /// Advance one step of `input.dt`. Never fails; problems are in the report.
    pub fn step(
        &self,
        st: &mut State,
        loads: &Loads,
        input: &StepInput,
        ws: &mut Workspace,
    ) -> StepReport {
        let dt = input.dt;
        // 1. Element forces at x_n.
        self.membrane_forces(st, loads, ws);
        self.slow_cable_forces(st, ws);
        let mut sum = self.slow_summary(ws);
        // 2. Gather per node and advance the slow nodes.
        let attach = self.attachment.filter(|_| input.attachment.is_some());
        let mut ke = self.advance_slow_nodes(st, loads, input, ws, attach);
        // Attachment: force of the structure on it (elements only), from the slow part.
        let mut att_f = [0.0; 3];
        if let Some(a) = self.attachment {
            att_f = self.attachment_force(ws, a as usize, false);
        }
        // 3. Fast nodes in substeps.
        let nsub = if self.fast_segs.is_empty() {
            0
        } else {
            ((dt / self.dt_fast) * (1.0 - 1e-12)).ceil().max(1.0) as usize
        };
        if nsub > 0 {
            let fast = self.advance_fast_nodes(st, input, ws, attach, nsub);
            ke = self.add_fast_kinetic_energy(st, ws, ke);
            sum.strain_energy += fast.strain_energy;
            sum.max_tension = sum.max_tension.max(fast.max_tension);
            (0..3).for_each(|d| att_f[d] += fast.attachment_force[d]);
        }
        // 4. Prescribed attachment (when not already moved as a fast node).
        if let (Some(a), Some((p, v))) = (attach, input.attachment) {
            let a = a as usize;
            st.x[a] = p[0];
            st.y[a] = p[1];
            st.z[a] = p[2];
            st.vx[a] = v[0];
            st.vy[a] = v[1];
            st.vz[a] = v[2];
        }
        st.time_s += dt;
        StepReport {
            time_s: st.time_s,
            substeps: nsub,
            dt_exceeded: dt > self.dt_slow * (1.0 + 1e-12),
            non_finite_node: self.first_non_finite(st),
            kinetic_energy_j: ke,
            strain_energy_j: sum.strain_energy,
            max_membrane_stress_pa: sum.max_stress,
            max_cable_tension_n: sum.max_tension,
            wrinkled: sum.wrinkled,
            slack: sum.slack,
            attachment_force_n: att_f,
        }
    }

    /// Evaluate the slow cables into the workspace (serially: they are few, and a serial loop
    /// avoids the scheduling cost).
    fn slow_cable_forces(&self, st: &State, ws: &mut Workspace) {
        for &s in &self.slow_segs {
            let mut o = [0.0; 8];
            self.seg_eval(s as usize, st, &mut o);
            ws.seg_buf[s as usize] = o;
        }
    }

    /// Energies and extremes of the membranes and slow cables in the workspace (fixed order:
    /// deterministic).
    fn slow_summary(&self, ws: &Workspace) -> Summary {
        let mut sum = Summary::default();
        for b in &ws.tri_buf {
            sum.strain_energy += b[9];
            sum.max_stress = sum.max_stress.max(b[10]);
            match b[11] as u8 {
                1 => sum.wrinkled += 1,
                2 => sum.slack += 1,
                _ => {}
            }
        }
        for &s in &self.slow_segs {
            sum.strain_energy += ws.seg_buf[s as usize][6];
            sum.max_tension = sum.max_tension.max(ws.seg_buf[s as usize][7]);
        }
        sum
    }

    /// Gather the element forces of the workspace per node (in parallel, fixed chunks), keep
    /// each node's slow force (external + gravity + membranes + slow cables) in the workspace
    /// and advance the slow nodes but `attach` by the leapfrog of the module docs, with the
    /// implicit normal damping of [`Loads::damping`]. Returns their kinetic energy at `t_n`.
    fn advance_slow_nodes(
        &self,
        st: &mut State,
        loads: &Loads,
        input: &StepInput,
        ws: &mut Workspace,
        attach: Option<u32>,
    ) -> f64 {
        let dt = input.dt;
        let g = input.gravity;
        let a_d = self.mass_damping;
        let (c1, c2) = (1.0 - 0.5 * a_d * dt, 1.0 / (1.0 + 0.5 * a_d * dt));
        let tri_flat: &[f64] = ws.tri_buf.as_flattened();
        let seg_flat: &[f64] = ws.seg_buf.as_flattened();
        (
            st.x.par_chunks_mut(CHUNK),
            st.y.par_chunks_mut(CHUNK),
            st.z.par_chunks_mut(CHUNK),
            st.vx.par_chunks_mut(CHUNK),
            st.vy.par_chunks_mut(CHUNK),
            st.vz.par_chunks_mut(CHUNK),
            ws.fx.par_chunks_mut(CHUNK),
            ws.fy.par_chunks_mut(CHUNK),
            ws.fz.par_chunks_mut(CHUNK),
            ws.partial.par_iter_mut(),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(c, (x, y, z, vx, vy, vz, fx, fy, fz, part))| {
                let base = c * CHUNK;
                let mut ke = 0.0;
                for k in 0..x.len() {
                    let i = base + k;
                    let m = self.mass[i];
                    let mut f = [
                        loads.fx[i] + m * g[0],
                        loads.fy[i] + m * g[1],
                        loads.fz[i] + m * g[2],
                    ];
                    for j in self.tri_csr.range(i) {
                        let o = self.tri_csr.slot[j] as usize;
                        f[0] += tri_flat[o];
                        f[1] += tri_flat[o + 1];
                        f[2] += tri_flat[o + 2];
                    }
                    for j in self.seg_csr.range(i) {
                        let o = self.seg_csr.slot[j] as usize;
                        f[0] += seg_flat[o];
                        f[1] += seg_flat[o + 1];
                        f[2] += seg_flat[o + 2];
                    }
                    fx[k] = f[0];
                    fy[k] = f[1];
                    fz[k] = f[2];
                    if self.is_fast[i] || Some(i as u32) == attach {
                        continue;
                    }
                    let im = self.inv_mass[i];
                    let v_old = [vx[k], vy[k], vz[k]];
                    vx[k] = (c1 * v_old[0] + dt * f[0] * im) * c2;
                    vy[k] = (c1 * v_old[1] + dt * f[1] * im) * c2;
                    vz[k] = (c1 * v_old[2] + dt * f[2] * im) * c2;
                    if let Some(&c) = loads.damping.get(i).filter(|&&c| c > 0.0) {
                        let nn = loads.damping_normal[i];
                        let beta = dt * im * c;
                        let vn = nn[0] * vx[k] + nn[1] * vy[k] + nn[2] * vz[k];
                        let dv = (vn + beta * loads.damping_velocity[i]) / (1.0 + beta) - vn;
                        vx[k] += dv * nn[0];
                        vy[k] += dv * nn[1];
                        vz[k] += dv * nn[2];
                    }
                    ke += 0.125
                        * m
                        * ((v_old[0] + vx[k]).powi(2)
                            + (v_old[1] + vy[k]).powi(2)
                            + (v_old[2] + vz[k]).powi(2));
                    x[k] += dt * vx[k];
                    y[k] += dt * vy[k];
                    z[k] += dt * vz[k];
                }
                part[0] = ke;
            });
        ws.partial.iter().map(|p| p[0]).sum()
    }

    /// Force of the elements on node `i` from the workspace: membranes and slow cables, or
    /// (`fast`) the fast cables, N.
    fn attachment_force(&self, ws: &Workspace, i: usize, fast: bool) -> [f64; 3] {
        let mut f = [0.0; 3];
        let tri_flat: &[f64] = ws.tri_buf.as_flattened();
        let seg_flat: &[f64] = ws.seg_buf.as_flattened();
        if !fast {
            for j in self.tri_csr.range(i) {
                let o = self.tri_csr.slot[j] as usize;
                (0..3).for_each(|d| f[d] += tri_flat[o + d]);
            }
            for j in self.seg_csr.range(i) {
                let o = self.seg_csr.slot[j] as usize;
                (0..3).for_each(|d| f[d] += seg_flat[o + d]);
            }
        } else {
            for j in self.fast_csr.range(i) {
                let o = self.fast_csr.slot[j] as usize;
                (0..3).for_each(|d| f[d] += seg_flat[o + d]);
            }
        }
        f
    }

    /// Advance the fast nodes in `nsub` substeps (the fast cables re-evaluated each substep,
    /// the slow force of [`Structure::advance_slow_nodes`] held; the attachment, when
    /// prescribed, moved linearly to its target). Keeps their velocities at the start in the
    /// workspace for [`Structure::add_fast_kinetic_energy`].
    fn advance_fast_nodes(
        &self,
        st: &mut State,
        input: &StepInput,
        ws: &mut Workspace,
        attach: Option<u32>,
        nsub: usize,
    ) -> FastSummary {
        let att_start = self.attachment.map(|a| st.pos(a as usize));
        let h = input.dt / nsub as f64;
        let a_d = self.mass_damping;
        let (c1, c2) = (1.0 - 0.5 * a_d * h, 1.0 / (1.0 + 0.5 * a_d * h));
        for (k, &i) in self.fast_nodes.iter().enumerate() {
            ws.v0[k] = st.vel(i as usize);
        }
        let mut out = FastSummary::default();
        for sub in 0..nsub {
            let first = sub == 0;
            for &s in &self.fast_segs {
                let s = s as usize;
                let mut o = [0.0; 8];
                self.seg_eval_opt(s, st, &mut o, first);
                out.strain_energy += o[6];
                out.max_tension = out.max_tension.max(o[7]);
                ws.seg_buf[s] = o;
            }
            if let Some(a) = self.attachment {
                let f = self.attachment_force(ws, a as usize, true);
                (0..3).for_each(|d| out.attachment_force[d] += f[d] / nsub as f64);
            }
            let seg_flat: &[f64] = ws.seg_buf.as_flattened();
            for &i in &self.fast_nodes {
                let i = i as usize;
                if Some(i as u32) == attach {
                    let (target, vel) = input.attachment.unwrap_or_default();
                    let s0 = att_start.unwrap_or(target);
                    let u = (sub + 1) as f64 / nsub as f64;
                    st.x[i] = s0[0] + u * (target[0] - s0[0]);
                    st.y[i] = s0[1] + u * (target[1] - s0[1]);
                    st.z[i] = s0[2] + u * (target[2] - s0[2]);
                    st.vx[i] = vel[0];
                    st.vy[i] = vel[1];
                    st.vz[i] = vel[2];
                    continue;
                }
                let mut f = [ws.fx[i], ws.fy[i], ws.fz[i]];
                for j in self.fast_csr.range(i) {
                    let o = self.fast_csr.slot[j] as usize;
                    f[0] += seg_flat[o];
                    f[1] += seg_flat[o + 1];
                    f[2] += seg_flat[o + 2];
                }
                let im = self.inv_mass[i];
                st.vx[i] = (c1 * st.vx[i] + h * f[0] * im) * c2;
                st.vy[i] = (c1 * st.vy[i] + h * f[1] * im) * c2;
                st.vz[i] = (c1 * st.vz[i] + h * f[2] * im) * c2;
                st.x[i] += h * st.vx[i];
                st.y[i] += h * st.vy[i];
                st.z[i] += h * st.vz[i];
            }
        }
        out
    }

    /// `ke` plus the fast nodes' kinetic energy at `t_n`, from their velocities before
    /// (workspace) and after the substeps, J.
    fn add_fast_kinetic_energy(&self, st: &State, ws: &Workspace, mut ke: f64) -> f64 {
        for (k, &i) in self.fast_nodes.iter().enumerate() {
            let i = i as usize;
            let v = st.vel(i);
            let v0 = ws.v0[k];
            ke += 0.125
                * self.mass[i]
                * ((v0[0] + v[0]).powi(2) + (v0[1] + v[1]).powi(2) + (v0[2] + v[2]).powi(2));
        }
        ke
    }

    /// The first node with a non-finite position or velocity.
    fn first_non_finite(&self, st: &State) -> Option<usize> {
        (0..self.n).find(|&i| {
            !(st.x[i].is_finite()
                && st.y[i].is_finite()
                && st.z[i].is_finite()
                && st.vx[i].is_finite()
                && st.vy[i].is_finite()
                && st.vz[i].is_finite())
        })
    }

    /// The membrane kernel of triangle `e` at the positions of `st`, at rest (no velocity,
    /// no damping) under the pressure `p`: what the diagnostics below read.
    fn static_membrane(&self, st: &State, e: usize, p: f64) -> membrane::MembraneOut {
        let t = self.tri[e];
        let m = MembraneMat {
            damping: StiffnessDamping::default(),
            ..self.mem_mats[self.tri_mat[e] as usize]
        };
        membrane_force(
            [
                st.pos(t[0] as usize),
                st.pos(t[1] as usize),
                st.pos(t[2] as usize),
            ],
            [[0.0; 3]; 3],
            &self.tri_ref[e],
            &m,
            p,
        )
    }

    /// Second Piola-Kirchhoff stress `[S11, S22, S12]` (warp/fill basis, Pa) of every
    /// triangle at `st` (allocates; diagnostics).
    pub fn membrane_stresses(&self, st: &State) -> Vec<[f64; 3]> {
        (0..self.tri.len())
            .map(|e| self.static_membrane(st, e, 0.0).s)
            .collect()
    }

    /// Wrinkle field at `st`, per triangle (allocates; diagnostics and VTK snapshots): the
    /// state ([`crate::material::wrinkling::TAUT`] 0, [`crate::material::wrinkling::WRINKLED`]
    /// 1, [`crate::material::wrinkling::SLACK`] 2) and,
    /// for wrinkled triangles, the unit tension direction (the wrinkles' crests) in the
    /// current configuration, zero otherwise. The state is the one [`Structure::step`] sees
    /// at these positions (it does not depend on the velocities).
    pub fn wrinkle_field(&self, st: &State) -> (Vec<u8>, Vec<[f64; 3]>) {
        (0..self.tri.len())
            .map(|e| {
                let o = self.static_membrane(st, e, 0.0);
                (o.state, o.wrinkle_dir)
            })
            .unzip()
    }

    /// Static internal + pressure nodal forces at `st` (no damping, no gravity), N, SoA
    /// (allocates; diagnostics and tests).
    pub fn nodal_forces(&self, st: &State, loads: &Loads) -> Shape {
        let mut f = Shape::zeros(self.n);
        for e in 0..self.tri.len() {
            let t = self.tri[e];
            let o = self.static_membrane(st, e, loads.pressure[e]);
            for (c, &node) in t.iter().enumerate() {
                let i = node as usize;
                f.x[i] += o.f[c][0];
                f.y[i] += o.f[c][1];
                f.z[i] += o.f[c][2];
            }
        }
        for s in 0..self.seg.len() {
            let [a, b] = self.seg[s];
            let o = cable_force(
                st.pos(a as usize),
                st.pos(b as usize),
                [0.0; 3],
                [0.0; 3],
                self.seg_l0[s],
                &self.cab_mats[self.seg_mat[s] as usize],
            );
            for (i, sg) in [(a as usize, 1.0), (b as usize, -1.0)] {
                f.x[i] += sg * o.f1[0];
                f.y[i] += sg * o.f1[1];
                f.z[i] += sg * o.f1[2];
            }
        }
        f
    }

    /// Kinetic energy of `st` with its stored velocities, J.
    pub fn kinetic_energy(&self, st: &State) -> f64 {
        (0..self.n)
            .map(|i| 0.5 * self.mass[i] * (st.vx[i].powi(2) + st.vy[i].powi(2) + st.vz[i].powi(2)))
            .sum()
    }

    /// Strain energy at `st`, J.
    pub fn strain_energy(&self, st: &State) -> f64 {
        let mut w = 0.0;
        for e in 0..self.tri.len() {
            let t = self.tri[e];
            let x = [
                st.pos(t[0] as usize),
                st.pos(t[1] as usize),
                st.pos(t[2] as usize),
            ];
            let m = &self.mem_mats[self.tri_mat[e] as usize];
            w += membrane_force(x, [[0.0; 3]; 3], &self.tri_ref[e], m, 0.0).energy;
        }
        for s in 0..self.seg.len() {
            let [a, b] = self.seg[s];
            let (pa, pb) = (st.pos(a as usize), st.pos(b as usize));
            let l = ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2))
                .sqrt();
            w += self.cab_mats[self.seg_mat[s] as usize]
                .energy(l / self.seg_l0[s] - 1.0, self.seg_l0[s]);
        }
        w
    }

    /// Area of the membrane's outline projected onto the plane normal to `axis` (unit), m^2:
    /// the nodes are binned by polar angle (720 bins) about their projected centroid and the
    /// outline taken as the largest radius per bin (assumes a star-shaped projection, true of a
    /// canopy seen along its axis).
    pub fn projected_area(&self, st: &State, axis: [f64; 3]) -> f64 {
        const BINS: usize = 720;
        let a = Vec3::from(axis).normalize();
        let u = a
            .cross(&if a.x.abs() < 0.9 {
                Vec3::x()
            } else {
                Vec3::y()
            })
            .normalize();
        let w = a.cross(&u);
        let mut cnt = 0.0;
        let mut c = Vec3::zeros();
        let mut on = vec![false; self.n];
        for t in &self.tri {
            for &v in t {
                on[v as usize] = true;
            }
        }
        for (i, &used) in on.iter().enumerate() {
            if used {
                c += Vec3::from(st.pos(i));
                cnt += 1.0;
            }
        }
        if cnt == 0.0 {
            return 0.0;
        }
        c /= cnt;
        let mut rmax = [0.0f64; BINS];
        let mut add = |p: Vec3| {
            let d = p - c;
            let (px, py) = (d.dot(&u), d.dot(&w));
            let ang = py.atan2(px) + std::f64::consts::PI;
            let b = ((ang / (2.0 * std::f64::consts::PI) * BINS as f64) as usize).min(BINS - 1);
            rmax[b] = rmax[b].max(px.hypot(py));
        };
        for t in &self.tri {
            for e in 0..3 {
                let p = Vec3::from(st.pos(t[e] as usize));
                let q = Vec3::from(st.pos(t[(e + 1) % 3] as usize));
                add(p);
                add(0.5 * (p + q));
            }
        }
        // Empty bins take the larger neighbour value, then the polygon's area.
        let dphi = 2.0 * std::f64::consts::PI / BINS as f64;
        (0..BINS)
            .map(|b| {
                let r = if rmax[b] > 0.0 {
                    rmax[b]
                } else {
                    rmax[(b + 1) % BINS].max(rmax[(b + BINS - 1) % BINS])
                };
                0.5 * r * r * dphi
            })
            .sum()
    }

    /// Volume enclosed by the membrane plus the `closure` triangles (see
    /// [`crate::mesh::CanopyMesh::closure_triangles`]) and the cone to `apex_ref`, usually the
    /// skirt centroid, m^3 (positive for outward normals).
    pub fn enclosed_volume(&self, st: &State, closure: &[[u32; 3]], apex_ref: [f64; 3]) -> f64 {
        let c = Vec3::from(apex_ref);
        self.tri
            .iter()
            .chain(closure.iter())
            .map(|t| {
                let a = Vec3::from(st.pos(t[0] as usize)) - c;
                let b = Vec3::from(st.pos(t[1] as usize)) - c;
                let d = Vec3::from(st.pos(t[2] as usize)) - c;
                a.dot(&b.cross(&d)) / 6.0
            })
            .sum()
    }
}
