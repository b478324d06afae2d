//! Writes the synthetic run log (`sim_cli::log_mcap::write_synthetic_log`: known sine-wave
//! content on every channel) for checking MCAP readers, Foxglove or the Python tests:
//!
//! ```text
//! cargo run -p sim-cli --example mcap_sample -- sample.mcap [duration_s] [rate_hz]
//! TILTSIM_MCAP_SAMPLE=sample.mcap pytest crates/py/tests/test_mcap_official_reader.py
//! ```
use sim_cli::log_mcap::{write_synthetic_log, LogOptions};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "sample.mcap".into());
    let duration_s: f64 = args.next().map_or(Ok(10.0), |s| s.parse())?;
    let rate_hz: f64 = args.next().map_or(Ok(100.0), |s| s.parse())?;
    let s = write_synthetic_log(&path, duration_s, rate_hz, LogOptions::new())?;
    println!(
        "{}: {} messages in {} chunks, {} bytes",
        s.path.display(),
        s.total_messages,
        s.chunks,
        s.bytes
    );
    for (topic, n) in &s.messages {
        println!("  {topic}: {n}");
    }
    Ok(())
}
