//! A rigid impermeable disc moving face-on through still air, coupled by the penalty method:
//! the pressure jump at its centre (stagnation in front, base pressure behind). The total drag is printed, not asserted: the rim's
//! penalty over-predicts it (see the module docs of `penalty`, "Free edges").

use paradyn_canopy::{circular_membrane, Loads, State};
use paradyn_coupling::{NodeGeometry, Params, Penalty, Points, Porosity};
use paradyn_fluid::{Ambient, Boundaries, Boundary, Cells, Fluid};

#[test]
fn disc_centre_carries_the_stagnation_to_base_pressure_jump() {
    let (r, v, rho) = (2.0, -30.0, 1.2);
    let mesh = circular_membrane(r, 12, 1);
    let mut st = State::at_rest(&mesh.nodes);
    st.vz.iter_mut().for_each(|x| *x = v);
    let n = st.len();
    let fp = paradyn_fluid::Params {
        cells: Cells::Each([24, 24, 36]),
        length_m: Some([16.0, 16.0, 24.0]),
        lower_m: Some([-8.0, -8.0, -8.0]),
        boundaries: Some(Boundaries::all(Boundary::FarField)),
        ..paradyn_fluid::Params::default()
    };
    let mut fl = Fluid::new(&fp, Ambient::still(rho, 1e5), [0.0; 3]).unwrap();
    let params = Params {
        porosity: Porosity::Impermeable,
        penalty_factor: 10.0,
        ..Params::default()
    };
    let mut pen = Penalty::new(params, n).unwrap();
    let mut geom = NodeGeometry::new(n);
    let mut loads = Loads {
        fx: vec![0.0; n],
        fy: vec![0.0; n],
        fz: vec![0.0; n],
        pressure: vec![],
    };
    let (mut t, mut fz) = (0.0, 0.0);
    // Mean pressure over the central nodes (r < R/4), averaged over the last 0.2 s (after 4.5 diameters of travel).
    let (mut pc, mut samples) = (0.0, 0usize);
    while t < 0.8 {
        let rep = fl.step_stable([0.0, 0.0, v], 1e-3);
        assert!(rep.ok(), "{rep:?}");
        let dt = rep.dt_s;
        t += dt;
        st.z.iter_mut().for_each(|z| *z += v * dt);
        geom.update(&mesh.triangles, &st.x, &st.y, &st.z);
        for a in [&mut loads.fx, &mut loads.fy, &mut loads.fz] {
            a.iter_mut().for_each(|x| *x = 0.0);
        }
        fl.sources_mut().clear();
        let cr = pen.couple(&mut fl, &Points::from_state(&st, &geom), dt, &mut loads);
        assert!(cr.ok());
        if t > 0.6 {
            let (mut s, mut a) = (0.0, 0.0);
            for i in 0..n {
                let rr = mesh.nodes.x[i].hypot(mesh.nodes.y[i]);
                if rr < 0.25 * r {
                    s += loads.fz[i];
                    a += geom.areas[i];
                }
            }
            pc += s / a;
            samples += 1;
            fz = cr.force_on_structure_n[2];
        }
    }
    let q = 0.5 * rho * v * v;
    let p_centre = pc / samples as f64;
    let cd = fz / (q * std::f64::consts::PI * r * r);
    eprintln!(
        "centre pressure {p_centre:.1} Pa = {:.3} q; C_D {cd:.3} (experiments 1.17)",
        p_centre / q
    );
    // The penalty carries the jump across the membrane: the stagnation pressure in front,
    // q (1 + M^2 / 4), M = 0.09, minus the base pressure behind, C_p about -0.4 q for a disc
    // normal to the flow (Hoerner, Fluid-Dynamic Drag, 1965, ch. 3). Within 25 %: the grid
    // puts 3 cells across the disc's radius.
    let expected = 1.0 + 0.09f64.powi(2) / 4.0 + 0.4;
    assert!(
        (p_centre / q / expected - 1.0).abs() < 0.25,
        "centre pressure jump {:.3} q, expected about {expected:.2} q",
        p_centre / q
    );
    assert!(cd > 0.5, "the disc must feel a drag: C_D {cd}");
}
