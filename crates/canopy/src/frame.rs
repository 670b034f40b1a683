//! The mesh frame: canopy meshes use their own frame, confluence point O at the origin,
//! symmetry axis +z with the apex at the top (z > 0). The parachute body frame of
//! `paradyn_core::frames` has x from the apex towards O, so `x_body = -z_mesh`,
//! `y_body = x_mesh`, `z_body = y_mesh` ([`mesh_to_body`]).

use paradyn_core::{Mat3, Vec3};

/// Map a point from mesh coordinates (O at origin, axis +z towards the apex) to the parachute
/// body frame (x from the apex towards O): `(x, y, z)_body = (-z, y, x)_mesh`. A proper
/// rotation (determinant +1).
pub fn mesh_to_body(p: [f64; 3]) -> Vec3 {
    Vec3::new(-p[2], p[1], p[0])
}

/// Inverse of [`mesh_to_body`].
pub fn body_to_mesh(v: &Vec3) -> [f64; 3] {
    [v.z, v.y, -v.x]
}

/// The rotation matrix `R` with `v_body = R v_mesh`.
pub fn mesh_to_body_matrix() -> Mat3 {
    Mat3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_to_body_is_a_rotation() {
        let r = mesh_to_body_matrix();
        assert!((r.determinant() - 1.0).abs() < 1e-15);
        let p = [1.0, 2.0, 3.0];
        assert_eq!(mesh_to_body(p), r * Vec3::from(p));
        assert_eq!(body_to_mesh(&mesh_to_body(p)), p);
        // The apex (z > 0 in the mesh) lies at negative body x.
        assert!(mesh_to_body([0.0, 0.0, 1.0]).x < 0.0);
    }
}
