//! The committed default meshes in `meshes/` are what the current generator makes from the
//! built-in default configuration (the canopy's three shapes and the payload's surface).
//! Regenerate with `cargo xtask mesh`.

mod common;
use common::write_vtu;
use std::path::Path;

use paradyn_canopy::io::write_gmsh;

use paradyn_canopy::CanopyMesh;
use paradyn_sim::Config;

#[test]
fn committed_meshes_are_current() {
    let c = Config::default();
    let cm = CanopyMesh::generate(&c.canopy, &c.lines);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes");
    for (name, shape) in [
        ("reference", &cm.mesh.nodes),
        ("inflated", &cm.inflated),
        ("folded", &cm.folded),
    ] {
        for (ext, text) in [
            ("vtu", write_vtu(&cm.mesh, shape, &[], &[])),
            ("msh", write_gmsh(&cm.with_shape(shape))),
        ] {
            let path = dir.join(format!("{name}.{ext}"));
            let committed = std::fs::read_to_string(&path).unwrap_or_default();
            assert!(
                committed == text,
                "{} is stale: run `cargo xtask mesh`",
                path.display()
            );
        }
    }
    let payload = paradyn_sim::setup::payload_mesh(&c.payload);
    for (ext, text) in [
        ("vtu", write_vtu(&payload, &payload.nodes, &[], &[])),
        ("msh", write_gmsh(&payload)),
    ] {
        let path = dir.join(format!("payload.{ext}"));
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == text,
            "{} is stale: run `cargo xtask mesh`",
            path.display()
        );
    }
}

/// The validation bodies of `coeffs.body` in `solver-configs/verification/` (docs/validation.md):
/// a 0.3 m cube (6 x 6 squares a face). Regenerate with
/// `PARADYN_UPDATE_MESHES=1 cargo test --test meshes`.
#[test]
fn committed_validation_bodies_are_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("solver-configs/verification");
    let cube = paradyn_canopy::box_body([0.3, 0.3, 0.3], 6);
    let text = write_vtu(&cube, &cube.nodes, &[], &[]);
    let path = dir.join("cube.vtu");
    if std::env::var_os("PARADYN_UPDATE_MESHES").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == text,
        "{} is stale: run `PARADYN_UPDATE_MESHES=1 cargo test --test meshes`",
        path.display()
    );
}
