//! Real-time factor of the SIL runner on the 120 s benchmark scenario
//! (`assets/scenarios/evtol_cruise_turbulence.toml`: the 8-rotor eVTOL, RK4 at 1 kHz, the
//! open-loop controller at 100 Hz, every sensor, Dryden turbulence) — with the MCAP log at
//! 100 Hz (the headline figure), without the log, and the bare plant (RK4 of the model
//! alone, the same steps) — medians of five runs each, measured in the same process.
//! Then the `mcap` writer alone: the logged run's messages, read back, written again with
//! the runner's writer options and chunk period (no model, no encoding), which bounds the
//! real-time factor of any run that writes this log.
//!
//! `cargo bench -p sim-cli --bench sil_run`
use fdm_core::evaluator::Evaluator;
use fdm_core::integrator::rk4_step;
use fdm_core::tiltrotor::{Faults, StateVector};
use fdm_core::Vector3;
use mcap::records::MessageHeader;
use sim_cli::controller::OpenLoop;
use sim_cli::log_mcap::{mcap_write_options, DEFAULT_CHUNK_PERIOD_S};
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{initial_point, run, RunOptions, LOG_ZSTD_LEVEL};
use std::collections::BTreeMap;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    // `cargo test --benches` runs bench binaries with `--bench` absent: stay quick there.
    let runs = if std::env::args().any(|a| a == "--bench") {
        5
    } else {
        1
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let s = Scenario::load(&root.join("assets/scenarios/evtol_cruise_turbulence.toml"))
        .expect("the benchmark scenario loads");
    let dir = std::env::temp_dir().join(format!("tiltsim-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let log = dir.join("bench.mcap");

    let mut logged = Vec::new();
    let mut unlogged = Vec::new();
    let mut bare = Vec::new();
    for _ in 0..runs {
        let opts = RunOptions {
            log_path: Some(log.clone()),
            ..RunOptions::default()
        };
        let o = run(&s, &mut OpenLoop, &opts).expect("the run completes");
        assert!(o.divergence.is_none());
        logged.push(o.wall_s);
        let o = run(&s, &mut OpenLoop, &RunOptions::default()).expect("the run completes");
        unlogged.push(o.wall_s);

        let (st, cmd) = initial_point(&s).expect("trim");
        let m = &s.aircraft.model;
        let faults = Faults::default();
        let mut ev = Evaluator::new(m);
        let mut f = |_t: f64, x: &StateVector| ev.rate(&s.env, x, &cmd, &faults, &Vector3::zeros());
        let h = s.plant_step_s;
        let t0 = Instant::now();
        let mut x = st.to_vector();
        for k in 0..s.steps() {
            x = rk4_step(&mut f, k as f64 * h, &x, h);
        }
        black_box(x);
        bare.push(t0.elapsed().as_secs_f64());
    }
    let writer_alone = replay_times(&log, &dir.join("replay.mcap"), runs);
    let _ = std::fs::remove_dir_all(&dir);
    let d = s.duration_s;
    let (a, b, c) = (median(logged), median(unlogged), median(bare));
    println!(
        "SIL runner, {} ({d} s simulated), median of {runs}:",
        s.file.name
    );
    println!(
        "  with MCAP log at 100 Hz : {a:.3} s wall, real-time factor {:.0}",
        d / a
    );
    println!(
        "  without log             : {b:.3} s wall, real-time factor {:.0}",
        d / b
    );
    println!(
        "  bare plant (RK4 only)   : {c:.3} s wall, real-time factor {:.0}",
        d / c
    );
    println!(
        "  runner overhead over the bare plant: sensors+wind+controller {:.0} %, logging {:.0} %",
        100.0 * (b - c) / c,
        100.0 * (a - b) / c
    );
    let (w, messages) = writer_alone;
    println!(
        "  mcap writer alone       : {w:.3} s wall for the run's {messages} messages \
         (replayed), so no run writing this log exceeds {:.0}× real time",
        d / w
    );
}

/// Median wall time of `runs` replays of the log at `source` into `out` through the `mcap`
/// writer with the runner's options ([`mcap_write_options`] at [`LOG_ZSTD_LEVEL`]), a chunk
/// closed every [`DEFAULT_CHUNK_PERIOD_S`] of log time as the runner does (its other
/// limits, 5000 messages or 1 MiB, are not reached here: about 400 messages and 105 kB a
/// chunk); and the number of messages.
fn replay_times(source: &Path, out: &Path, runs: usize) -> (f64, usize) {
    let bytes = std::fs::read(source).expect("the benchmark log reads");
    // Id, topic, message encoding, schema name, schema encoding and data.
    let mut channels: Vec<(u16, String, String, String, String, Vec<u8>)> = Vec::new();
    let mut messages = Vec::new();
    for m in mcap::MessageStream::new(&bytes).expect("the log opens") {
        let m = m.expect("every message reads");
        let c = &m.channel;
        let index = match channels.iter().position(|(id, ..)| *id == c.id) {
            Some(k) => k,
            None => {
                let schema = c.schema.as_ref().expect("every channel has a schema");
                channels.push((
                    c.id,
                    c.topic.clone(),
                    c.message_encoding.clone(),
                    schema.name.clone(),
                    schema.encoding.clone(),
                    schema.data.to_vec(),
                ));
                channels.len() - 1
            }
        };
        messages.push((index, m.sequence, m.log_time, m.data.to_vec()));
    }
    let mut times = Vec::new();
    for _ in 0..runs {
        let t0 = Instant::now();
        let file = std::fs::File::create(out).expect("the replay file");
        let mut w = mcap_write_options(LOG_ZSTD_LEVEL)
            .create(std::io::BufWriter::new(file))
            .expect("the replay writer");
        let ids: Vec<u16> = channels
            .iter()
            .map(|(_, topic, encoding, name, schema_encoding, data)| {
                let schema = w.add_schema(name, schema_encoding, data).expect("schema");
                w.add_channel(schema, topic, encoding, &BTreeMap::new())
                    .expect("channel")
            })
            .collect();
        let period_ns = (DEFAULT_CHUNK_PERIOD_S * 1e9).round() as u64;
        let mut chunk_start = None;
        for (index, sequence, t_ns, data) in &messages {
            if chunk_start.is_some_and(|t0: u64| t_ns.saturating_sub(t0) >= period_ns) {
                w.flush().expect("chunk");
                chunk_start = None;
            }
            chunk_start.get_or_insert(*t_ns);
            let header = MessageHeader {
                channel_id: ids[*index],
                sequence: *sequence,
                log_time: *t_ns,
                publish_time: *t_ns,
            };
            w.write_to_known_channel(&header, data).expect("message");
        }
        w.finish().expect("the replay finishes");
        times.push(t0.elapsed().as_secs_f64());
    }
    (median(times), messages.len())
}
