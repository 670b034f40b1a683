//! A whole run's output directory, written the way `sim` is meant to write it, then read
//! back: the output contract of docs/architecture.md ("Every run writes into DIR").

use paradyn_record::mcap::{foxglove, ns_from_secs, schema_for_numbers, McapRecorder};
use paradyn_record::rundir::RunDir;
use paradyn_record::{checkpoint, csv, plot, vtk};
use std::collections::BTreeMap;

#[test]
fn a_run_directory_holds_every_contract_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = RunDir::create(tmp.path().join("runs/drop-20261213T000000Z")).unwrap();
    let config = "[payload]\nmass_kg = 120.0\n";
    dir.write_text("config.toml", config).unwrap();

    let mut rec = McapRecorder::create(dir.path("run.mcap")).unwrap();
    rec.config_toml(config).unwrap();
    let tf = rec
        .add_foxglove_channel("/tf", foxglove::FRAME_TRANSFORM)
        .unwrap();
    let series = rec
        .add_channel(
            "/payload",
            "paradyn.Payload",
            &schema_for_numbers("paradyn.Payload", &["t_s", "z_m"]),
        )
        .unwrap();
    let mut t_s = Vec::new();
    let mut z_m = Vec::new();
    let mut pvd = vtk::PvdSeries::new(dir.path("canopy.pvd"));
    let vtk_dir = dir.subdir("vtk").unwrap();
    for i in 0..20 {
        let t = 0.1 * f64::from(i);
        let z = 1000.0 - 50.0 * t;
        t_s.push(t);
        z_m.push(z);
        let ns = ns_from_secs(t);
        let mut msg = BTreeMap::new();
        msg.insert("t_s", t);
        msg.insert("z_m", z);
        rec.write(series, ns, &msg).unwrap();
        rec.write(
            tf,
            ns,
            &foxglove::FrameTransform {
                timestamp: foxglove::Time::from_ns(ns),
                parent_frame_id: "world".into(),
                child_frame_id: "payload".into(),
                translation: foxglove::Vector3 { x: 0.0, y: 0.0, z },
                rotation: foxglove::Quaternion::default(),
            },
        )
        .unwrap();
        if i % 10 == 0 {
            let points = [[0.0, 0.0, z], [1.0, 0.0, z], [0.0, 1.0, z + 0.5]];
            let file = vtk_dir.join(format!("canopy_{i:04}.vtu"));
            vtk::write_vtu(
                &file,
                &vtk::UnstructuredMesh {
                    points: &points,
                    triangles: &[[0, 1, 2]],
                    lines: &[],
                    parts: &[],
                },
                &[],
                &[],
                vtk::Encoding::Base64,
            )
            .unwrap();
            pvd.push(t, &file).unwrap();
        }
    }
    rec.finish().unwrap();

    csv::write_columns(dir.path("trajectory.csv"), &["t_s", "z_m"], &[&t_s, &z_m]).unwrap();
    let pts: Vec<(f64, f64)> = t_s.iter().copied().zip(z_m.iter().copied()).collect();
    plot::line_plot(
        dir.path("altitude.png"),
        "Altitude",
        "t [s]",
        "z [m]",
        &[plot::Series {
            name: "z",
            points: &pts,
        }],
    )
    .unwrap();
    checkpoint::write_checkpoint(dir.path("state.ckpt"), &(t_s.len(), &z_m)).unwrap();
    let mut summary = BTreeMap::new();
    summary.insert("landing_time_s", 1.9);
    summary.insert("landing_speed_mps", 50.0);
    dir.write_json("summary.json", &summary).unwrap();

    let mut names: Vec<String> = std::fs::read_dir(dir.root())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "altitude.png",
            "canopy.pvd",
            "config.toml",
            "run.mcap",
            "state.ckpt",
            "summary.json",
            "trajectory.csv",
            "vtk"
        ]
    );
    let s = paradyn_record::mcap::inspect(dir.path("run.mcap")).unwrap();
    assert!(s.finished);
    assert_eq!(s.message_count, 40);
    assert_eq!(s.metadata_names(), ["config"]);
    let mut out = Vec::new();
    let rows =
        paradyn_record::mcap::export_topic_csv(dir.path("run.mcap"), "/payload", &mut out).unwrap();
    assert_eq!(rows, 20);
    assert!(String::from_utf8(out)
        .unwrap()
        .starts_with("log_time_s,t_s,z_m\n0.0,0.0,1000.0\n"));
    let (n, z): (usize, Vec<f64>) = checkpoint::read_checkpoint(dir.path("state.ckpt")).unwrap();
    assert_eq!((n, z), (20, z_m));
    let pvd_text = std::fs::read_to_string(dir.path("canopy.pvd")).unwrap();
    assert!(
        pvd_text.contains("file=\"vtk/canopy_0010.vtu\""),
        "{pvd_text}"
    );
}
