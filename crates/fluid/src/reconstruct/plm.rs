//! Piecewise-linear reconstruction (PLM). Slopes are differences per cell (index space):
//! the face values of cell `i` are `w_i -/+ s_i / 2` with
//! `s_i = phi(w_i - w_{i-1}, w_{i+1} - w_i)` and `phi` the slope limiter
//! ([`super::limiters`]).

use super::{FaceStates, SlopeLimiter};
use crate::{IDN, IPR, IVX, IVY, IVZ, NVAR};

/// Slopes of a row with the limiter `L`: `s[i] = phi(c[i] - m[i], p[i] - c[i])` for the
/// backward neighbours `m`, centres `c` and forward neighbours `p`.
#[inline(always)]
pub fn slopes<L: SlopeLimiter>(m: &[f64], c: &[f64], p: &[f64], s: &mut [f64]) {
    let n = s.len();
    let (m, c, p) = (&m[..n], &c[..n], &p[..n]);
    for i in 0..n {
        s[i] = L::slope(c[i] - m[i], p[i] - c[i]);
    }
}

/// The PLM states of a row of faces, each between a left cell `a` and a right cell `b`
/// (values `wa`, `wb` and slopes `sa`, `sb` along the face normal, in the face's local
/// order; see [`crate::rsolvers`]): `wl = wa + sa / 2 - wv`, `wr = wb - sb / 2 - wv`, with
/// `wv` the grid velocity in local order (zero for density and pressure), so that the states
/// carry the velocities relative to the grid.
#[derive(Clone, Copy)]
pub struct PlmFaces<'a> {
    /// Left cells' values.
    pub wa: [&'a [f64]; NVAR],
    /// Left cells' slopes.
    pub sa: [&'a [f64]; NVAR],
    /// Right cells' values.
    pub wb: [&'a [f64]; NVAR],
    /// Right cells' slopes.
    pub sb: [&'a [f64]; NVAR],
    /// Grid velocity in local order.
    pub wv: [f64; NVAR],
}

impl FaceStates for PlmFaces<'_> {
    #[inline(always)]
    fn first(self, n: usize) -> Self {
        fn cut(a: [&[f64]; NVAR], n: usize) -> [&[f64]; NVAR] {
            [&a[0][..n], &a[1][..n], &a[2][..n], &a[3][..n], &a[4][..n]]
        }
        Self {
            wa: cut(self.wa, n),
            sa: cut(self.sa, n),
            wb: cut(self.wb, n),
            sb: cut(self.sb, n),
            wv: self.wv,
        }
    }

    #[inline(always)]
    fn at(&self, i: usize) -> ([f64; NVAR], [f64; NVAR]) {
        // Written out: `std::array::from_fn` here is not inlined into the AVX2 kernel (its
        // closure lacks the caller's target features) and cost 18 % of the fluid step.
        let (wa, sa, wb, sb, wv) = (&self.wa, &self.sa, &self.wb, &self.sb, &self.wv);
        let l = |v: usize| (wa[v][i] + 0.5 * sa[v][i]) - wv[v];
        let r = |v: usize| (wb[v][i] - 0.5 * sb[v][i]) - wv[v];
        (
            [l(IDN), l(IVX), l(IVY), l(IVZ), l(IPR)],
            [r(IDN), r(IVX), r(IVY), r(IVZ), r(IPR)],
        )
    }
}
