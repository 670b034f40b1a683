//! VTK snapshot series shared by `fluid` and the coupled runs: when one is due and the fluid
//! grid as ImageData or RectilinearGrid.

use paradyn_fluid::{cell_fields, Fluid};
use paradyn_record::vtk::{
    write_vti, write_vtr, DataArray, Encoding, ImageGrid, PvdSeries, RectilinearGrid,
};

use crate::{RunContext, SimError};

/// Whether snapshot `k` of `n` (first and last included) is due at run fraction `frac`.
pub(crate) fn snapshot_due(n: usize, k: usize, frac: f64) -> bool {
    n > 1 && k < n - 1 && frac >= k as f64 / (n - 1) as f64
}

pub(crate) fn write_snapshot(
    ctx: &RunContext,
    fluid: &Fluid,
    k: usize,
    pvd: &mut PvdSeries,
) -> Result<(), SimError> {
    let f = cell_fields(fluid.grid(), fluid.state());
    // ImageData for a uniform grid, RectilinearGrid (its face coordinates) for a stretched one.
    let name = format!("fluid_{k:04}.{}", if f.uniform { "vti" } else { "vtr" });
    let vel: Vec<[f64; 3]> = f
        .velocity
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let arrays = [
        DataArray::scalar("density", &f.density),
        DataArray::vector("velocity", &vel),
        DataArray::scalar("pressure", &f.pressure),
    ];
    if f.uniform {
        let grid = ImageGrid {
            cells: f.dims,
            origin: f.lower_corner_m,
            spacing: f.spacing_m,
        };
        write_vti(
            ctx.path("vtk").join(&name),
            &grid,
            &arrays,
            &[],
            Encoding::Base64,
        )?;
    } else {
        let o = fluid.state().origin_m;
        let faces: [Vec<f64>; 3] = std::array::from_fn(|d| {
            fluid.grid().axes[d]
                .faces
                .iter()
                .map(|x| o[d] + x)
                .collect()
        });
        let grid = RectilinearGrid {
            x: &faces[0],
            y: &faces[1],
            z: &faces[2],
        };
        write_vtr(
            ctx.path("vtk").join(&name),
            &grid,
            &arrays,
            &[],
            Encoding::Base64,
        )?;
    }
    pvd.push(fluid.state().t_s, format!("vtk/{name}"))
        .map_err(SimError::from)
}

/// A mesh of the canopy crate (a canopy, a payload, an imported mesh) in the shape
/// `positions` as `.vtu` text, ASCII, through the one VTU writer ([`paradyn_record::vtk`]):
/// triangles then segments, the part ids as the `part` cell array (which
/// [`paradyn_canopy::read_vtu`] reads back), `point_vectors` per node and `cell_scalars` per
/// cell. `name` names the file in errors.
pub fn mesh_vtu(
    name: &str,
    mesh: &paradyn_canopy::Mesh,
    positions: &paradyn_canopy::Shape,
    point_vectors: &[(&str, &paradyn_canopy::Shape)],
    cell_scalars: &[(&str, &[f64])],
) -> Result<String, SimError> {
    use paradyn_record::vtk::{vtu_text, UnstructuredMesh};
    let vectors: Vec<(&str, Vec<[f64; 3]>)> = point_vectors
        .iter()
        .map(|(n, v)| (*n, v.points()))
        .collect();
    let parts: Vec<i32> = mesh
        .cell_parts()
        .map(|p| i32::try_from(p).unwrap_or(i32::MAX))
        .collect();
    let pts = positions.points();
    let pd: Vec<DataArray> = vectors
        .iter()
        .map(|(n, v)| DataArray::vector(n, v))
        .collect();
    let cd: Vec<DataArray> = cell_scalars
        .iter()
        .map(|(n, v)| DataArray::scalar(n, v))
        .collect();
    let m = UnstructuredMesh {
        points: &pts,
        triangles: &mesh.triangles,
        lines: &mesh.segments,
        parts: &parts,
    };
    Ok(vtu_text(name, &m, &pd, &cd)?)
}
