//! Canopy meshes: a generic triangle + two-node-element [`Mesh`] (what the FEM consumes and the
//! readers produce) and the generated DGB [`CanopyMesh`] with its three shapes.
//!
//! # Mesh frame
//! Confluence point O at the origin, canopy axis +z, apex at the top (z > 0). Use
//! [`crate::geometry::mesh_to_body`] to go to the parachute body frame (`x_body = -z_mesh`).
//!
//! # Generated DGB
//! Nodes sit on rings of constant meridian coordinate `s` (see [`crate::geometry`]): disk rings
//! from the vent edge to the disk edge with a number of nodes per gore proportional to the ring
//! radius (at least one; `hoop_divisions` at the disk edge), gap rings holding only the seam
//! nodes, and band rings with `hoop_divisions` nodes per gore. Neighbouring rings are zipped into
//! triangles gore by gore, so gore seams are mesh edges. Two-node elements: a radial tape along
//! every seam from the vent to the skirt, rings at the vent (vent reinforcement), disk edge,
//! band top and skirt (seam material), and one suspension line per seam from its skirt node to
//! the confluence node.
//!
//! Triangle normals point out of the canopy (away from the air it holds: +z on the flat disk,
//! radially outward on the band). Each triangle carries a warp direction (unit vector in the
//! reference geometry, in the triangle's plane): along the gore centreline (disk) or the
//! meridian (band), turned by `membrane.warp_angle_deg`.
//!
//! # Shapes (same connectivity)
//! - `reference`: the constructed, stress-free geometry (flat disk, cylindrical band);
//! - `inflated`: the design shape (seams on the inflated meridian, gores bulging between seams
//!   as circular arcs of their constructed width);
//! - `folded`: the paper's Fig. 4a cone, open at the skirt. Every material meridian maps to a
//!   straight cone generator of its constructed length and the circumference is gathered, so no
//!   edge is longer than in the reference: the folded shape carries no tension.
//!
//! In every shape the lines run straight from the skirt seam nodes to O with length L.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::geometry::{CanopyParams, LineParams};

/// Part ids of the generated canopy (also the physical-group / part numbers in files).
pub mod part {
    /// Disk membrane.
    pub const DISK: u32 = 1;
    /// Band membrane.
    pub const BAND: u32 = 2;
    /// Radial tapes along the gore seams.
    pub const RADIAL_TAPE: u32 = 3;
    /// Vent reinforcing ring.
    pub const VENT_RING: u32 = 4;
    /// Disk-edge, band-top and skirt rings.
    pub const EDGE_RING: u32 = 5;
    /// Suspension lines.
    pub const LINE: u32 = 6;

    /// Name of a part id (used as the physical-group name in Gmsh files).
    pub fn name(id: u32) -> &'static str {
        match id {
            DISK => "disk",
            BAND => "band",
            RADIAL_TAPE => "radial_tape",
            VENT_RING => "vent_ring",
            EDGE_RING => "edge_ring",
            LINE => "line",
            _ => "part",
        }
    }

    /// Part id of a name given by [`name`].
    pub fn from_name(s: &str) -> Option<u32> {
        Some(match s {
            "disk" => DISK,
            "band" => BAND,
            "radial_tape" => RADIAL_TAPE,
            "vent_ring" => VENT_RING,
            "edge_ring" => EDGE_RING,
            "line" => LINE,
            _ => return None,
        })
    }
}

/// Node coordinates, structure-of-arrays, m.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Shape {
    /// x coordinates.
    pub x: Vec<f64>,
    /// y coordinates.
    pub y: Vec<f64>,
    /// z coordinates.
    pub z: Vec<f64>,
}

impl Shape {
    /// `n` nodes at the origin.
    pub fn zeros(n: usize) -> Self {
        Self {
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
        }
    }
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// True when there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Node `i` as an array.
    pub fn get(&self, i: usize) -> [f64; 3] {
        [self.x[i], self.y[i], self.z[i]]
    }
    /// The nodes as arrays, in order.
    pub fn points(&self) -> Vec<[f64; 3]> {
        (0..self.len()).map(|i| self.get(i)).collect()
    }
    /// Set node `i`.
    pub fn set(&mut self, i: usize, p: [f64; 3]) {
        self.x[i] = p[0];
        self.y[i] = p[1];
        self.z[i] = p[2];
    }
    /// Append a node, returning its index.
    pub fn push(&mut self, p: [f64; 3]) -> u32 {
        self.x.push(p[0]);
        self.y.push(p[1]);
        self.z.push(p[2]);
        (self.x.len() - 1) as u32
    }
    /// Distance between nodes `a` and `b`.
    pub fn dist(&self, a: u32, b: u32) -> f64 {
        let (a, b) = (a as usize, b as usize);
        ((self.x[a] - self.x[b]).powi(2)
            + (self.y[a] - self.y[b]).powi(2)
            + (self.z[a] - self.z[b]).powi(2))
        .sqrt()
    }
}

/// A triangle + two-node-element mesh with part ids.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Mesh {
    /// Node coordinates (the reference, stress-free geometry for the FEM).
    pub nodes: Shape,
    /// Triangles (node indices, counter-clockwise about the outward normal).
    pub triangles: Vec<[u32; 3]>,
    /// Part id per triangle.
    pub triangle_part: Vec<u32>,
    /// Two-node elements (tapes, rings, lines).
    pub segments: Vec<[u32; 2]>,
    /// Part id per segment.
    pub segment_part: Vec<u32>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

impl Mesh {
    /// The part id of every cell: the triangles', then the segments'.
    pub fn cell_parts(&self) -> impl Iterator<Item = u32> + '_ {
        self.triangle_part.iter().chain(&self.segment_part).copied()
    }

    /// Area of triangle `t` in shape `s`, m^2.
    pub fn triangle_area(&self, s: &Shape, t: usize) -> f64 {
        let [a, b, c] = self.triangles[t];
        let (pa, pb, pc) = (s.get(a as usize), s.get(b as usize), s.get(c as usize));
        0.5 * norm(cross(sub(pb, pa), sub(pc, pa)))
    }

    /// Total triangle area of part `id` in shape `s` (all parts when `None`), m^2.
    pub fn area(&self, s: &Shape, id: Option<u32>) -> f64 {
        (0..self.triangles.len())
            .filter(|&t| id.is_none_or(|i| self.triangle_part[t] == i))
            .map(|t| self.triangle_area(s, t))
            .sum()
    }

    /// Check indices and sizes; `Err` names the first problem.
    pub fn check(&self) -> Result<(), String> {
        let n = self.nodes.len() as u32;
        if self.nodes.y.len() != n as usize || self.nodes.z.len() != n as usize {
            return Err("coordinate arrays differ in length".into());
        }
        if self.triangle_part.len() != self.triangles.len() {
            return Err("triangle_part length differs from triangles".into());
        }
        if self.segment_part.len() != self.segments.len() {
            return Err("segment_part length differs from segments".into());
        }
        for (i, t) in self.triangles.iter().enumerate() {
            if t.iter().any(|&v| v >= n) || t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return Err(format!("triangle {i} has bad nodes {t:?}"));
            }
        }
        for (i, s) in self.segments.iter().enumerate() {
            if s.iter().any(|&v| v >= n) || s[0] == s[1] {
                return Err(format!("segment {i} has bad nodes {s:?}"));
            }
        }
        Ok(())
    }

    /// Default warp directions for a mesh without them (e.g. imported): the meridional
    /// direction (the +z axis projected into the triangle's plane, or, for triangles normal to
    /// the axis, the radial direction from the axis), else the first edge.
    pub fn meridional_warp(&self) -> Vec<[f64; 3]> {
        self.triangles
            .iter()
            .map(|&[a, b, c]| {
                let (pa, pb, pc) = (
                    self.nodes.get(a as usize),
                    self.nodes.get(b as usize),
                    self.nodes.get(c as usize),
                );
                let n = cross(sub(pb, pa), sub(pc, pa));
                let nn = norm(n).max(1e-300);
                let n = [n[0] / nn, n[1] / nn, n[2] / nn];
                let cen = [
                    (pa[0] + pb[0] + pc[0]) / 3.0,
                    (pa[1] + pb[1] + pc[1]) / 3.0,
                    (pa[2] + pb[2] + pc[2]) / 3.0,
                ];
                for d in [[0.0, 0.0, 1.0], [cen[0], cen[1], 0.0], sub(pb, pa)] {
                    let k = dot(d, n);
                    let p = [d[0] - k * n[0], d[1] - k * n[1], d[2] - k * n[2]];
                    let l = norm(p);
                    if l > 0.3 * norm(d) && l > 1e-12 {
                        return [p[0] / l, p[1] / l, p[2] / l];
                    }
                }
                [1.0, 0.0, 0.0]
            })
            .collect()
    }
}

/// A flat rectangle `lx` x `ly` in the plane z = 0 with `nx` x `ny` cells, each split into two
/// triangles with alternating diagonals (normals +z), all of part `id`. For verification.
pub fn rectangle(lx: f64, ly: f64, nx: usize, ny: usize, id: u32) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=ny {
        for i in 0..=nx {
            m.nodes
                .push([lx * i as f64 / nx as f64, ly * j as f64 / ny as f64, 0.0]);
        }
    }
    let at = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            if (i + j) % 2 == 0 {
                m.triangles.push([a, b, c]);
                m.triangles.push([a, c, d]);
            } else {
                m.triangles.push([a, b, d]);
                m.triangles.push([b, c, d]);
            }
            m.triangle_part.push(id);
            m.triangle_part.push(id);
        }
    }
    m
}

/// Twice the area vector of the triangle `p` (the cross product of its edges from `p[0]`;
/// along the counter-clockwise normal).
pub fn triangle_cross(p: [[f64; 3]; 3]) -> [f64; 3] {
    let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
    let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
    [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ]
}

/// An icosphere: the icosahedron subdivided `n` times, projected onto the sphere of radius
/// `r` (outward normals, part id 1). A closed surface for tests of the coupling and the
/// membrane.
pub fn icosphere(r: f64, n: usize) -> Mesh {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p: Vec<[f64; 3]> = vec![
        [-1.0, g, 0.0],
        [1.0, g, 0.0],
        [-1.0, -g, 0.0],
        [1.0, -g, 0.0],
        [0.0, -1.0, g],
        [0.0, 1.0, g],
        [0.0, -1.0, -g],
        [0.0, 1.0, -g],
        [g, 0.0, -1.0],
        [g, 0.0, 1.0],
        [-g, 0.0, -1.0],
        [-g, 0.0, 1.0],
    ];
    let mut t: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..n {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::new();
        for tri in &t {
            let mut m = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                m[k] = *mid.entry(key).or_insert_with(|| {
                    let (pa, pb) = (p[a as usize], p[b as usize]);
                    p.push([
                        0.5 * (pa[0] + pb[0]),
                        0.5 * (pa[1] + pb[1]),
                        0.5 * (pa[2] + pb[2]),
                    ]);
                    (p.len() - 1) as u32
                });
            }
            next.push([tri[0], m[0], m[2]]);
            next.push([tri[1], m[1], m[0]]);
            next.push([tri[2], m[2], m[1]]);
            next.push(m);
        }
        t = next;
    }
    let mut mesh = Mesh::default();
    for q in &p {
        let k = r / (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        mesh.nodes.push([q[0] * k, q[1] * k, q[2] * k]);
    }
    mesh.triangle_part = vec![1; t.len()];
    mesh.triangles = t;
    mesh
}

/// A flat circular membrane of radius `a` in the plane z = 0: a centre node and `rings`
/// rings, ring `i` holding `6 i` nodes, zipped into triangles (normals +z), part `id`. The last
/// `6 rings` nodes are the rim. For verification (Hencky's problem).
pub fn circular_membrane(a: f64, rings: usize, id: u32) -> Mesh {
    let mut m = Mesh::default();
    m.nodes.push([0.0, 0.0, 0.0]);
    let mut off = vec![0u32];
    for i in 1..=rings {
        off.push(m.nodes.len() as u32);
        let r = a * i as f64 / rings as f64;
        for j in 0..6 * i {
            let th = 2.0 * PI * j as f64 / (6 * i) as f64;
            m.nodes.push([r * th.cos(), r * th.sin(), 0.0]);
        }
    }
    for i in 0..rings {
        let (ca, cb) = (if i == 0 { 1 } else { 6 * i }, 6 * (i + 1));
        for k in 0..6 {
            let (ma, mb) = (i, i + 1);
            let a_n = |q: usize| {
                if i == 0 {
                    0
                } else {
                    off[i] + ((k * ma + q) % ca) as u32
                }
            };
            let b_n = |q: usize| off[i + 1] + ((k * mb + q) % cb) as u32;
            let (mut p, mut q) = (0, 0);
            while p < ma || q < mb {
                let adv_a = q == mb || (p < ma && (p + 1) * mb <= (q + 1) * ma);
                let t = if adv_a {
                    p += 1;
                    [a_n(p - 1), a_n(p), b_n(q)]
                } else {
                    q += 1;
                    [a_n(p), b_n(q), b_n(q - 1)]
                };
                m.triangles.push(t);
                m.triangle_part.push(id);
            }
        }
    }
    // Orient +z.
    for t in m.triangles.iter_mut() {
        let (pa, pb, pc) = (
            m.nodes.get(t[0] as usize),
            m.nodes.get(t[1] as usize),
            m.nodes.get(t[2] as usize),
        );
        if cross(sub(pb, pa), sub(pc, pa))[2] < 0.0 {
            t.swap(1, 2);
        }
    }
    m
}

/// Counts and areas of a generated mesh.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeshSummary {
    /// Nodes.
    pub nodes: usize,
    /// Triangles.
    pub triangles: usize,
    /// Two-node elements of all kinds.
    pub segments: usize,
    /// Suspension-line elements.
    pub line_elements: usize,
    /// Tape and ring elements.
    pub tape_elements: usize,
    /// Disk cloth area of the reference mesh, m^2.
    pub disk_area_m2: f64,
    /// Band cloth area of the reference mesh, m^2.
    pub band_area_m2: f64,
    /// Vent opening of the reference mesh (polygon), m^2.
    pub vent_area_m2: f64,
    /// Gap opening of the reference mesh (band-top ring perimeter x gap height), m^2.
    pub gap_area_m2: f64,
    /// (vent + gap) / S0 of the mesh.
    pub geometric_porosity: f64,
    /// Suspension line length in the reference shape (mean), m.
    pub line_length_m: f64,
}

/// The generated DGB mesh: reference mesh, two more shapes, warp directions and node sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CanopyMesh {
    /// Connectivity, parts and the reference (constructed, stress-free) geometry.
    pub mesh: Mesh,
    /// Inflated design shape.
    pub inflated: Shape,
    /// Folded initial shape (cone).
    pub folded: Shape,
    /// Warp direction per triangle in the reference geometry (unit, in-plane).
    pub warp: Vec<[f64; 3]>,
    /// Confluence node O.
    pub confluence: u32,
    /// Skirt ring nodes (in hoop order).
    pub skirt: Vec<u32>,
    /// Vent ring nodes (in hoop order).
    pub vent: Vec<u32>,
    /// Disk-edge ring nodes (in hoop order).
    pub disk_edge: Vec<u32>,
    /// Band-top ring nodes (in hoop order).
    pub band_top: Vec<u32>,
    /// Seam node chains from the vent to the skirt, one per seam.
    pub seams: Vec<Vec<u32>>,
    /// Material meridian coordinate `s` per canopy node (NaN for line nodes), m.
    pub meridian_s: Vec<f64>,
}

/// Position on the inflated shape of material point (`s`, `theta`) whose seam radius / height
/// are `(r, z)` and whose constructed hoop radius is `rho_c`.
fn bulged(r: f64, z: f64, rho_c: f64, theta: f64, gores: usize) -> [f64; 3] {
    let dth = 2.0 * PI / gores as f64;
    let k = (theta / dth).floor();
    let th0 = k * dth;
    let t = ((theta - th0) / dth).clamp(0.0, 1.0);
    let mid = th0 + 0.5 * dth;
    let half = 0.5 * dth;
    let c = 2.0 * r * half.sin();
    let w = rho_c * dth;
    let (um, ut) = ([mid.cos(), mid.sin()], [-mid.sin(), mid.cos()]);
    if c <= 0.0 || w <= c * (1.0 + 1e-12) {
        // No excess cloth: the chord.
        let a = r * half.cos();
        let b = r * half.sin() * (2.0 * t - 1.0);
        return [a * um[0] + b * ut[0], a * um[1] + b * ut[1], z];
    }
    let q = w / c;
    // Solve psi / sin(psi) = q for the half-angle of the bulge arc.
    let mut psi = (6.0 * (q - 1.0)).sqrt().min(3.0);
    for _ in 0..50 {
        let g = psi / psi.sin() - q;
        let dg = (psi.sin() - psi * psi.cos()) / psi.sin().powi(2);
        let step = g / dg;
        psi = (psi - step).clamp(1e-9, PI - 1e-6);
        if step.abs() < 1e-15 {
            break;
        }
    }
    let rb = c / (2.0 * psi.sin());
    let dc = r * half.cos() - rb * psi.cos();
    let phi = -psi + 2.0 * psi * t;
    let a = dc + rb * phi.cos();
    let b = rb * phi.sin();
    [a * um[0] + b * ut[0], a * um[1] + b * ut[1], z]
}

impl CanopyMesh {
    /// Generate the DGB mesh from (validated) parameters.
    pub fn generate(c: &CanopyParams, lines: &LineParams) -> CanopyMesh {
        let n = c.gores;
        let mp = c.mesh;
        let rv = 0.5 * c.vent_diameter_m();
        let rd = 0.5 * c.disk_diameter_m();
        let ld = c.disk_meridian_m();
        let hg = c.gap_width_m();
        let hb = c.band_width_m();
        let l_tot = c.meridian_length_m();
        let l_line = lines.line_length_m(c);

        // Rings: (s, nodes per gore (0 = seam only), constructed hoop radius, membrane part).
        let mut rings: Vec<(f64, usize, f64)> = Vec::new();
        for i in 0..=mp.disk_radial_divisions {
            let s = ld * i as f64 / mp.disk_radial_divisions as f64;
            let m = ((mp.hoop_divisions as f64 * (rv + s) / rd).round() as usize).max(1);
            let m = if i == mp.disk_radial_divisions {
                mp.hoop_divisions
            } else {
                m.min(mp.hoop_divisions)
            };
            rings.push((s, m, rv + s));
        }
        for k in 1..mp.gap_divisions {
            rings.push((ld + hg * k as f64 / mp.gap_divisions as f64, 0, rd));
        }
        for k in 0..=mp.band_divisions {
            let s = ld + hg + hb * k as f64 / mp.band_divisions as f64;
            rings.push((
                if k == mp.band_divisions { l_tot } else { s },
                mp.hoop_divisions,
                rd,
            ));
        }
        let disk_rings = mp.disk_radial_divisions + 1;
        let band_first = disk_rings + mp.gap_divisions - 1;

        let mut reference = Shape::default();
        let mut inflated = Shape::default();
        let mut folded = Shape::default();
        let mut meridian_s = Vec::new();
        let mut offsets = Vec::with_capacity(rings.len());
        let z_ref = (l_line * l_line - rd * rd).sqrt();
        let (r_inf_sk, _) = c.inflated_meridian(l_tot);
        let z_inf = (l_line * l_line - r_inf_sk * r_inf_sk).sqrt();
        let (r_fold_sk, _) = c.folded_meridian(l_tot);
        let z_fold = (l_line * l_line - r_fold_sk * r_fold_sk).sqrt();
        for &(s, m, rho_c) in &rings {
            offsets.push(reference.len() as u32);
            let count = if m == 0 { n } else { n * m };
            let (rr, zr) = c.constructed_meridian(s);
            let (ri, zi) = c.inflated_meridian(s);
            let (rf, zf) = c.folded_meridian(s);
            for j in 0..count {
                let th = 2.0 * PI * j as f64 / count as f64;
                let (ct, st) = (th.cos(), th.sin());
                reference.push([rr * ct, rr * st, z_ref + zr]);
                folded.push([rf * ct, rf * st, z_fold + zf]);
                inflated.push(bulged(ri, z_inf + zi, rho_c, th, n));
                meridian_s.push(s);
            }
        }
        let ring_count = |r: usize| if rings[r].1 == 0 { n } else { n * rings[r].1 };
        let seam_node = |r: usize, k: usize| {
            offsets[r] + if rings[r].1 == 0 { k } else { k * rings[r].1 } as u32
        };

        let mut mesh = Mesh::default();
        let mut warp = Vec::new();
        let wa = c.membrane.warp_angle_deg.to_radians();
        // Zip rings r (outer side = larger s) and r + 1 gore by gore.
        let zip = |mesh: &mut Mesh, warp: &mut Vec<[f64; 3]>, r: usize, id: u32| {
            let (ma, mb) = (rings[r].1, rings[r + 1].1);
            let (ca, cb) = (ring_count(r) as u32, ring_count(r + 1) as u32);
            for k in 0..n {
                let a = |i: usize| offsets[r] + ((k * ma + i) as u32 % ca);
                let b = |j: usize| offsets[r + 1] + ((k * mb + j) as u32 % cb);
                let (mut i, mut j) = (0, 0);
                let mid = (k as f64 + 0.5) * 2.0 * PI / n as f64;
                let w = if id == part::DISK {
                    let (cm, sm) = (mid.cos(), mid.sin());
                    // Gore centreline (radial) turned by the warp angle towards the hoop.
                    [
                        wa.cos() * cm - wa.sin() * sm,
                        wa.cos() * sm + wa.sin() * cm,
                        0.0,
                    ]
                } else {
                    let (cm, sm) = (mid.cos(), mid.sin());
                    [-wa.sin() * sm, wa.sin() * cm, wa.cos()]
                };
                while i < ma || j < mb {
                    // Advance the ring that lags in hoop fraction; ties advance the inner ring.
                    let adv_a = j == mb || (i < ma && (i + 1) * mb <= (j + 1) * ma);
                    let tri = if adv_a {
                        i += 1;
                        [a(i - 1), b(j), a(i)]
                    } else {
                        j += 1;
                        [a(i), b(j - 1), b(j)]
                    };
                    mesh.triangles.push(tri);
                    mesh.triangle_part.push(id);
                    warp.push(w);
                }
            }
        };
        for r in 0..disk_rings - 1 {
            zip(&mut mesh, &mut warp, r, part::DISK);
        }
        for r in band_first..rings.len() - 1 {
            zip(&mut mesh, &mut warp, r, part::BAND);
        }
        // Orient every triangle outward in the reference geometry.
        for (t, tri) in mesh.triangles.iter_mut().enumerate() {
            let (pa, pb, pc) = (
                reference.get(tri[0] as usize),
                reference.get(tri[1] as usize),
                reference.get(tri[2] as usize),
            );
            let nrm = cross(sub(pb, pa), sub(pc, pa));
            let out = if mesh.triangle_part[t] == part::DISK {
                [0.0, 0.0, 1.0]
            } else {
                let cx = (pa[0] + pb[0] + pc[0]) / 3.0;
                let cy = (pa[1] + pb[1] + pc[1]) / 3.0;
                [cx, cy, 0.0]
            };
            if dot(nrm, out) < 0.0 {
                tri.swap(1, 2);
            }
        }
        // Radial tapes and seam chains.
        let mut seams = Vec::with_capacity(n);
        for k in 0..n {
            let chain: Vec<u32> = (0..rings.len()).map(|r| seam_node(r, k)).collect();
            for w in chain.windows(2) {
                mesh.segments.push([w[0], w[1]]);
                mesh.segment_part.push(part::RADIAL_TAPE);
            }
            seams.push(chain);
        }
        // Rings.
        let ring_nodes =
            |r: usize| -> Vec<u32> { (0..ring_count(r) as u32).map(|j| offsets[r] + j).collect() };
        for (r, id) in [
            (0, part::VENT_RING),
            (disk_rings - 1, part::EDGE_RING),
            (band_first, part::EDGE_RING),
            (rings.len() - 1, part::EDGE_RING),
        ] {
            let nodes = ring_nodes(r);
            for j in 0..nodes.len() {
                mesh.segments.push([nodes[j], nodes[(j + 1) % nodes.len()]]);
                mesh.segment_part.push(id);
            }
        }
        let vent = ring_nodes(0);
        let skirt = ring_nodes(rings.len() - 1);
        let disk_edge = ring_nodes(disk_rings - 1);
        let band_top = ring_nodes(band_first);
        // Lines: confluence node first, then the interior line nodes.
        let confluence = reference.push([0.0, 0.0, 0.0]);
        inflated.push([0.0, 0.0, 0.0]);
        folded.push([0.0, 0.0, 0.0]);
        meridian_s.push(f64::NAN);
        for k in 0..n {
            let top = seam_node(rings.len() - 1, k);
            let mut prev = top;
            for i in 1..=mp.line_divisions {
                let node = if i == mp.line_divisions {
                    confluence
                } else {
                    let u = 1.0 - i as f64 / mp.line_divisions as f64;
                    let t = top as usize;
                    reference.push([reference.x[t] * u, reference.y[t] * u, reference.z[t] * u]);
                    inflated.push([inflated.x[t] * u, inflated.y[t] * u, inflated.z[t] * u]);
                    folded.push([folded.x[t] * u, folded.y[t] * u, folded.z[t] * u]);
                    meridian_s.push(f64::NAN);
                    (reference.len() - 1) as u32
                };
                mesh.segments.push([prev, node]);
                mesh.segment_part.push(part::LINE);
                prev = node;
            }
        }
        mesh.nodes = reference;
        CanopyMesh {
            mesh,
            inflated,
            folded,
            warp,
            confluence,
            skirt,
            vent,
            disk_edge,
            band_top,
            seams,
            meridian_s,
        }
    }

    /// Counts, areas and porosity of the mesh (reference geometry), for `nominal_area_m2` S0.
    pub fn summary(&self, nominal_area_m2: f64) -> MeshSummary {
        let m = &self.mesh;
        let s = &m.nodes;
        let polygon_area = |ring: &[u32]| {
            let mut a = 0.0;
            for j in 0..ring.len() {
                let (p, q) = (ring[j] as usize, ring[(j + 1) % ring.len()] as usize);
                a += 0.5 * (s.x[p] * s.y[q] - s.x[q] * s.y[p]);
            }
            a.abs()
        };
        let perimeter = |ring: &[u32]| -> f64 {
            (0..ring.len())
                .map(|j| s.dist(ring[j], ring[(j + 1) % ring.len()]))
                .sum()
        };
        // Gap: the cylinder between the disk-edge ring and the band-top ring.
        let (de, bt) = (self.disk_edge[0], self.band_top[0]);
        let gap_h = s.dist(de, bt);
        let band_perim = perimeter(&self.band_top);
        let vent_area = polygon_area(&self.vent);
        let gap_area = band_perim * gap_h;
        let lines: Vec<usize> = (0..m.segments.len())
            .filter(|&i| m.segment_part[i] == part::LINE)
            .collect();
        let line_len: f64 = lines
            .iter()
            .map(|&i| s.dist(m.segments[i][0], m.segments[i][1]))
            .sum::<f64>()
            / self.seams.len().max(1) as f64;
        MeshSummary {
            nodes: s.len(),
            triangles: m.triangles.len(),
            segments: m.segments.len(),
            line_elements: lines.len(),
            tape_elements: m.segments.len() - lines.len(),
            disk_area_m2: m.area(s, Some(part::DISK)),
            band_area_m2: m.area(s, Some(part::BAND)),
            vent_area_m2: vent_area,
            gap_area_m2: gap_area,
            geometric_porosity: (vent_area + gap_area) / nominal_area_m2,
            line_length_m: line_len,
        }
    }

    /// Triangles closing the vent (a fan) and the gap (a strip between the disk-edge and
    /// band-top rings), oriented outward, for [`crate::fem::Structure::enclosed_volume`].
    pub fn closure_triangles(&self) -> Vec<[u32; 3]> {
        let s = &self.mesh.nodes;
        let mut out = Vec::new();
        let orient = |t: [u32; 3], dir: [f64; 3]| {
            let (pa, pb, pc) = (
                s.get(t[0] as usize),
                s.get(t[1] as usize),
                s.get(t[2] as usize),
            );
            if dot(cross(sub(pb, pa), sub(pc, pa)), dir) < 0.0 {
                [t[0], t[2], t[1]]
            } else {
                t
            }
        };
        let v = &self.vent;
        for j in 1..v.len().saturating_sub(1) {
            out.push(orient([v[0], v[j], v[j + 1]], [0.0, 0.0, 1.0]));
        }
        let (d, b) = (&self.disk_edge, &self.band_top);
        if d.len() == b.len() {
            for j in 0..d.len() {
                let k = (j + 1) % d.len();
                let p = s.get(d[j] as usize);
                let dir = [p[0], p[1], 0.0];
                out.push(orient([d[j], d[k], b[j]], dir));
                out.push(orient([d[k], b[k], b[j]], dir));
            }
        }
        out
    }

    /// Centroid of the skirt ring in shape `sh`.
    pub fn skirt_centroid(&self, sh: &Shape) -> [f64; 3] {
        let mut c = [0.0; 3];
        for &i in &self.skirt {
            let p = sh.get(i as usize);
            (0..3).for_each(|d| c[d] += p[d] / self.skirt.len() as f64);
        }
        c
    }

    /// A copy of the mesh whose node coordinates are the given shape (e.g. for export).
    pub fn with_shape(&self, shape: &Shape) -> Mesh {
        Mesh {
            nodes: shape.clone(),
            ..self.mesh.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn default_mesh() -> (CanopyParams, LineParams, CanopyMesh) {
        let c = CanopyParams::default();
        let l = LineParams::default();
        let m = CanopyMesh::generate(&c, &l);
        (c, l, m)
    }

    #[test]
    fn default_mesh_matches_formulas() {
        let (c, l, m) = default_mesh();
        m.mesh.check().unwrap();
        let s = m.summary(c.nominal_area_m2());
        println!("{s:?}");
        assert!(s.triangles > 13000 && s.triangles < 17000, "{s:?}");
        assert_eq!(s.line_elements, 24 * 78);
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        // Polygonal rings of 24 x 10 sides: areas within 1e-4 of the circles'.
        assert!(rel(s.disk_area_m2, c.disk_area_m2()) < 2e-4, "{s:?}");
        assert!(rel(s.band_area_m2, c.band_area_m2()) < 2e-4, "{s:?}");
        assert!(rel(s.vent_area_m2, c.vent_area_m2()) < 2e-2, "{s:?}");
        assert!(rel(s.gap_area_m2, c.gap_area_m2()) < 2e-4, "{s:?}");
        assert!(
            rel(s.geometric_porosity, c.geometric_porosity()) < 2e-3,
            "{s:?}"
        );
        assert!(rel(s.line_length_m, l.line_length_m(&c)) < 1e-12, "{s:?}");
        // Lines have length L in every shape.
        for sh in [&m.mesh.nodes, &m.inflated, &m.folded] {
            for chain in &m.seams {
                let top = *chain.last().unwrap();
                let d = sh.dist(top, m.confluence);
                assert!(rel(d, l.line_length_m(&c)) < 1e-12);
            }
        }
    }

    #[test]
    fn folded_shape_keeps_meridians_and_stretches_nothing() {
        let (c, _, m) = default_mesh();
        let len = |sh: &Shape, chain: &[u32]| -> f64 {
            chain.windows(2).map(|w| sh.dist(w[0], w[1])).sum()
        };
        for chain in &m.seams {
            let l0 = len(&m.mesh.nodes, chain);
            assert!((l0 / c.meridian_length_m() - 1.0).abs() < 1e-12);
            let lf = len(&m.folded, chain);
            assert!((lf / l0 - 1.0).abs() < 1e-12, "{lf} vs {l0}");
            let li = len(&m.inflated, chain);
            assert!((li / l0 - 1.0).abs() < 2e-3, "inflated seam {li} vs {l0}");
        }
        // Band columns of constant hoop angle are meridians too.
        let mut stretched = 0;
        for t in &m.mesh.triangles {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                let (l0, lf) = (m.mesh.nodes.dist(a, b), m.folded.dist(a, b));
                if lf > l0 * (1.0 + 1e-12) {
                    stretched += 1;
                }
            }
        }
        assert_eq!(stretched, 0, "folded edges longer than constructed");
    }

    #[test]
    fn normals_point_outward_and_warp_is_in_plane() {
        let (_, _, m) = default_mesh();
        let s = &m.mesh.nodes;
        for (t, tri) in m.mesh.triangles.iter().enumerate() {
            let (pa, pb, pc) = (
                s.get(tri[0] as usize),
                s.get(tri[1] as usize),
                s.get(tri[2] as usize),
            );
            let nrm = cross(sub(pb, pa), sub(pc, pa));
            let w = m.warp[t];
            assert!(dot(nrm, w).abs() < 1e-9 * norm(nrm));
            assert!((norm(w) - 1.0).abs() < 1e-12);
            if m.mesh.triangle_part[t] == part::DISK {
                assert!(nrm[2] > 0.0);
            } else {
                assert!(nrm[0] * pa[0] + nrm[1] * pa[1] > 0.0);
            }
            // The inflated shape keeps the orientation: normals point away from the axis or up.
            let si = &m.inflated;
            let (qa, qb, qc) = (
                si.get(tri[0] as usize),
                si.get(tri[1] as usize),
                si.get(tri[2] as usize),
            );
            let ni = cross(sub(qb, qa), sub(qc, qa));
            let cen = [
                (qa[0] + qb[0] + qc[0]) / 3.0,
                (qa[1] + qb[1] + qc[1]) / 3.0,
                (qa[2] + qb[2] + qc[2]) / 3.0 - 10.0,
            ];
            assert!(dot(ni, cen) > 0.0, "inflated triangle {t} points inward");
        }
    }
}
