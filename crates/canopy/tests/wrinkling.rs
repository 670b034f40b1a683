//! Verification of the tension-field (wrinkling) fabric law against elastic and tension-field
//! solutions the code does not use: strips in uniaxial tension along the warp, the fill and the
//! bias, a wrinkled shear panel, slack under biaxial compression, a pressurised closed sphere,
//! and the continuity of the stress across the state boundaries (proptest).
//!
//! Every check runs with wrinkling on, the default of every canopy run.

use paradyn_canopy::fem::membrane::{membrane_force, tri_ref, MembraneMat};
use paradyn_canopy::geometry::FabricParams;
use paradyn_canopy::material::wrinkling::{relaxed_stress, SLACK, TAUT, WRINKLED};
use paradyn_canopy::material::OrthotropicFabric;
use paradyn_canopy::mesh::{icosphere, rectangle, Mesh};
use paradyn_canopy::{
    Loads, PartMaterial, PartMaterials, SolverParams, State, StepInput, Structure,
};
use proptest::prelude::*;

fn fabric(f: &FabricParams) -> PartMaterials {
    PartMaterials {
        parts: vec![(1, PartMaterial::fabric(f, true))],
    }
}

/// The orthotropic fabric of the issue: E1 = 4e8, E2 = 2e8, G12 = 5e7 Pa, nu12 = 0.25.
fn ortho() -> FabricParams {
    FabricParams {
        e1_pa: 4.0e8,
        e2_pa: 2.0e8,
        g12_pa: Some(5.0e7),
        nu12: 0.25,
        damping_time_s: 0.0,
        ..FabricParams::default()
    }
}

fn warp(m: &Mesh, deg: f64) -> Vec<[f64; 3]> {
    let a = deg.to_radians();
    vec![[a.cos(), a.sin(), 0.0]; m.triangles.len()]
}

/// Green-Lagrange strain `[E11, E22, 2 E12]` (warp/fill basis) of the uniaxial stress
/// `sigma n n^T` with `n` at `th` from the warp, from the compliance form of eq. 22 as
/// `FabricParams` documents it (independent of the code's stiffness form).
fn uniaxial_strain(f: &FabricParams, sigma: f64, th: f64) -> [f64; 3] {
    let (c, s) = (th.cos(), th.sin());
    let (s11, s22, s12) = (sigma * c * c, sigma * s * s, sigma * s * c);
    [
        (s11 - f.nu12 * s22) / f.e1_pa,
        s22 / f.e2_pa - f.nu12 * s11 / f.e1_pa,
        s12 / f.g12() + f.shear_alpha_per_pa3 * s12.powi(3),
    ]
}

/// Strain along `th` (from the warp) of a strain `[E11, E22, 2 E12]`.
fn strain_along(e: [f64; 3], th: f64) -> f64 {
    let (c, s) = (th.cos(), th.sin());
    c * c * e[0] + s * s * e[1] + s * c * e[2]
}

/// What a relaxed strip did.
struct Strip {
    /// Green strain along x on the middle half at the end (1 s) and at 0.5 s.
    e_end: f64,
    e_half: f64,
    /// The exact strain.
    want: f64,
    /// Velocity norms: largest, at 0.5 s, at the end, m/s.
    v_peak: f64,
    v_half: f64,
    v_end: f64,
}

/// A strip `L x W` along x in uniaxial dead-load tension `p` (nominal stress, Pa) on both
/// ends, with the warp at `warp_deg` from x, relaxed with mass damping: node (0, 0) is held,
/// node (L, 0) slides along x (so the x-fibre through them stays on the load line), nothing
/// else is held, so the exact answer is a uniform uniaxial stress state.
fn strip(f: &FabricParams, warp_deg: f64, p: f64) -> Strip {
    let (l, w, nx, ny) = (1.0, 0.1, 20, 2);
    let m = rectangle(l, w, nx, ny, 1);
    let solver = SolverParams {
        mass_damping_per_s: 100.0,
        ..SolverParams::default()
    };
    let mut s = Structure::new(&m, &warp(&m, warp_deg), &fabric(f), &solver, None).unwrap();
    s.fix_node(0);
    let slider = nx;
    let mut st = State::at_rest(&m.nodes);
    let mut loads = Loads::zeros(&s);
    for j in 0..=ny {
        let share = if j == 0 || j == ny { 0.5 } else { 1.0 };
        let fj = p * f.thickness_m * w / ny as f64 * share;
        loads.fx[j * (nx + 1)] -= fj;
        loads.fx[j * (nx + 1) + nx] += fj;
    }
    let mut ws = s.workspace();
    let input = StepInput {
        dt: s.stable_dt(),
        ..Default::default()
    };
    let vnorm = |st: &State| {
        (0..st.len())
            .map(|i| st.vx[i].powi(2) + st.vy[i].powi(2) + st.vz[i].powi(2))
            .sum::<f64>()
            .sqrt()
    };
    // Green strain of the x-fibre y = 0 over the middle half, and its stretch.
    let (a, b) = (nx / 4, 3 * nx / 4);
    let strain = |st: &State| {
        let len = (st.x[b] - st.x[a]).hypot(st.y[b] - st.y[a]);
        let lam = len / (m.nodes.x[b] - m.nodes.x[a]);
        (0.5 * (lam * lam - 1.0), lam)
    };
    let steps = (1.0 / input.dt).ceil() as usize;
    let (mut v_peak, mut v_half, mut e_half) = (0.0f64, 0.0, 0.0);
    for k in 0..steps {
        let r = s.step(&mut st, &loads, &input, &mut ws);
        assert!(r.non_finite_node.is_none());
        st.y[slider] = 0.0;
        st.vy[slider] = 0.0;
        v_peak = v_peak.max(vnorm(&st));
        if k == steps / 2 {
            v_half = vnorm(&st);
            e_half = strain(&st).0;
        }
    }
    let (e_end, lam) = strain(&st);
    // Exact: S = sigma e_x e_x with F e_x along the load, so the nominal stress is sigma lam.
    let th = -warp_deg.to_radians();
    Strip {
        e_end,
        e_half,
        want: strain_along(uniaxial_strain(f, p / lam, th), th),
        v_peak,
        v_half,
        v_end: vnorm(&st),
    }
}

/// Settled, not creeping: the motion has died out under the mass damping (the old tension
/// field crept at about 1e-3 of the peak velocity) and the strain no longer moves.
fn assert_settled(name: &str, r: &Strip) {
    assert!(
        r.v_half < 1e-6 * r.v_peak && r.v_end < 1e-6 * r.v_peak,
        "{name}: |v| {} at 0.5 s, {} at 1 s, peak {}",
        r.v_half,
        r.v_end,
        r.v_peak
    );
    assert!(
        (r.e_end / r.e_half - 1.0).abs() < 1e-6,
        "{name}: strain {} at 0.5 s, {} at 1 s",
        r.e_half,
        r.e_end
    );
}

/// `1 / E_th = c^4 / E1 + (1 / G12 - 2 nu12 / E1) s^2 c^2 + s^4 / E2`.
fn uniaxial_modulus(f: &FabricParams, th: f64) -> f64 {
    let (c, s) = (th.cos(), th.sin());
    1.0 / (c.powi(4) / f.e1_pa
        + (1.0 / f.g12() - 2.0 * f.nu12 / f.e1_pa) * s * s * c * c
        + s.powi(4) / f.e2_pa)
}

fn check_strip(name: &str, f: &FabricParams, warp_deg: f64) {
    let p = 1.0e6;
    let r = strip(f, warp_deg, p);
    let small = p / uniaxial_modulus(f, warp_deg.to_radians());
    let err = r.e_end / r.want - 1.0;
    println!(
        "strip along the {name}: strain {:.6e}, exact {:.6e} ({:+.5} %), sigma/E_th {small:.6e}; \
         |v| peak {:.3e}, {:.3e} at 0.5 s, {:.3e} at 1 s; strain change 0.5 -> 1 s {:.2e}",
        r.e_end,
        r.want,
        100.0 * err,
        r.v_peak,
        r.v_half,
        r.v_end,
        r.e_end / r.e_half - 1.0
    );
    assert!(err.abs() < 0.01, "{name}: strain {} vs {}", r.e_end, r.want);
    assert_settled(name, &r);
    // And within 1 % of the small-strain sigma / E_th (it is below by about the strain).
    assert!(
        (r.e_end / small - 1.0).abs() < 0.01,
        "{name}: {} vs {small}",
        r.e_end
    );
}

#[test]
fn strip_in_uniaxial_tension_along_the_warp_settles_at_the_elastic_strain() {
    check_strip("warp", &ortho(), 0.0);
}

#[test]
fn strip_in_uniaxial_tension_along_the_fill_settles_at_the_elastic_strain() {
    check_strip("fill", &ortho(), 90.0);
}

#[test]
fn strip_in_uniaxial_tension_on_the_bias_settles_at_the_elastic_strain() {
    check_strip("bias", &ortho(), 45.0);
}

/// The same on the bias with the paper's nonlinear shear (1.5 times the linear shear strain
/// at 1 MPa): the wrinkled solve carries `alpha` (the small-strain comparison does not apply).
#[test]
fn strip_on_the_bias_with_nonlinear_shear_settles_at_the_elastic_strain() {
    let f = FabricParams {
        shear_alpha_per_pa3: 4e-20,
        ..ortho()
    };
    let r = strip(&f, 45.0, 1.0e6);
    let lin = strip(&ortho(), 45.0, 1.0e6).e_end;
    println!(
        "bias strip, nonlinear shear: strain {:.6e}, exact {:.6e} ({:+.5} %), linear shear \
         {lin:.6e}; |v| peak {:.3e}, end {:.3e}",
        r.e_end,
        r.want,
        100.0 * (r.e_end / r.want - 1.0),
        r.v_peak,
        r.v_end
    );
    assert!((r.e_end / r.want - 1.0).abs() < 0.01);
    assert!(r.e_end > 1.2 * lin);
    assert_settled("bias, nonlinear shear", &r);
}

/// A long panel, its lower edge fixed and its upper edge moved by `gamma H` along x: the
/// interior is a tension field at 45 deg with `sigma = E gamma / 2` and the shear force per
/// length `N_xy = sigma t / 2 = E t gamma / 4` (Wagner, Mansfield), against `G t gamma` taut.
/// (The exact large-strain field for `gamma = 0.01`: the tension along 45.14 deg in the
/// reference, 44.86 deg in the current configuration, and `N_xy` 1.5 % above `E t gamma / 4`.)
#[test]
fn sheared_panel_wrinkles_at_45_deg_with_the_tension_field_shear_force() {
    let f = FabricParams {
        damping_time_s: 0.0,
        ..FabricParams::default()
    };
    // 6:1, so that the middle third is clear of the free ends' unloaded and corner zones.
    let (l, h, nx, ny) = (3.0, 0.5, 48, 8);
    let gamma = 0.01;
    let m = rectangle(l, h, nx, ny, 1);
    let solver = SolverParams {
        mass_damping_per_s: 200.0,
        ..SolverParams::default()
    };
    let mut s = Structure::new(&m, &warp(&m, 0.0), &fabric(&f), &solver, None).unwrap();
    let mut st = State::at_rest(&m.nodes);
    for i in 0..m.nodes.len() {
        st.x[i] += gamma * m.nodes.y[i];
        let y = m.nodes.y[i];
        if y == 0.0 || y == h {
            s.fix_node(i);
        }
    }
    let loads = Loads::zeros(&s);
    let mut ws = s.workspace();
    let input = StepInput {
        dt: s.stable_dt(),
        ..Default::default()
    };
    for _ in 0..(0.5 / input.dt) as usize {
        let r = s.step(&mut st, &loads, &input, &mut ws);
        assert!(r.non_finite_node.is_none());
    }
    // Shear force on the middle third of the sheared edge.
    let fr = s.nodal_forces(&st, &loads);
    let dx = l / nx as f64;
    let top = ny * (nx + 1);
    let (mut fx, mut len) = (0.0, 0.0);
    for i in nx / 3..=2 * nx / 3 {
        fx -= fr.x[top + i];
        len += dx;
    }
    let nxy = fx / len;
    let tft = f.e1_pa * f.thickness_m * gamma / 4.0;
    let taut = f.g12() * f.thickness_m * gamma;
    // Wrinkle directions of the interior elements (away from the free ends).
    let (states, dirs) = s.wrinkle_field(&st);
    let mut angles = Vec::new();
    for (e, t) in m.triangles.iter().enumerate() {
        let xc: f64 = t.iter().map(|&v| m.nodes.x[v as usize]).sum::<f64>() / 3.0;
        if (1.0..=2.0).contains(&xc) {
            assert_eq!(states[e], WRINKLED, "element {e} at x = {xc}");
            let d = dirs[e];
            let a = d[1].atan2(d[0]).to_degrees();
            angles.push(if a < 0.0 { a + 180.0 } else { a });
        }
    }
    let (amin, amax) = angles
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    println!(
        "shear panel: N_xy {nxy:.3} N/m, tension field {tft:.3} N/m ({:+.2} %), taut {taut:.3} \
         N/m; wrinkle angle {amin:.3}..{amax:.3} deg",
        100.0 * (nxy / tft - 1.0)
    );
    assert!((nxy / tft - 1.0).abs() < 0.05, "{nxy} vs {tft}");
    assert!(amin > 45.0 * 0.95 && amax < 45.0 * 1.05);
}

#[test]
fn biaxial_compression_is_slack_with_zero_stress_and_energy() {
    let f = ortho();
    let m = rectangle(1.0, 1.0, 3, 3, 1);
    let s = Structure::new(
        &m,
        &warp(&m, 30.0),
        &fabric(&f),
        &SolverParams::default(),
        None,
    )
    .unwrap();
    let mut st = State::at_rest(&m.nodes);
    for i in 0..m.nodes.len() {
        let (x, y) = (m.nodes.x[i], m.nodes.y[i]);
        st.x[i] = 0.97 * x + 0.01 * y;
        st.y[i] = 0.005 * x + 0.98 * y;
    }
    assert_eq!(s.strain_energy(&st), 0.0);
    assert!(s.membrane_stresses(&st).iter().all(|s| *s == [0.0; 3]));
    let fr = s.nodal_forces(&st, &Loads::zeros(&s));
    assert!(fr.x.iter().chain(&fr.y).chain(&fr.z).all(|&v| v == 0.0));
    let (states, dirs) = s.wrinkle_field(&st);
    assert!(states.iter().all(|&v| v == SLACK));
    assert!(dirs.iter().all(|d| *d == [0.0; 3]));
    // Just off the boundary the stress is small: slack is reached continuously.
    let mm = OrthotropicFabric::from_fabric(&f);
    let r = relaxed_stress([1e-9, -0.02, 0.0], &mm);
    assert_eq!(r.state, WRINKLED);
    assert!((r.s[0] - f.e1_pa * 1e-9).abs() < 1e-6 * f.e1_pa * 1e-9);
}

/// A closed sphere under internal pressure: thin-shell theory gives the equal-biaxial
/// membrane force `N = p r / 2` on the current radius; with the St Venant-Kirchhoff fabric
/// (isotropic, the default) `S t = p lam R / 2`, `S = E (lam^2 - 1) / (2 (1 - nu))`. `R` is
/// the faceted sphere's `3 V / A` (the radius at which a uniform stretch balances the
/// pressure on the flat facets); it is 0.3 % under the node radius for this mesh.
#[test]
fn pressurised_sphere_matches_thin_shell_theory() {
    let f = FabricParams {
        damping_time_s: 0.0,
        ..FabricParams::default()
    };
    let (r0, p) = (1.0, 500.0);
    let m = icosphere(r0, 3);
    let w: Vec<[f64; 3]> = m
        .triangles
        .iter()
        .map(|t| {
            let c = m.nodes.get(t[0] as usize);
            // Any tangent direction will do for an isotropic fabric.
            if c[2].abs() < 0.9 * r0 {
                [-c[1], c[0], 0.0]
            } else {
                [1.0, 0.0, 0.0]
            }
        })
        .collect();
    let solver = SolverParams {
        mass_damping_per_s: 300.0,
        ..SolverParams::default()
    };
    let s = Structure::new(&m, &w, &fabric(&f), &solver, None).unwrap();
    let mut st = State::at_rest(&m.nodes);
    let mut loads = Loads::zeros(&s);
    loads.pressure.iter_mut().for_each(|v| *v = p);
    let mut ws = s.workspace();
    let input = StepInput {
        dt: s.stable_dt(),
        ..Default::default()
    };
    let mut rep = None;
    for _ in 0..(0.2 / input.dt) as usize {
        rep = Some(s.step(&mut st, &loads, &input, &mut ws));
    }
    let rep = rep.unwrap();
    assert_eq!(rep.wrinkled + rep.slack, 0, "{rep:?}");
    let n = m.nodes.len();
    let rmean = (0..n)
        .map(|i| (st.x[i].powi(2) + st.y[i].powi(2) + st.z[i].powi(2)).sqrt())
        .sum::<f64>()
        / n as f64;
    // Faceted reference: R = 3 V0 / A0.
    let (mut v0, mut a0) = (0.0, 0.0);
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| m.nodes.get(i as usize));
        let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let ac = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let cr = [
            ab[1] * ac[2] - ab[2] * ac[1],
            ab[2] * ac[0] - ab[0] * ac[2],
            ab[0] * ac[1] - ab[1] * ac[0],
        ];
        a0 += 0.5 * (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
        v0 += (a[0] * cr[0] + a[1] * cr[1] + a[2] * cr[2]) / 6.0;
    }
    let r_eff = 3.0 * v0 / a0;
    // Solve E t (lam^2 - 1) / (2 (1 - nu)) = p lam R / 2 for lam (a quadratic).
    let k = f.e1_pa * f.thickness_m / (1.0 - f.nu12);
    let b = p * r_eff / k;
    let lam = 0.5 * (b + (b * b + 4.0).sqrt());
    let (dr, want) = (rmean - r0, (lam - 1.0) * r0);
    println!(
        "sphere: radius change {dr:.6e} m, thin-shell theory {want:.6e} m ({:+.3} %); with the \
         node radius instead of 3V/A {:.6e} m; R_eff / r0 = {:.5}",
        100.0 * (dr / want - 1.0),
        {
            let b = p * r0 / k;
            (0.5 * (b + (b * b + 4.0).sqrt()) - 1.0) * r0
        },
        r_eff / r0
    );
    assert!((dr / want - 1.0).abs() < 0.01, "{dr} vs {want}");
}

fn stress_norm(s: [f64; 3]) -> f64 {
    (s[0] * s[0] + s[1] * s[1] + 2.0 * s[2] * s[2]).sqrt()
}

fn strain_norm(e: [f64; 3]) -> f64 {
    (e[0] * e[0] + e[1] * e[1] + 0.5 * e[2] * e[2]).sqrt()
}

/// The fabric's largest modulus in the tensor norm: the Lipschitz constant of the law.
fn max_modulus(m: &OrthotropicFabric) -> f64 {
    let (a, b, c) = (m.c11, m.c22, m.c12);
    let l = 0.5 * (a + b) + (0.25 * (a - b) * (a - b) + c * c).sqrt();
    l.max(2.0 * m.g12)
}

fn materials() -> [FabricParams; 4] {
    [
        FabricParams::default(),
        ortho(),
        FabricParams {
            g12_pa: Some(5.0e6),
            ..ortho()
        },
        FabricParams {
            shear_alpha_per_pa3: 2e-20,
            ..ortho()
        },
    ]
}

fn along(th: f64) -> ([f64; 3], [f64; 3]) {
    let (c, s) = (th.cos(), th.sin());
    // n n^T and m m^T as [E11, E22, 2 E12].
    ([c * c, s * s, 2.0 * s * c], [s * s, c * c, -2.0 * s * c])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Across the taut/wrinkled boundary (the smaller principal stress crossing zero) the
    /// stress has no jump: it is Lipschitz with the largest modulus, as the gap goes to 0.
    #[test]
    fn stress_is_continuous_across_the_taut_wrinkled_boundary(
        k in 0usize..4, th in 0.0f64..std::f64::consts::PI, sig in 1e5f64..1e7,
        r in prop::array::uniform3(-0.1f64..0.1), gap in prop::sample::select(vec![1e-4, 1e-6, 1e-8]),
    ) {
        let f = materials()[k];
        let mm = OrthotropicFabric::from_fabric(&f);
        let eb = uniaxial_strain(&f, sig, th);
        let (_, mt) = along(th);
        let scale = sig / f.e1_pa;
        let d: Vec<f64> = (0..3).map(|i| scale * gap * (mt[i] + r[i])).collect();
        let ep = [eb[0] + d[0], eb[1] + d[1], eb[2] + d[2]];
        let em = [eb[0] - d[0], eb[1] - d[1], eb[2] - d[2]];
        let (sp, sm) = (relaxed_stress(ep, &mm), relaxed_stress(em, &mm));
        prop_assert_eq!(sp.state, TAUT);
        prop_assert_eq!(sm.state, WRINKLED);
        let ds = stress_norm([sp.s[0] - sm.s[0], sp.s[1] - sm.s[1], sp.s[2] - sm.s[2]]);
        let de = strain_norm([ep[0] - em[0], ep[1] - em[1], ep[2] - em[2]]);
        prop_assert!(ds <= max_modulus(&mm) * de * (1.0 + 1e-6) + 1e-7 * sig,
                     "jump {} Pa over {} (bound {})", ds, de, max_modulus(&mm) * de);
        // And the wrinkled side's tension direction tends to the boundary's.
        let n = sm.n;
        let dot = (n[0] * th.cos() + n[1] * th.sin()).abs();
        prop_assert!(1.0 - dot < 1e-6 + 10.0 * gap);
    }

    /// Across the wrinkled/slack boundary (the larger principal strain crossing zero).
    #[test]
    fn stress_is_continuous_across_the_wrinkled_slack_boundary(
        k in 0usize..4, th in 0.0f64..std::f64::consts::PI, e2 in 1e-4f64..1e-2,
        r in prop::array::uniform3(-0.1f64..0.1), gap in prop::sample::select(vec![1e-4, 1e-6, 1e-8]),
    ) {
        let f = materials()[k];
        let mm = OrthotropicFabric::from_fabric(&f);
        let (nt, mt) = along(th);
        let eb = [-e2 * mt[0], -e2 * mt[1], -e2 * mt[2]];
        let d: Vec<f64> = (0..3).map(|i| e2 * gap * (nt[i] + r[i])).collect();
        let ep = [eb[0] + d[0], eb[1] + d[1], eb[2] + d[2]];
        let em = [eb[0] - d[0], eb[1] - d[1], eb[2] - d[2]];
        let (sp, sm) = (relaxed_stress(ep, &mm), relaxed_stress(em, &mm));
        prop_assert_eq!(sp.state, WRINKLED);
        prop_assert_eq!(sm.state, SLACK);
        prop_assert_eq!(sm.s, [0.0; 3]);
        prop_assert_eq!(sm.energy, 0.0);
        let ds = stress_norm(sp.s);
        let de = strain_norm([ep[0] - em[0], ep[1] - em[1], ep[2] - em[2]]);
        prop_assert!(ds <= max_modulus(&mm) * de * (1.0 + 1e-6), "{} over {}", ds, de);
    }

    /// The wrinkled stress is the gradient of the wrinkled (relaxed) energy, and it is a
    /// tension: `S = sigma n n^T` with `sigma > 0`.
    #[test]
    fn wrinkled_stress_is_the_gradient_of_the_relaxed_energy(
        k in 0usize..4, e in prop::array::uniform3(-0.01f64..0.01),
        d in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let f = materials()[k];
        let mm = OrthotropicFabric::from_fabric(&f);
        let r = relaxed_stress(e, &mm);
        prop_assume!(r.state == WRINKLED);
        let h = 1e-7;
        let wp = relaxed_stress([e[0] + h * d[0], e[1] + h * d[1], e[2] + h * d[2]], &mm).energy;
        let wm = relaxed_stress([e[0] - h * d[0], e[1] - h * d[1], e[2] - h * d[2]], &mm).energy;
        let fd = (wp - wm) / (2.0 * h);
        let an = r.s[0] * d[0] + r.s[1] * d[1] + r.s[2] * d[2];
        prop_assert!((fd - an).abs() <= 1e-5 * stress_norm(r.s), "{} vs {}", fd, an);
        let det = r.s[0] * r.s[1] - r.s[2] * r.s[2];
        prop_assert!(det.abs() <= 1e-9 * (r.s[0] + r.s[1]).powi(2));
        prop_assert!(r.s[0] + r.s[1] > 0.0 && r.beta >= 0.0);
    }
}

/// The kernel reports the wrinkle direction in the current configuration: a triangle
/// stretched along the warp and compressed across, then rotated, wrinkles along the rotated
/// warp.
#[test]
fn kernel_reports_the_wrinkle_direction_in_the_current_configuration() {
    let f = ortho();
    let mm = MembraneMat::from_fabric(&f, true);
    let x0 = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let r = tri_ref(x0, [1.0, 0.0, 0.0], f.thickness_m).unwrap();
    // Stretch 1 % along x, compress 3 % along y, then rotate by 90 deg about z.
    let x = [[0.0, 0.0, 0.0], [0.0, 1.01, 0.0], [-0.97, 0.0, 0.0]];
    let o = membrane_force(x, [[0.0; 3]; 3], &r, &mm, 0.0);
    assert_eq!(o.state, WRINKLED);
    let d = o.wrinkle_dir;
    assert!(
        d[0].abs() < 1e-12 && (d[1].abs() - 1.0).abs() < 1e-12,
        "{d:?}"
    );
    let e11 = 0.5 * (1.01f64 * 1.01 - 1.0);
    assert!((o.s[0] / (f.e1_pa * e11) - 1.0).abs() < 1e-12);
}
