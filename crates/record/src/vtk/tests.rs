use super::*;

/// Decodes an inline base64 DataArray: checks the UInt64 byte-count header, returns the bytes.
fn decode_inline(text: &str) -> Vec<u8> {
    let raw = base64::engine::general_purpose::STANDARD
        .decode(text.trim())
        .expect("valid base64");
    let n = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
    assert_eq!(
        raw.len(),
        8 + n,
        "byte-count header disagrees with the data"
    );
    raw[8..].to_vec()
}

fn f64s(bytes: &[u8]) -> Vec<u64> {
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()).to_bits())
        .collect()
}

fn i64s(bytes: &[u8]) -> Vec<i64> {
    bytes
        .chunks_exact(8)
        .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Every `<DataArray>` of a well-formed document: (name, type, components, decoded bytes).
fn inline_arrays(xml: &str) -> Vec<(String, String, usize, Vec<u8>)> {
    let doc = roxmltree::Document::parse(xml).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "VTKFile");
    assert_eq!(root.attribute("byte_order"), Some("LittleEndian"));
    assert_eq!(root.attribute("header_type"), Some("UInt64"));
    doc.descendants()
        .filter(|n| n.has_tag_name("DataArray"))
        .map(|n| {
            assert_eq!(n.attribute("format"), Some("binary"));
            (
                n.attribute("Name").unwrap().to_string(),
                n.attribute("type").unwrap().to_string(),
                n.attribute("NumberOfComponents").unwrap().parse().unwrap(),
                decode_inline(n.text().unwrap_or("")),
            )
        })
        .collect()
}

fn grid() -> ImageGrid {
    ImageGrid {
        cells: [3, 2, 2],
        origin: [-1.5, 0.25, 100.0],
        spacing: [0.5, 0.5, 0.125],
    }
}

fn cell_fields(n: usize) -> (Vec<f64>, Vec<f64>, Vec<[f64; 3]>) {
    let rho: Vec<f64> = (0..n).map(|i| 1.225 + 0.001 * i as f64).collect();
    let mut p: Vec<f64> = (0..n).map(|i| 101325.0 - (i as f64).sqrt()).collect();
    p[1] = f64::NAN; // diverged cells must survive the trip too
    let v: Vec<[f64; 3]> = (0..n)
        .map(|i| [i as f64, -(i as f64) / 3.0, 1e-300])
        .collect();
    (rho, p, v)
}

#[test]
fn vti_base64_decodes_back_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fluid.vti");
    let g = grid();
    let (rho, p, v) = cell_fields(g.cell_count());
    write_vti(
        &path,
        &g,
        &[
            DataArray::scalar("density_kgpm3", &rho),
            DataArray::scalar("pressure_Pa", &p),
            DataArray::vector("velocity_mps", &v),
        ],
        &[],
        Encoding::Base64,
    )
    .unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let image = doc
        .descendants()
        .find(|n| n.has_tag_name("ImageData"))
        .unwrap();
    assert_eq!(image.attribute("WholeExtent"), Some("0 3 0 2 0 2"));
    assert_eq!(image.attribute("Origin"), Some("-1.5 0.25 100.0"));
    assert_eq!(image.attribute("Spacing"), Some("0.5 0.5 0.125"));
    let cd = doc
        .descendants()
        .find(|n| n.has_tag_name("CellData"))
        .unwrap();
    assert_eq!(cd.attribute("Scalars"), Some("density_kgpm3"));
    assert_eq!(cd.attribute("Vectors"), Some("velocity_mps"));

    let arrays = inline_arrays(&xml);
    assert_eq!(arrays.len(), 3);
    assert_eq!(arrays[0].0, "density_kgpm3");
    assert_eq!(arrays[0].1, "Float64");
    assert_eq!(f64s(&arrays[0].3), bits(&rho));
    assert_eq!(f64s(&arrays[1].3), bits(&p));
    assert_eq!(arrays[2].2, 3);
    assert_eq!(f64s(&arrays[2].3), bits(v.as_flattened()));
}

/// Splits a raw-appended file into its XML head and the bytes after the `_` marker.
fn split_appended(bytes: &[u8]) -> (String, &[u8]) {
    let marker = b"<AppendedData encoding=\"raw\">";
    let at = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .expect("AppendedData present");
    let head = String::from_utf8(bytes[..at].to_vec()).unwrap();
    let underscore = at + bytes[at..].iter().position(|&b| b == b'_').unwrap();
    (head, &bytes[underscore + 1..])
}

fn appended_block(data: &[u8], offset: usize) -> &[u8] {
    let n = u64::from_le_bytes(data[offset..offset + 8].try_into().unwrap()) as usize;
    &data[offset + 8..offset + 8 + n]
}

#[test]
fn vti_raw_appended_offsets_point_at_the_data() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fluid.vti");
    let g = grid();
    let (rho, p, v) = cell_fields(g.cell_count());
    let pts: Vec<f64> = (0..g.point_count()).map(|i| i as f64 * 0.5).collect();
    write_vti(
        &path,
        &g,
        &[
            DataArray::scalar("rho", &rho),
            DataArray::scalar("p", &p),
            DataArray::vector("v", &v),
        ],
        &[DataArray::scalar("phi", &pts)],
        Encoding::RawAppended,
    )
    .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert!(bytes.ends_with(b"</AppendedData>\n</VTKFile>\n"));
    let (head, data) = split_appended(&bytes);
    let offsets: Vec<(String, usize)> = head
        .lines()
        .filter(|l| l.contains("<DataArray"))
        .map(|l| {
            let name = l
                .split("Name=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            let off = l
                .split("offset=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            (name.to_string(), off.parse().unwrap())
        })
        .collect();
    let expect: [(&str, &[f64]); 4] = [
        ("phi", &pts),
        ("rho", &rho),
        ("p", &p),
        ("v", v.as_flattened()),
    ];
    assert_eq!(offsets.len(), expect.len());
    for ((name, off), (want_name, want)) in offsets.iter().zip(expect) {
        assert_eq!(name, want_name);
        assert_eq!(f64s(appended_block(data, *off)), bits(want), "{name}");
    }
}

#[test]
fn vtu_triangles_and_lines_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("canopy.vtu");
    let points = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.5],
        [0.5, 0.5, -3.0],
    ];
    let triangles = [[0, 1, 2], [1, 3, 2]];
    let lines = [[0, 4], [3, 4]];
    let mesh = UnstructuredMesh {
        points: &points,
        triangles: &triangles,
        lines: &lines,
        parts: &[],
    };
    let disp: Vec<[f64; 3]> = points.iter().map(|p| [p[0] * 0.1, 0.0, 0.0]).collect();
    let tension = [0.0, 0.0, 150.0, 151.5];
    write_vtu(
        &path,
        &mesh,
        &[DataArray::vector("displacement_m", &disp)],
        &[DataArray::scalar("tension_N", &tension)],
        Encoding::Base64,
    )
    .unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
    assert_eq!(piece.attribute("NumberOfPoints"), Some("5"));
    assert_eq!(piece.attribute("NumberOfCells"), Some("4"));
    let arrays = inline_arrays(&xml);
    let get = |name: &str| {
        arrays
            .iter()
            .find(|a| a.0 == name)
            .unwrap_or_else(|| panic!("{name} missing"))
    };
    assert_eq!(f64s(&get("displacement_m").3), bits(disp.as_flattened()));
    assert_eq!(f64s(&get("tension_N").3), bits(&tension));
    assert_eq!(f64s(&get("Points").3), bits(points.as_flattened()));
    assert_eq!(get("connectivity").1, "Int64");
    assert_eq!(i64s(&get("connectivity").3), [0, 1, 2, 1, 3, 2, 0, 4, 3, 4]);
    assert_eq!(i64s(&get("offsets").3), [3, 6, 8, 10]);
    assert_eq!(get("types").1, "UInt8");
    assert_eq!(get("types").3, [5, 5, 3, 3]);
}

#[test]
fn bad_lengths_and_indices_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let g = grid();
    let short = vec![0.0; g.cell_count() - 1];
    let e = write_vti(
        dir.path().join("a.vti"),
        &g,
        &[DataArray::scalar("rho", &short)],
        &[],
        Encoding::Base64,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`rho`") && e.contains("expected 12"), "{e}");

    let points = [[0.0; 3]; 2];
    let mesh = UnstructuredMesh {
        points: &points,
        triangles: &[[0, 1, 2]],
        lines: &[],
        parts: &[],
    };
    let e = write_vtu(dir.path().join("b.vtu"), &mesh, &[], &[], Encoding::Base64)
        .unwrap_err()
        .to_string();
    assert!(e.contains("point 2"), "{e}");
}

#[test]
fn names_are_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("e.vti");
    let g = ImageGrid {
        cells: [1, 1, 1],
        origin: [0.0; 3],
        spacing: [1.0; 3],
    };
    write_vti(
        &path,
        &g,
        &[DataArray::scalar("a<b & \"c\"", &[1.0])],
        &[],
        Encoding::Base64,
    )
    .unwrap();
    let arrays = inline_arrays(&std::fs::read_to_string(&path).unwrap());
    assert_eq!(arrays[0].0, "a<b & \"c\"");
}

#[test]
fn pvd_lists_every_step_after_each_push() {
    let dir = tempfile::tempdir().unwrap();
    let pvd_path = dir.path().join("canopy.pvd");
    let mut pvd = PvdSeries::new(&pvd_path);
    pvd.push(0.0, dir.path().join("vtk/canopy_0000.vtu"))
        .unwrap();
    pvd.push(0.05, "vtk/canopy_0001.vtu").unwrap();
    let xml = std::fs::read_to_string(&pvd_path).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    assert_eq!(doc.root_element().attribute("type"), Some("Collection"));
    let sets: Vec<(String, String)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .map(|n| {
            (
                n.attribute("timestep").unwrap().to_string(),
                n.attribute("file").unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(
        sets,
        [
            ("0.0".to_string(), "vtk/canopy_0000.vtu".to_string()),
            ("0.05".to_string(), "vtk/canopy_0001.vtu".to_string()),
        ]
    );
    assert_eq!(pvd.entries().len(), 2);
}

/// Writes sample VTK files to `$PARADYN_VTK_SAMPLES` for checking with VTK/ParaView
/// (`cargo xtask samples`).
#[test]
#[ignore = "writes files for review by other readers: cargo xtask samples"]
fn sample_files_for_review() {
    let dir = std::path::PathBuf::from(
        std::env::var_os("PARADYN_VTK_SAMPLES")
            .expect("set PARADYN_VTK_SAMPLES to the output folder"),
    );
    std::fs::create_dir_all(&dir).unwrap();
    let g = grid();
    let (rho, p, v) = cell_fields(g.cell_count());
    let cells = [
        DataArray::scalar("rho", &rho),
        DataArray::scalar("p", &p),
        DataArray::vector("v", &v),
    ];
    let points = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.5],
        [0.5, 0.5, -3.0],
    ];
    let mesh = UnstructuredMesh {
        points: &points,
        triangles: &[[0, 1, 2], [1, 3, 2]],
        lines: &[[0, 4], [3, 4]],
        parts: &[],
    };
    let disp: Vec<[f64; 3]> = points.iter().map(|p| [p[0] * 0.1, 0.0, 0.0]).collect();
    let tension = [0.0, 0.0, 150.0, 151.5];
    let mut pvd = PvdSeries::new(dir.join("canopy.pvd"));
    for (name, enc) in [("b64", Encoding::Base64), ("raw", Encoding::RawAppended)] {
        write_vti(dir.join(format!("fluid_{name}.vti")), &g, &cells, &[], enc).unwrap();
        let f = dir.join(format!("canopy_{name}.vtu"));
        write_vtu(
            &f,
            &mesh,
            &[DataArray::vector("displacement_m", &disp)],
            &[DataArray::scalar("tension_N", &tension)],
            enc,
        )
        .unwrap();
        pvd.push(pvd.entries().len() as f64 * 0.1, &f).unwrap();
    }
}

#[test]
fn vtr_carries_the_coordinates_and_data_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fluid.vtr");
    let (x, y, z) = (
        vec![-2.0, -0.9, 0.0, 0.9, 2.0],
        vec![0.0, 0.5, 1.5],
        vec![10.0, 10.25, 10.75],
    );
    let g = RectilinearGrid {
        x: &x,
        y: &y,
        z: &z,
    };
    assert_eq!(g.cells(), [4, 2, 2]);
    let (rho, p, v) = cell_fields(g.cell_count());
    write_vtr(
        &path,
        &g,
        &[
            DataArray::scalar("density", &rho),
            DataArray::scalar("pressure", &p),
            DataArray::vector("velocity", &v),
        ],
        &[],
        Encoding::Base64,
    )
    .unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let rg = doc
        .descendants()
        .find(|n| n.has_tag_name("RectilinearGrid"))
        .unwrap();
    assert_eq!(rg.attribute("WholeExtent"), Some("0 4 0 2 0 2"));
    assert!(doc.descendants().any(|n| n.has_tag_name("Coordinates")));
    let arrays = inline_arrays(&xml);
    let names: Vec<&str> = arrays.iter().map(|a| a.0.as_str()).collect();
    assert_eq!(names, ["density", "pressure", "velocity", "x", "y", "z"]);
    assert_eq!(f64s(&arrays[1].3), bits(&p));
    assert_eq!(f64s(&arrays[2].3), bits(v.as_flattened()));
    assert_eq!(f64s(&arrays[3].3), bits(&x));
    assert_eq!(f64s(&arrays[5].3), bits(&z));
    // Coordinates that do not increase, and data of the wrong length, are errors.
    let bad = [0.0, 0.0];
    let e = write_vtr(
        &path,
        &RectilinearGrid {
            x: &bad,
            y: &y,
            z: &z,
        },
        &[],
        &[],
        Encoding::Base64,
    );
    assert!(e.unwrap_err().to_string().contains("x coordinates"));
    let short = vec![1.0; 3];
    assert!(write_vtr(
        &path,
        &g,
        &[DataArray::scalar("density", &short)],
        &[],
        Encoding::Base64
    )
    .is_err());
}
