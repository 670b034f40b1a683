use super::foxglove::{self, FrameTransform, Log, LogLevel, Quaternion, Time, Vector3};
use super::*;
use ::mcap::read::Options;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Payload {
    t_s: f64,
    altitude_m: f64,
    velocity_mps: [f64; 3],
}

const CONFIG: &str = "[payload]\nmass_kg = 120.0\n";

/// Writes the standard three-channel record used by several tests; returns what was written.
fn write_sample(rec: &mut McapRecorder) -> (Vec<FrameTransform>, Vec<Log>, Vec<Payload>) {
    let tf = rec
        .add_foxglove_channel("/tf", foxglove::FRAME_TRANSFORM)
        .unwrap();
    let log = rec.add_foxglove_channel("/log", foxglove::LOG).unwrap();
    let schema = schema_for_numbers("paradyn.Payload", &["t_s", "altitude_m", "velocity_mps[]"]);
    let payload = rec
        .add_channel("/payload", "paradyn.Payload", &schema)
        .unwrap();
    rec.config_toml(CONFIG).unwrap();
    let mut extra = BTreeMap::new();
    extra.insert("version".to_string(), "0.1.0".to_string());
    rec.metadata("paradyn", extra).unwrap();

    let (mut tfs, mut logs, mut payloads) = (Vec::new(), Vec::new(), Vec::new());
    let l = Log::new(Time::from_secs(0.0), LogLevel::Info, "sim", "release");
    rec.write(log, 0, &l).unwrap();
    logs.push(l);
    for i in 0..100u32 {
        let t = 0.01 * f64::from(i) + 0.5; // 0.5 s .. 1.49 s
        let ns = ns_from_secs(t);
        let f = FrameTransform {
            timestamp: Time::from_ns(ns),
            parent_frame_id: "world".into(),
            child_frame_id: "payload".into(),
            translation: Vector3 {
                x: 0.1 * f64::from(i),
                y: -0.0,
                z: 1000.0 - f64::from(i),
            },
            rotation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: (0.001 * f64::from(i)).sin(),
                w: (0.001 * f64::from(i)).cos(),
            },
        };
        rec.write(tf, ns, &f).unwrap();
        tfs.push(f);
        let p = Payload {
            t_s: t,
            altitude_m: 1000.0 - f64::from(i),
            velocity_mps: [1.0 / 3.0, 0.0, -9.81 * t],
        };
        rec.write(payload, ns, &p).unwrap();
        payloads.push(p);
    }
    let l = Log::new(Time::from_secs(1.49), LogLevel::Warning, "sim", "touchdown");
    rec.write(log, ns_from_secs(1.49), &l).unwrap();
    logs.push(l);
    (tfs, logs, payloads)
}

fn messages_on(bytes: &[u8], topic: &str) -> Vec<::mcap::Message<'static>> {
    ::mcap::MessageStream::new_with_options(bytes, Options::ValidateChunkCrcs.into())
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .collect()
}

#[test]
fn round_trip_through_the_mcap_reader() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = McapRecorder::create(&path).unwrap();
    let (tfs, logs, payloads) = write_sample(&mut rec);
    rec.finish().unwrap();
    assert!(rec.is_finished());

    let bytes = std::fs::read(&path).unwrap();
    let summary = ::mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section present");
    let stats = summary.stats.as_ref().expect("statistics record");
    assert_eq!(stats.message_count, 202);
    assert_eq!(stats.channel_count, 3);
    assert_eq!(stats.schema_count, 3);
    assert_eq!(stats.metadata_count, 2);
    assert_eq!(stats.message_start_time, 0);
    assert_eq!(stats.message_end_time, ns_from_secs(1.49));
    assert!(!summary.chunk_indexes.is_empty(), "chunk indexes written");
    assert_eq!(summary.metadata_indexes.len(), 2);

    let mut topics: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (
                c.topic.clone(),
                c.message_encoding.clone(),
                s.name.clone(),
                s.encoding.clone(),
            )
        })
        .collect();
    topics.sort();
    let expect = |t: &str, s: &str| (t.into(), "json".into(), s.into(), "jsonschema".into());
    assert_eq!(
        topics,
        vec![
            expect("/log", "foxglove.Log"),
            expect("/payload", "paradyn.Payload"),
            expect("/tf", "foxglove.FrameTransform"),
        ]
    );
    for (id, count) in &stats.channel_message_counts {
        let topic = &summary.channels[id].topic;
        let want = if topic == "/log" { 2 } else { 100 };
        assert_eq!(*count, want, "{topic}");
    }

    // Contents, in order, with per-channel sequence numbers.
    let tf_msgs = messages_on(&bytes, "/tf");
    assert_eq!(tf_msgs.len(), tfs.len());
    for (i, (m, want)) in tf_msgs.iter().zip(&tfs).enumerate() {
        let got: FrameTransform = serde_json::from_slice(&m.data).unwrap();
        assert_eq!(&got, want);
        assert_eq!(m.sequence, i as u32);
        assert_eq!(m.log_time, want.timestamp.as_ns());
        assert_eq!(m.publish_time, m.log_time);
    }
    let raw: serde_json::Value = serde_json::from_slice(&tf_msgs[3].data).unwrap();
    assert_eq!(raw["translation"]["z"], 997.0);
    assert_eq!(raw["rotation"]["w"], (0.003f64).cos());
    let got_logs: Vec<Log> = messages_on(&bytes, "/log")
        .iter()
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    assert_eq!(got_logs, logs);
    let got_payload: Vec<Payload> = messages_on(&bytes, "/payload")
        .iter()
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    assert_eq!(got_payload, payloads); // serde_json floats round-trip exactly

    // Metadata through the summary's index.
    let mut found = BTreeMap::new();
    for idx in &summary.metadata_indexes {
        let m = ::mcap::read::metadata(&bytes, idx).unwrap();
        found.insert(m.name, m.metadata);
    }
    assert_eq!(found["config"]["toml"], CONFIG);
    assert_eq!(found["paradyn"]["version"], "0.1.0");

    // And our own reader agrees.
    let s = inspect(&path).unwrap();
    assert!(s.finished && s.truncated.is_none());
    assert_eq!(s.message_count, 202);
    assert_eq!((s.start_ns, s.end_ns), (Some(0), Some(ns_from_secs(1.49))));
    assert_eq!(s.metadata_names(), ["config", "paradyn"]);
    let tf = s.channel("/tf").unwrap();
    assert_eq!(tf.schema_name, "foxglove.FrameTransform");
    assert_eq!(tf.message_count, 100);
    assert_eq!(tf.first_log_time_ns, Some(ns_from_secs(0.5)));
    assert_eq!(
        read_metadata(&path, "config").unwrap().unwrap()["toml"],
        CONFIG
    );
    let text = s.to_string();
    assert!(
        text.contains("/payload") && text.contains("paradyn.Payload"),
        "{text}"
    );
}

#[test]
fn dropped_recorder_still_leaves_a_finished_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    {
        let mut rec = McapRecorder::create(&path).unwrap();
        write_sample(&mut rec);
        // An early return / `?` in the run: the recorder goes out of scope unfinished.
    }
    let bytes = std::fs::read(&path).unwrap();
    let summary = ::mcap::Summary::read(&bytes).unwrap().expect("summary");
    assert_eq!(summary.stats.unwrap().message_count, 202);
    assert_eq!(messages_on(&bytes, "/tf").len(), 100);
    assert!(inspect(&path).unwrap().finished);
}

#[test]
fn panic_on_another_thread_still_leaves_a_finished_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = McapRecorder::create(&path).unwrap();
    // The recorder is Send: move it into a "solver" thread that then blows up.
    let handle = std::thread::spawn(move || {
        write_sample(&mut rec);
        panic!("solver diverged");
    });
    assert!(handle.join().is_err());
    let bytes = std::fs::read(&path).unwrap();
    let summary = ::mcap::Summary::read(&bytes).unwrap().expect("summary");
    assert_eq!(summary.stats.unwrap().message_count, 202);
}

/// The record is under its name only once finished (issue 13), also when its owner drops it
/// without `finish`.
#[test]
fn the_record_is_under_its_name_only_when_finished() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let partial = crate::rundir::partial_path(&path);
    let mut rec = McapRecorder::create(&path).unwrap();
    write_sample(&mut rec);
    rec.flush().unwrap();
    assert!(!path.exists() && partial.exists());
    rec.finish().unwrap();
    assert!(path.exists() && !partial.exists());
    assert!(inspect(&path).unwrap().finished);
    let mut rec = McapRecorder::create(&path).unwrap();
    write_sample(&mut rec);
    drop(rec);
    assert!(inspect(&path).unwrap().finished && !partial.exists());
}

#[test]
fn killed_run_without_summary_is_still_inspectable() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = McapRecorder::create(&path).unwrap();
    write_sample(&mut rec);
    rec.flush().unwrap();
    // SIGKILL: no destructor runs. The record stays under its partial name.
    std::mem::forget(rec);
    assert!(!path.exists());
    let path = crate::rundir::partial_path(&path);
    let s = inspect(&path).unwrap();
    assert!(!s.finished);
    assert_eq!(s.message_count, 202);
    assert_eq!(s.metadata_names(), ["config", "paradyn"]);
    assert!(s.to_string().contains("not finished"));

    // Cut in the middle of a record: reported as truncated, earlier records still counted.
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let s = inspect(&path).unwrap();
    assert!(!s.finished);
    assert!(s.truncated.is_some(), "{s:?}");
    assert!(s.message_count < 202);
}

#[test]
fn writes_after_finish_and_bad_schemas_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = McapRecorder::create(&path).unwrap();
    let e = rec.add_channel("/x", "x", "{not json").unwrap_err();
    assert!(e.to_string().contains("not valid JSON"), "{e}");
    let ch = rec.add_channel("/x", "x", r#"{"type":"object"}"#).unwrap();
    assert_eq!(
        rec.add_channel("/x", "x", r#"{"type":"object"}"#).unwrap(),
        ch,
        "same channel, same id"
    );
    rec.finish().unwrap();
    rec.finish().unwrap(); // idempotent
    let e = rec.write(ch, 0, &1.0).unwrap_err();
    assert!(matches!(e, Error::Finished { .. }), "{e}");
}

#[test]
fn inspect_errors_are_clear() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.mcap");
    let e = inspect(&missing).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e}");
    assert!(e.to_string().contains("nope.mcap"), "{e}");
    assert!(e.is_bad_input());

    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, "this is a TOML file, honest\n").unwrap();
    let e = inspect(&junk).unwrap_err();
    assert!(matches!(e, Error::NotMcap { .. }), "{e}");
    assert!(e.to_string().contains("magic"), "{e}");
    assert!(e.is_bad_input());

    let path = dir.path().join("run.mcap");
    let mut rec = McapRecorder::create(&path).unwrap();
    write_sample(&mut rec);
    rec.finish().unwrap();
    let e = export_topic_csv(&path, "/canopy", Vec::new()).unwrap_err();
    assert!(matches!(e, Error::UnknownTopic { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("/canopy") && msg.contains("/log, /payload, /tf"),
        "{msg}"
    );
}

/// A byte flipped inside a message's JSON (the chunk's CRC is checked only after its records
/// were handed over) is damage, as a bad CRC is: the strict export fails naming it, the
/// lenient one keeps the rows before it and reports it as corrupt.
#[test]
fn a_damaged_message_stops_the_csv_export_as_damage() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = McapRecorder::create(&path).unwrap();
    write_sample(&mut rec);
    rec.finish().unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    // The 21st `/payload` message: break its JSON (the file is written uncompressed).
    let needle = b"{\"t_s\":";
    let at = bytes
        .windows(needle.len())
        .enumerate()
        .filter(|(_, w)| *w == needle)
        .nth(20)
        .map(|(i, _)| i)
        .unwrap();
    bytes[at] = b'[';
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let mut out = Vec::new();
    let e = export_topic_csv(&bad, "/payload", &mut out).unwrap_err();
    assert!(e.to_string().contains("is not JSON"), "{e}");
    let mut out = Vec::new();
    let (rows, why) = export_topic_csv_lenient(&bad, "/payload", &mut out).unwrap();
    let why = why.expect("damage reported");
    assert!(is_corrupt(&why), "{why}");
    assert!(rows < 100, "{rows}");
    assert_eq!(
        String::from_utf8(out).unwrap().lines().count() as u64,
        rows + 1
    );
}

#[test]
fn csv_export_flattens_nested_fields_in_message_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = McapRecorder::create(&path).unwrap();
    let (tfs, _, payloads) = write_sample(&mut rec);
    rec.finish().unwrap();

    let mut out = Vec::new();
    let rows = export_topic_csv(&path, "/tf", &mut out).unwrap();
    assert_eq!(rows, 100);
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "log_time_s,timestamp.sec,timestamp.nsec,parent_frame_id,child_frame_id,\
         translation.x,translation.y,translation.z,rotation.x,rotation.y,rotation.z,rotation.w"
    );
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(first[..5], ["0.5", "0", "500000000", "world", "payload"]);
    let rest: Vec<f64> = first[5..].iter().map(|c| c.parse().unwrap()).collect();
    let f = &tfs[0];
    assert_eq!(
        rest,
        [
            f.translation.x,
            f.translation.y,
            f.translation.z,
            f.rotation.x,
            f.rotation.y,
            f.rotation.z,
            f.rotation.w
        ]
    );
    assert_eq!(text.lines().count(), 101);

    let mut out = Vec::new();
    export_topic_csv(&path, "/payload", &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "log_time_s,t_s,altitude_m,velocity_mps[0],velocity_mps[1],velocity_mps[2]"
    );
    let last: Vec<f64> = lines
        .last()
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    let p = payloads.last().unwrap();
    // Values come back bit-identical through JSON and CSV.
    assert_eq!(
        last[1..].iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        [
            p.t_s,
            p.altitude_m,
            p.velocity_mps[0],
            p.velocity_mps[1],
            p.velocity_mps[2]
        ]
        .iter()
        .map(|x| x.to_bits())
        .collect::<Vec<_>>()
    );
}

#[test]
fn numeric_schemas() {
    let s: serde_json::Value =
        serde_json::from_str(&schema_for_numbers("paradyn.X", &["a", "b[]"])).unwrap();
    assert_eq!(s["title"], "paradyn.X");
    assert_eq!(s["type"], "object");
    assert_eq!(s["properties"]["a"]["type"], "number");
    assert_eq!(s["properties"]["b"]["type"], "array");
    assert_eq!(s["properties"]["b"]["items"]["type"], "number");

    let example = Payload {
        t_s: 0.0,
        altitude_m: f64::NAN,
        velocity_mps: [0.0; 3],
    };
    let s: serde_json::Value =
        serde_json::from_str(&schema_from_example("paradyn.Payload", &example).unwrap()).unwrap();
    assert_eq!(s["title"], "paradyn.Payload");
    assert_eq!(s["properties"]["altitude_m"]["type"], "number");
    assert_eq!(s["properties"]["velocity_mps"]["items"]["type"], "number");
}

#[test]
fn recorder_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<McapRecorder>();
}

#[test]
fn seconds_to_nanoseconds() {
    assert_eq!(ns_from_secs(1.5), 1_500_000_000);
    assert_eq!(ns_from_secs(0.1), 100_000_000);
    assert_eq!(ns_from_secs(-3.0), 0);
    assert_eq!(ns_from_secs(f64::NAN), 0);
    assert_eq!(ns_from_secs(f64::INFINITY), u64::MAX);
}

fn canopy_update(t: f64) -> foxglove::SceneUpdate {
    use foxglove::*;
    let p = |x, y, z| Vector3 { x, y, z };
    SceneUpdate {
        deletions: vec![],
        entities: vec![SceneEntity {
            timestamp: Time::from_secs(t),
            frame_id: "world".into(),
            id: "canopy".into(),
            triangles: vec![TriangleListPrimitive {
                points: vec![p(0.0, 0.0, 10.0), p(1.0, 0.0, 10.0), p(0.0, 1.0, 10.5)],
                color: Color {
                    r: 1.0,
                    g: 0.5,
                    b: 0.0,
                    a: 0.9,
                },
                ..Default::default()
            }],
            lines: vec![LinePrimitive {
                line_type: LineType::LineList,
                pose: Pose::default(),
                thickness: 2.0,
                scale_invariant: true,
                points: vec![p(0.0, 0.0, 10.0), p(0.0, 0.0, 0.0)],
                color: Color::default(),
                colors: vec![],
                indices: vec![],
            }],
            ..Default::default()
        }],
    }
}

#[test]
fn scene_update_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = McapRecorder::create(&path).unwrap();
    let ch = rec
        .add_foxglove_channel("/canopy", foxglove::SCENE_UPDATE)
        .unwrap();
    let u = canopy_update(0.25);
    rec.write(ch, ns_from_secs(0.25), &u).unwrap();
    let ckpt = crate::checkpoint::encode_checkpoint(&[1.0f64, 2.0]).unwrap();
    rec.attach("state.ckpt", crate::checkpoint::MEDIA_TYPE, 0, &ckpt)
        .unwrap();
    rec.finish().unwrap();
    assert_eq!(inspect(&path).unwrap().attachments, ["state.ckpt"]);
    let data = read_attachment(&path, "state.ckpt").unwrap().unwrap();
    let back: [f64; 2] =
        crate::checkpoint::decode_checkpoint(&data, std::path::Path::new("attachment")).unwrap();
    assert_eq!(back, [1.0, 2.0]);
    assert!(read_attachment(&path, "other").unwrap().is_none());
    let bytes = std::fs::read(&path).unwrap();
    let msgs = messages_on(&bytes, "/canopy");
    assert_eq!(msgs.len(), 1);
    assert_eq!(
        msgs[0].channel.schema.as_ref().unwrap().name,
        "foxglove.SceneUpdate"
    );
    let back: foxglove::SceneUpdate = serde_json::from_slice(&msgs[0].data).unwrap();
    assert_eq!(back, u);
    let raw: serde_json::Value = serde_json::from_slice(&msgs[0].data).unwrap();
    assert_eq!(raw["entities"][0]["lines"][0]["type"], 2);
}

/// Writes sample records to `$PARADYN_MCAP_SAMPLES` (a finished one and one dropped
/// unfinished) for checking with other readers (`cargo xtask samples`).
#[test]
#[ignore = "writes files for review by other readers: cargo xtask samples"]
fn sample_records_for_review() {
    let dir = std::path::PathBuf::from(
        std::env::var_os("PARADYN_MCAP_SAMPLES")
            .expect("set PARADYN_MCAP_SAMPLES to the output folder"),
    );
    std::fs::create_dir_all(&dir).unwrap();
    let mut rec = McapRecorder::create(dir.join("finished.mcap")).unwrap();
    write_sample(&mut rec);
    let ch = rec
        .add_foxglove_channel("/canopy", foxglove::SCENE_UPDATE)
        .unwrap();
    for i in 0..3 {
        let t = 0.5 + 0.5 * f64::from(i);
        rec.write(ch, ns_from_secs(t), &canopy_update(t)).unwrap();
    }
    rec.attach("state.ckpt", crate::checkpoint::MEDIA_TYPE, 0, b"PDYNCKPT")
        .unwrap();
    rec.finish().unwrap();
    let mut rec = McapRecorder::create(dir.join("dropped.mcap")).unwrap();
    write_sample(&mut rec);
    drop(rec);
}
