//! The embedded (sharp-interface) coupling against physics: the flat disc's drag, the
//! porous membrane's pressure jump against the Ergun law, a closed sphere that holds its air,
//! and momentum conservation between the air and the membrane.

#![allow(clippy::needless_range_loop)]

use paradyn_canopy::{circular_membrane, icosphere, rectangle, triangle_cross, Loads, State};
use paradyn_coupling::{Embedded, Law, NodeGeometry, Params, Penalty, Points, Porosity};
use paradyn_fluid::{Ambient, Boundaries, Boundary, Cells, Fluid, Stretch};

const RHO: f64 = 1.2;

/// A rigid disc of radius 1 m moving face-on at 30 m/s (along -z) through still air, the
/// grid moving with it; `cells` across the disc's diameter in the uniform core, the box
/// `lateral` diameters wide (stretched outside the core), `up`/`down` diameters
/// before/behind. Returns the mean `C_D` over the last quarter of `t_end`.
pub fn disc_cd(cells: usize, lateral: f64, up: f64, down: f64, t_end: f64) -> f64 {
    let mesh = circular_membrane(1.0, cells.max(8), 1);
    body_cd(&mesh, 1.0, cells, lateral, up, down, t_end)
}

/// A hemispherical shell of radius `r` (the pole at `z = r`, the rim at `z = 0`): concave side
/// towards -z. `rings` latitude rings, `4 rings` sectors.
fn hemisphere(r: f64, rings: usize) -> paradyn_canopy::Mesh {
    let mut m = paradyn_canopy::Mesh::default();
    let ns = 4 * rings;
    m.nodes.push([0.0, 0.0, r]);
    for i in 1..=rings {
        let th = 0.5 * std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..ns {
            let ph = 2.0 * std::f64::consts::PI * j as f64 / ns as f64;
            m.nodes.push([
                r * th.sin() * ph.cos(),
                r * th.sin() * ph.sin(),
                r * th.cos(),
            ]);
        }
    }
    let at = |i: usize, j: usize| (1 + (i - 1) * ns + j % ns) as u32;
    for j in 0..ns {
        m.triangles.push([0, at(1, j), at(1, j + 1)]);
    }
    for i in 1..rings {
        for j in 0..ns {
            m.triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            m.triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    m.triangle_part = vec![1; m.triangles.len()];
    m
}

/// A rigid impermeable body (`mesh`, frontal radius `r`, its front at about z = 0) moving at
/// 30 m/s along -z, as [`disc_cd`]. `C_D` on the frontal area.
pub fn body_cd(
    mesh: &paradyn_canopy::Mesh,
    r: f64,
    cells: usize,
    lateral: f64,
    up: f64,
    down: f64,
    t_end: f64,
) -> f64 {
    let v = -30.0;
    let d = 2.0 * r;
    let h = d / cells as f64;
    let mut st = State::at_rest(&mesh.nodes);
    // Offset by a quarter cell from the centres.
    st.z.iter_mut().for_each(|z| *z += 0.25 * h);
    st.vz.iter_mut().for_each(|x| *x = v);
    // Uniform core 1.5 D across and from 0.5 D before to 1 D behind; stretched outside.
    let core_xy = ((1.5 * d) / h).round() as usize;
    let core_z = ((1.5 * d) / h).round() as usize;
    let ratio = 1.12f64;
    let grow = |len: f64| -> usize {
        // cells of the geometric series from h reaching `len`.
        let mut s = 0.0;
        let mut n = 0;
        let mut w = h;
        while s < len {
            w *= ratio;
            s += w;
            n += 1;
        }
        n
    };
    let side = grow(0.5 * (lateral * d - core_xy as f64 * h));
    let below = grow(up * d - 0.5 * d);
    let above = grow(down * d - 1.0 * d);
    let nxy = core_xy + 2 * side;
    let nz = core_z + below + above;
    let series = |m: usize| -> f64 { (1..=m).map(|k| ratio.powi(k as i32)).sum::<f64>() * h };
    let lo = [
        -0.75 * d - series(side),
        -0.75 * d - series(side),
        -0.5 * d - series(below),
    ];
    let len = [
        core_xy as f64 * h + 2.0 * series(side),
        core_xy as f64 * h + 2.0 * series(side),
        core_z as f64 * h + series(below) + series(above),
    ];
    let fp = paradyn_fluid::Params {
        cells: Cells::Each([nxy, nxy, nz]),
        length_m: Some(len),
        lower_m: Some(lo),
        stretch: Some(Stretch {
            ratio,
            uniform_cells: [core_xy, core_xy, core_z],
            cells_below: Some([side, side, below]),
        }),
        boundaries: Some(Boundaries::all(Boundary::FarField)),
        // The study's `DISC_LOW_MACH` (any value) turns the low-Mach fix on (docs/fsi.md).
        low_mach_fix: if std::env::var_os("DISC_LOW_MACH").is_some() {
            Some(paradyn_fluid::LowMachFix::Thornber)
        } else {
            None
        },
        ..paradyn_fluid::Params::default()
    };
    let mut fl = Fluid::new(&fp, Ambient::still(RHO, 1e5), [0.0; 3]).unwrap();
    let mut mem = Membrane::new(mesh, st, None);
    let mut t = 0.0;
    let (mut cd, mut samples) = (0.0, 0usize);
    let q = 0.5 * RHO * v * v;
    while t < t_end {
        let (rep, er) = mem.step(&mut fl, [0.0, 0.0, v], None);
        let dt = rep.dt_s;
        t += dt;
        mem.translate([0.0, 0.0, v], dt);
        if std::env::var_os("DISC_TRACE").is_some()
            && (t / 0.02).floor() != ((t - dt) / 0.02).floor()
        {
            eprintln!(
                "t {t:.3} cd {:.4} walls {} cross {}",
                er.force_on_structure_n[2] / (q * std::f64::consts::PI * r * r),
                er.walls,
                er.crossings
            );
        }
        if t > 0.75 * t_end {
            cd += er.force_on_structure_n[2] / (q * std::f64::consts::PI * r * r);
            samples += 1;
        }
    }
    cd / samples as f64
}

#[test]
#[ignore]
fn disc_study() {
    let n: usize = std::env::var("DISC_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(16);
    let t: f64 = std::env::var("DISC_T")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.6);
    let lat: f64 = std::env::var("DISC_LAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4.0);
    let cd = if std::env::var_os("CUP").is_some() {
        body_cd(&hemisphere(1.0, n), 1.0, n, lat, 1.5, 3.0, t)
    } else {
        disc_cd(n, lat, 1.5, 3.0, t)
    };
    eprintln!("n {n} t {t} lateral {lat}: C_D {cd:.4}");
}

/// The coarse row of the disc study (docs/validation.md): 12 cells across the disc, 1.6 s
/// (24 diameters of travel). The study gives 1.27 at 12 cells and 1.18 at 16 in this box,
/// converging from above towards the experiments' 1.17 (Hoerner).
#[test]
fn coarse_disc_drag_is_near_experiment() {
    let cd = disc_cd(12, 4.0, 1.5, 3.0, 1.6);
    eprintln!("embedded disc, 12 cells across: C_D {cd:.3} (experiments 1.17)");
    assert!(cd > 1.17 && cd < 1.17 * 1.1, "C_D {cd:.3}");
}

/// The embedded coupling gives the same bits with one and two threads.
#[test]
fn embedded_is_thread_count_independent() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| disc_cd(8, 3.0, 1.0, 1.5, 0.02))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
}

/// A membrane across a duct (periodic across, far field at both ends, the air entering at
/// `u_in`) with the fabric's law: at steady state, `(p_up - p_down, u_through, law dp)`,
/// from cells a few cells away from the membrane on each side.
fn duct(nz: usize, u_in: f64, law: Option<Law>) -> (f64, f64, f64) {
    duct_ramped(nz, u_in, law, None)
}

/// [`duct`] with the walls ramped in to the fraction `ramp` of the fabric's resistance
/// ([`Embedded::set_ramp`]).
fn duct_ramped(nz: usize, u_in: f64, law: Option<Law>, ramp: Option<f64>) -> (f64, f64, f64) {
    let l = 0.2;
    let fp = paradyn_fluid::Params {
        cells: Cells::Each([4, 4, nz]),
        length_m: Some([l, l, 2.0]),
        lower_m: Some([-0.5 * l, -0.5 * l, -1.0]),
        boundaries: Some(Boundaries {
            x_lo: Boundary::Periodic,
            x_hi: Boundary::Periodic,
            y_lo: Boundary::Periodic,
            y_hi: Boundary::Periodic,
            z_lo: Boundary::FarField,
            z_hi: Boundary::FarField,
        }),
        ..paradyn_fluid::Params::default()
    };
    let amb = Ambient {
        rho: RHO,
        p: 1e5,
        velocity: [0.0, 0.0, u_in],
    };
    let mut fl = Fluid::new(&fp, amb, [0.0; 3]).unwrap();
    let mesh = rectangle(l, l, 3, 3, 1);
    let mut st = State::at_rest(&mesh.nodes);
    st.x.iter_mut().for_each(|x| *x -= 0.5 * l);
    st.y.iter_mut().for_each(|y| *y -= 0.5 * l);
    st.z.iter_mut().for_each(|z| *z = 0.013);
    let mut mem = Membrane::new(&mesh, st, law);
    mem.emb.set_ramp(ramp);
    let mut t = 0.0;
    while t < 0.12 {
        let (r, _) = mem.step(&mut fl, [0.0; 3], None);
        t += r.dt_s;
    }
    let g = fl.grid();
    let zc = &g.axes[2].centres;
    let k_up = zc.partition_point(|&z| z < -0.25);
    let k_dn = zc.partition_point(|&z| z < 0.25);
    let avg = |k: usize, v: usize| -> f64 {
        let mut s = 0.0;
        for j in 0..4 {
            for i in 0..4 {
                s += fl.state().prim(g.idx(i, j, k))[v];
            }
        }
        s / 16.0
    };
    let dp = avg(k_up, 4) - avg(k_dn, 4);
    let u = avg(k_dn, 3);
    let law_dp = law.map_or(f64::NAN, |l| l.pressure_jump(u));
    (dp, u, law_dp)
}

#[test]
fn porous_membrane_follows_the_ergun_law_at_any_cell_size() {
    let law = Porosity::default().law(1.81e-5, RHO);
    for nz in [16, 40, 100] {
        let (dp, u, want) = duct(nz, 2.0, law);
        eprintln!("duct {nz} cells: dp {dp:.2} Pa at {u:.4} m/s, Ergun {want:.2} Pa");
        assert!(u > 0.05, "some flow passes: {u}");
        assert!((dp / want - 1.0).abs() < 0.01, "{nz} cells: {dp} vs {want}");
    }
}

/// A hand-over's ramp (`Embedded::set_ramp`): the walls' pressure jump is the fabric's law
/// times the ramp's fraction at the seepage velocity it lets through (and an impermeable
/// wall ramping in lets air through at the rate its finite resistance says).
#[test]
fn ramped_walls_scale_the_fabric_law() {
    let law = Porosity::default().law(1.81e-5, RHO);
    let l = law.unwrap();
    for s in [0.1, 0.5] {
        let (dp, u, _) = duct_ramped(40, 2.0, law, Some(s));
        let want = s * l.pressure_jump(u);
        eprintln!("ramp {s}: dp {dp:.3} Pa at {u:.4} m/s, s x Ergun {want:.3} Pa");
        assert!((dp / want - 1.0).abs() < 0.01, "ramp {s}: {dp} vs {want}");
    }
    // Impermeable, ramped to 1/2: a = Z (rho c), so u = dp / Z.
    let (dp, u, _) = duct_ramped(40, 2.0, None, Some(0.5));
    let z = RHO * (1.4 * 1e5 / RHO).sqrt();
    eprintln!(
        "impermeable, ramp 0.5: dp {dp:.2} Pa at {u:.4} m/s, Z u {:.2}",
        z * u
    );
    assert!(
        u > 0.05 && (dp / (z * u) - 1.0).abs() < 0.02,
        "{dp} vs {}",
        z * u
    );
}

#[test]
fn impermeable_membrane_does_not_leak() {
    let (dp, u, _) = duct(40, 2.0, None);
    eprintln!("impermeable duct: dp {dp:.1} Pa, u behind {u:.2e} m/s");
    assert!(u.abs() < 1e-3 * 2.0, "leak {u} m/s");
    assert!(dp > 0.0);
}

/// A membrane coupled by the embedded method: its mesh, state, node geometry and loads.
struct Membrane<'m> {
    mesh: &'m paradyn_canopy::Mesh,
    st: State,
    geom: NodeGeometry,
    emb: Embedded,
    loads: Loads,
}

impl<'m> Membrane<'m> {
    fn new(mesh: &'m paradyn_canopy::Mesh, st: State, law: Option<Law>) -> Self {
        let n = st.len();
        Self {
            mesh,
            st,
            geom: NodeGeometry::new(n),
            emb: Embedded::new(law),
            loads: Loads::sized(n, 0),
        }
    }

    /// One coupled step: block from the current shape, step the fluid (stable step up to
    /// 1 ms, or `dt`) with the grid at `w`, read the walls' loads.
    fn step(
        &mut self,
        fl: &mut Fluid,
        w: [f64; 3],
        dt: Option<f64>,
    ) -> (paradyn_fluid::StepReport, paradyn_coupling::EmbeddedReport) {
        let (tris, st) = (&self.mesh.triangles, &self.st);
        self.geom.update(tris, &st.x, &st.y, &st.z);
        self.emb
            .block(fl, tris, &Points::from_state(st, &self.geom), w);
        let r = match dt {
            Some(dt) => fl.step(dt, w),
            None => fl.step_stable(w, 1e-3),
        };
        assert!(r.ok(), "{r:?}");
        self.loads.clear();
        let er = self.emb.loads(
            fl,
            tris,
            &Points::from_state(st, &self.geom),
            &mut self.loads,
        );
        (r, er)
    }

    /// One step of `dt` with the penalty coupling `pen` instead of the walls: the fluid step
    /// with the grid at `w` (it applies the previous coupling's forces), then the coupling of
    /// the current shape, whose forces go into the next fluid step. Returns the force on the
    /// structure, N.
    fn penalty_step(
        &mut self,
        fl: &mut Fluid,
        pen: &mut Penalty,
        dt: f64,
        w: [f64; 3],
    ) -> [f64; 3] {
        let r = fl.step(dt, w);
        assert!(r.ok(), "{r:?}");
        let tris = &self.mesh.triangles;
        self.geom.update(tris, &self.st.x, &self.st.y, &self.st.z);
        self.loads.clear();
        fl.sources_mut().clear();
        pen.couple(
            fl,
            &Points::from_state(&self.st, &self.geom),
            dt,
            &mut self.loads,
        )
        .force_on_structure_n
    }

    /// Move every node by `v dt`.
    fn translate(&mut self, v: [f64; 3], dt: f64) {
        for i in 0..self.st.len() {
            self.st.x[i] += v[0] * dt;
            self.st.y[i] += v[1] * dt;
            self.st.z[i] += v[2] * dt;
        }
    }
}

/// The nodes of `mesh` shifted by `c`, each moving at `v(x)` (x the shifted position).
fn moving(mesh: &paradyn_canopy::Mesh, c: [f64; 3], v: impl Fn([f64; 3]) -> [f64; 3]) -> State {
    let mut st = State::at_rest(&mesh.nodes);
    for i in 0..st.len() {
        st.x[i] += c[0];
        st.y[i] += c[1];
        st.z[i] += c[2];
        let u = v([st.x[i], st.y[i], st.z[i]]);
        st.vx[i] = u[0];
        st.vy[i] = u[1];
        st.vz[i] = u[2];
    }
    st
}

/// Cells whose centre is inside the convex polyhedron `mesh` (outward normals).
fn inside_cells(
    grid: &paradyn_fluid::Grid,
    mesh: &paradyn_canopy::Mesh,
    c: [f64; 3],
) -> Vec<usize> {
    let planes: Vec<([f64; 3], [f64; 3])> = mesh
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|i| {
                let q = mesh.nodes.get(i as usize);
                [q[0] + c[0], q[1] + c[1], q[2] + c[2]]
            });
            (p[0], triangle_cross(p))
        })
        .collect();
    let [nx, ny, nz] = grid.dims();
    let mut out = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let x = grid.centre(i, j, k);
                if planes.iter().all(|(p, n)| {
                    (x[0] - p[0]) * n[0] + (x[1] - p[1]) * n[1] + (x[2] - p[2]) * n[2] < 0.0
                }) {
                    out.push(grid.idx(i, j, k));
                }
            }
        }
    }
    out
}

/// A 1 m box of 20^3 cells at rest with a closed sphere (r = 0.31 m, 1,280 triangles)
/// centred at `c0` holding air at 1.3 times the outside pressure: the fluid, the mesh and
/// the cells inside.
fn pressurised_sphere(c0: [f64; 3]) -> (Fluid, paradyn_canopy::Mesh, Vec<usize>) {
    let fp = paradyn_fluid::Params {
        cells: Cells::Each([20, 20, 20]),
        length_m: Some([1.0; 3]),
        ..paradyn_fluid::Params::default()
    };
    let mut fl = Fluid::new(&fp, Ambient::still(RHO, 1e5), [0.0; 3]).unwrap();
    let mesh = icosphere(0.31, 3);
    let inside = inside_cells(fl.grid(), &mesh, c0);
    for &c in &inside {
        fl.state_mut()
            .set_prim(c, [1.3 * RHO, 0.0, 0.0, 0.0, 1.3e5]);
    }
    (fl, mesh, inside)
}

/// A closed impermeable sphere holding air at 1.3 times the outside pressure, carried with
/// the grid (which moves obliquely through still air): the air inside stays inside.
#[test]
fn closed_sphere_holds_its_air() {
    let c0 = [0.013, -0.021, 0.007];
    let (mut fl, mesh, inside) = pressurised_sphere(c0);
    assert!(inside.len() > 400, "{} cells inside", inside.len());
    let w = [3.0, -2.0, 5.0];
    let mut mem = Membrane::new(&mesh, moving(&mesh, c0, |_| w), None);
    let mass = |fl: &Fluid| -> f64 {
        let g = fl.grid();
        inside
            .iter()
            .map(|&c| {
                let [i, j, k] = g.ijk(c);
                fl.state().prim(c)[0] * g.volume(i, j, k)
            })
            .sum()
    };
    let m0 = mass(&fl);
    let mut max_jump: f64 = 0.0;
    for _ in 0..150 {
        let (r, er) = mem.step(&mut fl, w, None);
        max_jump = max_jump.max(er.max_pressure_jump_pa);
        mem.translate(w, r.dt_s);
    }
    let m1 = mass(&fl);
    eprintln!("sphere: mass inside {m0:.9} -> {m1:.9} kg, largest jump {max_jump:.0} Pa");
    assert!(max_jump > 1e4, "the wall holds the pressure: {max_jump}");
    assert!(((m1 - m0) / m0).abs() < 1e-6, "{m0} -> {m1}");
}

/// A closed impermeable sphere holding air at 1.3 times the outside pressure, moving at
/// 10 m/s obliquely through a grid at rest (four cells in 600 steps; the ladder: the
/// mass inside constant to 1e-6). The mass is that of the cells the walls enclose
/// ([`Fluid::enclosed_cells`], whose number changes as the staircase moves). With the swept
/// cells refilled (`SweptCells::Refill`) it is constant to round-off; kept as they are (the
/// default), each swept cell changes side with the other side's air and the sphere leaks
/// (measured 6.4 %; the refill's price, a pressure scatter inside of 5.9 kPa against 0.9,
/// is printed).
#[test]
fn a_sphere_moving_through_the_grid_holds_its_air() {
    let run = |swept: paradyn_coupling::SweptCells| {
        let c0 = [0.013, -0.021, 0.007];
        let (mut fl, mesh, _) = pressurised_sphere(c0);
        let v = [6.0, -4.0, 7.0];
        let mut mem = Membrane::new(&mesh, moving(&mesh, c0, |_| v), None);
        mem.emb.set_swept_cells(swept);
        let enclosed = |fl: &Fluid| -> f64 {
            let g = fl.grid();
            fl.enclosed_cells()
                .iter()
                .map(|&c| {
                    let [i, j, k] = g.ijk(c);
                    fl.state().prim(c)[0] * g.volume(i, j, k)
                })
                .sum()
        };
        let (mut t, mut refilled, mut m0, mut worst) = (0.0, 0, 0.0, 0.0f64);
        for step in 0..600 {
            let (r, er) = mem.step(&mut fl, [0.0; 3], None);
            // The walls of this step enclose the sphere's cells.
            let m = enclosed(&fl);
            if step == 0 {
                m0 = m;
            }
            worst = worst.max((m / m0 - 1.0).abs());
            refilled += er.refilled;
            mem.translate(v, r.dt_s);
            t += r.dt_s;
        }
        // The price of the refill's whole-cell moves: the pressure's scatter inside.
        let inside = fl.enclosed_cells();
        let ps: Vec<f64> = inside.iter().map(|&c| fl.state().prim(c)[4]).collect();
        let pm = ps.iter().sum::<f64>() / ps.len() as f64;
        let sd = (ps.iter().map(|p| (p - pm) * (p - pm)).sum::<f64>() / ps.len() as f64).sqrt();
        eprintln!("{swept:?}: pressure inside {pm:.0} Pa, scatter {sd:.0} Pa");
        eprintln!(
            "{swept:?}: {:.2} cells of travel, {refilled} cells refilled, mass inside {m0:.6} kg, \
             largest relative change {worst:.2e}",
            (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() * t / 0.05
        );
        assert!(t * 10.0 > 3.0 * 0.05, "the sphere crosses cells");
        (worst, refilled)
    };
    let (kept, n_kept) = run(paradyn_coupling::SweptCells::Keep);
    let (refilled, n) = run(paradyn_coupling::SweptCells::Refill);
    assert_eq!(n_kept, 0);
    assert!(n > 500, "{n} cells refilled");
    assert!(
        refilled < 1e-12,
        "refilled: mass inside changed by {refilled:e}"
    );
    assert!(kept > 1e-2, "kept: the leak the refill removes, {kept:e}");
}

/// In a periodic box the air's momentum change is exactly the opposite of the impulse the
/// membrane received, for a sphere moving through the grid, with either method (and the
/// embedded one with its swept cells refilled: the refill moves air within each side).
#[test]
fn both_methods_conserve_momentum() {
    for method in ["embedded", "embedded-refill", "penalty"] {
        let fp = paradyn_fluid::Params {
            cells: Cells::Each([16, 16, 16]),
            length_m: Some([1.0; 3]),
            boundaries: Some(Boundaries::all(Boundary::Periodic)),
            ..paradyn_fluid::Params::default()
        };
        let mut fl = Fluid::new(&fp, Ambient::still(RHO, 1e5), [0.0; 3]).unwrap();
        let mesh = icosphere(0.2, 2);
        let v = [12.0, -4.0, 3.0];
        let mut mem = Membrane::new(&mesh, moving(&mesh, [0.0; 3], |_| v), None);
        if method == "embedded-refill" {
            mem.emb
                .set_swept_cells(paradyn_coupling::SweptCells::Refill);
        }
        let np = mem.st.len();
        let mut pen = Penalty::new(
            Params {
                porosity: Porosity::Impermeable,
                sides: paradyn_coupling::Sides::Both,
                ..Params::default()
            },
            np,
        )
        .unwrap();
        let p0 = fl.compute_diagnostics().momentum_kgmps;
        let mut impulse = [0.0; 3];
        // A fixed step: the penalty's forces go into the next fluid step.
        let dt = 0.5 * fl.stable_dt([0.0; 3]);
        for _ in 0..60 {
            if method != "penalty" {
                let (_, er) = mem.step(&mut fl, [0.0; 3], Some(dt));
                for d in 0..3 {
                    impulse[d] += er.force_on_structure_n[d] * dt;
                }
            } else {
                // Applied in the next fluid step: counted then.
                let f = mem.penalty_step(&mut fl, &mut pen, dt, [0.0; 3]);
                for d in 0..3 {
                    impulse[d] += f[d] * dt;
                }
            }
            mem.translate(v, dt);
        }
        if method == "penalty" {
            // The last deposit goes in with one more step.
            assert!(fl.step(dt, [0.0; 3]).ok());
        }
        let p1 = fl.compute_diagnostics().momentum_kgmps;
        let scale = impulse.iter().map(|x| x.abs()).fold(0.0, f64::max);
        eprintln!(
            "{method}: impulse {impulse:?}, air change {:?}",
            [p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]]
        );
        assert!(scale > 1e-3, "{method}: the membrane pushes the air");
        for d in 0..3 {
            let err = (p1[d] - p0[d]) + impulse[d];
            assert!(
                err.abs() < 1e-9 * scale.max(1.0),
                "{method} axis {d}: {err}"
            );
        }
    }
}

/// Max |p - p0| after `steps` steps of a closed icosphere (radius 0.3 m, centred) whose nodes
/// move at `vel(x)` (relative to the centre) plus `w`, in air moving at `w` with the grid.
fn sphere_disturbance(w: [f64; 3], vel: impl Fn([f64; 3]) -> [f64; 3], steps: usize) -> f64 {
    let fp = paradyn_fluid::Params {
        cells: Cells::Each([20, 20, 20]),
        length_m: Some([1.0; 3]),
        boundaries: Some(Boundaries::all(Boundary::Periodic)),
        ..paradyn_fluid::Params::default()
    };
    let amb = Ambient {
        rho: RHO,
        p: 1e5,
        velocity: w,
    };
    let mut fl = Fluid::new(&fp, amb, [0.0; 3]).unwrap();
    let mesh = icosphere(0.3, 4);
    let st = moving(&mesh, [0.0; 3], |x| {
        let v = vel(x);
        [w[0] + v[0], w[1] + v[1], w[2] + v[2]]
    });
    let mut mem = Membrane::new(&mesh, st, None);
    for _ in 0..steps {
        // The shape moves with the grid and is otherwise held (a rigid rotation moves nodes
        // along the surface): only the velocities matter for the wall fluxes.
        let (r, _) = mem.step(&mut fl, w, None);
        mem.translate(w, r.dt_s);
    }
    let n = fl.grid().n_cells();
    (0..n)
        .map(|c| (fl.state().prim(c)[4] - 1e5).abs())
        .fold(0.0, f64::max)
}

/// A membrane at rest relative to air that moves with the grid disturbs nothing; one sliding
/// along itself (a spinning sphere) pumps nothing beyond its facets' small normal motion.
#[test]
fn comoving_and_sliding_membranes_pump_no_air() {
    let w = [10.0, -5.0, 20.0];
    let d = sphere_disturbance(w, |_| [0.0; 3], 40);
    eprintln!("co-moving sphere: max |dp| {d:.3e} Pa");
    assert!(d < 1e-6, "{d} Pa");
    // Spinning at 30 rad/s about z: 9 m/s at the equator; the acoustic scale rho c v is
    // 3.8 kPa, what a wall that took the sliding velocity as a piston would put out.
    let omega = 30.0;
    let d = sphere_disturbance([0.0; 3], |x| [-omega * x[1], omega * x[0], 0.0], 40);
    let scale = RHO * 340.0 * omega * 0.3;
    eprintln!("spinning sphere: max |dp| {d:.1} Pa (acoustic scale {scale:.0} Pa)");
    assert!(d < 0.05 * scale, "{d} Pa against {scale} Pa");
}

/// The potential flow's added mass of a disc moving broadside, `m_a = (8/3) rho r^3`
/// (Lamb, Hydrodynamics, art. 108), against the air force on a rigid impermeable disc of
/// radius 0.3 m starting from rest in still air at `a = 200 m/s^2` along its normal (-z):
/// the mean of `F_z / (m_a a)` from 3 to 6 ms (after about three acoustic times `r / c`, the
/// start's radiated pulse gone; the disc at 1.2 m/s at the end, its drag `q S C_D` below 2 %
/// of `m_a a`). `cells` across the disc, the box 4.8 radii wide (2.4 on each side, far field all
/// round; 8 radii changes the result by 1.3 %), the grid moving with the disc (the coupled
/// runs' frame) or at rest, the embedded coupling or the penalty with the given factor (both
/// sides, impermeable), the plain HLLC flux or the Thornber low-Mach fix.
fn accelerating_disc(cells: usize, comoving: bool, penalty: Option<f64>, low_mach: bool) -> f64 {
    let (r, a, t_end) = (0.3, 200.0, 0.006);
    let h = 2.0 * r / cells as f64;
    let n = (4.8 * r / h).round() as usize;
    let half = 0.5 * n as f64 * h;
    let fp = paradyn_fluid::Params {
        cells: Cells::Each([n, n, n]),
        length_m: Some([n as f64 * h; 3]),
        // Off the cells' symmetry, so no node sits on a dual edge.
        lower_m: Some([-half + 0.013 * h, -half - 0.021 * h, -half + 0.007 * h]),
        boundaries: Some(Boundaries::all(Boundary::FarField)),
        low_mach_fix: low_mach.then_some(paradyn_fluid::LowMachFix::Thornber),
        ..paradyn_fluid::Params::default()
    };
    let mut fl = Fluid::new(&fp, Ambient::still(RHO, 1e5), [0.0; 3]).unwrap();
    let mesh = circular_membrane(r, 12, 1);
    let mut mem = Membrane::new(&mesh, moving(&mesh, [0.0; 3], |_| [0.0; 3]), None);
    let np = mem.st.len();
    let mut pen = Penalty::new(
        Params {
            porosity: Porosity::Impermeable,
            sides: paradyn_coupling::Sides::Both,
            penalty_factor: penalty.unwrap_or(0.1),
            ..Params::default()
        },
        np,
    )
    .unwrap();
    let (mut t, mut v, mut impulse, mut span) = (0.0, 0.0, 0.0, 0.0);
    while t < t_end {
        let dt = 0.5 * fl.stable_dt([0.0, 0.0, v]);
        // The disc's (and the grid's) velocity at mid-step.
        let vm = v - 0.5 * a * dt;
        mem.st.vz.iter_mut().for_each(|x| *x = vm);
        let w = if comoving { [0.0, 0.0, vm] } else { [0.0; 3] };
        let fz = if penalty.is_some() {
            mem.penalty_step(&mut fl, &mut pen, dt, w)[2]
        } else {
            mem.step(&mut fl, w, Some(dt)).1.force_on_structure_n[2]
        };
        mem.translate([0.0, 0.0, vm], dt);
        t += dt;
        v -= a * dt;
        if t > 0.5 * t_end {
            impulse += fz * dt;
            span += dt;
        }
    }
    let m_a = 8.0 / 3.0 * RHO * r * r * r;
    impulse / span / (m_a * a)
}

/// A disc accelerating broadside from rest carries the potential flow's added mass
/// ([`accelerating_disc`]): in the frame of the coupled runs (the grid moving with the body)
/// with the low-Mach fix, the embedded coupling's force converges on `m_a a` at first order
/// in the cell size (measured 1.436 / 1.212 at 10 / 20 cells across: the excess halves).
/// The plain flux's excess is larger (2.08 / 1.61: its O(1/M) dissipation acts on unsteady
/// pressure too); with the grid at rest the walls stay on their faces while the disc moves
/// within a cell and the force is low and falls further on the finer grid (0.74 / 0.51 with
/// the fix); the penalty coupling gives 0.95 / 1.09 with the fix and 1.14 / 2.30 without at
/// the factor 0.1, 1.13 / 0.95 and 2.33 / 1.74 at `inflate`'s 10 (`added_mass_table`;
/// docs/validation.md).
#[test]
fn an_accelerating_disc_carries_its_added_mass() {
    let coarse = accelerating_disc(10, true, None, true);
    let fine = accelerating_disc(20, true, None, true);
    let plain = accelerating_disc(10, true, None, false);
    eprintln!(
        "disc accelerating broadside, F / (m_a a): 10 / 20 cells across {coarse:.3} / {fine:.3} \
         (the plain flux at 10 cells {plain:.3})"
    );
    assert!((fine - 1.0).abs() < 0.3, "20 cells: {fine}");
    assert!(
        (fine - 1.0).abs() < 0.65 * (coarse - 1.0).abs(),
        "first order: {coarse} -> {fine}"
    );
}

/// The added-mass study of docs/validation.md: [`accelerating_disc`] for both couplings, both
/// frames and both fluxes on 10 and 20 cells across the disc (about a minute in release).
#[test]
#[ignore]
fn added_mass_table() {
    for cells in [10, 20] {
        for (comoving, penalty) in [
            (true, None),
            (false, None),
            (true, Some(0.1)),
            (true, Some(10.0)),
        ] {
            for lm in [true, false] {
                eprintln!(
                    "cells {cells}, grid moving {comoving}, penalty {penalty:?}, Thornber {lm}: {:.3}",
                    accelerating_disc(cells, comoving, penalty, lm)
                );
            }
        }
    }
}
