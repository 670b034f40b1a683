//! The sponge layer ([`paradyn_fluid::sponge`]): an isentropic vortex carried out through a
//! far-field face leaves less behind with the sponge than with the characteristic far field
//! alone; the ambient stream is left bit for bit; the result does not depend on the thread
//! count.

use paradyn_fluid::problems::{vortex_exact, VortexProblem};
use paradyn_fluid::{prim_to_cons, Ambient, Cells, Fluid, Params, Sponge};

const N: usize = 64;

fn vortex() -> VortexProblem {
    VortexProblem {
        beta: 5.0,
        velocity: [0.5, 0.0],
        length_m: 10.0,
        t_end_s: 1.0,
    }
}

/// The fluid in a 10 m box (-5..5) with the vortex at the centre in a stream of 0.5 along +x.
fn setup(sponge: Option<Sponge>) -> Fluid {
    let params = Params {
        cells: Cells::Each([N, N, 2]),
        length_m: Some([10.0, 10.0, 10.0 / N as f64 * 2.0]),
        sponge,
        ..Params::default()
    };
    let amb = Ambient {
        rho: 1.0,
        p: 1.0,
        velocity: [0.5, 0.0, 0.0],
    };
    let mut f = Fluid::new(&params, amb, [0.0; 3]).unwrap();
    let g = f.grid().clone();
    let st = f.state_mut();
    for k in 0..2 {
        for j in 0..N {
            for i in 0..N {
                let x = g.centre(i, j, k);
                let w = vortex_exact(&vortex(), 1.4, x[0], x[1], 0.0);
                let u = prim_to_cons(1.4, w);
                let c = g.idx(i, j, k);
                for (uv, x) in st.u.iter_mut().zip(u) {
                    uv[c] = x;
                }
            }
        }
    }
    f
}

/// Perturbation energy: sum over cells of `|u - u_amb|^2 + ((p - p_amb) / (rho c))^2`.
fn perturbation(f: &Fluid) -> f64 {
    let st = f.state();
    let c2 = 1.4;
    (0..f.grid().n_cells())
        .map(|c| {
            let w = st.prim(c);
            (w[1] - 0.5).powi(2) + w[2].powi(2) + w[3].powi(2) + (w[4] - 1.0).powi(2) / c2
        })
        .sum()
}

/// Run until `t` (the vortex centre reaches the outlet at 10 s and its core has left by 16 s).
fn run(f: &mut Fluid, t: f64) {
    while f.state().t_s < t {
        let dt_max = t - f.state().t_s;
        let r = f.step_stable([0.0; 3], dt_max);
        assert!(r.ok(), "{r:?}");
    }
}

#[test]
fn a_vortex_leaves_through_the_sponge_with_less_reflection() {
    let mut plain = setup(None);
    let mut sponged = setup(Some(Sponge::default()));
    let e0 = perturbation(&plain);
    run(&mut plain, 24.0);
    run(&mut sponged, 24.0);
    let (ep, es) = (perturbation(&plain) / e0, perturbation(&sponged) / e0);
    eprintln!(
        "residual perturbation energy after the vortex left: far field {ep:.3e}, sponge {es:.3e}"
    );
    assert!(es < 0.5 * ep, "sponge {es:.3e} vs far field {ep:.3e}");
}

#[test]
fn the_ambient_stream_is_untouched_and_threads_do_not_matter() {
    let params = Params {
        cells: Cells::Each([16, 12, 10]),
        sponge: Some(Sponge {
            cells: 3,
            strength: 10.0,
        }),
        ..Params::default()
    };
    let amb = Ambient {
        rho: 1.1,
        p: 9.1e4,
        velocity: [3.0, -2.0, 30.0],
    };
    let mut f = Fluid::new(&params, amb, [0.0; 3]).unwrap();
    let u0 = f.state().u.clone();
    for _ in 0..5 {
        assert!(f.step_stable([1.0, 0.0, 25.0], 1e-3).ok());
    }
    assert_eq!(f.state().u, u0, "the ambient stream changed");
    // The vortex with 1 and 2 threads.
    let go = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut f = setup(Some(Sponge::default()));
                run(&mut f, 12.0);
                f.state().u.clone()
            })
    };
    assert_eq!(go(1), go(2));
}
