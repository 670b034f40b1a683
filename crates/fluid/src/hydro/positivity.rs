//! Positivity of the face states (see "Positivity" in [`super`]): a cell any of whose six
//! face states has `rho <= 0` or `p <= 0` goes first order.

use crate::{IDN, IPR, NVAR};

/// Whether all six face states of a cell, `wh -+ s_d / 2`, have positive density and
/// pressure: `rho - |s_d rho| / 2 > 0` and `p - |s_d p| / 2 > 0` for `d = x, y, z`.
/// `wh - |s| / 2 > 0` is evaluated exactly as the face value `wh -+ s / 2` is, so this is
/// the same test as on the face states themselves.
#[inline(always)]
pub(super) fn faces_positive(rho: f64, p: f64, sr: [f64; 3], sp: [f64; 3]) -> bool {
    // NaN anywhere makes a comparison false: not positive.
    let f = |x: f64, s: f64| x - 0.5 * s.abs() > 0.0;
    f(rho, sr[0]) & f(rho, sr[1]) & f(rho, sr[2]) & f(p, sp[0]) & f(p, sp[1]) & f(p, sp[2])
}

/// Cells of a slab-buffer row (offset `o`, `n` cells) with a non-positive face state:
/// a vectorisable count, so that the common all-positive row costs one pass.
#[inline(always)]
pub(super) fn count_bad_faces(
    wh: &[Vec<f64>; NVAR],
    s: [&[Vec<f64>; NVAR]; 3],
    o: usize,
    n: usize,
) -> usize {
    let (r, p) = (&wh[IDN][o..o + n], &wh[IPR][o..o + n]);
    let sr: [&[f64]; 3] = s.map(|a| &a[IDN][o..o + n]);
    let sp: [&[f64]; 3] = s.map(|a| &a[IPR][o..o + n]);
    let mut bad = 0usize;
    for i in 0..n {
        let ok = faces_positive(r[i], p[i], sr.map(|a| a[i]), sp.map(|a| a[i]));
        bad += usize::from(!ok);
    }
    bad
}

/// The rare path: cells of the row with a non-positive face state go first order, their
/// predicted state and all face states the cell's `W^n` (`wh = c`, `s_d = 0`).
#[inline(never)]
pub(super) fn first_order_where_bad(
    c: [&[f64]; NVAR],
    wh: &mut [Vec<f64>; NVAR],
    s: [&mut [Vec<f64>; NVAR]; 3],
    o: usize,
    n: usize,
) {
    let [sx, sy, sz] = s;
    for i in 0..n {
        let t = o + i;
        let sr = [sx[IDN][t], sy[IDN][t], sz[IDN][t]];
        let sp = [sx[IPR][t], sy[IPR][t], sz[IPR][t]];
        if faces_positive(wh[IDN][t], wh[IPR][t], sr, sp) {
            continue;
        }
        for v in 0..NVAR {
            wh[v][t] = c[v][i];
            sx[v][t] = 0.0;
            sy[v][t] = 0.0;
            sz[v][t] = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The cell-wise test gives exactly the verdict of forming the six face values.
        #[test]
        fn faces_positive_matches_the_face_values(
            rho in -1.0f64..2.0, p in -1.0f64..2.0,
            sr in proptest::array::uniform3(-4.0f64..4.0),
            sp in proptest::array::uniform3(-4.0f64..4.0),
        ) {
            let direct = (0..3).all(|d| {
                rho + 0.5 * sr[d] > 0.0
                    && rho - 0.5 * sr[d] > 0.0
                    && p + 0.5 * sp[d] > 0.0
                    && p - 0.5 * sp[d] > 0.0
            });
            prop_assert_eq!(faces_positive(rho, p, sr, sp), direct);
        }
    }

    #[test]
    fn faces_positive_rejects_nan() {
        assert!(!faces_positive(1.0, 1.0, [f64::NAN, 0.0, 0.0], [0.0; 3]));
        assert!(!faces_positive(1.0, f64::NAN, [0.0; 3], [0.0; 3]));
        assert!(!faces_positive(1.0, 1.0, [0.0; 3], [0.0, 0.0, f64::NAN]));
    }

    /// A row of three cells where only the middle one has a face with negative pressure
    /// (its z slope is too steep): that cell, and only it, goes first order.
    #[test]
    fn only_cells_with_a_bad_face_go_first_order() {
        let n = 3;
        let arr = |x: f64| -> [Vec<f64>; NVAR] { std::array::from_fn(|_| vec![x; n]) };
        let mut wh = arr(1.0);
        let (mut sx, mut sy, mut sz) = (arr(0.1), arr(-0.2), arr(0.3));
        sz[IPR][1] = 2.5; // p - 0.5 * 2.5 < 0 at the middle cell's lower z face
        assert_eq!(count_bad_faces(&wh, [&sx, &sy, &sz], 0, n), 1);
        let c: [Vec<f64>; NVAR] = std::array::from_fn(|v| vec![2.0 + v as f64; n]);
        let cr: [&[f64]; NVAR] = std::array::from_fn(|v| &c[v][..]);
        first_order_where_bad(cr, &mut wh, [&mut sx, &mut sy, &mut sz], 0, n);
        for v in 0..NVAR {
            assert_eq!(wh[v], vec![1.0, 2.0 + v as f64, 1.0]);
            assert_eq!(sx[v], vec![0.1, 0.0, 0.1]);
            assert_eq!(sy[v], vec![-0.2, 0.0, -0.2]);
            assert_eq!(sz[v], vec![0.3, 0.0, 0.3]);
        }
        assert_eq!(count_bad_faces(&wh, [&sx, &sy, &sz], 0, n), 0);
    }
}
