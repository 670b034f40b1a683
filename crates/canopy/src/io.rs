//! Mesh text formats, without file I/O: readers take the text and a source name (for
//! `source:line` messages), writers return a `String` (the record crate writes files).
//!
//! - Gmsh `.msh` 4.1 ASCII writer and 4.0/4.1 ASCII reader: 2-node lines (type 1) and 3-node
//!   triangles (type 2); points (type 15) are skipped, other element types rejected. The part
//!   id of an element is taken from its entity's physical group: a physical name of
//!   [`crate::mesh::part::name`] gives that id, otherwise the physical tag; without a physical
//!   group the entity tag.
//! - LS-DYNA keyword subset reader: `*NODE`, `*ELEMENT_SHELL` (3 nodes, or 4 with `n4 = n3`
//!   or 0; true quadrilaterals are split into two triangles), `*ELEMENT_BEAM`,
//!   `*ELEMENT_DISCRETE` (first two nodes), `*PART` (title, then `pid`); fields fixed-width
//!   (`*NODE` I8 + 3 E16, elements I8, `*PART` I10) or comma-separated; `$` comments; other
//!   keywords are skipped. The part id is the `pid`. Writer: the same subset, comma-separated
//!   with shortest round-trip numbers (exact).
//! - VTK `.vtu` (UnstructuredGrid) reader (the writer is `paradyn_record::vtk`, the one VTU
//!   writer, which `paradyn-sim` calls with a mesh's part ids as the `part` cell array): one `Piece`,
//!   ASCII `DataArray`s only (binary and appended data refused), triangles and lines (vertices
//!   skipped, other cell types rejected), the part id from an integer `part` cell array (else
//!   0); a small hand tokenizer, no XML crate (see [`read_vtu`]).

use std::collections::HashMap;
use std::fmt::Write as _;

use paradyn_core::InputError;

use crate::mesh::{part, Mesh};

/// A malformed mesh text: where and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}:{line}: {reason}")]
pub struct MeshError {
    /// Source name given to the reader (usually the file name).
    pub source_name: String,
    /// 1-based line number (0 when the problem is not on one line, e.g. a missing section).
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

impl From<MeshError> for InputError {
    fn from(e: MeshError) -> Self {
        if e.line == 0 {
            InputError::new(e.source_name, e.reason)
        } else {
            InputError::new(format!("{}:{}", e.source_name, e.line), e.reason)
        }
    }
}

/// Largest coordinate magnitude a mesh may hold, m (a parachute is metres to tens of metres;
/// 1e300 made the cloth area infinite).
pub const MAX_COORDINATE_M: f64 = 1e5;

/// Refuse a triangle (file node tags `tags`, on line `ln`) of zero area.
fn check_triangle(
    src: &str,
    mesh: &Mesh,
    t: [u32; 3],
    tags: [u64; 3],
    ln: usize,
) -> Result<(), MeshError> {
    let p = t.map(|i| mesh.nodes.get(i as usize));
    let c = crate::mesh::triangle_cross(p);
    let sq = |a: usize, b: usize| (0..3).map(|d| (p[a][d] - p[b][d]).powi(2)).sum::<f64>();
    let area2 = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let scale = sq(1, 0).max(sq(2, 0));
    if area2.is_nan() || area2 <= 1e-12 * scale {
        return Err(l_err(
            src,
            ln,
            format!(
                "triangle on nodes {} {} {} has zero area",
                tags[0], tags[1], tags[2]
            ),
        ));
    }
    Ok(())
}

/// Refuse a mesh with nodes and no elements.
fn check_has_elements(src: &str, mesh: &Mesh) -> Result<(), MeshError> {
    if mesh.triangles.is_empty() && mesh.segments.is_empty() {
        return Err(l_err(
            src,
            0,
            format!(
                "{} nodes and no elements (triangles or segments)",
                mesh.nodes.len()
            ),
        ));
    }
    Ok(())
}

struct Lines<'a> {
    src: &'a str,
    it: std::iter::Peekable<std::iter::Enumerate<std::str::Lines<'a>>>,
    last: usize,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str, src: &'a str) -> Self {
        Self {
            src,
            it: text.lines().enumerate().peekable(),
            last: 0,
        }
    }
    fn err(&self, line: usize, reason: impl Into<String>) -> MeshError {
        MeshError {
            source_name: self.src.to_string(),
            line,
            reason: reason.into(),
        }
    }
    /// Next non-empty line (trimmed) with its 1-based number.
    fn next_line(&mut self) -> Option<(usize, &'a str)> {
        for (i, l) in self.it.by_ref() {
            let t = l.trim_end_matches('\r');
            if !t.trim().is_empty() {
                self.last = i + 1;
                return Some((i + 1, t));
            }
        }
        None
    }
    fn expect_line(&mut self, what: &str) -> Result<(usize, &'a str), MeshError> {
        let last = self.last;
        self.next_line()
            .ok_or_else(|| self.err(last, format!("unexpected end of input, expected {what}")))
    }
}

fn parse<T: std::str::FromStr>(
    l: &Lines,
    line: usize,
    tok: Option<&str>,
    what: &str,
) -> Result<T, MeshError> {
    let t = tok.ok_or_else(|| l.err(line, format!("missing {what}")))?;
    t.parse()
        .map_err(|_| l.err(line, format!("bad {what} `{t}`")))
}

/// Write a Gmsh 4.1 ASCII mesh: one entity and physical group per part (surfaces for
/// triangle parts, curves for two-node parts), named by [`part::name`].
pub fn write_gmsh(mesh: &Mesh) -> String {
    let mut tri_parts: Vec<u32> = mesh.triangle_part.clone();
    tri_parts.sort_unstable();
    tri_parts.dedup();
    let mut seg_parts: Vec<u32> = mesh.segment_part.clone();
    seg_parts.sort_unstable();
    seg_parts.dedup();
    let mut s = String::new();
    s.push_str("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n");
    let _ = writeln!(s, "{}", tri_parts.len() + seg_parts.len());
    for &p in &seg_parts {
        let _ = writeln!(s, "1 {p} \"{}\"", part::name(p));
    }
    for &p in &tri_parts {
        let _ = writeln!(s, "2 {p} \"{}\"", part::name(p));
    }
    s.push_str("$EndPhysicalNames\n$Entities\n");
    let _ = writeln!(s, "0 {} {} 0", seg_parts.len(), tri_parts.len());
    let bbox = "0 0 0 0 0 0";
    for &p in &seg_parts {
        let _ = writeln!(s, "{p} {bbox} 1 {p} 0");
    }
    for &p in &tri_parts {
        let _ = writeln!(s, "{p} {bbox} 1 {p} 0");
    }
    s.push_str("$EndEntities\n$Nodes\n");
    let n = mesh.nodes.len();
    // All nodes in one block on the first entity (gmsh accepts unclassified placement).
    let (dim, tag) = if let Some(&p) = tri_parts.first() {
        (2, p)
    } else {
        (1, seg_parts.first().copied().unwrap_or(1))
    };
    let _ = writeln!(s, "1 {n} {} {n}", if n > 0 { 1 } else { 0 });
    let _ = writeln!(s, "{dim} {tag} 0 {n}");
    for i in 0..n {
        let _ = writeln!(s, "{}", i + 1);
    }
    for i in 0..n {
        let _ = writeln!(
            s,
            "{} {} {}",
            mesh.nodes.x[i], mesh.nodes.y[i], mesh.nodes.z[i]
        );
    }
    s.push_str("$EndNodes\n$Elements\n");
    let ne = mesh.triangles.len() + mesh.segments.len();
    let _ = writeln!(
        s,
        "{} {ne} {} {ne}",
        tri_parts.len() + seg_parts.len(),
        if ne > 0 { 1 } else { 0 }
    );
    let mut tag_e = 1;
    for &p in &seg_parts {
        let idx: Vec<usize> = (0..mesh.segments.len())
            .filter(|&i| mesh.segment_part[i] == p)
            .collect();
        let _ = writeln!(s, "1 {p} 1 {}", idx.len());
        for i in idx {
            let [a, b] = mesh.segments[i];
            let _ = writeln!(s, "{tag_e} {} {}", a + 1, b + 1);
            tag_e += 1;
        }
    }
    for &p in &tri_parts {
        let idx: Vec<usize> = (0..mesh.triangles.len())
            .filter(|&i| mesh.triangle_part[i] == p)
            .collect();
        let _ = writeln!(s, "2 {p} 2 {}", idx.len());
        for i in idx {
            let [a, b, c] = mesh.triangles[i];
            let _ = writeln!(s, "{tag_e} {} {} {}", a + 1, b + 1, c + 1);
            tag_e += 1;
        }
    }
    s.push_str("$EndElements\n");
    s
}

/// Read a Gmsh 4.0 or 4.1 ASCII mesh (see the module docs).
pub fn read_gmsh(text: &str, source: &str) -> Result<Mesh, MeshError> {
    let mut l = Lines::new(text, source);
    let mut version = None;
    let mut names: HashMap<(i32, i32), String> = HashMap::new();
    let mut ent_phys: HashMap<(i32, i32), i32> = HashMap::new();
    let mut node_index: HashMap<u64, u32> = HashMap::new();
    let mut mesh = Mesh::default();
    let mut raw_tris: Vec<([u64; 3], i32, i32, usize)> = Vec::new();
    let mut raw_segs: Vec<([u64; 2], i32, i32, usize)> = Vec::new();
    let mut saw_nodes = false;
    while let Some((ln, line)) = l.next_line() {
        let head = line.trim();
        match head {
            "$MeshFormat" => {
                let (ln2, v) = l.expect_line("the format line")?;
                let mut t = v.split_whitespace();
                let ver: f64 = parse(&l, ln2, t.next(), "version")?;
                let ft: i32 = parse(&l, ln2, t.next(), "file type")?;
                if !(4.0..4.2).contains(&ver) {
                    return Err(l.err(
                        ln2,
                        format!("unsupported msh version {ver} (4.0 or 4.1 expected)"),
                    ));
                }
                if ft != 0 {
                    return Err(l.err(ln2, "binary msh is not supported (file type must be 0)"));
                }
                version = Some(ver);
                skip_to(&mut l, "$EndMeshFormat")?;
            }
            "$PhysicalNames" => {
                let (ln2, c) = l.expect_line("the number of names")?;
                let n: usize = parse(&l, ln2, c.split_whitespace().next(), "count")?;
                for _ in 0..n {
                    let (ln3, r) = l.expect_line("a physical name")?;
                    let mut t = r.split_whitespace();
                    let dim: i32 = parse(&l, ln3, t.next(), "dimension")?;
                    let tag: i32 = parse(&l, ln3, t.next(), "physical tag")?;
                    let rest = r.splitn(3, char::is_whitespace).nth(2).unwrap_or("").trim();
                    names.insert((dim, tag), rest.trim_matches('"').to_string());
                }
                skip_to(&mut l, "$EndPhysicalNames")?;
            }
            "$Entities" => {
                let ver = version.ok_or_else(|| l.err(ln, "$Entities before $MeshFormat"))?;
                let (ln2, c) = l.expect_line("entity counts")?;
                let mut t = c.split_whitespace();
                let mut counts = [0usize; 4];
                for (d, cnt) in counts.iter_mut().enumerate() {
                    *cnt = parse(&l, ln2, t.next(), &format!("number of {d}-d entities"))?;
                }
                for (d, &cnt) in counts.iter().enumerate() {
                    for _ in 0..cnt {
                        let (ln3, r) = l.expect_line("an entity")?;
                        let tok: Vec<&str> = r.split_whitespace().collect();
                        let tag: i32 = parse(&l, ln3, tok.first().copied(), "entity tag")?;
                        // Points: tag x y z (4.1) or tag 6 bbox values (4.0); others: tag + 6 bbox.
                        let np_at = if d == 0 && ver >= 4.1 { 4 } else { 7 };
                        let np: usize =
                            parse(&l, ln3, tok.get(np_at).copied(), "physical tag count")?;
                        if np > 0 {
                            let p: i32 =
                                parse(&l, ln3, tok.get(np_at + 1).copied(), "physical tag")?;
                            ent_phys.insert((d as i32, tag), p.abs());
                        }
                    }
                }
                skip_to(&mut l, "$EndEntities")?;
            }
            "$Nodes" => {
                let ver = version.ok_or_else(|| l.err(ln, "$Nodes before $MeshFormat"))?;
                saw_nodes = true;
                let (ln2, c) = l.expect_line("node counts")?;
                let mut t = c.split_whitespace();
                let blocks: usize = parse(&l, ln2, t.next(), "number of node blocks")?;
                let total: usize = parse(&l, ln2, t.next(), "number of nodes")?;
                for _ in 0..blocks {
                    let (ln3, b) = l.expect_line("a node block header")?;
                    let tok: Vec<&str> = b.split_whitespace().collect();
                    let param: i32 = parse(&l, ln3, tok.get(2).copied(), "parametric flag")?;
                    let nb: usize = parse(&l, ln3, tok.get(3).copied(), "block size")?;
                    if param != 0 {
                        return Err(l.err(ln3, "parametric nodes are not supported"));
                    }
                    if ver >= 4.1 {
                        // Grown from the data, never from the header's count.
                        let mut tags = Vec::with_capacity(nb.min(4096));
                        for _ in 0..nb {
                            let (ln4, r) = l.expect_line("a node tag")?;
                            tags.push((
                                ln4,
                                parse::<u64>(&l, ln4, r.split_whitespace().next(), "node tag")?,
                            ));
                        }
                        for (ln4, tag) in tags {
                            let (ln5, r) = l.expect_line("node coordinates")?;
                            let mut t = r.split_whitespace();
                            let p = [
                                parse(&l, ln5, t.next(), "x")?,
                                parse(&l, ln5, t.next(), "y")?,
                                parse(&l, ln5, t.next(), "z")?,
                            ];
                            add_node(source, &mut mesh, &mut node_index, tag, p, ln4)?;
                        }
                    } else {
                        for _ in 0..nb {
                            let (ln4, r) = l.expect_line("a node")?;
                            let mut t = r.split_whitespace();
                            let tag: u64 = parse(&l, ln4, t.next(), "node tag")?;
                            let p = [
                                parse(&l, ln4, t.next(), "x")?,
                                parse(&l, ln4, t.next(), "y")?,
                                parse(&l, ln4, t.next(), "z")?,
                            ];
                            add_node(source, &mut mesh, &mut node_index, tag, p, ln4)?;
                        }
                    }
                }
                if mesh.nodes.len() != total {
                    return Err(l.err(
                        ln2,
                        format!(
                            "header promises {total} nodes, blocks hold {}",
                            mesh.nodes.len()
                        ),
                    ));
                }
                skip_to(&mut l, "$EndNodes")?;
            }
            "$Elements" => {
                let ver = version.ok_or_else(|| l.err(ln, "$Elements before $MeshFormat"))?;
                let (ln2, c) = l.expect_line("element counts")?;
                let blocks: usize = parse(
                    &l,
                    ln2,
                    c.split_whitespace().next(),
                    "number of element blocks",
                )?;
                for _ in 0..blocks {
                    let (ln3, b) = l.expect_line("an element block header")?;
                    let mut t = b.split_whitespace();
                    let (a0, a1): (i32, i32) = (
                        parse(&l, ln3, t.next(), "entity")?,
                        parse(&l, ln3, t.next(), "entity")?,
                    );
                    // 4.1: dim tag; 4.0: tag dim.
                    let (dim, tag) = if ver >= 4.1 { (a0, a1) } else { (a1, a0) };
                    let ty: i32 = parse(&l, ln3, t.next(), "element type")?;
                    let nb: usize = parse(&l, ln3, t.next(), "block size")?;
                    let nn = match ty {
                        1 => 2,
                        2 => 3,
                        15 => 1,
                        _ => return Err(l.err(ln3, format!("unsupported element type {ty} (lines 1, triangles 2 and points 15 only)"))),
                    };
                    for _ in 0..nb {
                        let (ln4, r) = l.expect_line("an element")?;
                        let tok: Vec<&str> = r.split_whitespace().collect();
                        if tok.len() != nn + 1 {
                            return Err(l.err(
                                ln4,
                                format!(
                                    "element of type {ty} needs {} numbers, got {}",
                                    nn + 1,
                                    tok.len()
                                ),
                            ));
                        }
                        let mut v = [0u64; 3];
                        for k in 0..nn {
                            v[k] = parse(&l, ln4, Some(tok[k + 1]), "node tag")?;
                        }
                        match ty {
                            1 => raw_segs.push(([v[0], v[1]], dim, tag, ln4)),
                            2 => raw_tris.push((v, dim, tag, ln4)),
                            _ => {}
                        }
                    }
                }
                skip_to(&mut l, "$EndElements")?;
            }
            h if h.starts_with('$') => {
                let end = format!("$End{}", &h[1..]);
                skip_to(&mut l, &end)?;
            }
            _ => {
                return Err(l.err(
                    ln,
                    format!("expected a section such as $Nodes, got `{head}`"),
                ))
            }
        }
    }
    if version.is_none() {
        return Err(l.err(0, "no $MeshFormat section"));
    }
    if !saw_nodes {
        return Err(l.err(0, "no $Nodes section"));
    }
    let part_of = |dim: i32, tag: i32| -> u32 {
        match ent_phys.get(&(dim, tag)) {
            Some(&p) => names
                .get(&(dim, p))
                .and_then(|n| part::from_name(n))
                .unwrap_or(p as u32),
            None => tag.unsigned_abs(),
        }
    };
    let find = |tag: u64, ln: usize| -> Result<u32, MeshError> {
        node_index
            .get(&tag)
            .copied()
            .ok_or_else(|| l.err(ln, format!("element refers to unknown node {tag}")))
    };
    for (v, dim, tag, ln) in raw_tris {
        let t = [find(v[0], ln)?, find(v[1], ln)?, find(v[2], ln)?];
        check_triangle(source, &mesh, t, v, ln)?;
        mesh.triangles.push(t);
        mesh.triangle_part.push(part_of(dim, tag));
    }
    for (v, dim, tag, ln) in raw_segs {
        mesh.segments.push([find(v[0], ln)?, find(v[1], ln)?]);
        mesh.segment_part.push(part_of(dim, tag));
    }
    check_has_elements(source, &mesh)?;
    mesh.check().map_err(|e| l.err(0, e))?;
    Ok(mesh)
}

fn add_node(
    src: &str,
    mesh: &mut Mesh,
    index: &mut HashMap<u64, u32>,
    tag: u64,
    p: [f64; 3],
    ln: usize,
) -> Result<(), MeshError> {
    if p.iter().any(|v| !v.is_finite()) {
        return Err(l_err(
            src,
            ln,
            format!("node {tag} has non-finite coordinates"),
        ));
    }
    if p.iter().any(|v| v.abs() > MAX_COORDINATE_M) {
        return Err(l_err(
            src,
            ln,
            format!("node {tag} has a coordinate beyond {MAX_COORDINATE_M:e} m"),
        ));
    }
    if index.insert(tag, mesh.nodes.len() as u32).is_some() {
        return Err(l_err(src, ln, format!("node {tag} defined twice")));
    }
    mesh.nodes.push(p);
    Ok(())
}

fn skip_to(l: &mut Lines, end: &str) -> Result<(), MeshError> {
    while let Some((ln, line)) = l.next_line() {
        let t = line.trim();
        if t == end {
            return Ok(());
        }
        if t.starts_with('$') {
            return Err(l.err(ln, format!("expected {end}, got `{t}`")));
        }
    }
    Err(l.err(l.last, format!("missing {end}")))
}

/// Write the LS-DYNA keyword subset (comma-separated, exact numbers): `*PART` per part id
/// (title = part name; section and material ids = part id), `*NODE`, `*ELEMENT_SHELL` (triangles
/// as `n1, n2, n3, n3`), `*ELEMENT_DISCRETE` for parts named `line`, `*ELEMENT_BEAM` for the
/// other two-node parts.
pub fn write_lsdyna(mesh: &Mesh) -> String {
    let mut parts: Vec<u32> = mesh.cell_parts().collect();
    parts.sort_unstable();
    parts.dedup();
    let mut s = String::from("*KEYWORD\n$ paradyn-canopy mesh\n");
    for &p in &parts {
        let _ = writeln!(s, "*PART\n{}\n{p},{p},{p}", part::name(p));
    }
    s.push_str("*NODE\n");
    for i in 0..mesh.nodes.len() {
        let _ = writeln!(
            s,
            "{},{},{},{}",
            i + 1,
            mesh.nodes.x[i],
            mesh.nodes.y[i],
            mesh.nodes.z[i]
        );
    }
    s.push_str("*ELEMENT_SHELL\n");
    let mut eid = 1;
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let _ = writeln!(
            s,
            "{eid},{},{},{},{},{}",
            mesh.triangle_part[t],
            tri[0] + 1,
            tri[1] + 1,
            tri[2] + 1,
            tri[2] + 1
        );
        eid += 1;
    }
    for (kw, want_line) in [("*ELEMENT_BEAM", false), ("*ELEMENT_DISCRETE", true)] {
        let idx: Vec<usize> = (0..mesh.segments.len())
            .filter(|&i| (mesh.segment_part[i] == part::LINE) == want_line)
            .collect();
        if idx.is_empty() {
            continue;
        }
        let _ = writeln!(s, "{kw}");
        for i in idx {
            let [a, b] = mesh.segments[i];
            let _ = writeln!(s, "{eid},{},{},{}", mesh.segment_part[i], a + 1, b + 1);
            eid += 1;
        }
    }
    s.push_str("*END\n");
    s
}

/// Split a data card into fields: comma-separated, or fixed widths.
fn fields<'a>(line: &'a str, widths: &[usize]) -> Vec<&'a str> {
    if line.contains(',') {
        return line.split(',').map(str::trim).collect();
    }
    let mut out = Vec::new();
    let mut pos = 0;
    for &w in widths {
        if pos >= line.len() {
            break;
        }
        let end = (pos + w).min(line.len());
        out.push(line.get(pos..end).unwrap_or("").trim());
        pos = end;
    }
    out
}

/// Read the LS-DYNA keyword subset (see the module docs).
pub fn read_lsdyna(text: &str, source: &str) -> Result<Mesh, MeshError> {
    #[derive(PartialEq, Clone, Copy)]
    enum Kw {
        None,
        Node,
        Shell,
        Beam,
        Discrete,
        PartTitle,
        PartCard,
        Other,
    }
    let mut kw = Kw::None;
    let mut mesh = Mesh::default();
    let mut node_index: HashMap<u64, u32> = HashMap::new();
    let mut tris: Vec<([u64; 3], u32, usize)> = Vec::new();
    let mut segs: Vec<([u64; 2], u32, usize)> = Vec::new();
    let mut part_ids: Vec<u32> = Vec::new();
    let mut saw_keyword = false;
    for (i, raw) in text.lines().enumerate() {
        let ln = i + 1;
        let line = raw.trim_end_matches('\r');
        if line.trim().is_empty() || line.starts_with('$') {
            continue;
        }
        if let Some(k) = line.strip_prefix('*') {
            saw_keyword = true;
            let k = k
                .split_whitespace()
                .next()
                .unwrap_or("")
                .to_ascii_uppercase();
            kw = match k.as_str() {
                "NODE" => Kw::Node,
                "ELEMENT_SHELL" => Kw::Shell,
                "ELEMENT_BEAM" => Kw::Beam,
                "ELEMENT_DISCRETE" => Kw::Discrete,
                "PART" => Kw::PartTitle,
                "END" => break,
                _ => Kw::Other,
            };
            continue;
        }
        let int = |f: &[&str], k: usize, what: &str| -> Result<u64, MeshError> {
            let t = f.get(k).copied().unwrap_or("");
            if t.is_empty() {
                return Err(l_err(source, ln, format!("missing {what}")));
            }
            t.parse::<u64>()
                .map_err(|_| l_err(source, ln, format!("bad {what} `{t}`")))
        };
        match kw {
            Kw::None => {
                return Err(l_err(source, ln, "data before the first keyword"));
            }
            Kw::Other => {}
            Kw::PartTitle => kw = Kw::PartCard,
            Kw::PartCard => {
                let f = fields(line, &[10; 8]);
                part_ids.push(int(&f, 0, "part id")? as u32);
                kw = Kw::Other;
            }
            Kw::Node => {
                let f = fields(line, &[8, 16, 16, 16, 8, 8]);
                let nid = int(&f, 0, "node id")?;
                let mut p = [0.0; 3];
                for (k, v) in p.iter_mut().enumerate() {
                    let t = f.get(k + 1).copied().unwrap_or("");
                    *v = if t.is_empty() {
                        0.0
                    } else {
                        t.parse::<f64>().map_err(|_| {
                            l_err(source, ln, format!("bad coordinate `{t}` of node {nid}"))
                        })?
                    };
                }
                add_node(source, &mut mesh, &mut node_index, nid, p, ln)?;
            }
            Kw::Shell => {
                let f = fields(line, &[8; 10]);
                let pid = int(&f, 1, "part id")? as u32;
                let n: Vec<u64> = (2..6)
                    .map(|k| f.get(k).and_then(|t| t.parse::<u64>().ok()).unwrap_or(0))
                    .collect();
                if n[0] == 0 || n[1] == 0 || n[2] == 0 {
                    return Err(l_err(source, ln, "a shell needs at least 3 nodes"));
                }
                tris.push(([n[0], n[1], n[2]], pid, ln));
                if n[3] != 0 && n[3] != n[2] {
                    tris.push(([n[0], n[2], n[3]], pid, ln));
                }
            }
            Kw::Beam | Kw::Discrete => {
                let f = fields(line, &[8; 10]);
                let pid = int(&f, 1, "part id")? as u32;
                segs.push(([int(&f, 2, "node n1")?, int(&f, 3, "node n2")?], pid, ln));
            }
        }
    }
    if !saw_keyword {
        return Err(l_err(
            source,
            0,
            "no keywords found (not an LS-DYNA keyword file)",
        ));
    }
    let _ = part_ids;
    let find = |tag: u64, ln: usize| -> Result<u32, MeshError> {
        node_index
            .get(&tag)
            .copied()
            .ok_or_else(|| l_err(source, ln, format!("element refers to unknown node {tag}")))
    };
    for (v, p, ln) in tris {
        let t = [find(v[0], ln)?, find(v[1], ln)?, find(v[2], ln)?];
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(l_err(source, ln, "degenerate shell (repeated node)"));
        }
        check_triangle(source, &mesh, t, v, ln)?;
        mesh.triangles.push(t);
        mesh.triangle_part.push(p);
    }
    for (v, p, ln) in segs {
        let s = [find(v[0], ln)?, find(v[1], ln)?];
        if s[0] == s[1] {
            return Err(l_err(source, ln, "degenerate element (repeated node)"));
        }
        mesh.segments.push(s);
        mesh.segment_part.push(p);
    }
    check_has_elements(source, &mesh)?;
    Ok(mesh)
}

fn l_err(src: &str, line: usize, reason: impl Into<String>) -> MeshError {
    MeshError {
        source_name: src.to_string(),
        line,
        reason: reason.into(),
    }
}

/// One event of [`XmlTokens`].
#[derive(Debug)]
enum XmlEvent<'a> {
    /// A start tag `<name a="v" ...>` (`empty` for `<name .../>`) that begins on `line`.
    Open {
        name: &'a str,
        attrs: Vec<(&'a str, &'a str)>,
        empty: bool,
        line: usize,
    },
    /// An end tag `</name>`.
    Close { name: &'a str, line: usize },
    /// One whitespace-separated word of character data.
    Word { text: &'a str, line: usize },
}

/// A small hand-written tokenizer for the XML that VTK writes: start, end and empty tags with
/// quoted attributes, character data split into words, and skipped comments, `<?...?>`
/// declarations and `<!...>` doctypes. No entity decoding, namespaces or CDATA (refused).
///
/// Why not an XML crate: this crate depends only on `paradyn-core` and numeric crates (see the
/// crate docs); the `.vtu` subset read here (attributes of `Piece`/`DataArray` and whitespace-
/// separated numbers) needs no more than this; and the `source:line` errors need the line of
/// every number, which a tokenizer that counts newlines as it goes gives for free.
struct XmlTokens<'a> {
    s: &'a str,
    pos: usize,
    /// 1-based line of `pos`.
    line: usize,
    src: &'a str,
}

impl<'a> XmlTokens<'a> {
    fn new(s: &'a str, src: &'a str) -> Self {
        Self {
            s,
            pos: 0,
            line: 1,
            src,
        }
    }

    /// Move to byte `to`, counting the newlines passed.
    fn advance(&mut self, to: usize) {
        let b = &self.s.as_bytes()[self.pos..to];
        self.line += b.iter().filter(|&&c| c == b'\n').count();
        self.pos = to;
    }

    fn skip_ws(&mut self) {
        let b = self.s.as_bytes();
        let mut i = self.pos;
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        self.advance(i);
    }

    /// Move past the next `end`; `Err` (at `line`, where the construct began) without one.
    fn skip_past(&mut self, end: &str, what: &str, line: usize) -> Result<(), MeshError> {
        match self.s[self.pos..].find(end) {
            Some(i) => {
                self.advance(self.pos + i + end.len());
                Ok(())
            }
            None => Err(l_err(self.src, line, format!("unterminated {what}"))),
        }
    }

    /// Bytes of an XML name from `pos`, returned without moving.
    fn name_end(&self) -> usize {
        let b = self.s.as_bytes();
        let mut i = self.pos;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || b"_-:.".contains(&b[i])) {
            i += 1;
        }
        i
    }

    /// The next event, `None` at the end of the text.
    fn next_event(&mut self) -> Result<Option<XmlEvent<'a>>, MeshError> {
        let b = self.s.as_bytes();
        loop {
            self.skip_ws();
            if self.pos >= b.len() {
                return Ok(None);
            }
            let line = self.line;
            if b[self.pos] != b'<' {
                let start = self.pos;
                let mut i = start;
                while i < b.len() && !b[i].is_ascii_whitespace() && b[i] != b'<' {
                    i += 1;
                }
                self.pos = i; // no newline inside a word
                return Ok(Some(XmlEvent::Word {
                    text: &self.s[start..i],
                    line,
                }));
            }
            let rest = &self.s[self.pos..];
            if rest.starts_with("<!--") {
                self.skip_past("-->", "comment", line)?;
            } else if rest.starts_with("<![CDATA[") {
                return Err(l_err(self.src, line, "CDATA sections are not supported"));
            } else if rest.starts_with("<?") {
                self.skip_past("?>", "`<?` declaration", line)?;
            } else if rest.starts_with("<!") {
                self.skip_past(">", "`<!` declaration", line)?;
            } else if rest.starts_with("</") {
                self.advance(self.pos + 2);
                let end = self.name_end();
                let name = &self.s[self.pos..end];
                self.advance(end);
                self.skip_ws();
                if name.is_empty() || b.get(self.pos) != Some(&b'>') {
                    return Err(l_err(self.src, line, "malformed end tag"));
                }
                self.advance(self.pos + 1);
                return Ok(Some(XmlEvent::Close { name, line }));
            } else {
                self.advance(self.pos + 1);
                let end = self.name_end();
                let name = &self.s[self.pos..end];
                if name.is_empty() {
                    return Err(l_err(self.src, line, "malformed tag (`<` without a name)"));
                }
                self.advance(end);
                let mut attrs = Vec::new();
                loop {
                    self.skip_ws();
                    match b.get(self.pos) {
                        None => {
                            return Err(l_err(self.src, line, format!("unterminated <{name}> tag")))
                        }
                        Some(b'>') => {
                            self.advance(self.pos + 1);
                            return Ok(Some(XmlEvent::Open {
                                name,
                                attrs,
                                empty: false,
                                line,
                            }));
                        }
                        Some(b'/') if b.get(self.pos + 1) == Some(&b'>') => {
                            self.advance(self.pos + 2);
                            return Ok(Some(XmlEvent::Open {
                                name,
                                attrs,
                                empty: true,
                                line,
                            }));
                        }
                        Some(_) => {
                            let bad = |t: &Self| {
                                l_err(t.src, t.line, format!("malformed attribute in <{name}>"))
                            };
                            let end = self.name_end();
                            let key = &self.s[self.pos..end];
                            if key.is_empty() {
                                return Err(bad(self));
                            }
                            self.advance(end);
                            self.skip_ws();
                            if b.get(self.pos) != Some(&b'=') {
                                return Err(bad(self));
                            }
                            self.advance(self.pos + 1);
                            self.skip_ws();
                            let q = match b.get(self.pos) {
                                Some(&q) if q == b'"' || q == b'\'' => q as char,
                                _ => return Err(bad(self)),
                            };
                            let open = self.pos + 1;
                            let close =
                                self.s[open..].find(q).map(|i| open + i).ok_or_else(|| {
                                    l_err(
                                        self.src,
                                        self.line,
                                        format!("unterminated attribute `{key}`"),
                                    )
                                })?;
                            attrs.push((key, &self.s[open..close]));
                            self.advance(close + 1);
                        }
                    }
                }
            }
        }
    }
}

/// The value of attribute `key`.
fn attr<'a>(attrs: &[(&'a str, &'a str)], key: &str) -> Option<&'a str> {
    attrs.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
}

/// A `DataArray` read by [`read_vtu`]: its tag's line, type, component count and words.
struct VtuArray<'a> {
    line: usize,
    ty: &'a str,
    components: Option<&'a str>,
    words: Vec<(&'a str, usize)>,
}

/// Integer values of an array, each with its line.
type IntWords = Vec<(i64, usize)>;

/// VTK integer array types (connectivity, offsets, types and part ids may be any of them).
const VTK_INT_TYPES: [&str; 8] = [
    "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
];

/// Name of a VTK cell type (for messages).
fn vtk_cell_name(ty: i64) -> &'static str {
    match ty {
        1 => "vertex",
        2 => "poly-vertex",
        3 => "line",
        4 => "poly-line",
        5 => "triangle",
        6 => "triangle strip",
        7 => "polygon",
        8 => "pixel",
        9 => "quad",
        10 => "tetra",
        11 => "voxel",
        12 => "hexahedron",
        13 => "wedge",
        14 => "pyramid",
        21 => "quadratic edge",
        22 => "quadratic triangle",
        23 => "quadratic quad",
        24 => "quadratic tetra",
        25 => "quadratic hexahedron",
        42 => "polyhedron",
        _ => "unknown",
    }
}

/// Read a VTK XML UnstructuredGrid (`.vtu`) with one `Piece` and ASCII data arrays, such as
/// `paradyn_record::vtk::vtu_text` writes: `Points` (Float32 or Float64, 3 components), `Cells` (`connectivity`,
/// `offsets`, `types`, any integer type), and optionally an integer `CellData` array named
/// `part` (the part id per cell; 0 without it). Cells of VTK type 5 become triangles, type 3
/// segments; vertices (type 1) are skipped; any other type is refused naming the type and the
/// cell index. Other arrays (point data, other cell data, field data, VTK's information keys)
/// are ignored. Node indices are the 0-based VTK point ids (as in messages).
///
/// `format="binary"` and `format="appended"` arrays are refused (write ASCII, or use a Gmsh
/// `.msh` file). Errors carry the 1-based line of the offending number or tag, or of the
/// `Piece` tag for a count that disagrees with its `NumberOfPoints`/`NumberOfCells`.
pub fn read_vtu(text: &str, source: &str) -> Result<Mesh, MeshError> {
    const POINTS: usize = 0;
    const CONN: usize = 1;
    const OFFSETS: usize = 2;
    const TYPES: usize = 3;
    const PART: usize = 4;
    const WHAT: [&str; 5] = ["Points", "connectivity", "offsets", "types", "part"];
    let err = |line: usize, reason: String| l_err(source, line, reason);
    let mut x = XmlTokens::new(text, source);
    let mut stack: Vec<(&str, usize)> = Vec::new();
    let mut saw_root = false;
    let mut appended = false;
    let mut piece: Option<(usize, usize, usize)> = None;
    let mut arrays: [Option<VtuArray>; 5] = Default::default();
    // The array being read: slot and the stack depth of its DataArray element.
    let mut cur: Option<(usize, VtuArray, usize)> = None;
    while let Some(ev) = x.next_event()? {
        match ev {
            XmlEvent::Open {
                name,
                attrs,
                empty,
                line,
            } => {
                if !saw_root {
                    if name != "VTKFile" {
                        return Err(err(
                            line,
                            format!("expected <VTKFile>, got <{name}> (not a VTK XML file)"),
                        ));
                    }
                    if let Some(t) = attr(&attrs, "type") {
                        if t != "UnstructuredGrid" {
                            return Err(err(
                                line,
                                format!(
                                    "VTK file type `{t}` is not supported \
                                     (UnstructuredGrid .vtu only)"
                                ),
                            ));
                        }
                    }
                    saw_root = true;
                }
                let parent = stack.last().map(|s| s.0);
                match name {
                    "Piece" if parent == Some("UnstructuredGrid") => {
                        if let Some((l0, _, _)) = piece {
                            return Err(err(
                                line,
                                format!(
                                    "a second Piece (the first is on line {l0}): only \
                                     single-piece files are read"
                                ),
                            ));
                        }
                        let count = |k: &str| -> Result<usize, MeshError> {
                            let v = attr(&attrs, k)
                                .ok_or_else(|| err(line, format!("Piece lacks {k}")))?;
                            v.trim()
                                .parse()
                                .map_err(|_| err(line, format!("bad {k} `{v}`")))
                        };
                        piece = Some((line, count("NumberOfPoints")?, count("NumberOfCells")?));
                    }
                    "DataArray" => {
                        let array_name = attr(&attrs, "Name").unwrap_or("");
                        match attr(&attrs, "format").unwrap_or("ascii") {
                            "ascii" => {}
                            f @ ("binary" | "appended") => {
                                return Err(err(
                                    line,
                                    format!(
                                        "DataArray `{array_name}` has format=\"{f}\": only ASCII \
                                         arrays are read; write the .vtu with ASCII data (e.g. \
                                         ParaView's Data Mode: Ascii) or use a Gmsh .msh file"
                                    ),
                                ))
                            }
                            f => return Err(err(line, format!("unknown DataArray format `{f}`"))),
                        }
                        let slot = match (parent, array_name) {
                            (Some("Points"), _) => Some(POINTS),
                            (Some("Cells"), "connectivity") => Some(CONN),
                            (Some("Cells"), "offsets") => Some(OFFSETS),
                            (Some("Cells"), "types") => Some(TYPES),
                            (Some("CellData"), "part") => Some(PART),
                            _ => None,
                        };
                        if let Some(k) = slot {
                            if piece.is_none() {
                                return Err(err(
                                    line,
                                    format!("{} array outside a Piece", WHAT[k]),
                                ));
                            }
                            if let Some(a) = &arrays[k] {
                                return Err(err(
                                    line,
                                    format!(
                                        "a second {} array (the first is on line {})",
                                        WHAT[k], a.line
                                    ),
                                ));
                            }
                            let a = VtuArray {
                                line,
                                ty: attr(&attrs, "type").unwrap_or(""),
                                components: attr(&attrs, "NumberOfComponents"),
                                words: Vec::new(),
                            };
                            if empty {
                                arrays[k] = Some(a);
                            } else {
                                cur = Some((k, a, stack.len() + 1));
                            }
                        }
                    }
                    // Raw (possibly binary) data follows; the appended arrays were refused.
                    "AppendedData" => {
                        appended = true;
                        break;
                    }
                    _ => {}
                }
                if !empty {
                    stack.push((name, line));
                }
            }
            XmlEvent::Close { name, line } => {
                match stack.pop() {
                    Some((open, _)) if open == name => {}
                    Some((open, ol)) => {
                        return Err(err(line, format!("</{name}> closes <{open}> of line {ol}")))
                    }
                    None => return Err(err(line, format!("</{name}> without a start tag"))),
                }
                if cur.as_ref().is_some_and(|c| c.2 == stack.len() + 1) {
                    let (k, a, _) = cur.take().expect("checked");
                    arrays[k] = Some(a);
                }
            }
            XmlEvent::Word { text, line } => match &mut cur {
                // Only the array's own text (not that of nested information keys).
                Some((_, a, depth)) if *depth == stack.len() => a.words.push((text, line)),
                _ => {}
            },
        }
    }
    if !saw_root {
        return Err(err(0, "no <VTKFile> element (not a VTK XML file)".into()));
    }
    if let (Some((open, ol)), false) = (stack.last(), appended) {
        return Err(err(
            x.line,
            format!("unexpected end of input: <{open}> of line {ol} is not closed"),
        ));
    }
    let (pline, np, nc) = piece.ok_or_else(|| err(0, "no Piece in an UnstructuredGrid".into()))?;
    let [points, conn, offsets, types, part_ids] = arrays;

    // Points.
    let pts = points.ok_or_else(|| err(pline, "the Piece has no Points array".into()))?;
    if !matches!(pts.ty, "Float32" | "Float64") {
        return Err(err(
            pts.line,
            format!("Points must be Float32 or Float64, not `{}`", pts.ty),
        ));
    }
    if pts.components.map(str::trim) != Some("3") {
        return Err(err(
            pts.line,
            format!(
                "Points need NumberOfComponents=\"3\", not {}",
                pts.components.map_or("none".into(), |c| format!("\"{c}\""))
            ),
        ));
    }
    let nw = pts.words.len();
    if nw % 3 != 0 || nw / 3 != np {
        return Err(err(
            pline,
            format!(
                "NumberOfPoints=\"{np}\", but the Points array (line {}) holds {nw} numbers{}",
                pts.line,
                if nw % 3 == 0 {
                    format!(" ({} points)", nw / 3)
                } else {
                    ", not a whole number of points".into()
                }
            ),
        ));
    }
    let mut mesh = Mesh::default();
    let mut index: HashMap<u64, u32> = HashMap::new();
    for (i, c) in pts.words.chunks(3).enumerate() {
        let mut p = [0.0; 3];
        for (v, &(w, ln)) in p.iter_mut().zip(c) {
            *v = w
                .parse()
                .map_err(|_| err(ln, format!("bad coordinate `{w}` of point {i}")))?;
        }
        add_node(source, &mut mesh, &mut index, i as u64, p, c[0].1)?;
    }

    // Integer arrays, checked against the Piece's cell count where they have one value a cell.
    let ints = |a: Option<VtuArray>, k: usize| -> Result<Option<(usize, IntWords)>, MeshError> {
        let Some(a) = a else {
            return if nc == 0 || k == PART {
                Ok(None)
            } else {
                Err(err(
                    pline,
                    format!("the Piece has no Cells `{}` array", WHAT[k]),
                ))
            };
        };
        if !VTK_INT_TYPES.contains(&a.ty) {
            return Err(err(
                a.line,
                format!(
                    "the `{}` array must have an integer type, not `{}`",
                    WHAT[k], a.ty
                ),
            ));
        }
        if k != CONN && a.words.len() != nc {
            return Err(err(
                pline,
                format!(
                    "NumberOfCells=\"{nc}\", but the `{}` array (line {}) holds {} values",
                    WHAT[k],
                    a.line,
                    a.words.len()
                ),
            ));
        }
        let what = if k == PART { "part id" } else { WHAT[k] };
        let v = a
            .words
            .iter()
            .map(|&(w, ln)| {
                w.parse::<i64>()
                    .map(|v| (v, ln))
                    .map_err(|_| err(ln, format!("bad {what} `{w}`")))
            })
            .collect::<Result<_, _>>()?;
        Ok(Some((a.line, v)))
    };
    let conn = ints(conn, CONN)?.unwrap_or_default();
    let offsets = ints(offsets, OFFSETS)?.unwrap_or_default().1;
    let types = ints(types, TYPES)?.unwrap_or_default().1;
    let parts = ints(part_ids, PART)?.map(|p| p.1);

    // Cells.
    let mut start = 0usize;
    for k in 0..nc {
        let (end, oln) = offsets[k];
        if end < start as i64 || end > conn.1.len() as i64 {
            return Err(err(
                oln,
                format!(
                    "offset {end} of cell {k} is not between the previous offset {start} and the \
                     {} connectivity values",
                    conn.1.len()
                ),
            ));
        }
        let end = end as usize;
        let (ty, tln) = types[k];
        let want = match ty {
            1 => 1,
            3 => 2,
            5 => 3,
            _ => {
                return Err(err(
                    tln,
                    format!(
                        "cell {k} has unsupported VTK type {ty} ({}): only triangles (5) and \
                         lines (3) are read, vertices (1) skipped",
                        vtk_cell_name(ty)
                    ),
                ))
            }
        };
        if end - start != want {
            return Err(err(
                oln,
                format!(
                    "cell {k} of VTK type {ty} ({}) has {} nodes, needs {want}",
                    vtk_cell_name(ty),
                    end - start
                ),
            ));
        }
        let mut v = [0u32; 3];
        for (slot, &(i, ln)) in v.iter_mut().zip(&conn.1[start..end]) {
            if i < 0 || i >= np as i64 {
                return Err(err(
                    ln,
                    format!("cell {k} refers to point {i}, the mesh has {np} points (0-based)"),
                ));
            }
            *slot = i as u32;
        }
        let pid = match &parts {
            Some(p) => {
                let (id, ln) = p[k];
                u32::try_from(id).map_err(|_| err(ln, format!("bad part id `{id}` of cell {k}")))?
            }
            None => 0,
        };
        let ln = conn.1[start].1;
        match ty {
            5 => {
                let t = [v[0], v[1], v[2]];
                check_triangle(source, &mesh, t, t.map(u64::from), ln).map_err(|mut e| {
                    e.reason.push_str(&format!(" (cell {k})"));
                    e
                })?;
                mesh.triangles.push(t);
                mesh.triangle_part.push(pid);
            }
            3 => {
                if v[0] == v[1] {
                    return Err(err(
                        ln,
                        format!("line cell {k} has both ends on point {}", v[0]),
                    ));
                }
                mesh.segments.push([v[0], v[1]]);
                mesh.segment_part.push(pid);
            }
            _ => {}
        }
        start = end;
    }
    if start != conn.1.len() {
        return Err(err(
            conn.0,
            format!(
                "the connectivity array holds {} values, the offsets end at {start}",
                conn.1.len()
            ),
        ));
    }
    check_has_elements(source, &mesh)?;
    mesh.check().map_err(|e| err(0, e))?;
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{CanopyParams, LineParams, MeshParams};
    use crate::mesh::CanopyMesh;

    fn small() -> Mesh {
        let c = CanopyParams {
            gores: 6,
            mesh: MeshParams {
                disk_radial_divisions: 4,
                gap_divisions: 2,
                band_divisions: 2,
                hoop_divisions: 2,
                line_divisions: 3,
            },
            ..CanopyParams::default()
        };
        CanopyMesh::generate(&c, &LineParams::default()).mesh
    }

    #[test]
    fn gmsh_round_trip_preserves_the_mesh() {
        let m = small();
        let text = write_gmsh(&m);
        let back = read_gmsh(&text, "t.msh").unwrap();
        assert_eq!(back, m);
        // The default mesh too.
        let big = CanopyMesh::generate(&CanopyParams::default(), &LineParams::default()).mesh;
        assert_eq!(read_gmsh(&write_gmsh(&big), "big.msh").unwrap(), big);
    }

    #[test]
    fn lsdyna_round_trip_preserves_the_mesh() {
        let m = small();
        let back = read_lsdyna(&write_lsdyna(&m), "t.k").unwrap();
        assert_eq!(back.nodes, m.nodes);
        assert_eq!(back.triangles, m.triangles);
        assert_eq!(back.triangle_part, m.triangle_part);
        // Segments come back grouped by keyword (beams, then discretes): compare as sets.
        let mut a: Vec<_> = m.segments.iter().zip(&m.segment_part).collect();
        let mut b: Vec<_> = back.segments.iter().zip(&back.segment_part).collect();
        a.sort();
        b.sort();
        assert_eq!(a, b);
    }

    #[test]
    fn lsdyna_fixed_width_fields() {
        let k = "\
*KEYWORD
*PART
canopy
         7         1         1
*NODE
$#   nid               x               y               z
       1             0.0             0.0             0.0
       2             1.0             0.0             0.0
       3             1.0             2.5            -1.0
      10             0.0             1.0             0.0
*ELEMENT_SHELL
       1       7       1       2       3       3
       2       7       1       2       3      10
*ELEMENT_DISCRETE
       5       9       1      10       0     1.0
*END
";
        let m = read_lsdyna(k, "fixed.k").unwrap();
        assert_eq!(m.nodes.len(), 4);
        assert_eq!(m.nodes.get(2), [1.0, 2.5, -1.0]);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.triangle_part, vec![7, 7, 7]);
        assert_eq!(m.segments, vec![[0, 3]]);
        assert_eq!(m.segment_part, vec![9]);
    }

    #[test]
    fn malformed_files_name_source_and_line() {
        let m = small();
        let good = write_gmsh(&m);
        // A bad coordinate.
        let lines: Vec<&str> = good.lines().collect();
        let at = lines.iter().position(|l| l.starts_with("$Nodes")).unwrap() + 3 + m.nodes.len();
        let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        bad[at] = "1.0 abc 2.0".into();
        let e = read_gmsh(&bad.join("\n"), "canopy.msh").unwrap_err();
        assert_eq!(e.line, at + 1, "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("canopy.msh:{}:", at + 1)),
            "{e}"
        );
        assert!(e.reason.contains("abc"));
        // Unknown node in an element: the first element of the first block is `1 a b`.
        let first = lines
            .iter()
            .position(|l| l.starts_with("$Elements"))
            .unwrap()
            + 3;
        let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        bad[first] = "1 1 999999".into();
        let e = read_gmsh(&bad.join("\n"), "x.msh").unwrap_err();
        assert_eq!(e.line, first + 1, "{e}");
        assert!(e.reason.contains("unknown node 999999"), "{e}");
        // Unsupported element type.
        let e = read_gmsh(&good.replace("\n1 3 1 ", "\n1 3 4 "), "t.msh").unwrap_err();
        assert!(e.reason.contains("unsupported element type 4"), "{e}");
        // Version.
        let e = read_gmsh(&good.replace("4.1 0 8", "2.2 0 8"), "old.msh").unwrap_err();
        assert_eq!((e.line, e.source_name.as_str()), (2, "old.msh"));
        // Truncated.
        let cut = &good[..good.len() / 2];
        assert!(read_gmsh(cut, "cut.msh").is_err());
        // LS-DYNA: bad coordinate, unknown node.
        let k = "*NODE\n1,0,0,0\n2,1,x,0\n";
        let e = read_lsdyna(k, "a.k").unwrap_err();
        assert_eq!(e.to_string(), "a.k:3: bad coordinate `x` of node 2");
        let k = "*NODE\n1,0,0,0\n2,1,0,0\n*ELEMENT_BEAM\n1,3,1,7\n";
        let e = read_lsdyna(k, "b.k").unwrap_err();
        assert_eq!(e.line, 5);
        assert!(e.reason.contains("unknown node 7"));
        let e = read_lsdyna("1,2,3\n", "c.k").unwrap_err();
        assert_eq!(e.line, 1);
        let ie: InputError = e.into();
        assert_eq!(ie.key, "c.k:1");
    }

    #[test]
    fn gmsh_v4_0_is_read() {
        let t = "$MeshFormat\n4 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n2 5 \"band\"\n$EndPhysicalNames\n\
$Entities\n0 0 1 0\n3 0 0 0 1 1 0 1 5 0\n$EndEntities\n$Nodes\n1 3\n3 2 0 3\n\
10 0 0 0\n20 1 0 0\n30 0 1 0\n$EndNodes\n$Elements\n1 1\n3 2 2 1\n1 10 20 30\n$EndElements\n";
        let m = read_gmsh(t, "v40.msh").unwrap();
        assert_eq!(m.nodes.len(), 3);
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(m.triangle_part, vec![part::BAND]);
    }

    /// A v4.0 file with three nodes (`nodes`, one per line, tag then x y z) and `elements`.
    fn v40(nodes: &str, elements: &str) -> String {
        let n = nodes.lines().count();
        format!(
            "$MeshFormat\n4 0 8\n$EndMeshFormat\n$Nodes\n1 {n}\n3 2 0 {n}\n{nodes}$EndNodes\n{elements}"
        )
    }

    /// Hostile meshes are refused naming the file's line and its node tags (issue 13).
    #[test]
    fn bad_meshes_are_refused_with_line_and_tags() {
        let els = "$Elements\n1 1\n3 2 2 1\n1 10 20 30\n$EndElements\n";
        let err = |t: &str| read_gmsh(t, "m.msh").unwrap_err();
        // Zero area: three collinear nodes.
        let e = err(&v40("10 0 0 0\n20 1 0 0\n30 2 0 0\n", els));
        assert!(
            e.line > 0 && e.reason.contains("10 20 30") && e.reason.contains("zero area"),
            "{e:?}"
        );
        // A coordinate of 1e300.
        let e = err(&v40("10 0 0 0\n20 1e300 0 0\n30 0 1 0\n", els));
        assert_eq!(e.line, 8, "{e:?}");
        assert!(e.reason.contains("node 20"), "{e:?}");
        // Nodes and no elements: named by the file alone (no ':0').
        let e = err(&v40("10 0 0 0\n20 1 0 0\n30 0 1 0\n", ""));
        assert!(e.reason.contains("no elements"), "{e:?}");
        let ie: paradyn_core::InputError = e.into();
        assert!(!ie.to_string().contains("m.msh:0"), "{ie}");
        // A header promising 4e12 nodes in a block holding three: an error, not a 64 TB
        // allocation.
        let t = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 4000000000000 1 3\n\
2 1 0 4000000000000\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0\n$EndNodes\n";
        assert!(read_gmsh(t, "huge.msh").is_err());
    }

    /// The `.vtu` text of `m` in `shape` as paradyn writes it (`paradyn_record::vtk`, the
    /// one VTU writer), for the reader's tests.
    fn write_vtu(
        m: &Mesh,
        shape: &crate::mesh::Shape,
        point_vectors: &[(&str, &crate::mesh::Shape)],
        cell_scalars: &[(&str, &[f64])],
    ) -> String {
        use paradyn_record::vtk::{vtu_text, DataArray, UnstructuredMesh};
        let vecs: Vec<(&str, Vec<[f64; 3]>)> = point_vectors
            .iter()
            .map(|(n, v)| (*n, v.points()))
            .collect();
        let parts: Vec<i32> = m.cell_parts().map(|p| p as i32).collect();
        let points = shape.points();
        let pd: Vec<DataArray> = vecs.iter().map(|(n, v)| DataArray::vector(n, v)).collect();
        let cd: Vec<DataArray> = cell_scalars
            .iter()
            .map(|(n, v)| DataArray::scalar(n, v))
            .collect();
        let mesh = UnstructuredMesh {
            points: &points,
            triangles: &m.triangles,
            lines: &m.segments,
            parts: &parts,
        };
        vtu_text("test.vtu", &mesh, &pd, &cd).unwrap()
    }

    #[test]
    fn vtu_has_all_cells_with_parts() {
        let m = small();
        let v = write_vtu(&m, &m.nodes, &[("velocity", &m.nodes)], &[]);
        let nc = m.triangles.len() + m.segments.len();
        assert!(v.contains(&format!("NumberOfCells=\"{nc}\"")));
        assert_eq!(v.matches("<DataArray").count(), 6);
        assert!(v.trim_end().ends_with("</VTKFile>"));
    }

    /// 1-based line of the first line of `text` containing `needle`.
    fn line_of(text: &str, needle: &str) -> usize {
        text.lines().position(|l| l.contains(needle)).unwrap() + 1
    }

    /// A hand-written single-piece `.vtu` (Float32 points, Int32 cells, no part array).
    fn vtu(np: usize, points: &str, nc: usize, conn: &str, offsets: &str, types: &str) -> String {
        format!(
            "<?xml version=\"1.0\"?>\n\
<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n\
  <UnstructuredGrid>\n\
    <Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">\n\
      <Points>\n\
        <DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">\n\
{points}\n\
        </DataArray>\n\
      </Points>\n\
      <Cells>\n\
        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n\
{conn}\n\
        </DataArray>\n\
        <DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n\
{offsets}\n\
        </DataArray>\n\
        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n\
{types}\n\
        </DataArray>\n\
      </Cells>\n\
    </Piece>\n\
  </UnstructuredGrid>\n\
</VTKFile>\n"
        )
    }

    #[test]
    fn vtu_round_trip_preserves_the_mesh() {
        let m = small();
        assert!(!m.segments.is_empty() && !m.triangles.is_empty());
        let mut parts: Vec<u32> = m.cell_parts().collect();
        parts.dedup();
        assert!(parts.len() > 2, "several parts");
        let scal: Vec<f64> = (0..m.triangles.len() + m.segments.len())
            .map(|i| i as f64 * 0.1)
            .collect();
        let text = write_vtu(
            &m,
            &m.nodes,
            &[("velocity", &m.nodes)],
            &[("stress", &scal)],
        );
        let back = read_vtu(&text, "t.vtu").unwrap();
        // Exact: nodes bit for bit, triangles, segments and parts in order.
        assert_eq!(back, m);
    }

    #[test]
    fn vtu_paraview_style_file_is_read() {
        // Float32 points with an information key inside the array, a vertex cell (skipped),
        // an Int64 part array among other cell data, field data and a comment.
        let t = "<?xml version=\"1.0\"?>\n\
<!-- written by hand -->\n\
<VTKFile type='UnstructuredGrid' version='1.0' byte_order='LittleEndian' header_type='UInt64'>\n\
<UnstructuredGrid>\n\
<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">0.5</DataArray></FieldData>\n\
<Piece NumberOfPoints=\"4\" NumberOfCells=\"4\">\n\
<PointData><DataArray type=\"Float32\" Name=\"v\" format=\"ascii\">1 2 3 4</DataArray></PointData>\n\
<CellData>\n\
<DataArray type=\"Float32\" Name=\"p\" format=\"ascii\">9 9 9 9</DataArray>\n\
<DataArray type=\"Int64\" Name=\"part\" format=\"ascii\" RangeMin=\"1\" RangeMax=\"7\">1 1 7 3</DataArray>\n\
</CellData>\n\
<Points>\n\
<DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\" RangeMin=\"0\" RangeMax=\"1.4\">\n\
<InformationKey name=\"L2_NORM_RANGE\" location=\"vtkDataArray\" length=\"2\">\n\
<Value index=\"0\">0</Value><Value index=\"1\">1.4</Value>\n\
</InformationKey>\n\
0 0 0 1 0 0\n\
1 1 0 0 1 0\n\
</DataArray>\n\
</Points>\n\
<Cells>\n\
<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2 0 2 3 3 0 1</DataArray>\n\
<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">3 6 8 9</DataArray>\n\
<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">5 5 3 1</DataArray>\n\
</Cells>\n\
</Piece>\n\
</UnstructuredGrid>\n\
</VTKFile>\n";
        let m = read_vtu(t, "pv.vtu").unwrap();
        assert_eq!(m.nodes.len(), 4);
        assert_eq!(m.nodes.get(2), [1.0, 1.0, 0.0]);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.triangle_part, vec![1, 1]);
        assert_eq!(m.segments, vec![[3, 0]]);
        assert_eq!(m.segment_part, vec![7]);
        // Without a part array every part id is 0.
        let t = vtu(3, "0 0 0\n1 0 0\n0 1 0", 1, "0 1 2", "3", "5");
        let m = read_vtu(&t, "p.vtu").unwrap();
        assert_eq!(
            (m.triangles.clone(), m.triangle_part),
            (vec![[0, 1, 2]], vec![0])
        );
    }

    #[test]
    fn bad_vtu_files_name_the_line() {
        let m = small();
        let good = write_vtu(&m, &m.nodes, &[], &[]);
        let lines: Vec<&str> = good.lines().collect();
        let with_line = |at: usize, new: &str| {
            let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            v[at - 1] = new.into();
            v.join("\n")
        };
        let piece = line_of(&good, "<Piece");
        let first_point = line_of(&good, "<Points>") + 2;
        let first_cell = line_of(&good, "Name=\"connectivity\"") + 1;

        // NumberOfPoints disagreeing with the points given: the Piece's line.
        let n = m.nodes.len();
        let t = good.replace(
            &format!("NumberOfPoints=\"{n}\""),
            &format!("NumberOfPoints=\"{}\"", n + 1),
        );
        let e = read_vtu(&t, "c.vtu").unwrap_err();
        assert_eq!(e.line, piece, "{e}");
        assert!(
            e.reason.contains(&format!("NumberOfPoints=\"{}\"", n + 1))
                && e.reason.contains(&format!("({n} points)")),
            "{e}"
        );

        // A bad number: its own line.
        let e = read_vtu(&with_line(first_point + 1, "1.0 abc 2.0"), "n.vtu").unwrap_err();
        assert_eq!(e.line, first_point + 1, "{e}");
        assert_eq!(e.reason, "bad coordinate `abc` of point 1");
        assert!(e
            .to_string()
            .starts_with(&format!("n.vtu:{}:", first_point + 1)));

        // A node index out of range: the connectivity line.
        let e = read_vtu(&with_line(first_cell + 2, "0 1 99999"), "r.vtu").unwrap_err();
        assert_eq!(e.line, first_cell + 2, "{e}");
        assert!(e.reason.contains("cell 2 refers to point 99999"), "{e}");
        let e = read_vtu(&with_line(first_cell, "0 -1 2"), "r.vtu").unwrap_err();
        assert_eq!(e.line, first_cell, "{e}");

        // A zero-area triangle (collinear points): its connectivity line.
        let t = vtu(
            4,
            "0 0 0\n1 0 0\n2 0 0\n0 1 0",
            2,
            "0 1 3\n0 1 2",
            "3\n6",
            "5\n5",
        );
        let e = read_vtu(&t, "z.vtu").unwrap_err();
        assert_eq!(e.line, line_of(&t, "Name=\"connectivity\"") + 2, "{e}");
        assert_eq!(e.reason, "triangle on nodes 0 1 2 has zero area (cell 1)");

        // A quad: refused naming the type and the cell, on its types line.
        let t = vtu(
            5,
            "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 -1 0",
            2,
            "0 1 4\n0 1 2 3",
            "3\n7",
            "5\n9",
        );
        let e = read_vtu(&t, "q.vtu").unwrap_err();
        assert_eq!(e.line, line_of(&t, "Name=\"types\"") + 2, "{e}");
        assert!(
            e.reason
                .contains("cell 1 has unsupported VTK type 9 (quad)"),
            "{e}"
        );

        // A binary array: refused on its tag's line, pointing at ASCII and Gmsh.
        let t = good.replacen(
            "Name=\"connectivity\" format=\"ascii\"",
            "Name=\"connectivity\" format=\"binary\"",
            1,
        );
        let e = read_vtu(&t, "b.vtu").unwrap_err();
        assert_eq!(e.line, first_cell - 1, "{e}");
        assert!(
            e.reason.contains("format=\"binary\"")
                && e.reason.contains("ASCII")
                && e.reason.contains(".msh"),
            "{e}"
        );
        let t = good.replacen("format=\"ascii\"", "format=\"appended\" offset=\"0\"", 1);
        let e = read_vtu(&t, "a.vtu").unwrap_err();
        assert_eq!(e.line, line_of(&good, "format=\"ascii\""), "{e}");
        assert!(e.reason.contains("format=\"appended\""), "{e}");

        // An empty mesh: no elements, not on a line.
        let t = vtu(0, "", 0, "", "", "");
        let e = read_vtu(&t, "e.vtu").unwrap_err();
        assert_eq!(
            (e.line, e.reason.as_str()),
            (0, "0 nodes and no elements (triangles or segments)")
        );
        // Vertices only: no elements either.
        let t = vtu(1, "0 0 0", 1, "0", "1", "1");
        assert!(read_vtu(&t, "v.vtu")
            .unwrap_err()
            .reason
            .contains("no elements"));
    }

    #[test]
    fn malformed_vtu_structure_is_refused() {
        let ok = vtu(3, "0 0 0\n1 0 0\n0 1 0", 1, "0 1 2", "3", "5");
        assert!(read_vtu(&ok, "ok.vtu").is_ok());
        let err = |t: &str| read_vtu(t, "m.vtu").unwrap_err();
        // Cell count disagreeing with NumberOfCells: the Piece's line.
        let e = err(&ok.replace("NumberOfCells=\"1\"", "NumberOfCells=\"2\""));
        assert_eq!(e.line, 4, "{e}");
        assert!(e.reason.contains("`offsets` array"), "{e}");
        // A triangle with four nodes.
        let e = err(&ok.replace("0 1 2\n", "0 1 2 0\n").replace("\n3\n", "\n4\n"));
        assert!(e.reason.contains("has 4 nodes, needs 3"), "{e}");
        // Connectivity longer than the offsets say.
        let e = err(&ok.replace("0 1 2\n", "0 1 2 1\n"));
        assert!(e.reason.contains("offsets end at 3"), "{e}");
        // Two components, a PolyData file, a second piece, an unclosed tag, not XML at all.
        let e = err(&ok.replace("NumberOfComponents=\"3\"", "NumberOfComponents=\"2\""));
        assert_eq!(e.line, 6, "{e}");
        let e = err(&ok.replace("type=\"UnstructuredGrid\"", "type=\"PolyData\""));
        assert!(e.reason.contains("PolyData"), "{e}");
        let two = ok.replace(
            "</Piece>",
            "</Piece>\n<Piece NumberOfPoints=\"0\" NumberOfCells=\"0\"/>",
        );
        assert!(err(&two).reason.contains("second Piece"));
        let e = err(&ok.replace("</Cells>", ""));
        assert!(e.reason.contains("</Piece> closes <Cells>"), "{e}");
        let e = err(&ok[..ok.find("</Points>").unwrap()]);
        assert!(e.reason.contains("not closed"), "{e}");
        let e = err("$MeshFormat\n4.1 0 8\n");
        assert_eq!(e.line, 0, "{e}");
        assert!(e.reason.contains("not a VTK XML file"), "{e}");
        // A coordinate of 1e300 and a non-finite one, on their lines.
        let e = err(&ok.replace("1 0 0\n", "1e300 0 0\n"));
        assert_eq!(e.line, 8, "{e}");
        assert!(e.reason.contains("beyond"), "{e}");
        let e = err(&ok.replace("1 0 0\n", "nan 0 0\n"));
        assert_eq!(e.line, 8, "{e}");
        // A negative part id.
        let t = ok.replace(
            "</Cells>",
            "</Cells>\n<CellData><DataArray type=\"Int32\" Name=\"part\" format=\"ascii\">\
             -2</DataArray></CellData>",
        );
        let e = err(&t);
        assert_eq!(e.reason, "bad part id `-2` of cell 0");
    }
}
