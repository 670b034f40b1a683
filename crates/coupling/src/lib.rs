//! paradyn-coupling: the fluid-structure coupling of paradyn (paper sec. 3.2.3).
//!
//! - [`porosity`]: the fabric's Ergun permeability (eq. 27) as a per-area pressure-jump law
//!   and its inverse, the seepage velocity;
//! - [`penalty`]: the penalty coupling (eqs. 25-26) between canopy nodes and the air, with
//!   porous leakage, equal and opposite forces and a deterministic deposit order;
//! - [`loads`]: total canopy force and moment about a point, and `C_D`, `C_m`.
//!
//! A coupled step: `NodeGeometry::update` from the current canopy shape, clear the canopy
//! `Loads` and the fluid's sources, `Penalty::couple`, then step the structure and the fluid;
//! `loads::integrate_loads` gives the canopy force and moment for the flight model.
//!
//! ```
//! use paradyn_canopy::{rectangle, Loads, State};
//! use paradyn_coupling::{integrate_loads, NodeGeometry, Params, Penalty, Points};
//! use paradyn_fluid::{Ambient, Cells, Fluid};
//! let fp = paradyn_fluid::Params { cells: Cells::Each([8, 8, 8]), ..Default::default() };
//! let mut fluid = Fluid::new(&fp, Ambient::still(1.225, 101325.0), [0.0; 3]).unwrap();
//! let mesh = rectangle(0.4, 0.4, 4, 4, 1);
//! let mut st = State::at_rest(&mesh.nodes);
//! st.vz.iter_mut().for_each(|v| *v = -2.0); // moving against its +z normals
//! let n = st.len();
//! let mut geom = NodeGeometry::new(n);
//! let mut pen = Penalty::new(Params::default(), n).unwrap();
//! let mut loads = Loads::sized(n, 0);
//! let dt = fluid.stable_dt([0.0; 3]);
//! geom.update(&mesh.triangles, &st.x, &st.y, &st.z);
//! loads.clear();
//! fluid.sources_mut().clear();
//! let rep = pen.couple(&mut fluid, &Points::from_state(&st, &geom), dt, &mut loads);
//! assert!(rep.ok() && rep.force_on_structure_n[2] > 0.0);
//! let fm = integrate_loads(&st, &loads, [0.2, 0.2, 0.0]);
//! assert_eq!(fm.force_n, rep.force_on_structure_n);
//! assert!(fluid.step(dt, [0.0; 3]).ok());
//! ```
//!
//! Architecture Invariant: depends on `paradyn-core`, `paradyn-fluid`, `paradyn-canopy` and
//! numeric crates only; no file or terminal I/O.

// Index loops over several parallel structure-of-arrays slices read better than zipped
// iterators.
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is deliberate: it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod embedded;
pub mod loads;
pub mod penalty;
pub mod porosity;

pub use embedded::{Embedded, EmbeddedReport, SweptCells};
pub use loads::{coefficients, integrate, integrate_loads, Coefficients, ForceMoment, Reference};
pub use penalty::{
    penalty_pressure, CouplingReport, Deposit, Method, NodeGeometry, Params, Penalty, Points,
    Sides, State, Workspace,
};
pub use porosity::{ergun_per_thickness, Law, Porosity};
