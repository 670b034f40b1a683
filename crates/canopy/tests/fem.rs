//! Verification of the structural model: patch tests, Hencky's membrane, wave speed, energy
//! conservation, subcycling, wrinkling and determinism.

use paradyn_canopy::fem::cable::CableMat;
use paradyn_canopy::geometry::FabricParams;
use paradyn_canopy::material::OrthotropicFabric;
use paradyn_canopy::mesh::{circular_membrane, rectangle, Mesh};
use paradyn_canopy::{
    CanopyMesh, CanopyParams, LineParams, Loads, PartMaterial, PartMaterials, SolverParams, State,
    StepInput, Structure,
};
use proptest::prelude::*;

fn fabric(f: &FabricParams, wrinkling: bool) -> PartMaterials {
    PartMaterials {
        parts: vec![(1, PartMaterial::fabric(f, wrinkling))],
    }
}

fn ortho() -> FabricParams {
    FabricParams {
        e2_pa: 2.0e8,
        g12_pa: Some(5.0e7),
        nu12: 0.25,
        damping_time_s: 0.0,
        ..FabricParams::default()
    }
}

fn rot(a: f64, b: f64, c: f64) -> [[f64; 3]; 3] {
    let (ca, sa, cb, sb, cc, sc) = (a.cos(), a.sin(), b.cos(), b.sin(), c.cos(), c.sin());
    let rz = [[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]];
    let ry = [[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]];
    let rx = [[1.0, 0.0, 0.0], [0.0, cc, -sc], [0.0, sc, cc]];
    mul(mul(rz, ry), rx)
}

fn mul(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// State with x = R (F X) + t.
fn deformed(m: &Mesh, f: [[f64; 3]; 3], r: [[f64; 3]; 3], t: [f64; 3]) -> State {
    let mut s = State::at_rest(&m.nodes);
    let g = mul(r, f);
    for i in 0..m.nodes.len() {
        let p = m.nodes.get(i);
        let q: Vec<f64> = (0..3)
            .map(|a| (0..3).map(|b| g[a][b] * p[b]).sum::<f64>() + t[a])
            .collect();
        s.x[i] = q[0];
        s.y[i] = q[1];
        s.z[i] = q[2];
    }
    s
}

fn warp(m: &Mesh, deg: f64) -> Vec<[f64; 3]> {
    let a = deg.to_radians();
    vec![[a.cos(), a.sin(), 0.0]; m.triangles.len()]
}

#[test]
fn patch_test_uniform_stretch_gives_uniform_exact_stress() {
    let m = rectangle(1.0, 0.8, 5, 4, 1);
    let f = ortho();
    let s = Structure::new(
        &m,
        &warp(&m, 30.0),
        &fabric(&f, true),
        &SolverParams::default(),
        None,
    )
    .unwrap();
    let fm = [[1.02, 0.015, 0.0], [0.005, 1.03, 0.0], [0.0, 0.0, 1.0]];
    let st = deformed(&m, fm, rot(0.4, -0.7, 1.1), [1.0, -2.0, 3.0]);
    // Expected: E = (F^T F - I) / 2 in the warp basis e1 = (cos 30, sin 30), e2 = (-sin, cos).
    let (c, sn) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let e1 = [c, sn];
    let e2 = [-sn, c];
    let fe = |e: [f64; 2]| {
        [
            fm[0][0] * e[0] + fm[0][1] * e[1],
            fm[1][0] * e[0] + fm[1][1] * e[1],
        ]
    };
    let (a1, a2) = (fe(e1), fe(e2));
    let d = |p: [f64; 2], q: [f64; 2]| p[0] * q[0] + p[1] * q[1];
    let (e11, e22, g12) = (0.5 * (d(a1, a1) - 1.0), 0.5 * (d(a2, a2) - 1.0), d(a1, a2));
    let mm = OrthotropicFabric::from_fabric(&f);
    let want = [
        mm.c11 * e11 + mm.c12 * e22,
        mm.c12 * e11 + mm.c22 * e22,
        mm.g12 * g12,
    ];
    assert!(want[0] > 0.0 && want[1] > 0.0);
    for (e, got) in s.membrane_stresses(&st).iter().enumerate() {
        for k in 0..3 {
            assert!(
                (got[k] - want[k]).abs() <= 1e-9 * want[0].abs(),
                "element {e} component {k}: {} vs {}",
                got[k],
                want[k]
            );
        }
    }
    // Interior nodes are in equilibrium; boundary nodes are not.
    let fr = s.nodal_forces(&st, &Loads::zeros(&s));
    let fmax = (0..fr.len())
        .map(|i| fr.x[i].hypot(fr.y[i]).hypot(fr.z[i]))
        .fold(0.0, f64::max);
    assert!(fmax > 1.0);
    for j in 1..4 {
        for i in 1..5 {
            let n = j * 6 + i;
            let mag = fr.x[n].hypot(fr.y[n]).hypot(fr.z[n]);
            assert!(mag < 1e-9 * fmax, "interior node {n}: {mag}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn rigid_motion_gives_zero_force(a in -3.2f64..3.2, b in -1.6f64..1.6, c in -3.2f64..3.2,
                                      t in prop::array::uniform3(-10.0f64..10.0)) {
        let m = rectangle(1.0, 0.7, 4, 3, 1);
        let s = Structure::new(&m, &warp(&m, 20.0), &fabric(&ortho(), true),
                               &SolverParams::default(), None).unwrap();
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let st = deformed(&m, id, rot(a, b, c), t);
        let fr = s.nodal_forces(&st, &Loads::zeros(&s));
        for i in 0..fr.len() {
            let mag = fr.x[i].hypot(fr.y[i]).hypot(fr.z[i]);
            // E t h ~ 1e3 N: round-off level only.
            prop_assert!(mag < 1e-7, "node {} force {}", i, mag);
        }
    }

    #[test]
    fn no_compressive_principal_stress(f11 in 0.9f64..1.1, f22 in 0.9f64..1.1,
                                        f12 in -0.08f64..0.08, f21 in -0.08f64..0.08) {
        let m = rectangle(1.0, 1.0, 2, 2, 1);
        let s = Structure::new(&m, &warp(&m, 10.0), &fabric(&ortho(), true),
                               &SolverParams::default(), None).unwrap();
        let fm = [[f11, f12, 0.0], [f21, f22, 0.0], [0.0, 0.0, 1.0]];
        let st = deformed(&m, fm, rot(0.3, 0.2, 0.1), [0.0; 3]);
        for sg in s.membrane_stresses(&st) {
            let mean = 0.5 * (sg[0] + sg[1]);
            let rad = (0.25 * (sg[0] - sg[1]).powi(2) + sg[2] * sg[2]).sqrt();
            prop_assert!(mean - rad >= -1e-6 * (mean + rad).abs().max(1.0),
                         "compressive principal stress {}", mean - rad);
        }
    }
}

#[test]
fn membrane_in_compression_carries_no_stress() {
    let m = rectangle(1.0, 1.0, 3, 3, 1);
    let s = Structure::new(
        &m,
        &warp(&m, 0.0),
        &fabric(&ortho(), true),
        &SolverParams::default(),
        None,
    )
    .unwrap();
    // Biaxial compression: slack.
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let st = deformed(
        &m,
        [[0.98, 0.0, 0.0], [0.0, 0.97, 0.0], [0.0, 0.0, 1.0]],
        id,
        [0.0; 3],
    );
    for sg in s.membrane_stresses(&st) {
        assert_eq!(sg, [0.0, 0.0, 0.0]);
    }
    let fr = s.nodal_forces(&st, &Loads::zeros(&s));
    assert!(fr.x.iter().chain(&fr.y).all(|&v| v == 0.0));
    // Compression across a tension: uniaxial tension only.
    let st = deformed(
        &m,
        [[1.01, 0.0, 0.0], [0.0, 0.97, 0.0], [0.0, 0.0, 1.0]],
        id,
        [0.0; 3],
    );
    for sg in s.membrane_stresses(&st) {
        assert!(sg[0] > 0.0);
        assert!(
            sg[1].abs() < 1e-9 * sg[0] && sg[2].abs() < 1e-9 * sg[0],
            "{sg:?}"
        );
    }
    // Without wrinkling the same state is in compression across.
    let s2 = Structure::new(
        &m,
        &warp(&m, 0.0),
        &fabric(&ortho(), false),
        &SolverParams::default(),
        None,
    )
    .unwrap();
    assert!(s2.membrane_stresses(&st)[0][1] < 0.0);
}

/// Hencky's solution of the clamped circular membrane under uniform pressure (Foppl-Hencky
/// membrane theory), `w0 = C(nu) a (p a / (E t))^(1/3)`, by shooting rather than with the
/// power series: with `N_r = (E t p^2 a^2 / 8)^(1/3) n(xi)`, `xi = r / a`, radial equilibrium
/// and compatibility give `n'' + 3 n' / xi + 1 / n^2 = 0`, `n'(0) = 0`, the clamped edge
/// (`u(a) = 0`) `n'(1) + (1 - nu) n(1) = 0`, and then `C = integral_0^1 xi / n dxi`. Returns
/// `(b0, C)` with `b0 = 2 n(0)`, the leading coefficient of Hencky's stress series.
fn hencky(nu: f64) -> (f64, f64) {
    // RK4 from xi0 (series start n = n0 - xi^2 / (8 n0^2)) to 1; the boundary residual and C.
    let shoot = |n0: f64| {
        let rhs = |xi: f64, y: [f64; 3]| [y[1], -3.0 * y[1] / xi - 1.0 / (y[0] * y[0]), xi / y[0]];
        let add =
            |y: [f64; 3], k: [f64; 3], s: f64| [y[0] + s * k[0], y[1] + s * k[1], y[2] + s * k[2]];
        let xi0 = 1e-4;
        let mut y = [
            n0 - xi0 * xi0 / (8.0 * n0 * n0),
            -xi0 / (4.0 * n0 * n0),
            xi0 * xi0 / (2.0 * n0),
        ];
        let steps = 4000;
        let h = (1.0 - xi0) / steps as f64;
        let mut xi = xi0;
        for _ in 0..steps {
            let k1 = rhs(xi, y);
            let k2 = rhs(xi + 0.5 * h, add(y, k1, 0.5 * h));
            let k3 = rhs(xi + 0.5 * h, add(y, k2, 0.5 * h));
            let k4 = rhs(xi + h, add(y, k3, h));
            for i in 0..3 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            xi += h;
        }
        (y[1] + (1.0 - nu) * y[0], y[2])
    };
    let (mut lo, mut hi) = (0.3, 3.0);
    assert!(shoot(lo).0 < 0.0 && shoot(hi).0 > 0.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if shoot(mid).0 < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo + hi, shoot(0.5 * (lo + hi)).1)
}

/// The shooting solution reproduces the corrected Hencky series (Chien 1948; Fichter 1997,
/// NASA TP-3658): `b0 = 1.724` at nu = 0.3 and `C = sum a_2n` with `a0 = 1 / b0`,
/// `a2 = 1 / (2 b0^4)`, `a4 = 5 / (9 b0^7)`, `a6 = 55 / (72 b0^10)`, `a8 = 7 / (6 b0^13)`,
/// `a10 = 205 / (108 b0^16)`: `C = 0.6535`. The 0.662 quoted in Timoshenko and
/// Woinowsky-Krieger comes from Hencky's 1915 series before Chien's correction; it is 1.3 %
/// high, which is the 1.0 % "error" the earlier version of the test below reported.
#[test]
fn hencky_constant_matches_the_corrected_series() {
    let (b0, c) = hencky(0.3);
    let series: f64 = [
        1.0 / b0,
        1.0 / (2.0 * b0.powi(4)),
        5.0 / (9.0 * b0.powi(7)),
        55.0 / (72.0 * b0.powi(10)),
        7.0 / (6.0 * b0.powi(13)),
        205.0 / (108.0 * b0.powi(16)),
    ]
    .iter()
    .sum();
    println!(
        "Hencky: b0 {b0:.5}, C {c:.5} (6-term series {series:.5}) at nu 0.3; C {:.5} at nu \
         0.45, {:.5} at nu 0.1",
        hencky(0.45).1,
        hencky(0.1).1
    );
    assert!((b0 - 1.724).abs() < 1e-3, "{b0}");
    // The series' remaining terms add about 1e-4.
    assert!(c - series > 0.0 && c - series < 5e-4, "{c} vs {series}");
}

/// Centre deflection of a clamped circular membrane of radius `a` (fabric `f`) under `p`,
/// relaxed with mass damping, against Hencky's solution for the fabric's Poisson ratio.
fn hencky_case(f: &FabricParams, a: f64, p: f64, rings: usize) -> (f64, f64) {
    let m = circular_membrane(a, rings, 1);
    let solver = SolverParams {
        mass_damping_per_s: 100.0,
        ..SolverParams::default()
    };
    let mut s = Structure::new(
        &m,
        &vec![[1.0, 0.0, 0.0]; m.triangles.len()],
        &fabric(f, true),
        &solver,
        None,
    )
    .unwrap();
    let rim0 = m.nodes.len() - 6 * rings;
    for i in rim0..m.nodes.len() {
        s.fix_node(i);
    }
    let mut st = State::at_rest(&m.nodes);
    let mut loads = Loads::zeros(&s);
    loads.pressure.iter_mut().for_each(|v| *v = p);
    let mut ws = s.workspace();
    let input = StepInput {
        dt: s.stable_dt(),
        ..Default::default()
    };
    let steps = (1.0 / input.dt) as usize;
    for _ in 0..steps {
        let r = s.step(&mut st, &loads, &input, &mut ws);
        assert!(r.non_finite_node.is_none());
    }
    let w0 = st.z[0];
    assert!(
        st.vz[0].abs() < 1e-3 * w0 / 1e-2,
        "not converged: vz {}",
        st.vz[0]
    );
    let et = f.e1_pa * f.thickness_m;
    (w0, a * hencky(f.nu12).1 * (p * a / et).powf(1.0 / 3.0))
}

/// With wrinkling on, for the default fabric (nu 0.3) and one with nu 0.45, whose constant
/// (C = 0.611) is 8 % under a fixed 0.662.
#[test]
fn hencky_pressurised_circular_membrane() {
    for nu in [0.3, 0.45] {
        let f = FabricParams {
            nu12: nu,
            damping_time_s: 0.0,
            ..FabricParams::default()
        };
        let (w0, hencky) = hencky_case(&f, 1.0, 150.0, 16);
        let err = (w0 / hencky - 1.0).abs();
        println!(
            "Hencky, nu = {nu}: w0 = {w0:.5} m, analytic {hencky:.5} m, error {:.2} %",
            err * 100.0
        );
        assert!(err < 0.01, "centre deflection {w0} vs Hencky {hencky}");
    }
}

fn line_mesh(n: usize, l: f64) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..=n {
        m.nodes.push([l * i as f64 / n as f64, 0.0, 0.0]);
    }
    for i in 0..n {
        m.segments.push([i as u32, i as u32 + 1]);
        m.segment_part.push(6);
    }
    m
}

fn line_mat(l: &LineParams) -> PartMaterials {
    PartMaterials {
        parts: vec![(
            6,
            PartMaterial::Cable(CableMat {
                ea: l.modulus_pa * l.area_m2,
                mass_per_length: l.density_kg_m3 * l.area_m2,
                damping: l.damping_n_s,
                table: l.tension_table.clone(),
            }),
        )],
    }
}

#[test]
fn line_wave_speed_matches_sqrt_e_over_rho() {
    let lp = LineParams {
        damping_n_s: 0.0,
        ..LineParams::default()
    };
    let (n, l) = (100, 10.0);
    let m = line_mesh(n, l);
    let mut s = Structure::new(&m, &[], &line_mat(&lp), &SolverParams::default(), None).unwrap();
    s.fix_node(0);
    s.fix_node(n);
    let (eps0, amp) = (1e-3, 1e-5);
    let mut st = State::at_rest(&m.nodes);
    for i in 0..=n {
        let x = m.nodes.x[i];
        st.x[i] = (1.0 + eps0) * x + amp * (std::f64::consts::PI * x / l).sin();
    }
    let mut ws = s.workspace();
    let loads = Loads::zeros(&s);
    let input = StepInput {
        dt: s.stable_dt(),
        ..Default::default()
    };
    s.start(&mut st, &loads, &input, &mut ws);
    let mid = n / 2;
    let u = |st: &State| st.x[mid] - (1.0 + eps0) * m.nodes.x[mid];
    let (mut prev, mut t) = (u(&st), 0.0);
    let t0 = loop {
        s.step(&mut st, &loads, &input, &mut ws);
        t += input.dt;
        let cur = u(&st);
        if cur <= 0.0 {
            break t - input.dt * cur / (cur - prev);
        }
        prev = cur;
        assert!(t < 0.01, "no zero crossing: u = {cur}");
    };
    let c = l / (2.0 * t0);
    let c0 = lp.wave_speed_mps();
    println!("line wave speed {c:.1} m/s vs sqrt(E/rho) {c0:.1} m/s");
    assert!((c / c0 - 1.0).abs() < 0.01, "{c} vs {c0}");
    // The discrete scheme is far better than the 1 % asked for.
    assert!((c / c0 - 1.0).abs() < 2e-3, "{c} vs {c0}");
}

#[test]
fn compressed_line_carries_no_force() {
    let lp = LineParams::default();
    let m = line_mesh(4, 1.0);
    let s = Structure::new(&m, &[], &line_mat(&lp), &SolverParams::default(), None).unwrap();
    let mut st = State::at_rest(&m.nodes);
    st.x.iter_mut().for_each(|x| *x *= 0.9);
    let f = s.nodal_forces(&st, &Loads::zeros(&s));
    assert!(f.x.iter().all(|&v| v == 0.0));
    assert_eq!(s.strain_energy(&st), 0.0);
    st.x.iter_mut().for_each(|x| *x *= 1.01 / 0.9);
    let f = s.nodal_forces(&st, &Loads::zeros(&s));
    assert!((f.x[0] - lp.modulus_pa * lp.area_m2 * 0.01).abs() < 1e-3);
}

#[test]
fn undamped_free_vibration_conserves_energy() {
    let f = FabricParams {
        damping_time_s: 0.0,
        ..FabricParams::default()
    };
    let m = rectangle(1.0, 1.0, 8, 8, 1);
    let mut s = Structure::new(
        &m,
        &warp(&m, 0.0),
        &fabric(&f, true),
        &SolverParams::default(),
        None,
    )
    .unwrap();
    let mut st = State::at_rest(&m.nodes);
    for i in 0..m.nodes.len() {
        let (x, y) = (m.nodes.x[i], m.nodes.y[i]);
        if x == 0.0 || y == 0.0 || x == 1.0 || y == 1.0 {
            s.fix_node(i);
        } else {
            st.vz[i] = 0.5 * (std::f64::consts::PI * x).sin() * (std::f64::consts::PI * y).sin();
        }
        st.x[i] *= 1.02;
        st.y[i] *= 1.02;
    }
    let mut ws = s.workspace();
    let loads = Loads::zeros(&s);
    let input = StepInput {
        dt: s.stable_dt(),
        ..Default::default()
    };
    let mut energies = Vec::new();
    for _ in 0..1000 {
        let r = s.step(&mut st, &loads, &input, &mut ws);
        energies.push(r.kinetic_energy_j + r.strain_energy_j);
    }
    let e0 = energies[0];
    let dev = energies
        .iter()
        .map(|e| (e / e0 - 1.0).abs())
        .fold(0.0, f64::max);
    println!("energy deviation over 1000 steps: {:.3e}", dev);
    assert!(dev < 0.005, "energy drifts by {dev}");
}

/// A square membrane held by four stiff lines from its corners to a fixed confluence point,
/// pushed by pressure: run with and without subcycling.
fn parachute_model(subcycle: bool) -> (Structure, Mesh, u32) {
    let mut m = rectangle(1.0, 1.0, 8, 8, 1);
    let o = m.nodes.push([0.5, 0.5, -1.0]);
    let corners = [0u32, 8, 80, 72];
    for &c in &corners {
        let p = m.nodes.get(c as usize);
        let mut prev = c;
        for k in 1..=10 {
            let node = if k == 10 {
                o
            } else {
                let u = k as f64 / 10.0;
                m.nodes.push([
                    p[0] + u * (0.5 - p[0]),
                    p[1] + u * (0.5 - p[1]),
                    p[2] + u * (-1.0 - p[2]),
                ])
            };
            m.segments.push([prev, node]);
            m.segment_part.push(6);
            prev = node;
        }
    }
    let mut mats = fabric(&FabricParams::default(), true);
    mats.parts.extend(line_mat(&LineParams::default()).parts);
    let solver = SolverParams {
        subcycle_lines: subcycle,
        ..SolverParams::default()
    };
    let w = warp(&m, 0.0);
    let s = Structure::new(&m, &w, &mats, &solver, Some(o)).unwrap();
    (s, m, o)
}

#[test]
fn subcycled_and_plain_lines_agree() {
    let t_end = 0.1;
    let mut results = Vec::new();
    for sub in [true, false] {
        let (s, m, o) = parachute_model(sub);
        if sub {
            assert_eq!(s.fast_segments(), 40);
        } else {
            assert_eq!(s.fast_segments(), 0);
        }
        let mut st = State::at_rest(&m.nodes);
        let mut loads = Loads::zeros(&s);
        loads.pressure.iter_mut().for_each(|v| *v = 50.0);
        let mut ws = s.workspace();
        let steps = (t_end / s.stable_dt()).ceil() as usize;
        let input = StepInput {
            dt: t_end / steps as f64,
            gravity: [0.0, 0.0, 0.0],
            attachment: Some((m.nodes.get(o as usize), [0.0; 3])),
        };
        let mut last = None;
        for _ in 0..steps {
            let r = s.step(&mut st, &loads, &input, &mut ws);
            assert!(r.non_finite_node.is_none() && !r.dt_exceeded);
            last = Some(r);
        }
        let last = last.unwrap();
        println!("subcycle {sub}: {steps} steps, {last:?}");
        // The lines hold the pressure load: the pull on O is of the order of p A = 50 N.
        assert!(last.attachment_force_n[2] > 10.0 && last.attachment_force_n[2] < 100.0);
        assert!(last.max_membrane_stress_pa > 0.0);
        results.push((st, m));
    }
    let (a, m) = &results[0];
    let (b, _) = &results[1];
    let mut dmax: f64 = 0.0;
    let mut diff: f64 = 0.0;
    for i in 0..m.nodes.len() {
        let d0 = (a.x[i] - m.nodes.x[i])
            .hypot(a.y[i] - m.nodes.y[i])
            .hypot(a.z[i] - m.nodes.z[i]);
        dmax = dmax.max(d0);
        diff = diff.max(
            (a.x[i] - b.x[i])
                .hypot(a.y[i] - b.y[i])
                .hypot(a.z[i] - b.z[i]),
        );
    }
    println!("max displacement {dmax:.4e} m, max difference {diff:.4e} m");
    assert!(dmax > 1e-3);
    assert!(
        diff < 0.01 * dmax,
        "subcycled vs plain differ by {diff} (displacement {dmax})"
    );
}

#[test]
fn default_dgb_steps_are_finite_and_thread_count_independent() {
    let c = CanopyParams::default();
    let l = LineParams::default();
    let cm = CanopyMesh::generate(&c, &l);
    let s = Structure::dgb(&cm, &c, &l).unwrap();
    let mass = s.total_mass();
    let want = c.canopy_mass_kg() + l.lines_mass_kg(&c);
    assert!((mass / want - 1.0).abs() < 1e-3, "{mass} vs {want}");
    assert_eq!(s.fast_segments(), 24 * 78);
    println!(
        "DGB: stable dt {:.3e} s, line dt {:.3e} s",
        s.stable_dt(),
        s.fast_dt()
    );
    assert!(s.stable_dt() > 5.0 * s.fast_dt());
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut st = State::at_rest(&cm.inflated);
            let mut loads = Loads::zeros(&s);
            loads.pressure.iter_mut().for_each(|v| *v = 100.0);
            let mut ws = s.workspace();
            let input = StepInput {
                dt: s.stable_dt(),
                gravity: [0.0, 0.0, -9.81],
                attachment: Some(([0.0; 3], [0.0; 3])),
            };
            let mut r = None;
            for _ in 0..10 {
                r = Some(s.step(&mut st, &loads, &input, &mut ws));
            }
            (st, r.unwrap())
        })
    };
    let (a, ra) = run(1);
    let (b, _) = run(2);
    assert!(ra.non_finite_node.is_none());
    assert!(ra.substeps as f64 >= s.stable_dt() / s.fast_dt());
    assert_eq!(a, b, "results depend on the thread count");
    // Volume and projected area of the design shape are of the expected size.
    let st0 = State::at_rest(&cm.inflated);
    let area = s.projected_area(&st0, [0.0, 0.0, 1.0]);
    let r = c.inflated_radius_m();
    assert!(
        area > 0.95 * std::f64::consts::PI * r * r && area < 1.15 * std::f64::consts::PI * r * r,
        "{area}"
    );
    let vol = s.enclosed_volume(
        &st0,
        &cm.closure_triangles(),
        cm.skirt_centroid(&cm.inflated),
    );
    println!("design shape: projected area {area:.2} m^2, volume {vol:.2} m^3, {ra:?}");
    assert!(vol > 0.0 && vol < 4.0 / 3.0 * std::f64::consts::PI * r.powi(3));
}

/// The default DGB, held at O, under a uniform 100 Pa overpressure with mass damping: the pull
/// of the lines on O approaches the net pressure force along the axis.
#[test]
fn pressurised_dgb_pull_balances_pressure_force() {
    let mut c = CanopyParams::default();
    c.solver.mass_damping_per_s = 60.0;
    let l = LineParams::default();
    let cm = CanopyMesh::generate(&c, &l);
    let s = Structure::dgb(&cm, &c, &l).unwrap();
    let mut st = State::at_rest(&cm.inflated);
    let mut loads = Loads::zeros(&s);
    let p = 100.0;
    loads.pressure.iter_mut().for_each(|v| *v = p);
    let mut ws = s.workspace();
    let input = StepInput {
        dt: s.stable_dt(),
        gravity: [0.0; 3],
        attachment: Some(([0.0; 3], [0.0; 3])),
    };
    s.start(&mut st, &loads, &input, &mut ws);
    let steps = (0.4 / input.dt) as usize;
    let mut r = None;
    for k in 0..steps {
        let rep = s.step(&mut st, &loads, &input, &mut ws);
        assert!(rep.non_finite_node.is_none(), "step {k}");
        if k % 500 == 0 {
            println!(
                "{k}: pull {:?} KE {:.3e}",
                rep.attachment_force_n, rep.kinetic_energy_j
            );
        }
        r = Some(rep);
    }
    let r = r.unwrap();
    // Net pressure force: sum of p (d1 x d2) / 2 over the current triangles.
    let mut fz = 0.0;
    let f = s.nodal_forces(&st, &loads);
    let f0 = s.nodal_forces(&st, &Loads::zeros(&s));
    for i in 0..f.len() {
        fz += f.z[i] - f0.z[i];
    }
    let area = s.projected_area(&st, [0.0, 0.0, 1.0]);
    println!(
        "pull {:?}, pressure force {fz:.1} N, projected area {area:.2} m^2, {r:?}",
        r.attachment_force_n
    );
    assert!(fz > 0.5 * p * area && fz < 1.2 * p * area);
    assert!((r.attachment_force_n[2] / fz - 1.0).abs() < 0.1);
}

#[test]
fn mass_scaling_is_explicit_and_reported() {
    let c = CanopyParams::default();
    let l = LineParams::default();
    let cm = CanopyMesh::generate(&c, &l);
    let plain = Structure::dgb(&cm, &c, &l).unwrap();
    assert_eq!(plain.added_mass(), 0.0);
    let mut cs = c.clone();
    cs.solver.mass_scaling_dt_s = Some(2.5e-5);
    let scaled = Structure::dgb(&cm, &cs, &l).unwrap();
    // Lines (9.4e-6 s) are scaled up to the target; the membranes (1.3e-4 s) are untouched.
    assert!(scaled.added_mass() > 0.0);
    let d = scaled.total_mass() - plain.total_mass();
    assert!((d / scaled.added_mass() - 1.0).abs() < 1e-9);
    assert!(scaled.fast_dt() >= 0.9 * 2.5e-5 * (1.0 - 1e-9));
    assert_eq!(scaled.stable_dt(), plain.stable_dt());
    println!(
        "mass scaling to 2.5e-5 s adds {:.3} kg",
        scaled.added_mass()
    );
}

/// The folded cone (Fig. 4a) carries no compression and next to no tension at the start, and
/// opens under pressure.
///
/// No edge of the folded shape is longer than constructed (`mesh.rs`), and with the old
/// stress-only slack test it stored nothing (< 1e-9 J). With the mixed criterion (slack only
/// when no direction is stretched) the constant-strain triangles squashed up to 6:1 round the
/// hoop near the vent are stretched slightly along the meridian: their hoop chord sags less
/// than in the flat disk, `(r - r_f) (1 - cos(dth / 2)) / ds`, up to 0.9 %. They are wrinkled
/// (none is taut) and store about 1 J in all, 5e-5 of the canopy's kinetic energy at line
/// stretch: the vent ring gives about a millimetre at the first steps.
#[test]
fn folded_canopy_starts_stress_free_and_opens_under_pressure() {
    let c = CanopyParams::default();
    let l = LineParams::default();
    let cm = CanopyMesh::generate(&c, &l);
    let s = Structure::dgb(&cm, &c, &l).unwrap();
    let mut st = State::at_rest(&cm.folded);
    let (states, _) = s.wrinkle_field(&st);
    assert!(states.iter().all(|&k| k != 0), "a folded triangle is taut");
    let w = s.strain_energy(&st);
    let ke = 0.5 * c.canopy_mass_kg() * 30.0f64.powi(2);
    println!(
        "folded shape stores {w:.3} J ({:.1e} of the kinetic energy at 30 m/s)",
        w / ke
    );
    assert!(w < 1e-3 * ke, "folded shape stores {w} J");
    let mut loads = Loads::zeros(&s);
    loads.pressure.iter_mut().for_each(|v| *v = 200.0);
    let mut ws = s.workspace();
    let input = StepInput {
        dt: s.stable_dt(),
        gravity: [0.0, 0.0, -9.81],
        attachment: Some(([0.0; 3], [0.0; 3])),
    };
    s.start(&mut st, &loads, &input, &mut ws);
    let a0 = s.projected_area(&st, [0.0, 0.0, 1.0]);
    for _ in 0..150 {
        let r = s.step(&mut st, &loads, &input, &mut ws);
        assert!(r.non_finite_node.is_none());
    }
    let a1 = s.projected_area(&st, [0.0, 0.0, 1.0]);
    println!("folded: projected area {a0:.3} -> {a1:.3} m^2");
    assert!(a1 > 1.1 * a0);
}
