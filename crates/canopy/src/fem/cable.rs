//! Two-node tension-only cable (suspension lines, radial tapes, rings), paper eq. 23:
//!
//! `F = 0` for `eps <= 0`, `F = p(eps) + C deps/dt` for `eps > 0`, and never compressive, with
//! the engineering strain `eps = l / L0 - 1` and `deps/dt = (x2 - x1).(v2 - v1) / (l L0)`.
//! `p` and the damping are the law [`CableMat`] of [`crate::material::cable`]; this is the
//! element's kinematics.

pub use crate::material::CableMat;

/// Output of the cable kernel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CableOut {
    /// Force on node 1 (node 2 gets the opposite), N.
    pub f1: [f64; 3],
    /// Tension, N (>= 0).
    pub tension: f64,
    /// Strain energy, J.
    pub energy: f64,
}

/// The element kernel.
#[inline]
pub fn cable_force(
    x1: [f64; 3],
    x2: [f64; 3],
    v1: [f64; 3],
    v2: [f64; 3],
    l0: f64,
    m: &CableMat,
) -> CableOut {
    cable_force_opt(x1, x2, v1, v2, l0, m, true)
}

/// The element kernel, computing the strain energy only when `with_energy` (the subcycled
/// lines need it once per step, not every substep).
#[inline]
pub fn cable_force_opt(
    x1: [f64; 3],
    x2: [f64; 3],
    v1: [f64; 3],
    v2: [f64; 3],
    l0: f64,
    m: &CableMat,
    with_energy: bool,
) -> CableOut {
    let d = [x2[0] - x1[0], x2[1] - x1[1], x2[2] - x1[2]];
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let eps = l / l0 - 1.0;
    if eps <= 0.0 || l == 0.0 {
        return CableOut::default();
    }
    let dv = [v2[0] - v1[0], v2[1] - v1[1], v2[2] - v1[2]];
    let rate = (d[0] * dv[0] + d[1] * dv[1] + d[2] * dv[2]) / (l * l0);
    let t = m.axial_force(eps, rate);
    let k = t / l;
    CableOut {
        f1: [k * d[0], k * d[1], k * d[2]],
        tension: t,
        energy: if with_energy { m.energy(eps, l0) } else { 0.0 },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::material::cable::test_mat as mat;

    #[test]
    fn compressed_cable_carries_no_force() {
        let m = mat();
        let o = cable_force(
            [0.0; 3],
            [0.9, 0.0, 0.0],
            [0.0; 3],
            [-3.0, 0.0, 0.0],
            1.0,
            &m,
        );
        assert_eq!(o.tension, 0.0);
        assert_eq!(o.f1, [0.0; 3]);
        // Taut but closing fast: damping would push, the cable does not.
        let o = cable_force(
            [0.0; 3],
            [1.001, 0.0, 0.0],
            [0.0; 3],
            [-10.0, 0.0, 0.0],
            1.0,
            &m,
        );
        assert_eq!(o.tension, 0.0);
        let o = cable_force([0.0; 3], [0.0, 1.01, 0.0], [0.0; 3], [0.0; 3], 1.0, &m);
        assert!((o.tension - 10.0).abs() < 1e-9);
        assert!((o.f1[1] - 10.0).abs() < 1e-9);
        assert!((o.energy - 0.05).abs() < 1e-12);
    }
}
