//! Closed rigid-body surfaces for the coupling (the payload the canopy pulls, verification
//! boxes): watertight triangle meshes, counter-clockwise about the outward normal (see
//! [`Mesh`]), part id 0, no segments.
//!
//! - [`payload_body`]: a cylinder with a conical nose, axis along z, tip at the lowest z;
//! - [`box_body`]: a rectangular box centred on the origin.
//!
//! Round cross-sections are the polygon inscribed in the circle (nodes on the circle), so the
//! enclosed volume and projected area are those of the polygon, not of the circle.

use std::collections::HashMap;
use std::f64::consts::PI;

use crate::mesh::Mesh;

/// A payload: a cylinder of diameter `diameter_m` with a conical nose of length
/// `nose_length_m` (0 for a flat nose), `length_m` long in all, on the z axis with the nose tip
/// at the lowest z (pointing -z) and the flat base at the highest z. The origin sits on the axis
/// `origin_from_tip_m` above the tip (the tip is at `z = -origin_from_tip_m`, the base at
/// `z = length_m - origin_from_tip_m`), e.g. at the centre of mass or the attachment point.
///
/// Every ring holds `around` nodes at the same angles `2 pi j / around`: `along` rings of radius
/// `d / 2` on the cylinder from the nose joint to the base edge, evenly spaced, and cone rings
/// at radii `r k / m` (`k = 1..m`, the last being the joint) with `m = ceil(slant / spacing)`
/// for the cylinder's ring spacing, clamped to `1..=along`. Neighbouring rings are joined by
/// two triangles per quad; the tip node and a centre node on the base close the ends with fans.
/// Node 0 is the tip, the last node the base centre.
///
/// # Panics
/// If `diameter_m <= 0`, `nose_length_m` is outside `[0, length_m)`, `around < 3`, `along < 2`
/// or a length is not finite.
pub fn payload_body(
    length_m: f64,
    diameter_m: f64,
    nose_length_m: f64,
    origin_from_tip_m: f64,
    around: usize,
    along: usize,
) -> Mesh {
    assert!(
        [length_m, diameter_m, nose_length_m, origin_from_tip_m]
            .iter()
            .all(|v| v.is_finite()),
        "payload_body: non-finite dimension"
    );
    assert!(
        diameter_m > 0.0,
        "payload_body: diameter {diameter_m} m must be positive"
    );
    assert!(
        (0.0..length_m).contains(&nose_length_m),
        "payload_body: nose length {nose_length_m} m must be in [0, length {length_m} m)"
    );
    assert!(around >= 3, "payload_body: around = {around} < 3");
    assert!(along >= 2, "payload_body: along = {along} < 2");
    let r = 0.5 * diameter_m;
    let z_tip = -origin_from_tip_m;
    let z_joint = z_tip + nose_length_m;
    let spacing = (length_m - nose_length_m) / (along - 1) as f64;
    let slant = nose_length_m.hypot(r);
    let cone = ((slant / spacing).ceil() as usize).clamp(1, along);
    // Rings (radius, z) from the tip to the base edge.
    let mut rings: Vec<(f64, f64)> = (1..cone)
        .map(|k| {
            let f = k as f64 / cone as f64;
            (r * f, z_tip + nose_length_m * f)
        })
        .collect();
    rings.extend((0..along).map(|i| {
        let z = if i == along - 1 {
            z_tip + length_m
        } else {
            z_joint + spacing * i as f64
        };
        (r, z)
    }));
    let mut m = Mesh::default();
    let tip = m.nodes.push([0.0, 0.0, z_tip]);
    let (sin, cos): (Vec<f64>, Vec<f64>) = (0..around)
        .map(|j| (2.0 * PI * j as f64 / around as f64).sin_cos())
        .unzip();
    for &(rr, z) in &rings {
        for j in 0..around {
            m.nodes.push([rr * cos[j], rr * sin[j], z]);
        }
    }
    let base = m.nodes.push([0.0, 0.0, z_tip + length_m]);
    let at = |ring: usize, j: usize| (1 + ring * around + j % around) as u32;
    for j in 0..around {
        m.triangles.push([tip, at(0, j + 1), at(0, j)]);
    }
    for ring in 0..rings.len() - 1 {
        for j in 0..around {
            let (a, b) = (at(ring, j), at(ring, j + 1));
            let (c, d) = (at(ring + 1, j + 1), at(ring + 1, j));
            m.triangles.push([a, b, c]);
            m.triangles.push([a, c, d]);
        }
    }
    let last = rings.len() - 1;
    for j in 0..around {
        m.triangles.push([base, at(last, j), at(last, j + 1)]);
    }
    m.triangle_part = vec![0; m.triangles.len()];
    m
}

/// A closed rectangular box of edge lengths `size_m` (x, y, z), centred on the origin; each face
/// an `n` x `n` grid of rectangles split into two triangles along the same diagonal, the faces
/// sharing their edge nodes.
///
/// # Panics
/// If `n == 0` or a size is not positive and finite.
pub fn box_body(size_m: [f64; 3], n: usize) -> Mesh {
    assert!(n >= 1, "box_body: n = 0");
    assert!(
        size_m.iter().all(|s| s.is_finite() && *s > 0.0),
        "box_body: sizes {size_m:?} must be positive"
    );
    let mut m = Mesh::default();
    let mut index: HashMap<[usize; 3], u32> = HashMap::new();
    let mut node = |m: &mut Mesh, g: [usize; 3]| -> u32 {
        *index.entry(g).or_insert_with(|| {
            m.nodes.push(std::array::from_fn(|d| {
                size_m[d] * (g[d] as f64 / n as f64 - 0.5)
            }))
        })
    };
    for axis in 0..3 {
        // (u, v, axis) is a right-handed cycle, so u x v = +axis.
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [0, n] {
            for i in 0..n {
                for j in 0..n {
                    let mut corner = |di: usize, dj: usize| {
                        let mut g = [0; 3];
                        g[axis] = side;
                        g[u] = i + di;
                        g[v] = j + dj;
                        node(&mut m, g)
                    };
                    let (p00, p10, p11, p01) =
                        (corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1));
                    if side == n {
                        m.triangles.push([p00, p10, p11]);
                        m.triangles.push([p00, p11, p01]);
                    } else {
                        m.triangles.push([p00, p11, p10]);
                        m.triangles.push([p00, p01, p11]);
                    }
                }
            }
        }
    }
    m.triangle_part = vec![0; m.triangles.len()];
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::triangle_cross;

    /// Every directed edge once, its reverse once: each undirected edge is shared by exactly
    /// two triangles with opposite orientations. Also no degenerate triangle, a valid mesh,
    /// sphere topology (V - E + F = 2), no segments and part id 0.
    fn assert_closed(m: &Mesh) {
        m.check().unwrap();
        assert!(m.segments.is_empty() && m.segment_part.is_empty());
        assert!(m.triangle_part.iter().all(|&p| p == 0));
        let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
        for (t, tri) in m.triangles.iter().enumerate() {
            assert!(
                m.triangle_area(&m.nodes, t) > 1e-9,
                "triangle {t} {tri:?} degenerate"
            );
            for k in 0..3 {
                *edges.entry((tri[k], tri[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &c) in &edges {
            assert_eq!(c, 1, "edge {a}-{b} used {c} times in one direction");
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}-{b} has no opposite");
        }
        let (v, e, f) = (m.nodes.len(), edges.len() / 2, m.triangles.len());
        assert_eq!(v + f, e + 2, "Euler characteristic");
    }

    /// Signed volume sum p0 . (p1 x p2) / 6 (positive for outward counter-clockwise triangles).
    fn volume(m: &Mesh) -> f64 {
        m.triangles
            .iter()
            .map(|t| {
                let p = t.map(|i| m.nodes.get(i as usize));
                let c = [
                    p[1][1] * p[2][2] - p[1][2] * p[2][1],
                    p[1][2] * p[2][0] - p[1][0] * p[2][2],
                    p[1][0] * p[2][1] - p[1][1] * p[2][0],
                ];
                p[0][0] * c[0] + p[0][1] * c[1] + p[0][2] * c[2]
            })
            .sum::<f64>()
            / 6.0
    }

    /// Projected area on the xy plane: sum |n_z| A / 2 (each silhouette point is covered twice).
    fn projected_xy(m: &Mesh) -> f64 {
        m.triangles
            .iter()
            .map(|t| triangle_cross(t.map(|i| m.nodes.get(i as usize)))[2].abs() / 2.0)
            .sum::<f64>()
            / 2.0
    }

    #[test]
    fn box_is_closed_outward_and_exact() {
        for (size, n) in [
            ([1.0, 2.0, 3.0], 1),
            ([0.3, 0.5, 0.7], 4),
            ([2.0, 2.0, 2.0], 7),
        ] {
            let m = box_body(size, n);
            assert_closed(&m);
            assert_eq!(m.triangles.len(), 12 * n * n);
            assert_eq!(m.nodes.len(), 6 * n * n + 2);
            let exact = size[0] * size[1] * size[2];
            assert!(
                (volume(&m) - exact).abs() < 1e-12,
                "{} vs {exact}",
                volume(&m)
            );
            assert!((projected_xy(&m) - size[0] * size[1]).abs() < 1e-12);
            // Centred: the bounding box is +-size/2.
            for (d, c) in [&m.nodes.x, &m.nodes.y, &m.nodes.z].iter().enumerate() {
                let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                assert_eq!((lo, hi), (-0.5 * size[d], 0.5 * size[d]));
            }
        }
    }

    #[test]
    fn payload_is_closed_outward_with_the_polygon_volume_and_area() {
        // (length, diameter, nose, origin above the tip, around, along).
        let cases = [
            (2.0, 0.5, 0.4, 1.2, 16, 6),
            (1.0, 0.3, 0.0, 0.0, 3, 2),
            (0.8, 1.2, 0.7, -0.5, 40, 3),
            (5.0, 0.1, 0.02, 2.5, 7, 11),
        ];
        for (l, d, nose, o, around, along) in cases {
            let m = payload_body(l, d, nose, o, around, along);
            assert_closed(&m);
            let r = 0.5 * d;
            let poly = 0.5 * around as f64 * r * r * (2.0 * PI / around as f64).sin();
            let exact = poly * (l - nose + nose / 3.0);
            let v = volume(&m);
            assert!((v - exact).abs() < 1e-9, "volume {v} vs {exact}");
            assert!((projected_xy(&m) - poly).abs() < 1e-9);
            // The tip: on the axis, the lowest node, `o` below the origin; the base at the top.
            let zmin = m.nodes.z.iter().copied().fold(f64::INFINITY, f64::min);
            let zmax = m.nodes.z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(m.nodes.get(0), [0.0, 0.0, -o]);
            assert_eq!(zmin, -o);
            assert!((zmax - (l - o)).abs() < 1e-12);
            // Rings of `around` nodes: `along` on the cylinder, at least one on the cone.
            let on_cylinder = (0..m.nodes.len())
                .filter(|&i| {
                    let p = m.nodes.get(i);
                    (p[0].hypot(p[1]) - r).abs() < 1e-12
                })
                .count();
            assert_eq!(on_cylinder, around * along);
            assert_eq!((m.nodes.len() - 2) % around, 0);
        }
        // The nose points -z: every cone triangle's normal has n_z < 0, the base's n_z > 0.
        let m = payload_body(2.0, 0.5, 0.4, 1.2, 16, 6);
        for t in &m.triangles {
            let p = t.map(|i| m.nodes.get(i as usize));
            let c = triangle_cross(p);
            let zc = (p[0][2] + p[1][2] + p[2][2]) / 3.0;
            if zc < -1.2 + 0.4 - 1e-9 {
                assert!(c[2] < 0.0, "cone triangle {t:?} faces up");
            }
            if p.iter().all(|q| (q[2] - 0.8).abs() < 1e-12) {
                assert!(c[2] > 0.0, "base triangle {t:?} faces down");
            }
        }
    }

    #[test]
    #[should_panic(expected = "nose length")]
    fn payload_nose_longer_than_the_body_panics() {
        let _ = payload_body(1.0, 0.2, 1.0, 0.0, 8, 3);
    }
}
