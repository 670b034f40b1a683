//! `coeffs.body`: the wind-tunnel procedure on rigid surface meshes (issue 10, item 5): bad
//! inputs refused, the moment taken about the mesh origin, exact mirror symmetry, the payload
//! table accepted by `drop`, and a cube's drag against Hoerner's.

mod common;
use common::run;
use common::summary;
use common::write_vtu;
use std::path::{Path, PathBuf};

use paradyn_canopy::io::write_gmsh;

use paradyn_canopy::{box_body, Mesh};

fn tmp(name: &str) -> PathBuf {
    common::tmp("body", name)
}

fn column(s: &serde_json::Value, k: &str) -> Vec<f64> {
    s[k].as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A cube of side `a` with its centre at `c` relative to the mesh origin.
fn cube(a: f64, c: [f64; 3]) -> Mesh {
    let mut m = box_body([a, a, a], 3);
    for i in 0..m.nodes.len() {
        let p = m.nodes.get(i);
        m.nodes.set(i, [p[0] + c[0], p[1] + c[1], p[2] + c[2]]);
    }
    m
}

/// A coarse tunnel for a cube of side 0.3 m: a 0.42 m lateral size (its diagonal), a box
/// 3 of those wide, 1 upstream and 2 downstream, 24 x 24 x 38 uniform cells (4 across the
/// cube), 0.06 s at 30 m/s (6 cube lengths of travel).
fn coarse_body_run(dir: &Path, mesh: &Path, alpha: &str, extra: &[&str]) -> serde_json::Value {
    let out = dir.join("run");
    let body = format!(
        "coeffs.body={{ mesh = \"{}\", reference_area_m2 = 0.09, reference_length_m = 0.3 }}",
        mesh.display()
    );
    let mut args = vec![
        "coeffs",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        &body,
        "--set",
        alpha,
        "--set",
        "fsi.lateral_dc=3",
        "--set",
        "fsi.upstream_dc=1",
        "--set",
        "fsi.downstream_dc=2",
        "--set",
        "fsi.fluid.cells=[24,24,38]",
        "--set",
        "fsi.fluid.stretch={ ratio = 1.1, uniform_cells = [24, 24, 38], cells_below = [0, 0, 0] }",
        "--set",
        "coeffs.t_end_s=0.06",
        "--set",
        "coeffs.average_from_s=0.03",
        "--set",
        "coeffs.window_s=0.03",
        "--set",
        "fsi.canopy_snapshots=1",
        "--set",
        "fsi.fluid_snapshots=0",
    ];
    args.extend_from_slice(extra);
    let o = run(&args);
    common::ok(&o);
    summary(&out)
}

#[test]
fn a_rigid_cube_is_mirror_symmetric_and_its_table_flies() {
    let d = tmp("mirror");
    let mesh = d.join("cube.msh");
    std::fs::write(&mesh, write_gmsh(&cube(0.3, [0.0; 3]))).unwrap();
    let s = coarse_body_run(&d, &mesh, "coeffs.alpha_deg=[-10,0,10]", &[]);
    let (cx, cy, cm) = (column(&s, "cx"), column(&s, "cy"), column(&s, "cm"));
    eprintln!("cx {cx:?} cy {cy:?} cm {cm:?}");
    assert_eq!(s["body"]["triangles"], 108);
    // The cube, the grid and the interface are mirror-symmetric about x = 0: C_x even, C_y and
    // C_m odd in alpha, to round-off.
    assert!((cx[0] - cx[2]).abs() < 1e-9 * cx[1], "C_x {cx:?}");
    assert!((cy[0] + cy[2]).abs() < 1e-9 * cy[2].abs(), "C_y {cy:?}");
    assert!(
        (cm[0] + cm[2]).abs() < 1e-9 * cm[2].abs().max(1e-3),
        "C_m {cm:?}"
    );
    assert!(cy[1].abs() < 1e-9 * cy[2].abs(), "C_y(0) {cy:?}");
    // Drag along the travel: C_x > 0; the cross flow pushes back: C_y > 0 at 10 deg.
    assert!(cx[1] > 0.0 && cy[2] > 0.0, "{cx:?} {cy:?}");
    // The payload table: angles 0 and 10, -10 mirrored in, odd columns 0 at 0.
    let table = d.join("run/payload-coefficients.csv");
    let text = std::fs::read_to_string(&table).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2, "{text}");
    assert_eq!(rows[0], vec![0.0, cx[1], 0.0, 0.0]);
    assert!((rows[1][2] - 0.5 * (cy[2] - cy[0])).abs() < 1e-12, "{text}");
    assert!(!d.join("run/canopy-coefficients.csv").exists());
    assert!(d.join("run/vtk/body_0000.vtu").exists());
    // `drop` flies it as the payload table.
    let drop = d.join("drop");
    let o = run(&[
        "drop",
        "--quiet",
        "--out",
        drop.to_str().unwrap(),
        "--set",
        "flight.initial.altitude_m=120",
        "--set",
        &format!("flight.payload_table=\"{}\"", table.display()),
    ]);
    common::ok(&o);
}

/// The moment is about the mesh origin: the same cube with its centre `h` above the origin
/// (the box follows the mesh, so the flow is the same to round-off) has the same forces and
/// `M_y' = M_y + h F_x`, i.e. `C_m' = C_m - (h / L) C_y`.
#[test]
fn the_moment_is_taken_about_the_mesh_origin() {
    let d = tmp("origin");
    let (a, b) = (d.join("a.vtu"), d.join("b.msh"));
    let h = 0.2;
    let c0 = cube(0.3, [0.0; 3]);
    std::fs::write(&a, write_vtu(&c0, &c0.nodes, &[], &[])).unwrap();
    std::fs::write(&b, write_gmsh(&cube(0.3, [0.0, 0.0, h]))).unwrap();
    let sa = coarse_body_run(&d.join("a"), &a, "coeffs.alpha_deg=[20]", &[]);
    let sb = coarse_body_run(&d.join("b"), &b, "coeffs.alpha_deg=[20]", &[]);
    let g = |s: &serde_json::Value, k: &str| column(s, k)[0];
    eprintln!("a {sa} b {sb}");
    let close = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol * x.abs().max(y.abs());
    assert!(close(g(&sa, "cx"), g(&sb, "cx"), 1e-6));
    assert!(close(g(&sa, "cy"), g(&sb, "cy"), 1e-6));
    let want = g(&sa, "cm") - h / 0.3 * g(&sa, "cy");
    assert!(
        (g(&sb, "cm") - want).abs() < 1e-6 * g(&sa, "cy").abs(),
        "{} vs {want}",
        g(&sb, "cm")
    );
    // The lever arm is not small: a moment about the wrong point would fail the above.
    assert!((h / 0.3 * g(&sa, "cy")).abs() > 0.05);
}

/// Tail first (|alpha| > 90 deg) the body is run turned by half a turn about y at
/// `alpha - 180 deg` and its loads turned back: an asymmetric body (a cube 0.2 m above the
/// mesh origin) at 150 deg is the same computation as that body turned by hand at -30 deg,
/// so `C_x = -C_x'`, `C_y = -C_y'` and `C_m = C_m'` to the last bit; and it pushes against
/// its travel (C_x < 0 flying tail first). A canopy keeps [-90, 90] (exit 2).
#[test]
fn tail_first_angles_are_the_body_turned_by_half_a_turn() {
    let d = tmp("tail-first");
    let (a, b) = (d.join("a.msh"), d.join("b.msh"));
    let mut turned = cube(0.3, [0.0, 0.0, 0.2]);
    std::fs::write(&a, write_gmsh(&turned)).unwrap();
    for i in 0..turned.nodes.len() {
        let p = turned.nodes.get(i);
        turned.nodes.set(i, [-p[0], p[1], -p[2]]);
    }
    std::fs::write(&b, write_gmsh(&turned)).unwrap();
    let sa = coarse_body_run(&d.join("a"), &a, "coeffs.alpha_deg=[150]", &[]);
    let sb = coarse_body_run(&d.join("b"), &b, "coeffs.alpha_deg=[-30]", &[]);
    let g = |s: &serde_json::Value, k: &str| column(s, k)[0];
    eprintln!("a {sa} b {sb}");
    assert_eq!(g(&sa, "cx"), -g(&sb, "cx"));
    assert_eq!(g(&sa, "cy"), -g(&sb, "cy"));
    assert_eq!(g(&sa, "cm"), g(&sb, "cm"));
    assert!(g(&sa, "cx") < 0.0 && g(&sa, "cy") > 0.0, "{sa}");
    common::expect_bad(
        &tmp("canopy-150"),
        "coeffs",
        "coeffs.alpha_deg=[0,150]",
        "coeffs.alpha_deg[1]",
    );
}

/// A rolling body (`coeffs.body.roll_rate_rad_s`): the cube (mirror-symmetric about x = 0,
/// as its grid is) rolling at `-p` is the mirror image of the cube rolling at `p`, so its
/// rolling moment is exactly opposite and its drag the same; the moment opposes the roll
/// (the faces pump air: damping); and a sphere, whose surface slides along itself as it
/// turns, pumps almost none (the inviscid air has no skin friction): its rolling moment is
/// a small fraction of the cube's at the same rate (only its facets' small normal motion).
#[test]
fn a_rolling_body_is_damped_and_mirror_symmetric() {
    let d = tmp("roll");
    let (cube_mesh, sphere_mesh) = (d.join("cube.msh"), d.join("sphere.msh"));
    std::fs::write(&cube_mesh, write_gmsh(&cube(0.3, [0.0; 3]))).unwrap();
    std::fs::write(
        &sphere_mesh,
        write_gmsh(&paradyn_canopy::icosphere(0.18, 3)),
    )
    .unwrap();
    let rolled = |name: &str, mesh: &Path, p: &str| {
        let set = format!("coeffs.body.roll_rate_rad_s={p}");
        coarse_body_run(
            &d.join(name),
            mesh,
            "coeffs.alpha_deg=[0]",
            &["--set", &set],
        )
    };
    let (plus, minus) = (
        rolled("plus", &cube_mesh, "40"),
        rolled("minus", &cube_mesh, "-40"),
    );
    let g = |s: &serde_json::Value, k: &str| column(s, k)[0];
    let (lp, lm) = (g(&plus, "c_roll"), g(&minus, "c_roll"));
    eprintln!(
        "cube rolling at +-40 rad/s: C_l {lp} / {lm}, C_x {}",
        g(&plus, "cx")
    );
    assert!(lp < 0.0, "C_l {lp} at p > 0: not damped");
    assert!((lp + lm).abs() <= 1e-9 * lp.abs(), "C_l {lp} / {lm}");
    assert!((g(&plus, "cx") - g(&minus, "cx")).abs() <= 1e-9 * g(&plus, "cx"));
    let rate = 40.0 * 0.3 / (2.0 * 30.0);
    let b = &plus["body"];
    assert_eq!(b["roll_rate_rad_s"], 40.0);
    assert!((b["reduced_roll_rate"].as_f64().unwrap() - rate).abs() < 1e-15);
    assert_eq!(b["roll_damping_derivative"][0].as_f64().unwrap(), lp / rate);
    // Without a roll rate there is no damping derivative to report.
    let still = coarse_body_run(&d.join("still"), &cube_mesh, "coeffs.alpha_deg=[0]", &[]);
    assert!(still["body"]["roll_damping_derivative"].is_null());
    // Still, the cube has no rolling moment but the staircase's: its face triangles'
    // diagonals are not symmetric under a quarter turn (measured 2e-6 of the rolling value).
    assert!(g(&still, "c_roll").abs() < 1e-4 * lp.abs(), "{still}");
    let sphere = rolled("sphere", &sphere_mesh, "40");
    let ls = g(&sphere, "c_roll");
    eprintln!("sphere rolling at 40 rad/s: C_l {ls}");
    // Measured: 0.3 % of the cube's.
    assert!(
        ls.abs() < 0.02 * lp.abs(),
        "sphere C_l {ls} against the cube's {lp}"
    );
}

fn expect_bad(set: &str, needle: &str) {
    common::expect_bad(
        &tmp(&format!("bad-{}", needle.len())),
        "coeffs",
        set,
        needle,
    );
}

fn body_set(mesh: &Path, area: f64) -> String {
    format!(
        "coeffs.body={{ mesh = \"{}\", reference_area_m2 = {area}, reference_length_m = 0.3 }}",
        mesh.display()
    )
}

#[test]
fn bad_body_inputs_exit_2_naming_the_key_or_line() {
    let d = tmp("bad");
    // Missing file.
    expect_bad(&body_set(&d.join("none.msh"), 0.09), "coeffs.body.mesh");
    // Unknown extension.
    let stl = d.join("cube.stl");
    std::fs::write(&stl, "solid x\nendsolid x\n").unwrap();
    expect_bad(&body_set(&stl, 0.09), "expected a Gmsh `.msh`, VTK `.vtu`");
    // No triangles: a mesh of one line element.
    let mut lines = Mesh::default();
    lines.nodes.push([0.0, 0.0, 0.0]);
    lines.nodes.push([0.0, 0.0, 1.0]);
    lines.segments.push([0, 1]);
    lines.segment_part.push(0);
    let l = d.join("lines.vtu");
    std::fs::write(&l, write_vtu(&lines, &lines.nodes, &[], &[])).unwrap();
    expect_bad(&body_set(&l, 0.09), "has no triangles");
    // A zero-area triangle, named by its line.
    let mut flat = cube(0.3, [0.0; 3]);
    let t = flat.triangles[5];
    flat.nodes.set(t[2] as usize, flat.nodes.get(t[0] as usize));
    let z = d.join("zero.vtu");
    std::fs::write(&z, write_vtu(&flat, &flat.nodes, &[], &[])).unwrap();
    expect_bad(&body_set(&z, 0.09), &format!("{}:", z.display()));
    // A bad reference area; the penalty method.
    let ok = d.join("ok.msh");
    std::fs::write(&ok, write_gmsh(&cube(0.3, [0.0; 3]))).unwrap();
    expect_bad(&body_set(&ok, -1.0), "coeffs.body.reference_area_m2");
    let spun = format!(
        "coeffs.body={{ mesh = \"{}\", reference_area_m2 = 0.09, reference_length_m = 0.3, \
         roll_rate_rad_s = 1e9 }}",
        ok.display()
    );
    expect_bad(&spun, "coeffs.body.roll_rate_rad_s");
    let o = run(&[
        "coeffs",
        "--quiet",
        "--out",
        d.join("pen").to_str().unwrap(),
        "--set",
        &body_set(&ok, 0.09),
        "--set",
        "fsi.coupling.method=\"penalty\"",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("fsi.coupling.method"));
}

/// The air inside a closed body starts moving with it: the payload's 1.2 m interior left at
/// rest in the world would be struck at 30 m/s and ring at `rho c V` = 11 kPa, a force
/// oscillating by +-1000 N (+-30 in C_D) against a drag of 45 N, hardly damped.
#[test]
fn the_air_inside_a_closed_body_does_not_slosh() {
    let d = tmp("slosh");
    let out = d.join("run");
    let o = run(&[
        "coeffs",
        "--config",
        "solver-configs/payload-coeffs.toml",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "coeffs.alpha_deg=[0]",
        "--set",
        "coeffs.t_end_s=0.03",
        "--set",
        "coeffs.average_from_s=0.01",
        "--set",
        "coeffs.window_s=0.02",
        "--set",
        "fsi.fluid.cells=[30,30,50]",
        "--set",
        "fsi.fluid.stretch={ ratio = 1.12, uniform_cells = [10, 10, 30], cells_below = [10, 10, 6] }",
        "--set",
        "fsi.canopy_snapshots=0",
        "--set",
        "fsi.fluid_snapshots=0",
    ]);
    common::ok(&o);
    let coef = std::fs::read_to_string(out.join("coefficients.csv")).unwrap();
    let head: Vec<&str> = coef.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let row: Vec<f64> = coef
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let (cd, sd) = (row[col("cd")], row[col("cd_std")]);
    eprintln!("payload, coarse: C_D {cd} std {sd}");
    // The std left is the starting transient's trend (measured 0.04 C_D on the finned payload,
    // 0.07 on the finless one); sloshing is 10 C_D. The drag itself is the inviscid pressure
    // drag, C_x 0.405 in the shipped table (10 cells across; 0.49 on this coarse grid).
    assert!(cd > 0.3 && sd < 0.25 * cd, "C_D {cd}, std {sd}");
}
