//! A rigid impermeable disc moving face-on through still air, coupled by the penalty method:
//! the pressure jump at its centre (stagnation in front, base pressure behind), and a drag
//! error that falls with the grid. The drag itself is over-predicted at these resolutions
//! (see the module docs of `penalty`, "Free edges").

use paradyn_canopy::{circular_membrane, Loads, State};
use paradyn_coupling::{NodeGeometry, Params, Penalty, Points, Porosity};
use paradyn_fluid::{Ambient, Boundaries, Boundary, Cells, Fluid};

const R: f64 = 2.0;
const V: f64 = -30.0;
const RHO: f64 = 1.2;

/// `(centre pressure jump / q, C_D)` of the disc (radius 2 m, 30 m/s) in a 16 x 16 x 24 m box
/// of `n x n x 1.5 n` cells, averaged over the last 0.2 s of 0.8 s (4.5 diameters of travel
/// before the window).
fn disc(n: usize) -> (f64, f64) {
    let mesh = circular_membrane(R, 12, 1);
    let mut st = State::at_rest(&mesh.nodes);
    st.vz.iter_mut().for_each(|x| *x = V);
    let np = st.len();
    let fp = paradyn_fluid::Params {
        cells: Cells::Each([n, n, n * 3 / 2]),
        length_m: Some([16.0, 16.0, 24.0]),
        lower_m: Some([-8.0, -8.0, -8.0]),
        boundaries: Some(Boundaries::all(Boundary::FarField)),
        ..paradyn_fluid::Params::default()
    };
    let mut fl = Fluid::new(&fp, Ambient::still(RHO, 1e5), [0.0; 3]).unwrap();
    let params = Params {
        porosity: Porosity::Impermeable,
        penalty_factor: 10.0,
        ..Params::default()
    };
    let mut pen = Penalty::new(params, np).unwrap();
    let mut geom = NodeGeometry::new(np);
    let mut loads = Loads::sized(np, 0);
    let mut t = 0.0;
    let (mut pc, mut cd, mut samples) = (0.0, 0.0, 0usize);
    let q = 0.5 * RHO * V * V;
    while t < 0.8 {
        let rep = fl.step_stable([0.0, 0.0, V], 1e-3);
        assert!(rep.ok(), "{rep:?}");
        let dt = rep.dt_s;
        t += dt;
        st.z.iter_mut().for_each(|z| *z += V * dt);
        geom.update(&mesh.triangles, &st.x, &st.y, &st.z);
        for a in [&mut loads.fx, &mut loads.fy, &mut loads.fz] {
            a.iter_mut().for_each(|x| *x = 0.0);
        }
        fl.sources_mut().clear();
        let cr = pen.couple(&mut fl, &Points::from_state(&st, &geom), dt, &mut loads);
        assert!(cr.ok());
        if t > 0.6 {
            // Mean jump over the central nodes (r < R/4).
            let (mut f, mut a) = (0.0, 0.0);
            for i in 0..np {
                if mesh.nodes.x[i].hypot(mesh.nodes.y[i]) < 0.25 * R {
                    f += loads.fz[i];
                    a += geom.areas[i];
                }
            }
            pc += f / a / q;
            cd += cr.force_on_structure_n[2] / (q * std::f64::consts::PI * R * R);
            samples += 1;
        }
    }
    (pc / samples as f64, cd / samples as f64)
}

#[test]
fn disc_centre_carries_the_stagnation_to_base_pressure_jump() {
    let (p, cd) = disc(24);
    eprintln!("24 cells: centre jump {p:.3} q, C_D {cd:.3} (experiments 1.17)");
    // The penalty carries the jump across the membrane: the stagnation pressure in front,
    // q (1 + M^2 / 4), M = 0.09, minus the base pressure behind, C_p about -0.4 for a disc
    // normal to the flow (Hoerner, Fluid-Dynamic Drag, 1965, ch. 3). Within 25 %: the grid
    // puts 3 cells across the disc's radius.
    let expected = 1.0 + 0.09f64.powi(2) / 4.0 + 0.4;
    assert!(
        (p / expected - 1.0).abs() < 0.25,
        "centre pressure jump {p:.3} q, expected about {expected:.2} q"
    );
}

#[test]
fn disc_drag_error_falls_with_resolution() {
    let (_, c1) = disc(24);
    let (_, c2) = disc(40);
    eprintln!("C_D {c1:.3} (24 cells), {c2:.3} (40 cells); experiments 1.17");
    // Both over-predict (edge cells, see the module docs); the error falls at least in
    // proportion to the cell size (24/40 = 0.6: first order). From 16 cells, with two cells
    // per radius, it does not yet (2.63 -> 2.38 at 28).
    assert!(c2 > 1.17 && c1 > c2, "C_D {c1} -> {c2}");
    assert!(
        (c2 - 1.17) < 0.6 * (c1 - 1.17),
        "error {} -> {}",
        c1 - 1.17,
        c2 - 1.17
    );
}
