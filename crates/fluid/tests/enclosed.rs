//! `Fluid::enclosed_cells`: the cells a closed set of walls seals off from the boundary.

use paradyn_fluid::{Ambient, Cells, Fluid, Params, Wall};

fn fluid() -> Fluid {
    let params = Params {
        cells: Cells::Each([10, 9, 8]),
        ..Params::default()
    };
    let amb = Ambient {
        rho: 1.2,
        p: 1e5,
        velocity: [0.0; 3],
    };
    Fluid::new(&params, amb, [0.0; 3]).unwrap()
}

/// The walls around the block of cells `lo..=hi` (every face between a cell of the block and
/// one outside it).
fn box_walls(lo: [u32; 3], hi: [u32; 3]) -> Vec<Wall> {
    let mut w = Vec::new();
    for d in 0..3 {
        let (e1, e2) = ((d + 1) % 3, (d + 2) % 3);
        for a in lo[e1]..=hi[e1] {
            for b in lo[e2]..=hi[e2] {
                for left in [lo[d] - 1, hi[d]] {
                    let mut c = [0u32; 3];
                    c[d] = left;
                    c[e1] = a;
                    c[e2] = b;
                    w.push(Wall {
                        axis: d as u8,
                        left: c,
                        velocity: 0.0,
                        a: f64::INFINITY,
                        b: 0.0,
                    });
                }
            }
        }
    }
    w
}

#[test]
fn a_closed_set_of_walls_encloses_its_cells_and_an_open_one_none() {
    let mut f = fluid();
    assert!(f.enclosed_cells().is_empty(), "no walls");
    let (lo, hi) = ([3, 2, 2], [5, 5, 4]);
    let walls = box_walls(lo, hi);
    f.set_walls(&walls);
    let g = f.grid().clone();
    let mut want = Vec::new();
    for k in lo[2]..=hi[2] {
        for j in lo[1]..=hi[1] {
            for i in lo[0]..=hi[0] {
                want.push(g.idx(i as usize, j as usize, k as usize));
            }
        }
    }
    want.sort_unstable();
    assert_eq!(f.enclosed_cells(), want);
    // One wall face missing: the inside leaks, nothing is enclosed.
    f.set_walls(&walls[1..]);
    assert!(f.enclosed_cells().is_empty());
}
