//! Penalty coupling against a real `Fluid` and a flat `rectangle` membrane.

// Index loops over parallel arrays read better here than zipped iterators.
#![allow(clippy::needless_range_loop)]

use paradyn_canopy::{rectangle, Loads};
use paradyn_coupling::{NodeGeometry, Params, Penalty, Points, Porosity, Sides};
use paradyn_fluid::{Ambient, Cells, Fluid};

const P0: f64 = 101_325.0;
const RHO0: f64 = 1.225;

fn fluid(ambient: Ambient) -> Fluid {
    let params = paradyn_fluid::Params {
        cells: Cells::Each([8, 8, 8]),
        length_m: Some([1.0; 3]),
        ..paradyn_fluid::Params::default()
    };
    Fluid::new(&params, ambient, [0.0; 3]).unwrap()
}

/// A 0.5 m x 0.5 m membrane centred on the box axis at height `z0`, normals +z, moving with `v`.
struct Membrane {
    tris: Vec<[u32; 3]>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    v: [Vec<f64>; 3],
    geom: NodeGeometry,
    loads: Loads,
}

impl Membrane {
    fn new(n: usize, z0: f64, v: [f64; 3]) -> Self {
        let mesh = rectangle(0.5, 0.5, n, n, 1);
        let s = &mesh.nodes;
        let m = s.len();
        let mut me = Self {
            tris: mesh.triangles.clone(),
            x: s.x.iter().map(|a| a - 0.25).collect(),
            y: s.y.iter().map(|a| a - 0.25).collect(),
            z: s.z.iter().map(|a| a + z0).collect(),
            v: std::array::from_fn(|d| vec![v[d]; m]),
            geom: NodeGeometry::new(m),
            loads: Loads::sized(m, mesh.triangles.len()),
        };
        me.geom.update(&me.tris, &me.x, &me.y, &me.z);
        me
    }

    fn len(&self) -> usize {
        self.x.len()
    }

    /// Couple once (without clearing anything).
    fn couple(
        &mut self,
        pen: &mut Penalty,
        fl: &mut Fluid,
        dt: f64,
    ) -> paradyn_coupling::CouplingReport {
        let pts = Points {
            x: &self.x,
            y: &self.y,
            z: &self.z,
            vx: &self.v[0],
            vy: &self.v[1],
            vz: &self.v[2],
            normals: &self.geom.normals,
            areas: &self.geom.areas,
        };
        pen.couple(fl, &pts, dt, &mut self.loads)
    }

    /// Clear loads and sources, couple, then move the nodes by `v dt`.
    fn step(
        &mut self,
        pen: &mut Penalty,
        fl: &mut Fluid,
        dt: f64,
    ) -> paradyn_coupling::CouplingReport {
        self.loads.clear();
        fl.sources_mut().clear();
        let rep = self.couple(pen, fl, dt);
        for i in 0..self.len() {
            self.x[i] += dt * self.v[0][i];
            self.y[i] += dt * self.v[1][i];
            self.z[i] += dt * self.v[2][i];
        }
        self.geom.update(&self.tris, &self.x, &self.y, &self.z);
        rep
    }

    fn total(&self) -> [f64; 3] {
        [
            self.loads.fx.iter().sum(),
            self.loads.fy.iter().sum(),
            self.loads.fz.iter().sum(),
        ]
    }
}

fn impermeable(sides: Sides) -> Params {
    Params {
        porosity: Porosity::Impermeable,
        sides,
        ..Params::default()
    }
}

fn sheared_fluid() -> Fluid {
    let mut fl = fluid(Ambient::still(RHO0, P0));
    let g = fl.grid().clone();
    fl.state_mut().fill_with(&g, |x| {
        [
            RHO0 * (1.0 + 0.05 * x[0]),
            3.0 * x[1] + 0.3,
            -2.0 * x[2],
            1.5 * x[0] - 0.7 + 0.2 * (7.0 * x[1]).sin(),
            P0 * (1.0 + 0.01 * x[2]),
        ]
    });
    fl
}

/// A tilted membrane with per-node velocities that differ (some penetrate, some separate).
fn busy_membrane() -> Membrane {
    let mut m = Membrane::new(16, 0.03, [0.0; 3]);
    for i in 0..m.len() {
        let (x, y) = (m.x[i], m.y[i]);
        m.z[i] += 0.2 * x - 0.1 * y;
        m.v[0][i] = 0.5 * y;
        m.v[1][i] = -0.3;
        m.v[2][i] = -1.0 + 4.0 * x * y + (13.0 * x).sin();
    }
    m.geom.update(&m.tris, &m.x, &m.y, &m.z);
    m
}

#[test]
fn node_geometry_of_flat_rectangle() {
    let m = Membrane::new(8, 0.0, [0.0; 3]);
    let a: f64 = m.geom.areas.iter().sum();
    assert!((a - 0.25).abs() < 1e-14, "area {a}");
    for n in &m.geom.normals {
        assert_eq!(*n, [0.0, 0.0, 1.0]);
    }
}

#[test]
fn momentum_balance_structure_plus_fluid_is_zero() {
    for sides in [Sides::Inner, Sides::Both] {
        let mut fl = sheared_fluid();
        let mut m = busy_membrane();
        let params = Params {
            sides,
            damping: 0.3,
            ..Params::default()
        };
        let mut pen = Penalty::new(params, m.len()).unwrap();
        let dt = 2e-4;
        for _ in 0..5 {
            let rep = m.step(&mut pen, &mut fl, dt);
            assert!(rep.ok());
            assert!(rep.active > 10, "active {}", rep.active);
            let fs = m.total();
            let src = fl.sources();
            let ff: [f64; 3] = std::array::from_fn(|d| src.force_n[d].iter().sum());
            let scale = fs.iter().map(|v| v.abs()).fold(0.0, f64::max);
            assert!(scale > 0.0);
            for d in 0..3 {
                assert!(
                    (fs[d] + ff[d]).abs() <= 1e-12 * scale,
                    "{sides:?} axis {d}: structure {} fluid {}",
                    fs[d],
                    ff[d]
                );
                assert!(
                    (rep.force_on_structure_n[d] + rep.force_on_fluid_n[d]).abs() <= 1e-12 * scale
                );
            }
            let pw: f64 = src.power_w.iter().sum();
            assert!((pw - rep.power_to_fluid_w).abs() <= 1e-10 * pw.abs().max(1e-30));
        }
    }
}

#[test]
fn membrane_moving_into_still_air_is_pushed_back_linearly() {
    let mut fl = fluid(Ambient::still(RHO0, P0));
    // Moving along -n (its inner side leads): the paper's rule penalises this.
    let mut m = Membrane::new(8, 0.03, [0.0, 0.0, -1.0]);
    let mut pen = Penalty::new(impermeable(Sides::Inner), m.len()).unwrap();
    let dt = 1e-4;
    let mut f1 = 0.0;
    for n in 1..=50 {
        let rep = m.step(&mut pen, &mut fl, dt);
        let f = m.total();
        assert!(
            f[2] > 0.0,
            "step {n}: force {f:?} does not oppose the motion"
        );
        assert!(f[0].abs() < 1e-9 * f[2] && f[1].abs() < 1e-9 * f[2]);
        if n == 1 {
            f1 = f[2];
        }
        // Impermeable: d = n w dt, F = k |d| per point, linear in the penetration.
        assert!(
            (f[2] - n as f64 * f1).abs() < 1e-9 * f[2],
            "step {n}: {} vs {}",
            f[2],
            n as f64 * f1
        );
        assert!((rep.max_penetration_m - n as f64 * dt).abs() < 1e-12);
    }
    // Expected magnitude: sum_i p_f K A_i^2 / V |d| with K = gamma p.
    let v = 0.125f64.powi(3);
    let sum_a2: f64 = m.geom.areas.iter().map(|a| a * a).sum();
    let expect = 0.1 * 1.4 * P0 * sum_a2 / v * 50.0 * dt;
    assert!((m.total()[2] - expect).abs() < 1e-9 * expect);
}

#[test]
fn membrane_moving_away_separates_unless_both_sides() {
    let mut fl = fluid(Ambient::still(RHO0, P0));
    let mut m = Membrane::new(8, 0.03, [0.0, 0.0, 1.0]);
    let mut pen = Penalty::new(impermeable(Sides::Inner), m.len()).unwrap();
    for _ in 0..10 {
        let rep = m.step(&mut pen, &mut fl, 1e-4);
        assert_eq!(rep.active, 0);
        assert_eq!(m.total(), [0.0; 3]);
        assert!(!fl.sources().active);
    }
    let mut m = Membrane::new(8, 0.03, [0.0, 0.0, 1.0]);
    let mut pen = Penalty::new(impermeable(Sides::Both), m.len()).unwrap();
    m.step(&mut pen, &mut fl, 1e-4);
    assert!(m.total()[2] < 0.0);
}

#[test]
fn porous_membrane_settles_at_the_ergun_pressure() {
    let mut fl = fluid(Ambient::still(RHO0, P0));
    let w = 1.0;
    let mut m = Membrane::new(8, 0.2, [0.0, 0.0, -w]);
    let mut pen = Penalty::new(Params::default(), m.len()).unwrap();
    let law = Params::default().porosity.law(1.81e-5, RHO0).unwrap();
    let p_ergun = law.pressure_jump(w);
    let dt = 1e-3;
    let mut last = 0.0;
    let mut d_prev = 0.0;
    let mut growth = 0.0;
    for _ in 0..300 {
        let rep = m.step(&mut pen, &mut fl, dt);
        let p = m.total()[2] / 0.25;
        assert!(
            p >= last - 1e-12,
            "penalty pressure decreased: {p} < {last}"
        );
        assert!(
            p <= p_ergun * (1.0 + 1e-12),
            "{p} above the Ergun pressure {p_ergun}"
        );
        last = p;
        growth = rep.max_penetration_m - d_prev;
        d_prev = rep.max_penetration_m;
    }
    assert!(
        (last - p_ergun).abs() < 1e-3 * p_ergun,
        "p = {last}, Ergun {p_ergun}"
    );
    // At the seepage speed the penetration no longer grows.
    assert!(growth.abs() < 1e-6 * d_prev, "growth {growth} of {d_prev}");
    // Every node carries the same pressure once settled.
    let rep = m.step(&mut pen, &mut fl, dt);
    assert!((rep.max_pressure_pa - p_ergun).abs() < 1e-3 * p_ergun);
    assert!(rep.penalty_energy_j > 0.0);
}

#[test]
fn fully_porous_fabric_does_not_penetrate() {
    let mut fl = fluid(Ambient::still(RHO0, P0));
    let mut m = Membrane::new(8, 0.03, [0.0, 0.0, -1.0]);
    let params = Params {
        porosity: Porosity::Coefficients {
            linear_pa_s_per_m: 1e-9,
            quadratic_pa_s2_per_m2: 0.0,
        },
        ..Params::default()
    };
    let mut pen = Penalty::new(params, m.len()).unwrap();
    let dt = 1e-4;
    let mut d1 = 0.0;
    for n in 1..=50 {
        let rep = m.step(&mut pen, &mut fl, dt);
        // Impermeable would give n dt; here only the Ergun pressure a |w| over k / A remains.
        assert!(
            rep.max_penetration_m < 1e-6 * n as f64 * dt,
            "d = {}",
            rep.max_penetration_m
        );
        if n == 1 {
            d1 = rep.max_penetration_m;
        }
        // No growth: the relative motion is all seepage.
        assert!((rep.max_penetration_m - d1).abs() < 1e-6 * d1);
        // The force is the fabric's own Ergun pressure a |w| over the area, 2.5e-10 N.
        let f = m.total()[2];
        assert!((f - 1e-9 * 0.25).abs() < 1e-6 * 2.5e-10, "F = {f}");
    }
}

#[test]
fn no_force_when_moving_with_the_air() {
    let wind = [2.0, -1.0, -3.0];
    let mut fl = fluid(Ambient {
        rho: RHO0,
        p: P0,
        velocity: wind,
    });
    let mut m = Membrane::new(8, 0.03, wind);
    let mut pen = Penalty::new(impermeable(Sides::Both), m.len()).unwrap();
    for _ in 0..20 {
        let rep = m.step(&mut pen, &mut fl, 1e-4);
        assert!(rep.ok());
        assert!(
            rep.max_penetration_m < 1e-16,
            "d = {}",
            rep.max_penetration_m
        );
        let f = m.total();
        assert!(f.iter().all(|v| v.abs() < 1e-9), "{f:?}");
    }
}

#[test]
fn deposits_are_bit_identical_with_1_and_2_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut fl = sheared_fluid();
            let mut m = busy_membrane();
            let mut pen = Penalty::new(
                Params {
                    sides: Sides::Both,
                    ..Params::default()
                },
                m.len(),
            )
            .unwrap();
            let mut reps = Vec::new();
            for _ in 0..4 {
                reps.push(m.step(&mut pen, &mut fl, 3e-4));
            }
            let s = fl.sources();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            (
                [
                    bits(&s.force_n[0]),
                    bits(&s.force_n[1]),
                    bits(&s.force_n[2]),
                    bits(&s.power_w),
                ],
                [bits(&m.loads.fx), bits(&m.loads.fy), bits(&m.loads.fz)],
                bits(&pen.state().d),
                reps,
            )
        })
    };
    let a = run(1);
    let b = run(2);
    // Several points share each cell, so the deposit order matters.
    assert!(a.3.last().unwrap().active > 100);
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
    assert_eq!(a.3, b.3);
}

#[test]
fn points_outside_the_grid_and_non_finite_points_are_reported() {
    let mut fl = fluid(Ambient::still(RHO0, P0));
    let mut m = Membrane::new(4, 0.03, [0.0, 0.0, -1.0]);
    m.x[0] = 3.0;
    m.z[1] = f64::NAN;
    let mut pen = Penalty::new(impermeable(Sides::Inner), m.len()).unwrap();
    m.loads.clear();
    let rep = m.couple(&mut pen, &mut fl, 1e-4);
    assert_eq!(rep.outside, 1);
    assert_eq!(rep.non_finite, 1);
    assert_eq!(rep.first_non_finite, Some(1));
    assert!(!rep.ok());
    assert_eq!(m.loads.fz[0], 0.0);
    assert_eq!(m.loads.fz[1], 0.0);
    assert!(pen.state().d.iter().all(|d| d.is_finite()));
    assert_eq!(rep.active, m.len() - 2);
}

#[test]
fn coupled_steps_conserve_momentum_and_energy_through_the_fluid_solver() {
    // Periodic box: the fluid's total momentum changes only by the deposited impulse.
    let params = paradyn_fluid::Params {
        cells: Cells::Each([8, 8, 8]),
        length_m: Some([1.0; 3]),
        boundaries: Some(paradyn_fluid::Boundaries::all(
            paradyn_fluid::Boundary::Periodic,
        )),
        ..paradyn_fluid::Params::default()
    };
    let mut fl = Fluid::new(&params, Ambient::still(RHO0, P0), [0.0; 3]).unwrap();
    let mut m = Membrane::new(8, 0.1, [0.0, 0.0, -5.0]);
    let mut pen = Penalty::new(Params::default(), m.len()).unwrap();
    let d0 = fl.diagnostics();
    let mut impulse = [0.0; 3];
    let mut work = 0.0;
    for _ in 0..20 {
        let dt = fl.stable_dt([0.0; 3]);
        let rep = m.step(&mut pen, &mut fl, dt);
        assert!(rep.ok() && rep.active > 0);
        for d in 0..3 {
            impulse[d] += rep.force_on_fluid_n[d] * dt;
        }
        work += rep.power_to_fluid_w * dt;
        assert!(fl.step(dt, [0.0; 3]).ok());
    }
    let d1 = fl.diagnostics();
    assert!(
        impulse[2] < 0.0,
        "the air ahead of the plate is pushed along -z"
    );
    for d in 0..3 {
        let dp = d1.momentum_kgmps[d] - d0.momentum_kgmps[d];
        assert!(
            (dp - impulse[d]).abs() < 1e-9 * impulse[2].abs(),
            "axis {d}: fluid gained {dp}, deposited {}",
            impulse[d]
        );
    }
    let de = d1.energy_j - d0.energy_j;
    assert!(work > 0.0);
    // Round-off of the total energy (about 2.5e5 J) dominates the tolerance.
    let tol = 1e-13 * d0.energy_j.abs() + 1e-9 * work;
    assert!((de - work).abs() < tol, "dE {de} vs work {work}");
}
