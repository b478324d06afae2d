//! MCAP run logs: written with `log_mcap`, read back with `read_mcap` (complete, cut at
//! arbitrary bytes, and after the writer was killed with SIGKILL), and opened with the
//! official Python reader (PyPI `mcap`) when it is installed.
use serde_json::json;
use sim_cli::log_mcap::{
    synthetic_state, to_foxglove_pose, topic, write_synthetic_log, EventKind, LogOptions, RunLog,
    RunMetadata, StateRecord,
};
use sim_cli::read_mcap::{read_log, read_log_bytes, LogData};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("tiltsim-mcap-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Self(d)
    }
    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Channels the synthetic log writes every step.
const STEP_TOPICS: [&str; 8] = [
    topic::STATE,
    topic::FORCES,
    topic::ACTUATORS,
    topic::SENSORS,
    topic::CONTROLLER,
    topic::PILOT,
    topic::TF,
    topic::POSE,
];

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

fn col<'a>(log: &'a LogData, topic: &str, field: &str) -> &'a [f64] {
    log.channel(topic)
        .unwrap_or_else(|| panic!("no channel {topic}"))
        .field(field)
        .unwrap_or_else(|| panic!("{topic}: no field {field}"))
}

#[test]
fn synthetic_log_reads_back_with_counts_and_values() {
    let dir = Scratch::new("roundtrip");
    let path = dir.path("run.mcap");
    let summary = write_synthetic_log(&path, 10.0, 100.0, LogOptions::new()).unwrap();
    for t in STEP_TOPICS {
        assert_eq!(summary.messages[t], 1000, "{t}");
    }
    assert_eq!(summary.messages[topic::EVENTS], 2);
    assert_eq!(summary.total_messages, 8 * 1000 + 2);
    // The declarations' chunk, then 0.5 s chunks of whole steps over 10 s.
    assert_eq!(summary.chunks, 21);
    assert_eq!(summary.metadata_records, 4);
    assert_eq!(summary.time_span_s, Some((0.0, 9.99)));
    assert_eq!(summary.bytes, std::fs::metadata(&path).unwrap().len());

    let log = read_log(&path).unwrap();
    let st = &log.status;
    assert!(st.summary_present && st.data_end, "{st:?}");
    assert_eq!(st.truncated, None);
    assert_eq!(st.chunks, 21);
    assert_eq!(st.messages, summary.total_messages);
    assert_eq!(st.complete_bytes, summary.bytes);
    assert_eq!(st.expected_messages.as_ref(), Some(&summary.messages));
    for (t, n) in &summary.messages {
        let ch = log.channel(t).unwrap();
        assert_eq!(ch.len() as u64, *n, "{t}");
        let (schema, message) = encodings(t);
        assert_eq!(ch.schema_encoding, schema, "{t}");
        assert_eq!(ch.message_encoding, message, "{t}");
        assert_eq!(ch.undecoded, 0);
    }
    assert_eq!(
        log.channel(topic::TF).unwrap().schema_name,
        "foxglove.FrameTransform"
    );
    assert_eq!(
        log.channel(topic::POSE).unwrap().schema_name,
        "foxglove.PoseInFrame"
    );
    assert_eq!(
        log.channel(topic::STATE).unwrap().schema_name,
        "tiltsim.State"
    );

    let time = &log.channel(topic::STATE).unwrap().time;
    let time_s = col(&log, topic::STATE, "time_s");
    for k in 0..1000 {
        let t = k as f64 / 100.0;
        assert!(close(time[k], t) && close(time_s[k], t), "time at step {k}");
    }
    for k in [0usize, 1, 57, 500, 999] {
        let t = k as f64 / 100.0;
        let s = synthetic_state(t);
        assert!(close(
            col(&log, topic::STATE, "pos_ned_m[0]")[k],
            10.0 * t.sin()
        ));
        assert!(close(
            col(&log, topic::STATE, "pos_ned_m[2]")[k],
            -100.0 - t
        ));
        for i in 0..4 {
            let q = col(&log, topic::STATE, &format!("q_nb[{i}]"))[k];
            assert!(close(q, s.q_nb[i]), "q_nb[{i}] at {t}");
        }
        assert!(close(col(&log, topic::STATE, "yaw_rad")[k], s.yaw_rad));
        assert!(close(
            col(&log, topic::STATE, "rotor_speed_revps[3]")[k],
            53.0 + t.sin()
        ));
        assert!(close(
            col(&log, topic::STATE, "surface_rad[1]")[k],
            -0.02 * (2.0 * t).sin()
        ));
        assert!(close(
            col(&log, topic::FORCES, "rotors[1].force_b_n[2]")[k],
            -2.0
        ));
        assert!(close(
            col(&log, topic::FORCES, "aero.force_b_n[2]")[k],
            -9.81 * t
        ));
        assert!(close(
            col(&log, topic::CONTROLLER, "values.step")[k],
            k as f64
        ));
        assert!(close(col(&log, topic::PILOT, "roll")[k], t.sin()));
        let (p, q) = to_foxglove_pose(s.pos_ned_m, s.q_nb);
        for (i, a) in ["x", "y", "z"].iter().enumerate() {
            assert!(close(
                col(&log, topic::TF, &format!("translation.{a}"))[k],
                p[i]
            ));
            assert!(close(
                col(&log, topic::POSE, &format!("pose.position.{a}"))[k],
                p[i]
            ));
        }
        for (i, a) in ["x", "y", "z", "w"].iter().enumerate() {
            assert!(close(
                col(&log, topic::TF, &format!("rotation.{a}"))[k],
                q[i]
            ));
        }
        let ns = (t * 1e9).round() as u64;
        for t in [topic::TF, topic::POSE] {
            assert_eq!(
                col(&log, t, "timestamp.seconds")[k],
                (ns / 1_000_000_000) as f64
            );
            assert_eq!(
                col(&log, t, "timestamp.nanos")[k],
                (ns % 1_000_000_000) as f64
            );
        }
    }
    let tf = log.channel(topic::TF).unwrap();
    assert!(tf.text["parent_frame_id"].iter().all(|s| s == "world"));
    assert!(tf.text["child_frame_id"].iter().all(|s| s == "base_link"));
    let ev = log.channel(topic::EVENTS).unwrap();
    assert_eq!(ev.text["kind"], ["info", "criterion"]);
    assert_eq!(ev.text["text"][1], "synthetic run end: pass");
    assert_eq!(ev.time, [0.0, 9.99]);

    assert_eq!(
        log.metadata["tiltsim"]["version"],
        env!("CARGO_PKG_VERSION")
    );
    assert_eq!(log.metadata["tiltsim"]["log_format"], "3");
    assert_eq!(log.metadata["scenario"]["path"], "synthetic.toml");
    assert!(log.metadata["aircraft"]["text"].contains("mass_kg = 25.0"));
    assert_eq!(log.metadata["run"]["generator"], "synthetic");

    // As a table: time first, then every numeric field.
    let table = log.channel(topic::STATE).unwrap().to_trajectory();
    assert_eq!(table.len(), 1000);
    assert_eq!(table.names()[0], "time");
    assert_eq!(table.column("pos_ned_m[1]").unwrap()[0], 5.0);
}

#[test]
fn extra_channels_variable_arrays_text_and_metadata() {
    let dir = Scratch::new("extra");
    let path = dir.path("nested/dir/extra.mcap");
    let meta = RunMetadata::default().with("seed", "42");
    let mut log = LogOptions::new()
        .frames(false)
        .channel(
            "/estimator",
            "tiltsim.Estimator",
            json!({"type": "object", "properties": {"a": {"type": "array"}}}),
        )
        .create(&path, &meta)
        .unwrap();
    assert!(!log.topics().any(|t| t == topic::TF));
    log.log_json(
        "/estimator",
        0.0,
        &json!({"a": [1.0], "flag": true, "s": "x"}),
    )
    .unwrap();
    log.log_json("/estimator", 0.1, &json!({"a": [1.0, 2.0, 3.0], "v": null}))
        .unwrap();
    log.log_json("/estimator", 0.2, &json!({"a": [], "s": "z"}))
        .unwrap();
    log.log_state(
        0.0,
        &StateRecord {
            pos_ned_m: [f64::NAN, 0.0, 0.0],
            ..Default::default()
        },
    )
    .unwrap();
    log.log_controller(0.0, "hover", &[("a", 1.0), ("b", -2.5)])
        .unwrap();
    log.log_event(0.05, EventKind::Failure, "motor 2 out")
        .unwrap();
    log.log_metadata(
        "outcome",
        &BTreeMap::from([("result".into(), "fail".into())]),
    )
    .unwrap();
    let s = log.finish().unwrap();
    assert_eq!(s.messages["/estimator"], 3);
    assert!(!s.messages.contains_key(topic::TF));

    let data = read_log(&path).unwrap();
    let e = data.channel("/estimator").unwrap();
    assert_eq!(e.schema_name, "tiltsim.Estimator");
    assert_eq!(e.field("a[0]").unwrap()[..2], [1.0, 1.0]);
    assert!(e.field("a[0]").unwrap()[2].is_nan());
    let a2 = e.field("a[2]").unwrap();
    assert!(a2[0].is_nan() && a2[1] == 3.0 && a2[2].is_nan());
    assert_eq!(e.field("flag").unwrap()[0], 1.0);
    assert!(e.field("v").unwrap()[1].is_nan());
    assert_eq!(e.text["s"], ["x", "", "z"]);
    // NaN is written as null and read back as NaN.
    assert!(col(&data, topic::STATE, "pos_ned_m[0]")[0].is_nan());
    assert_eq!(col(&data, topic::CONTROLLER, "values.b"), [-2.5]);
    assert_eq!(
        data.channel(topic::CONTROLLER).unwrap().text["mode"],
        ["hover"]
    );
    assert_eq!(
        data.channel(topic::EVENTS).unwrap().text["kind"],
        ["failure"]
    );
    // Channels without messages are listed too.
    assert!(data.channel(topic::PILOT).unwrap().is_empty());
    assert_eq!(data.metadata["run"]["seed"], "42");
    assert_eq!(data.metadata["outcome"]["result"], "fail");
}

#[test]
fn dropped_or_panicking_writers_leave_finished_logs() {
    let dir = Scratch::new("drop");
    let dropped = dir.path("dropped.mcap");
    {
        let mut log = RunLog::create(&dropped, &RunMetadata::default()).unwrap();
        for k in 0..300 {
            log.log_state(k as f64 * 0.01, &synthetic_state(k as f64 * 0.01))
                .unwrap();
        }
        // No finish(): Drop writes the summary.
    }
    let d = read_log(&dropped).unwrap();
    assert!(d.status.summary_present && d.status.truncated.is_none());
    assert_eq!(d.channel(topic::STATE).unwrap().len(), 300);

    let panicked = dir.path("panicked.mcap");
    let p = panicked.clone();
    let result = std::thread::spawn(move || {
        let mut log = RunLog::create(&p, &RunMetadata::default()).unwrap();
        for k in 0..120 {
            log.log_state(k as f64 * 0.01, &synthetic_state(k as f64 * 0.01))
                .unwrap();
        }
        log.log_event(1.2, EventKind::Failure, "diverged").unwrap();
        panic!("the run failed mid-way");
    })
    .join();
    assert!(result.is_err());
    let d = read_log(&panicked).unwrap();
    assert!(d.status.summary_present && d.status.truncated.is_none());
    assert_eq!(d.channel(topic::STATE).unwrap().len(), 120);
    assert_eq!(d.channel(topic::EVENTS).unwrap().text["text"], ["diverged"]);
}

#[test]
fn not_an_mcap_file_is_an_error() {
    let err = read_log_bytes(b"time,x\n0,1\n", Path::new("x.csv")).unwrap_err();
    assert!(err.to_string().contains("not an MCAP file"), "{err}");
    assert!(read_log(Path::new("/nonexistent/run.mcap")).is_err());
}

/// Protobuf channels of another writer: one with tiltsim's schema decodes (an empty
/// message is every field at its default), one whose schema is not a FileDescriptorSet
/// keeps its messages undecoded, and neither stops the read.
#[test]
fn protobuf_channels_with_unusable_schemas_stay_undecoded() {
    let mut w = mcap::Writer::new(std::io::Cursor::new(Vec::new())).unwrap();
    let good = w
        .add_schema(
            "tiltsim.State",
            "protobuf",
            &sim_cli::log_mcap::proto_schema(),
        )
        .unwrap();
    let bad = w
        .add_schema("x.Y", "protobuf", &[0xff, 0xff, 0x01])
        .unwrap();
    let c_good = w
        .add_channel(good, "/good", "protobuf", &BTreeMap::new())
        .unwrap();
    let c_bad = w
        .add_channel(bad, "/bad", "protobuf", &BTreeMap::new())
        .unwrap();
    for (i, c) in [c_good, c_bad, c_bad, c_good].into_iter().enumerate() {
        let header = mcap::records::MessageHeader {
            channel_id: c,
            sequence: i as u32,
            log_time: i as u64,
            publish_time: i as u64,
        };
        w.write_to_known_channel(&header, &[]).unwrap();
    }
    w.finish().unwrap();
    let bytes = w.into_inner().into_inner();
    let log = read_log_bytes(&bytes, Path::new("other.mcap")).unwrap();
    assert!(log.status.truncated.is_none() && log.status.summary_present);
    let g = log.channel("/good").unwrap();
    assert_eq!((g.len(), g.undecoded), (2, 0));
    assert_eq!(g.field("time_s"), Some(&[0.0, 0.0][..]));
    assert!(
        g.field("pos_ned_m[0]").is_none(),
        "an empty repeated field has no column"
    );
    let b = log.channel("/bad").unwrap();
    assert_eq!((b.len(), b.undecoded), (2, 2));
    assert!(b.fields.is_empty());
}

/// Cuts a finished log at many byte offsets, as a killed writer would leave it: every cut
/// reads without error, holds exactly the messages of the chunks that end before the cut
/// (a prefix of the full log, same values), and reports the missing summary.
#[test]
fn truncated_logs_yield_every_complete_chunk() {
    let dir = Scratch::new("truncate");
    let path = dir.path("full.mcap");
    let opts = LogOptions::new().chunk_period_s(0.1);
    let summary = write_synthetic_log(&path, 2.0, 100.0, opts).unwrap();
    assert_eq!(summary.chunks, 21);
    let bytes = std::fs::read(&path).unwrap();
    let full = read_log_bytes(&bytes, &path).unwrap();

    // Independent reference: the mcap crate's own summary and chunk index.
    let index = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let summary_start = mcap::read::footer(&bytes).unwrap().summary_start as usize;
    let mut chunks: Vec<(usize, usize, u64)> = index
        .chunk_indexes
        .iter()
        .map(|c| {
            let n = index.stream_chunk(&bytes, c).unwrap().count() as u64;
            let start = c.chunk_start_offset as usize;
            (start, start + c.chunk_length as usize, n)
        })
        .collect();
    chunks.sort();
    assert_eq!(chunks.len(), 21);
    assert_eq!(
        chunks[0].2, 0,
        "the first chunk holds the schemas and channels"
    );
    assert_eq!(
        chunks.iter().map(|c| c.2).sum::<u64>(),
        summary.total_messages
    );

    let mut cuts: Vec<usize> = vec![0, 1, 7, 8, 9, 30, summary_start - 1, summary_start];
    for &(start, end, _) in &chunks {
        cuts.extend([
            start,
            start + 1,
            start + 40,
            (start + end) / 2,
            end - 1,
            end,
            end + 1,
        ]);
    }
    cuts.extend((0..bytes.len()).step_by(997));
    cuts.extend([bytes.len() - 9, bytes.len() - 8, bytes.len() - 1]);
    cuts.sort();
    cuts.dedup();
    let state_full = &full.channel(topic::STATE).unwrap().time;
    for &cut in &cuts {
        let part = read_log_bytes(&bytes[..cut], Path::new("cut.mcap"))
            .unwrap_or_else(|e| panic!("cut at {cut}: {e}"));
        let st = &part.status;
        let expected: u64 = chunks.iter().filter(|c| c.1 <= cut).map(|c| c.2).sum();
        let complete = chunks.iter().filter(|c| c.1 <= cut).count() as u64;
        assert_eq!(st.messages, expected, "cut at {cut} of {}", bytes.len());
        assert_eq!(st.chunks, complete, "cut at {cut}");
        assert!(st.truncated.is_some(), "cut at {cut}");
        assert!(st.complete_bytes <= cut as u64);
        if cut < summary_start {
            assert!(!st.summary_present, "cut at {cut}");
            assert!(st.expected_messages.is_none());
        }
        if let Some(state) = part.channel(topic::STATE) {
            assert_eq!(state.time[..], state_full[..state.len()], "cut at {cut}");
            let x = state.field("pos_ned_m[0]").unwrap_or(&[]);
            assert_eq!(x, &col(&full, topic::STATE, "pos_ned_m[0]")[..x.len()]);
        }
    }
    // The same through a file on disk.
    let cut = (chunks[6].1 + chunks[7].1) / 2;
    let cut_path = dir.path("cut.mcap");
    std::fs::write(&cut_path, &bytes[..cut]).unwrap();
    let part = read_log(&cut_path).unwrap();
    assert_eq!(part.status.chunks, 7);
    assert_eq!(part.channel(topic::STATE).unwrap().len(), 60);
    assert!(!part.status.summary_present);
    assert!(part
        .status
        .truncated
        .as_ref()
        .unwrap()
        .contains("incomplete record"));
    assert_eq!(part.metadata["run"]["generator"], "synthetic");
}

const CHILD_ENV: &str = "TILTSIM_MCAP_KILL_CHILD";

/// The child process of the SIGKILL test (this test binary run again): logs the synthetic
/// steps at 100 Hz of simulated time, a little over 1 ms of wall time per step, and prints
/// `step <written> <committed>` after every step, until it is killed (or 60 s pass).
/// Without the environment variable it returns at once.
#[test]
#[ignore = "child process of sigkill_leaves_a_log_readable_up_to_its_last_chunk"]
fn sigkill_child_logs_forever() {
    let Some(path) = std::env::var_os(CHILD_ENV) else {
        return;
    };
    let mut log = RunLog::create(PathBuf::from(path), &RunMetadata::default()).unwrap();
    log.log_event(0.0, EventKind::Info, "start").unwrap();
    let start = Instant::now();
    let mut k = 0u64;
    while start.elapsed() < Duration::from_secs(60) {
        sim_cli::log_mcap::log_synthetic_step(&mut log, k as f64 / 100.0, k).unwrap();
        println!(
            "step {} {}",
            log.messages_written(),
            log.messages_committed()
        );
        k += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
}

struct KillOnDrop(std::process::Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn sigkill_leaves_a_log_readable_up_to_its_last_chunk() {
    let dir = Scratch::new("sigkill");
    let path = dir.path("killed.mcap");
    let child = Command::new(std::env::current_exe().unwrap())
        .args([
            "sigkill_child_logs_forever",
            "--exact",
            "--ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, &path)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut child = KillOnDrop(child);
    let progress: Arc<Mutex<(u64, u64)>> = Arc::default();
    let stdout = child.0.stdout.take().unwrap();
    let seen = Arc::clone(&progress);
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            let mut w = line.split_whitespace();
            if w.next() == Some("step") {
                let n: Vec<u64> = w.filter_map(|x| x.parse().ok()).collect();
                if n.len() == 2 {
                    *seen.lock().unwrap() = (n[0], n[1]);
                }
            }
        }
    });
    // About a second of logging, and at least three closed chunks (a loaded machine).
    let started = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(50));
        let committed = progress.lock().unwrap().1;
        let enough = started.elapsed() >= Duration::from_secs(1) && committed >= 3 * 400;
        if enough || started.elapsed() > Duration::from_secs(30) {
            break;
        }
    }
    child.0.kill().unwrap(); // SIGKILL
    let status = child.0.wait().unwrap();
    reader.join().unwrap();
    let (written, committed) = *progress.lock().unwrap();
    assert!(!status.success());
    assert!(
        committed > 0,
        "the child closed no chunk (written {written})"
    );

    let log = read_log(&path).unwrap();
    let st = &log.status;
    let recovered = st.messages;
    println!(
        "SIGKILL after {:.2} s: at least {written} messages written, {committed} reported \
         committed, {recovered} recovered in {} chunks ({} of {} bytes complete); {:?}",
        started.elapsed().as_secs_f64(),
        st.chunks,
        st.complete_bytes,
        st.bytes,
        st.truncated
    );
    assert!(!st.summary_present && !st.data_end);
    assert!(st.truncated.is_some());
    // Everything reported committed is there; beyond it at most the chunk closed between
    // the child's last report and the kill (50 steps of 8 messages).
    assert!(recovered >= committed, "{recovered} < {committed}");
    assert!(
        recovered <= committed + 400,
        "{recovered} > {committed} + 400"
    );
    // Whole steps only: the start event, then 8 messages per step.
    assert_eq!((recovered - 1) % 8, 0);
    let steps = ((recovered - 1) / 8) as usize;
    let state = log.channel(topic::STATE).unwrap();
    assert_eq!(state.len(), steps);
    for (k, &t) in state.time.iter().enumerate() {
        assert!(close(t, k as f64 / 100.0), "state {k} at {t}");
    }
    let x = state.field("pos_ned_m[0]").unwrap();
    assert!(close(
        x[steps - 1],
        10.0 * ((steps - 1) as f64 / 100.0).sin()
    ));
    for t in STEP_TOPICS {
        assert_eq!(log.channel(t).unwrap().len(), steps, "{t}");
    }
    assert_eq!(log.metadata["tiltsim"]["log_format"], "3");
}

/// The interpreter for the official-reader checks: `TILTSIM_PYTHON` or `python3`.
fn python() -> String {
    std::env::var("TILTSIM_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn python_has(module: &str) -> bool {
    Command::new(python())
        .args(["-c", &format!("import {module}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Schema and message encodings of a standard channel (format 2: the channels written at
/// the logging rate in protobuf, the others in JSON).
fn encodings(topic: &str) -> (&'static str, &'static str) {
    if [
        topic::STATE,
        topic::FORCES,
        topic::ACTUATORS,
        topic::SENSORS,
        topic::PILOT,
        topic::CONTROLLER,
        topic::TF,
        topic::POSE,
    ]
    .contains(&topic)
    {
        ("protobuf", "protobuf")
    } else {
        ("jsonschema", "json")
    }
}

const OFFICIAL_READER_CHECK: &str = r#"
import json, sys
from google.protobuf.json_format import MessageToDict
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

protobuf = DecoderFactory()
decoders = {}

def decode(schema, channel, data):
    if channel.message_encoding == "json":
        return json.loads(data)
    if channel.id not in decoders:
        decoders[channel.id] = protobuf.decoder_for(channel.message_encoding, schema)
    return MessageToDict(
        decoders[channel.id](data),
        preserving_proto_field_name=True,
        always_print_fields_with_no_presence=True,
    )

with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    schemas = summary.schemas
    out = {"channels": {}, "counts": {}, "decoded": {}}
    for cid, ch in summary.channels.items():
        sc = schemas[ch.schema_id]
        if sc.encoding == "jsonschema":
            json.loads(sc.data)
        else:
            assert protobuf.decoder_for(ch.message_encoding, sc) is not None, ch.topic
        out["channels"][ch.topic] = [sc.name, sc.encoding, ch.message_encoding]
        out["counts"][ch.topic] = summary.statistics.channel_message_counts.get(cid, 0)
    seen = {}
    for schema, channel, message in reader.iter_messages():
        seen[channel.topic] = seen.get(channel.topic, 0) + 1
        if channel.topic not in out["decoded"]:
            out["decoded"][channel.topic] = [message.log_time, decode(schema, channel, message.data)]
    out["iterated"] = seen
    out["metadata"] = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
print(json.dumps(out))
"#;

/// `TILTSIM_REQUIRE_MCAP=1` (set by `scripts/python-tests`, which runs this test with its
/// virtual environment's interpreter): a missing `mcap` or `pytest` fails the test instead
/// of skipping it.
fn python_required() -> bool {
    std::env::var("TILTSIM_REQUIRE_MCAP").is_ok_and(|v| v == "1")
}

#[test]
fn official_python_reader_opens_the_log() {
    if !python_has("mcap, mcap_protobuf") {
        assert!(
            !python_required(),
            "`{} -c 'import mcap, mcap_protobuf'` failed and TILTSIM_REQUIRE_MCAP=1",
            python()
        );
        println!(
            "skipped: `{} -c 'import mcap, mcap_protobuf'` failed (pip install mcap \
             mcap-protobuf-support to run this check)",
            python()
        );
        return;
    }
    let dir = Scratch::new("python");
    let path = dir.path("sample.mcap");
    let summary = write_synthetic_log(&path, 10.0, 100.0, LogOptions::new()).unwrap();
    let out = Command::new(python())
        .args(["-c", OFFICIAL_READER_CHECK])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: Vec<&str> = summary.messages.keys().map(String::as_str).collect();
    let mut got: Vec<&str> = v["channels"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    got.sort();
    assert_eq!(got, names);
    for (t, n) in &summary.messages {
        let ch = &v["channels"][t];
        let (schema, message) = encodings(t);
        assert_eq!(ch[1], schema, "{t}");
        assert_eq!(ch[2], message, "{t}");
        assert_eq!(v["counts"][t], *n, "{t}");
        assert_eq!(v["iterated"][t], *n, "{t}");
    }
    assert_eq!(v["channels"]["/tf"][0], "foxglove.FrameTransform");
    assert_eq!(v["channels"]["/pose"][0], "foxglove.PoseInFrame");
    let state = &v["decoded"]["/state"];
    assert_eq!(state[0], 0);
    assert_eq!(state[1]["pos_ned_m"], json!([0.0, 5.0, -100.0]));
    assert_eq!(state[1]["rotor_speed_revps"].as_array().unwrap().len(), 4);
    let tf = &v["decoded"]["/tf"][1];
    assert_eq!(tf["parent_frame_id"], "world");
    assert_eq!(tf["child_frame_id"], "base_link");
    assert_eq!(tf["translation"], json!({"x": 5.0, "y": 0.0, "z": 100.0}));
    // google.protobuf.Timestamp in the proto3 JSON mapping: RFC 3339 (t = 0 here).
    assert_eq!(tf["timestamp"], "1970-01-01T00:00:00Z");
    let pose = &v["decoded"]["/pose"][1];
    assert_eq!(pose["frame_id"], "world");
    assert_eq!(pose["pose"]["position"], tf["translation"]);
    assert_eq!(pose["pose"]["orientation"], tf["rotation"]);
    assert_eq!(v["metadata"]["run"]["generator"], "synthetic");

    // The pytest file of the Python package, against the same sample.
    if python_has("pytest") {
        let test =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../py/tests/test_mcap_official_reader.py");
        let out = Command::new(python())
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
            .arg(&test)
            .env("TILTSIM_MCAP_SAMPLE", &path)
            .env("PYTHONDONTWRITEBYTECODE", "1")
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "pytest failed:\n{text}");
        assert!(
            text.contains("passed") && !text.contains("skipped"),
            "{text}"
        );
    } else {
        assert!(
            !python_required(),
            "pytest not installed and TILTSIM_REQUIRE_MCAP=1"
        );
        println!("pytest not installed: test_mcap_official_reader.py not run");
    }
}
