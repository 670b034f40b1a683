//! Rigid-body surfaces for the coupling (the payload the canopy pulls, verification
//! boxes): watertight triangle meshes, counter-clockwise about the outward normal (see
//! [`Mesh`]), part id 0, no segments, and open fin sheets to add to them.
//!
//! - [`payload_body`]: a cylinder with a conical nose, axis along z, tip at the lowest z;
//! - [`box_body`]: a rectangular box centred on the origin;
//! - [`wrap_around_fins`]: open curved fin sheets to add to a payload ([`merged`]).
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

/// Wrap-around fins: `count` open sheets, each a cylindrical arc of the body radius `r_m`
/// (the shape a fin stowed against the body keeps when it unfolds) spanning `arc_deg` of turn,
/// `chord_m` long along z from `z_te_m - chord_m` (leading edge) to `z_te_m` (trailing edge).
///
/// Fin `k`'s root lies on the body circle at `phi_k = 2 pi k / count`; leaving the root
/// radially, the sheet curves towards +phi about the centre `r (e_r + e_phi)` of its arc (the
/// point one radius along the body's tangent from the root), so its cross-section is
/// `r e_r + r (sin t e_r + (1 - cos t) e_phi)` for `t` in `[0, arc]`. Each fin is an
/// `arc_cells` x `chord_cells` grid of quads split into two triangles; the fins share no nodes
/// with each other or with the body (the root touches the body circle; the polygon of a body
/// mesh lies inside it by at most `r (1 - cos(pi / around))`). Part id 0 (the body's), no
/// segments.
///
/// Turning the set by `2 pi / count` maps it onto itself, so for an even `count` it is
/// symmetric under a half-turn about z: the flow at `-alpha` in the xz plane is the flow at
/// `+alpha` turned by pi, and a force along x is odd in alpha (the fins are handed, so the
/// set has no mirror plane: a side force along y and a rolling moment may appear).
///
/// # Panics
/// If `count == 0`, a cell count is 0, or `r_m`, `chord_m`, `arc_deg` are not positive and
/// finite.
pub fn wrap_around_fins(
    r_m: f64,
    chord_m: f64,
    arc_deg: f64,
    z_te_m: f64,
    count: usize,
    arc_cells: usize,
    chord_cells: usize,
) -> Mesh {
    assert!(count >= 1, "wrap_around_fins: count = 0");
    assert!(
        arc_cells >= 1 && chord_cells >= 1,
        "wrap_around_fins: cell counts must be positive"
    );
    assert!(
        [r_m, chord_m, arc_deg]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0)
            && z_te_m.is_finite(),
        "wrap_around_fins: radius {r_m} m, chord {chord_m} m and arc {arc_deg} deg must be \
         positive"
    );
    let mut m = Mesh::default();
    let arc = arc_deg.to_radians();
    for k in 0..count {
        let (s, c) = (2.0 * PI * k as f64 / count as f64).sin_cos();
        let (er, ephi) = ([c, s], [-s, c]);
        let first = m.nodes.len() as u32;
        for i in 0..=chord_cells {
            let z = z_te_m - chord_m + chord_m * i as f64 / chord_cells as f64;
            for j in 0..=arc_cells {
                let t = arc * j as f64 / arc_cells as f64;
                let (a, b) = (r_m * (1.0 + t.sin()), r_m * (1.0 - t.cos()));
                m.nodes
                    .push([a * er[0] + b * ephi[0], a * er[1] + b * ephi[1], z]);
            }
        }
        let at = |i: usize, j: usize| first + (i * (arc_cells + 1) + j) as u32;
        for i in 0..chord_cells {
            for j in 0..arc_cells {
                let (p00, p01, p11, p10) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
                m.triangles.push([p00, p01, p11]);
                m.triangles.push([p00, p11, p10]);
            }
        }
    }
    m.triangle_part = vec![0; m.triangles.len()];
    m
}

/// `a` with `b`'s nodes and elements appended (`b`'s indices shifted past `a`'s nodes).
pub fn merged(mut a: Mesh, b: &Mesh) -> Mesh {
    let shift = a.nodes.len() as u32;
    for i in 0..b.nodes.len() {
        a.nodes.push(b.nodes.get(i));
    }
    a.triangles
        .extend(b.triangles.iter().map(|t| t.map(|v| v + shift)));
    a.triangle_part.extend_from_slice(&b.triangle_part);
    a.segments
        .extend(b.segments.iter().map(|s| s.map(|v| v + shift)));
    a.segment_part.extend_from_slice(&b.segment_part);
    a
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

    /// The fins' geometry is exact: every node at its arc's radius from the arc's centre, the
    /// root on the body circle, the tip at `r sqrt((1 + sin a)^2 + (1 - cos a)^2)` from the
    /// axis; the sheet area `count * chord * r * arc` to the chord of the polygon; a turn by
    /// `2 pi / count` maps the node set onto itself; merged with a body, the body stays
    /// closed.
    #[test]
    fn wrap_around_fins_are_exact_arcs_with_rotational_symmetry() {
        let (r, chord, arc, zte, n) = (0.15, 0.3, 60.0_f64, 0.6, 6);
        let f = wrap_around_fins(r, chord, arc, zte, n, 8, 5);
        f.check().unwrap();
        assert_eq!(f.triangles.len(), n * 8 * 5 * 2);
        assert!(f.triangle_part.iter().all(|&p| p == 0));
        let a = arc.to_radians();
        let tip = r * ((1.0 + a.sin()).powi(2) + (1.0 - a.cos()).powi(2)).sqrt();
        let mut rmax: f64 = 0.0;
        for i in 0..f.nodes.len() {
            let p = f.nodes.get(i);
            let rho = p[0].hypot(p[1]);
            rmax = rmax.max(rho);
            assert!(p[2] >= zte - chord - 1e-12 && p[2] <= zte + 1e-12);
            // Some fin's arc centre lies one radius from this node.
            let on_arc = (0..n).any(|k| {
                let (s, c) = (2.0 * PI * k as f64 / n as f64).sin_cos();
                let centre = [r * (c - s), r * (s + c)];
                ((p[0] - centre[0]).hypot(p[1] - centre[1]) - r).abs() < 1e-12
            });
            assert!(on_arc, "node {i} {p:?} off every arc");
        }
        assert!((rmax - tip).abs() < 1e-12, "tip radius {rmax} vs {tip}");
        let roots = (0..f.nodes.len())
            .filter(|&i| {
                let p = f.nodes.get(i);
                (p[0].hypot(p[1]) - r).abs() < 1e-12
            })
            .count();
        assert_eq!(roots, n * 6);
        // Polygonal arc of 8 chords: area count * chord * 8 * 2 r sin(a / 16).
        let exact = n as f64 * chord * 8.0 * 2.0 * r * (a / 16.0).sin();
        assert!((f.area(&f.nodes, None) - exact).abs() < 1e-12);
        let turn = 2.0 * PI / n as f64;
        let (s, c) = turn.sin_cos();
        for i in 0..f.nodes.len() {
            let p = f.nodes.get(i);
            let q = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
            let hit = (0..f.nodes.len()).any(|j| {
                let o = f.nodes.get(j);
                (0..3).all(|d| (o[d] - q[d]).abs() < 1e-12)
            });
            assert!(hit, "node {i} turned by 2 pi / {n} is no node");
        }
        let body = payload_body(1.2, 0.3, 0.3, 0.6, 32, 17);
        let nb = body.triangles.len();
        let all = merged(body.clone(), &f);
        all.check().unwrap();
        assert_eq!(all.triangles.len(), nb + f.triangles.len());
        let mut b_only = all.clone();
        b_only.triangles.truncate(nb);
        b_only.triangle_part.truncate(nb);
        b_only.nodes = body.nodes.clone();
        assert_closed(&b_only);
    }

    #[test]
    #[should_panic(expected = "nose length")]
    fn payload_nose_longer_than_the_body_panics() {
        let _ = payload_body(1.0, 0.2, 1.0, 0.0, 8, 3);
    }
}
