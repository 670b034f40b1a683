//! VTK XML files for ParaView: ImageData (`.vti`) for the fluid grid, UnstructuredGrid
//! (`.vtu`) for the canopy membrane (triangles) and lines (2-node cells), and `.pvd`
//! collections for time series.
//!
//! Data are `Float64`, little endian, written either inline as base64 (`format="binary"`,
//! the default: the file stays well-formed XML) or as raw appended data
//! (`<AppendedData encoding="raw">`, smaller and faster, not strict XML). In both cases each
//! array is preceded by a `UInt64` byte count (`header_type="UInt64"`); for inline base64 the
//! count and the data are encoded together as one base64 stream, as VTK's reader expects for
//! uncompressed data.

use crate::{Error, Result};
use base64::Engine as _;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// How array data are stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Encoding {
    /// Inline base64 (`format="binary"`). Well-formed XML.
    #[default]
    Base64,
    /// Raw bytes in an `<AppendedData encoding="raw">` section.
    RawAppended,
    /// Text (`format="ascii"`), one tuple per line; floats in Rust's shortest form that
    /// reads back to the same bits. For meshes meant to be read and edited as text.
    Ascii,
}

/// A named field: `components` values per point or cell, interleaved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DataArray<'a> {
    pub name: &'a str,
    pub components: usize,
    pub values: &'a [f64],
}

impl<'a> DataArray<'a> {
    /// One value per point or cell.
    pub fn scalar(name: &'a str, values: &'a [f64]) -> Self {
        DataArray {
            name,
            components: 1,
            values,
        }
    }

    /// A 3-vector per point or cell (ParaView shows these as vectors / glyphs).
    pub fn vector(name: &'a str, values: &'a [[f64; 3]]) -> Self {
        DataArray {
            name,
            components: 3,
            values: values.as_flattened(),
        }
    }

    /// Number of tuples (points or cells) the array holds.
    pub fn tuples(&self) -> usize {
        self.values.len() / self.components.max(1)
    }
}

/// A uniform grid of `cells[0] x cells[1] x cells[2]` cells. Cell data are ordered with x
/// fastest, then y, then z (index `i + nx*(j + ny*k)`), point data likewise over
/// `(nx+1)(ny+1)(nz+1)` points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageGrid {
    pub cells: [usize; 3],
    /// Position of the corner point (0, 0, 0), m.
    pub origin: [f64; 3],
    /// Cell size along x, y, z, m.
    pub spacing: [f64; 3],
}

impl ImageGrid {
    pub fn cell_count(&self) -> usize {
        self.cells.iter().product()
    }

    pub fn point_count(&self) -> usize {
        self.cells.iter().map(|n| n + 1).product()
    }
}

/// A rectilinear grid (a stretched structured grid): the face coordinates along each axis,
/// `cells + 1` strictly increasing values per axis. Cell and point data are ordered as for
/// [`ImageGrid`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectilinearGrid<'a> {
    /// Face coordinates along x, m.
    pub x: &'a [f64],
    /// Face coordinates along y, m.
    pub y: &'a [f64],
    /// Face coordinates along z, m.
    pub z: &'a [f64],
}

impl RectilinearGrid<'_> {
    /// Cells per axis.
    pub fn cells(&self) -> [usize; 3] {
        [self.x, self.y, self.z].map(|a| a.len().saturating_sub(1))
    }

    pub fn cell_count(&self) -> usize {
        self.cells().iter().product()
    }

    pub fn point_count(&self) -> usize {
        self.x.len() * self.y.len() * self.z.len()
    }
}

/// Points with triangle and line (2-node) cells. Cells are numbered triangles first, then
/// lines, and cell data follow that order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnstructuredMesh<'a> {
    pub points: &'a [[f64; 3]],
    pub triangles: &'a [[u32; 3]],
    pub lines: &'a [[u32; 2]],
    /// Part id per cell (triangles, then lines), written as the first cell array, `part`
    /// (Int32), which mesh readers take as the part; empty: none.
    pub parts: &'a [i32],
}

impl UnstructuredMesh<'_> {
    pub fn cell_count(&self) -> usize {
        self.triangles.len() + self.lines.len()
    }
}

/// VTK cell type ids.
const VTK_LINE: u8 = 3;
const VTK_TRIANGLE: u8 = 5;

/// XML text with `& < > " '` escaped (also used by [`crate::kml`]).
pub(crate) fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Assembles one VTK XML file: the XML text, plus appended raw blocks when needed.
struct Doc {
    xml: String,
    encoding: Encoding,
    appended: Vec<u8>,
}

/// Typed data for one `<DataArray>`.
enum Values<'a> {
    F64(&'a [f64]),
    I32(&'a [i32]),
    I64(Vec<i64>),
    U8(Vec<u8>),
}

impl Values<'_> {
    fn vtk_type(&self) -> &'static str {
        match self {
            Values::F64(_) => "Float64",
            Values::I32(_) => "Int32",
            Values::I64(_) => "Int64",
            Values::U8(_) => "UInt8",
        }
    }

    fn le_bytes(&self) -> Vec<u8> {
        match self {
            Values::F64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::I32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::I64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::U8(v) => v.clone(),
        }
    }

    /// The values as text, `components` per line, each line indented by `pad`.
    fn text(&self, components: usize, pad: &str) -> String {
        fn lines<T: std::fmt::Display>(v: &[T], components: usize, pad: &str) -> String {
            let mut out = String::new();
            for tuple in v.chunks(components.max(1)) {
                out.push_str(pad);
                for (k, x) in tuple.iter().enumerate() {
                    if k > 0 {
                        out.push(' ');
                    }
                    let _ = write!(out, "{x}");
                }
                out.push('\n');
            }
            out
        }
        match self {
            Values::F64(v) => lines(v, components, pad),
            Values::I32(v) => lines(v, components, pad),
            Values::I64(v) => lines(v, components, pad),
            Values::U8(v) => lines(v, components, pad),
        }
    }
}

impl Doc {
    fn new(kind: &str, encoding: Encoding) -> Self {
        let mut xml = String::new();
        xml.push_str("<?xml version=\"1.0\"?>\n");
        let _ = writeln!(
            xml,
            "<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
        );
        Doc {
            xml,
            encoding,
            appended: Vec::new(),
        }
    }

    fn array(&mut self, name: &str, components: usize, values: Values<'_>, indent: usize) {
        let pad = " ".repeat(indent);
        if self.encoding == Encoding::Ascii {
            let _ = writeln!(
                self.xml,
                "{pad}<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{components}\" format=\"ascii\">",
                values.vtk_type(),
                xml_escape(name)
            );
            self.xml
                .push_str(&values.text(components, &format!("{pad}  ")));
            let _ = writeln!(self.xml, "{pad}</DataArray>");
            return;
        }
        let bytes = values.le_bytes();
        let _ = write!(
            self.xml,
            "{pad}<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{components}\" ",
            values.vtk_type(),
            xml_escape(name)
        );
        match self.encoding {
            Encoding::Base64 => {
                let mut block = Vec::with_capacity(8 + bytes.len());
                block.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
                block.extend_from_slice(&bytes);
                self.xml.push_str("format=\"binary\">\n");
                self.xml.push_str(&pad);
                self.xml.push_str("  ");
                base64::engine::general_purpose::STANDARD.encode_string(&block, &mut self.xml);
                let _ = writeln!(self.xml, "\n{pad}</DataArray>");
            }
            Encoding::RawAppended => {
                let _ = writeln!(
                    self.xml,
                    "format=\"appended\" offset=\"{}\"/>",
                    self.appended.len()
                );
                self.appended
                    .extend_from_slice(&(bytes.len() as u64).to_le_bytes());
                self.appended.extend_from_slice(&bytes);
            }
            Encoding::Ascii => unreachable!("written above"),
        }
    }

    /// The `connectivity` array; as text one cell per line (cell `c` ends at `offsets[c]`).
    fn connectivity(&mut self, connectivity: Vec<i64>, offsets: &[i64], indent: usize) {
        if self.encoding != Encoding::Ascii {
            self.array("connectivity", 1, Values::I64(connectivity), indent);
            return;
        }
        let pad = " ".repeat(indent);
        let _ = writeln!(
            self.xml,
            "{pad}<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
        );
        let mut start = 0;
        for &end in offsets {
            let cell = &connectivity[start..end as usize];
            start = end as usize;
            let _ = write!(self.xml, "{pad}  ");
            for (k, i) in cell.iter().enumerate() {
                let _ = write!(self.xml, "{}{i}", if k > 0 { " " } else { "" });
            }
            self.xml.push('\n');
        }
        let _ = writeln!(self.xml, "{pad}</DataArray>");
    }

    fn fields(&mut self, tag: &str, arrays: &[DataArray<'_>], indent: usize) {
        self.fields_after(tag, None, arrays, indent);
    }

    /// `fields` with an integer array `first` (name, values) ahead of `arrays`.
    fn fields_after(
        &mut self,
        tag: &str,
        first: Option<(&str, &[i32])>,
        arrays: &[DataArray<'_>],
        indent: usize,
    ) {
        let pad = " ".repeat(indent);
        if arrays.is_empty() && first.is_none() {
            let _ = writeln!(self.xml, "{pad}<{tag}/>");
            return;
        }
        // Tell ParaView which arrays to show first.
        let scalars = first
            .map(|f| f.0)
            .or_else(|| arrays.iter().find(|a| a.components == 1).map(|a| a.name));
        let vectors = arrays.iter().find(|a| a.components == 3).map(|a| a.name);
        let _ = write!(self.xml, "{pad}<{tag}");
        if let Some(s) = scalars {
            let _ = write!(self.xml, " Scalars=\"{}\"", xml_escape(s));
        }
        if let Some(v) = vectors {
            let _ = write!(self.xml, " Vectors=\"{}\"", xml_escape(v));
        }
        self.xml.push_str(">\n");
        if let Some((name, v)) = first {
            self.array(name, 1, Values::I32(v), indent + 2);
        }
        for a in arrays {
            self.array(a.name, a.components, Values::F64(a.values), indent + 2);
        }
        let _ = writeln!(self.xml, "{pad}</{tag}>");
    }

    fn write(mut self, path: &Path) -> Result<()> {
        let file = std::fs::File::create(path).map_err(Error::io(path))?;
        let mut out = std::io::BufWriter::new(file);
        let io = Error::io(path);
        let res = (|| {
            out.write_all(self.xml.as_bytes())?;
            if self.encoding == Encoding::RawAppended {
                out.write_all(b"  <AppendedData encoding=\"raw\">\n   _")?;
                out.write_all(&self.appended)?;
                out.write_all(b"\n  </AppendedData>\n")?;
            }
            out.write_all(b"</VTKFile>\n")?;
            out.flush()
        })();
        self.xml.clear();
        res.map_err(io)
    }
}

/// [`check_arrays`] for a grid file's cell and point data.
fn check_grid_arrays(
    path: &Path,
    cell_data: &[DataArray<'_>],
    cells: usize,
    point_data: &[DataArray<'_>],
    points: usize,
) -> Result<()> {
    let name = path.display().to_string();
    check_arrays(&name, "cell", cell_data, cells)?;
    check_arrays(&name, "point", point_data, points)
}

fn check_arrays(name: &str, what: &str, arrays: &[DataArray<'_>], tuples: usize) -> Result<()> {
    for a in arrays {
        if a.components == 0 || a.values.len() != a.components * tuples {
            return Err(Error::InvalidInput(format!(
                "{name}: {what} array `{}` has {} values, expected {} ({tuples} x {} components)",
                a.name,
                a.values.len(),
                a.components * tuples,
                a.components
            )));
        }
    }
    Ok(())
}

fn fmt3(v: [f64; 3]) -> String {
    format!("{:?} {:?} {:?}", v[0], v[1], v[2])
}

/// Writes a `.vti` ImageData file with cell data (and optionally point data).
pub fn write_vti(
    path: impl AsRef<Path>,
    grid: &ImageGrid,
    cell_data: &[DataArray<'_>],
    point_data: &[DataArray<'_>],
    encoding: Encoding,
) -> Result<()> {
    let path = path.as_ref();
    if grid.cells.contains(&0) || grid.spacing.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(Error::InvalidInput(format!(
            "{}: grid needs at least one cell per axis and positive spacing, got cells {:?} spacing {:?}",
            path.display(),
            grid.cells,
            grid.spacing
        )));
    }
    check_grid_arrays(
        path,
        cell_data,
        grid.cell_count(),
        point_data,
        grid.point_count(),
    )?;
    let [nx, ny, nz] = grid.cells;
    let extent = format!("0 {nx} 0 {ny} 0 {nz}");
    let mut doc = Doc::new("ImageData", encoding);
    let _ = writeln!(
        doc.xml,
        "  <ImageData WholeExtent=\"{extent}\" Origin=\"{}\" Spacing=\"{}\">",
        fmt3(grid.origin),
        fmt3(grid.spacing)
    );
    let _ = writeln!(doc.xml, "    <Piece Extent=\"{extent}\">");
    doc.fields("PointData", point_data, 6);
    doc.fields("CellData", cell_data, 6);
    doc.xml.push_str("    </Piece>\n  </ImageData>\n");
    doc.write(path)
}

/// Writes a `.vtr` RectilinearGrid file (for stretched grids) with cell and point data.
pub fn write_vtr(
    path: impl AsRef<Path>,
    grid: &RectilinearGrid<'_>,
    cell_data: &[DataArray<'_>],
    point_data: &[DataArray<'_>],
    encoding: Encoding,
) -> Result<()> {
    let path = path.as_ref();
    for (name, a) in [("x", grid.x), ("y", grid.y), ("z", grid.z)] {
        let ok =
            a.len() >= 2 && a.iter().all(|v| v.is_finite()) && a.windows(2).all(|w| w[1] > w[0]);
        if !ok {
            return Err(Error::InvalidInput(format!(
                "{}: {name} coordinates need at least two finite, strictly increasing values, got {} values",
                path.display(),
                a.len()
            )));
        }
    }
    check_grid_arrays(
        path,
        cell_data,
        grid.cell_count(),
        point_data,
        grid.point_count(),
    )?;
    let [nx, ny, nz] = grid.cells();
    let extent = format!("0 {nx} 0 {ny} 0 {nz}");
    let mut doc = Doc::new("RectilinearGrid", encoding);
    let _ = writeln!(doc.xml, "  <RectilinearGrid WholeExtent=\"{extent}\">");
    let _ = writeln!(doc.xml, "    <Piece Extent=\"{extent}\">");
    doc.fields("PointData", point_data, 6);
    doc.fields("CellData", cell_data, 6);
    doc.xml.push_str("      <Coordinates>\n");
    for (name, a) in [("x", grid.x), ("y", grid.y), ("z", grid.z)] {
        doc.array(name, 1, Values::F64(a), 8);
    }
    doc.xml
        .push_str("      </Coordinates>\n    </Piece>\n  </RectilinearGrid>\n");
    doc.write(path)
}

/// Writes a `.vtu` UnstructuredGrid of triangles and lines with point and cell data.
pub fn write_vtu(
    path: impl AsRef<Path>,
    mesh: &UnstructuredMesh<'_>,
    point_data: &[DataArray<'_>],
    cell_data: &[DataArray<'_>],
    encoding: Encoding,
) -> Result<()> {
    let path = path.as_ref();
    vtu_doc(
        &path.display().to_string(),
        mesh,
        point_data,
        cell_data,
        encoding,
    )?
    .write(path)
}

/// The `.vtu` of [`write_vtu`] as text, [`Encoding::Ascii`] (for a caller that writes the
/// file itself, atomically, or keeps it in memory); `name` names the file in errors.
pub fn vtu_text(
    name: &str,
    mesh: &UnstructuredMesh<'_>,
    point_data: &[DataArray<'_>],
    cell_data: &[DataArray<'_>],
) -> Result<String> {
    let doc = vtu_doc(name, mesh, point_data, cell_data, Encoding::Ascii)?;
    Ok(doc.xml + "</VTKFile>\n")
}

/// The document of [`write_vtu`]; `name` names the file in errors.
fn vtu_doc(
    name: &str,
    mesh: &UnstructuredMesh<'_>,
    point_data: &[DataArray<'_>],
    cell_data: &[DataArray<'_>],
    encoding: Encoding,
) -> Result<Doc> {
    let np = mesh.points.len();
    let bad = mesh
        .triangles
        .iter()
        .flat_map(|t| t.iter())
        .chain(mesh.lines.iter().flat_map(|l| l.iter()))
        .find(|&&i| i as usize >= np);
    if let Some(i) = bad {
        return Err(Error::InvalidInput(format!(
            "{}: cell refers to point {i}, but the mesh has {np} points",
            name
        )));
    }
    check_arrays(name, "point", point_data, np)?;
    check_arrays(name, "cell", cell_data, mesh.cell_count())?;
    if !mesh.parts.is_empty() && mesh.parts.len() != mesh.cell_count() {
        return Err(Error::InvalidInput(format!(
            "{name}: {} part ids for {} cells",
            mesh.parts.len(),
            mesh.cell_count()
        )));
    }

    let mut connectivity = Vec::with_capacity(3 * mesh.triangles.len() + 2 * mesh.lines.len());
    let mut offsets = Vec::with_capacity(mesh.cell_count());
    let mut types = Vec::with_capacity(mesh.cell_count());
    for t in mesh.triangles {
        connectivity.extend(t.iter().map(|&i| i64::from(i)));
        offsets.push(connectivity.len() as i64);
        types.push(VTK_TRIANGLE);
    }
    for l in mesh.lines {
        connectivity.extend(l.iter().map(|&i| i64::from(i)));
        offsets.push(connectivity.len() as i64);
        types.push(VTK_LINE);
    }

    let mut doc = Doc::new("UnstructuredGrid", encoding);
    doc.xml.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        doc.xml,
        "    <Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{}\">",
        mesh.cell_count()
    );
    doc.fields("PointData", point_data, 6);
    let parts = (!mesh.parts.is_empty()).then_some(("part", mesh.parts));
    doc.fields_after("CellData", parts, cell_data, 6);
    doc.xml.push_str("      <Points>\n");
    doc.array("Points", 3, Values::F64(mesh.points.as_flattened()), 8);
    doc.xml.push_str("      </Points>\n      <Cells>\n");
    doc.connectivity(connectivity, &offsets, 8);
    doc.array("offsets", 1, Values::I64(offsets), 8);
    doc.array("types", 1, Values::U8(types), 8);
    doc.xml
        .push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n");
    Ok(doc)
}

/// A `.pvd` collection: a time series of VTK files. Every [`push`](Self::push) rewrites the
/// `.pvd` (atomically), so the collection on disk is always complete up to the last step,
/// also when the run stops early.
#[derive(Clone, Debug)]
pub struct PvdSeries {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdSeries {
    /// A new, empty series to be written at `path` (nothing is written until the first push).
    pub fn new(path: impl AsRef<Path>) -> Self {
        PvdSeries {
            path: path.as_ref().to_path_buf(),
            entries: Vec::new(),
        }
    }

    /// A series continued from `entries` (a resumed run's snapshots so far), rewriting the
    /// `.pvd` at `path` to hold exactly those.
    pub fn resumed(path: impl AsRef<Path>, entries: Vec<(f64, String)>) -> Result<Self> {
        let s = PvdSeries {
            path: path.as_ref().to_path_buf(),
            entries,
        };
        if !s.entries.is_empty() {
            s.write()?;
        }
        Ok(s)
    }

    /// The `.pvd` path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `(time, file)` entries so far; files relative to the `.pvd`'s directory.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Appends `(time_s, file)` and rewrites the `.pvd`. `file` may be relative to the
    /// `.pvd`'s directory or a path inside it (it is then made relative).
    pub fn push(&mut self, time_s: f64, file: impl AsRef<Path>) -> Result<()> {
        let file = file.as_ref();
        let dir = self.path.parent().unwrap_or(Path::new(""));
        let rel = file.strip_prefix(dir).unwrap_or(file);
        let rel: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        self.entries.push((time_s, rel.join("/")));
        self.write()
    }

    fn write(&self) -> Result<()> {
        let mut xml = String::from("<?xml version=\"1.0\"?>\n");
        xml.push_str(
            "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, f) in &self.entries {
            let _ = writeln!(
                xml,
                "    <DataSet timestep=\"{t:?}\" group=\"\" part=\"0\" file=\"{}\"/>",
                xml_escape(f)
            );
        }
        xml.push_str("  </Collection>\n</VTKFile>\n");
        crate::rundir::write_atomic(&self.path, xml.as_bytes())
    }
}

#[cfg(test)]
mod tests;
