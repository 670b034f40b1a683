//! Constant-strain membrane triangle for large displacements (total Lagrangian).
//!
//! Reference: nodes `X0, X1, X2`, a local orthonormal basis `(e1, e2)` in the reference plane
//! with `e1` the fabric warp; local edge matrix `D = [X1 - X0, X2 - X0]` in that basis and its
//! inverse `Dinv` (stored row-major). Current edges `d1, d2` give the deformation gradient
//! `F = [d1 d2] Dinv` (3 x 2) and the Green-Lagrange strain `E = (F^T F - I) / 2` in the
//! warp/fill basis; the velocities give its rate `dE/dt = sym(F^T dF/dt)`. The material maps
//! `E` to the second Piola-Kirchhoff stress `S`.
//!
//! The law and its layers (tension-field wrinkling, liner, damping) are the part's
//! [`MembraneMat`] ([`crate::material`]); this is the element's kinematics.
//!
//! Nodal internal forces `f_a = A0 t F S grad N_a`; pressure `p` (positive along the current
//! normal `d1 x d2`) adds `p (d1 x d2) / 6` to each node.

#[cfg(doc)]
use crate::material::wrinkling::TAUT;
use crate::material::wrinkling::{SLACK, WRINKLED};
pub use crate::material::MembraneMat;

/// Stress state reported by the kernel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MembraneOut {
    /// Forces on the three nodes (external sign: add to the node), N.
    pub f: [[f64; 3]; 3],
    /// Strain energy, J.
    pub energy: f64,
    /// Second Piola-Kirchhoff stress in the warp/fill basis `[S11, S22, S12]`, Pa.
    pub s: [f64; 3],
    /// Largest principal stress, Pa.
    pub s_max: f64,
    /// [`TAUT`] (0), [`WRINKLED`] (1) or [`SLACK`] (2).
    pub state: u8,
    /// Wrinkled elements: the tension direction (the wrinkles' crests) in the current
    /// configuration, `F n / |F n|`, world components; zero when taut or slack.
    pub wrinkle_dir: [f64; 3],
}

/// Element constants.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TriRef {
    /// Row-major inverse of the local reference edge matrix.
    pub dinv: [f64; 4],
    /// Reference area times thickness, m^3.
    pub a0t: f64,
}

/// Build the element constants from the reference nodes, warp direction and thickness.
/// Returns `None` for a degenerate triangle.
pub fn tri_ref(x: [[f64; 3]; 3], warp: [f64; 3], thickness: f64) -> Option<TriRef> {
    let d1 = sub(x[1], x[0]);
    let d2 = sub(x[2], x[0]);
    let n = cross(d1, d2);
    let nn = norm(n);
    if nn <= 1e-14 * (dot(d1, d1) + dot(d2, d2)) || !nn.is_finite() {
        return None;
    }
    let n = scale(n, 1.0 / nn);
    let mut e1 = sub(warp, scale(n, dot(warp, n)));
    if norm(e1) < 1e-6 {
        e1 = d1;
    }
    let e1 = scale(e1, 1.0 / norm(e1));
    let e2 = cross(n, e1);
    let (a, b, c, d) = (dot(d1, e1), dot(d2, e1), dot(d1, e2), dot(d2, e2));
    let det = a * d - b * c;
    if det <= 0.0 {
        return None;
    }
    Some(TriRef {
        dinv: [d / det, -b / det, -c / det, a / det],
        a0t: 0.5 * det * thickness,
    })
}

#[inline(always)]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline(always)]
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline(always)]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
#[inline(always)]
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline(always)]
fn axpy(a: [f64; 3], s: f64, b: [f64; 3]) -> [f64; 3] {
    [a[0] * s + b[0], a[1] * s + b[1], a[2] * s + b[2]]
}

/// The element kernel: current positions `x`, velocities `v`, constants `r`, material `m`,
/// pressure `p`.
#[inline]
pub fn membrane_force(
    x: [[f64; 3]; 3],
    v: [[f64; 3]; 3],
    r: &TriRef,
    m: &MembraneMat,
    p: f64,
) -> MembraneOut {
    let d1 = sub(x[1], x[0]);
    let d2 = sub(x[2], x[0]);
    let [i00, i01, i10, i11] = r.dinv;
    // F columns: f0 = d1 i00 + d2 i10, f1 = d1 i01 + d2 i11.
    let f0 = axpy(d1, i00, scale(d2, i10));
    let f1 = axpy(d1, i01, scale(d2, i11));
    let e11 = 0.5 * (dot(f0, f0) - 1.0);
    let e22 = 0.5 * (dot(f1, f1) - 1.0);
    let g12 = dot(f0, f1);
    let law = m.elastic([e11, e22, g12]);
    let [mut s11, mut s22, mut s12] = law.s;
    let energy = law.energy;
    let state = law.state;
    let s_report = [s11, s22, s12];
    let s_max = 0.5 * (s11 + s22) + (0.25 * (s11 - s22) * (s11 - s22) + s12 * s12).sqrt();
    if m.damping.is_active() && state != SLACK {
        let w1 = sub(v[1], v[0]);
        let w2 = sub(v[2], v[0]);
        let fd0 = axpy(w1, i00, scale(w2, i10));
        let fd1 = axpy(w1, i01, scale(w2, i11));
        let rate = [dot(f0, fd0), dot(f1, fd1), dot(f0, fd1) + dot(fd0, f1)];
        let sv = m.damping.stress(&m.law, rate);
        s11 += sv[0];
        s22 += sv[1];
        s12 += sv[2];
    }
    // P = F S (3 x 2), columns p0, p1.
    let p0 = axpy(f0, s11, scale(f1, s12));
    let p1 = axpy(f0, s12, scale(f1, s22));
    let a = r.a0t;
    // Internal forces on nodes 1 and 2 (grad N1 = Dinv row 0, grad N2 = Dinv row 1).
    let q1 = scale(axpy(p0, i00, scale(p1, i01)), a);
    let q2 = scale(axpy(p0, i10, scale(p1, i11)), a);
    let pn = scale(cross(d1, d2), p / 6.0);
    let n1 = sub(pn, q1);
    let n2 = sub(pn, q2);
    let n0 = [
        pn[0] + q1[0] + q2[0],
        pn[1] + q1[1] + q2[1],
        pn[2] + q1[2] + q2[2],
    ];
    MembraneOut {
        f: [n0, n1, n2],
        energy: energy * a,
        s: s_report,
        s_max,
        state,
        wrinkle_dir: if state == WRINKLED {
            let d = axpy(f0, law.n[0], scale(f1, law.n[1]));
            scale(d, 1.0 / norm(d))
        } else {
            [0.0; 3]
        },
    }
}
