//! A real canopy `Structure` (a free flat membrane) coupled to a periodic `Fluid`: the total
//! momentum of structure plus air is conserved through both solvers.

use paradyn_canopy::geometry::FabricParams;
use paradyn_canopy::{
    rectangle, Loads, PartMaterial, PartMaterials, SolverParams, State, StepInput, Structure,
};
use paradyn_coupling::{NodeGeometry, Params, Penalty, Points, Porosity};
use paradyn_fluid::{Ambient, Boundaries, Boundary, Cells, Fluid};

#[test]
fn free_membrane_hitting_still_air_conserves_total_momentum() {
    let mut mesh = rectangle(0.5, 0.5, 8, 8, 1);
    for i in 0..mesh.nodes.len() {
        mesh.nodes.x[i] -= 0.25;
        mesh.nodes.y[i] -= 0.25;
        mesh.nodes.z[i] += 0.1;
    }
    let f = FabricParams::default();
    let mats = PartMaterials {
        parts: vec![(1, PartMaterial::fabric(&f, true))],
    };
    let solver = SolverParams {
        mass_damping_per_s: 0.0,
        ..SolverParams::default()
    };
    let warp = vec![[1.0, 0.0, 0.0]; mesh.triangles.len()];
    let s = Structure::new(&mesh, &warp, &mats, &solver, None).unwrap();
    let mut st = State::at_rest(&mesh.nodes);
    st.vz.iter_mut().for_each(|v| *v = -3.0);
    let mut loads = Loads::zeros(&s);
    let mut ws = s.workspace();

    let fp = paradyn_fluid::Params {
        cells: Cells::Each([8, 8, 8]),
        length_m: Some([1.0; 3]),
        boundaries: Some(Boundaries::all(Boundary::Periodic)),
        ..paradyn_fluid::Params::default()
    };
    let mut fl = Fluid::new(&fp, Ambient::still(1.225, 101_325.0), [0.0; 3]).unwrap();
    let params = Params {
        porosity: Porosity::Impermeable,
        ..Params::default()
    };
    let mut pen = Penalty::new(params, s.nodes()).unwrap();
    let mut geom = NodeGeometry::new(s.nodes());

    // Half the still-air limit: the air set in motion must stay within the CFL limit.
    let dt = (0.5 * fl.stable_dt([0.0; 3])).min(s.stable_dt());
    let input = StepInput {
        dt,
        gravity: [0.0; 3],
        attachment: None,
    };
    s.start(&mut st, &loads, &input, &mut ws);
    let momentum = |st: &State, fl: &Fluid| -> [f64; 3] {
        let m = s.masses();
        let pf = fl.diagnostics().momentum_kgmps;
        let ps = [
            (0..st.len()).map(|i| m[i] * st.vx[i]).sum::<f64>(),
            (0..st.len()).map(|i| m[i] * st.vy[i]).sum::<f64>(),
            (0..st.len()).map(|i| m[i] * st.vz[i]).sum::<f64>(),
        ];
        [ps[0] + pf[0], ps[1] + pf[1], ps[2] + pf[2]]
    };
    let p0 = momentum(&st, &fl);
    let pz_structure0 = -3.0 * s.total_mass();
    let mut impulse = 0.0;
    for _ in 0..60 {
        geom.update(&mesh.triangles, &st.x, &st.y, &st.z);
        loads.clear();
        fl.sources_mut().clear();
        let rep = pen.couple(&mut fl, &Points::from_state(&st, &geom), dt, &mut loads);
        assert!(rep.ok());
        impulse += rep.force_on_structure_n[2] * dt;
        let r = s.step(&mut st, &loads, &input, &mut ws);
        assert!(r.non_finite_node.is_none());
        let fr = fl.step(dt, [0.0; 3]);
        assert!(fr.ok(), "{fr:?}");
    }
    // The air pushed the membrane back (along +z, opposing the motion)...
    assert!(impulse > 1e-4 * pz_structure0.abs(), "impulse {impulse}");
    let p1 = momentum(&st, &fl);
    // ...and the sum of structure and air momentum did not change.
    for d in 0..3 {
        assert!(
            (p1[d] - p0[d]).abs() < 1e-10 * pz_structure0.abs(),
            "axis {d}: {} -> {} (impulse {impulse})",
            p0[d],
            p1[d]
        );
    }
}
