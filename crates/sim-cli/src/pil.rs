//! Processor-in-the-loop (`tiltsim pil`): the plant flies on the host, the FBW on the
//! flight computer, here the Cortex-M4F firmware `firmware-pil` under QEMU.
//!
//! Every controller tick the host sends the FBW's sensors and pilot inputs to the
//! firmware and applies the commands it answers; the link is two named pipes that the
//! firmware opens as semihosting files, in lockstep (the firmware blocks on its next
//! input, the host on the answer):
//!
//! ```text
//! host (sim_cli::sil_run, plant at its own step)        firmware (fbw::cascade, f32)
//!   params.tspb  ────────────── file ───────────────▶  checked at start-up
//!   sensors.fifo ── header, engagement, each step ──▶  Cascade::step
//!   commands.fifo ◀──────── 24 commands a step ──────
//! ```
//!
//! The flight is recorded ([`fbw::flight_record`]: what was sent, and the firmware's
//! commands as the recorded ones) for a host replay of the same inputs through the same
//! crates (`cargo run -p fbw --features f32 --example replay`), and compared with the
//! same scenario flown in SIL by the double-precision FBW on the host: criteria of both
//! flights, and the largest command difference.
//!
//! A firmware that stops (refused parameters, a fault, a timeout) ends the link: the
//! flight holds the last commands, and the run reports the firmware's exit status and
//! log.
use crate::controller::{Controller, ControllerSetup, PilotInput};
use crate::error::{Error, Result};
use crate::fbw_controller::{
    cascade_pilot, cascade_sensors, engagement, plant_commands, record_head, FbwController,
};
use crate::scenario_file::Scenario;
use crate::sensors::SensorFrame;
use crate::sil_run::{run, RunOptions, RunOutcome};
use clap::Args;
use fbw::effectiveness::ACTUATORS;
use fbw::flight_record::{self, RecordedStep};
use fdm_core::tiltrotor::Commands;
use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// `tiltsim pil`.
#[derive(Debug, Args, Clone)]
pub struct PilArgs {
    /// Scenario flown (`[controller] kind = "fbw"`).
    pub scenario: PathBuf,
    /// The firmware ELF (`firmware-pil`, built by scripts/run-firmware-pil).
    #[arg(long)]
    pub firmware: PathBuf,
    /// Seconds flown from the start (at most the scenario's duration).
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Output directory.
    #[arg(long, default_value = "out/pil")]
    pub out: PathBuf,
    /// QEMU system emulator.
    #[arg(long, default_value = "qemu-system-arm")]
    pub qemu: String,
    /// Seconds the firmware may take in all.
    #[arg(long, default_value_t = 300.0)]
    pub timeout: f64,
    /// Fail when a PIL command (single precision) differs from the SIL's (double
    /// precision) by more than this, relative to `max(|u|, 1)`.
    #[arg(long)]
    pub max_sil_difference: Option<f64>,
}

/// The figures the firmware printed (`firmware-pil: figure NAME=VALUE`).
pub fn firmware_figures(log: &str) -> Vec<(String, String)> {
    log.lines()
        .filter_map(|l| l.strip_prefix("firmware-pil: figure "))
        .filter_map(|kv| kv.split_once('='))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect()
}

/// The firmware under QEMU and the two pipes to it.
struct FirmwareLink {
    child: Arc<Mutex<Child>>,
    to_fw: Option<File>,
    from_fw: File,
    done: Arc<Mutex<bool>>,
}

fn mkfifo(path: &Path) -> Result<()> {
    let _ = std::fs::remove_file(path);
    let status = Command::new("mkfifo")
        .arg(path)
        .status()
        .map_err(|e| Error::io(path, e))?;
    if status.success() {
        Ok(())
    } else {
        Err(Error::Run(format!(
            "mkfifo {} failed: {status}",
            path.display()
        )))
    }
}

impl FirmwareLink {
    /// Starts QEMU on `elf` with the block at `params` and pipes in `dir`; returns when
    /// the firmware has opened both pipes (or has stopped).
    fn start(args: &PilArgs, params: &Path, dir: &Path, log: &Path) -> Result<Self> {
        let sensors = dir.join("sensors.fifo");
        let commands = dir.join("commands.fifo");
        mkfifo(&sensors)?;
        mkfifo(&commands)?;
        let log_file = File::create(log).map_err(|e| Error::io(log, e))?;
        let log_err = log_file.try_clone().map_err(|e| Error::io(log, e))?;
        for p in [&args.firmware, params, &sensors, &commands] {
            if p.to_string_lossy().contains(' ') {
                return Err(Error::Run(format!(
                    "{}: QEMU's -append splits at spaces; use a path without one",
                    p.display()
                )));
            }
        }
        let append = format!(
            "params={} record={} trace={}",
            params.display(),
            sensors.display(),
            commands.display()
        );
        let child = Command::new(&args.qemu)
            .args(["-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic"])
            .args(["-icount", "shift=0"])
            .args(["-semihosting-config", "enable=on,target=native"])
            .arg("-kernel")
            .arg(&args.firmware)
            .arg("-append")
            .arg(&append)
            .stdin(Stdio::null())
            .stdout(log_file)
            .stderr(log_err)
            .spawn()
            .map_err(|e| Error::Run(format!("{}: cannot start: {e}", args.qemu)))?;
        let child = Arc::new(Mutex::new(child));
        let done = Arc::new(Mutex::new(false));
        // The watchdog: a firmware that stops (or overruns the timeout, and is killed)
        // before the host has opened the pipes would leave the host blocked in open();
        // opening the other ends unblocks it, and the host then reads end-of-file.
        {
            let (child, done) = (Arc::clone(&child), Arc::clone(&done));
            let (sensors, commands) = (sensors.clone(), commands.clone());
            let timeout = Duration::from_secs_f64(args.timeout.max(1.0));
            std::thread::spawn(move || {
                let start = Instant::now();
                loop {
                    std::thread::sleep(Duration::from_millis(20));
                    if *done.lock().unwrap_or_else(|e| e.into_inner()) {
                        return;
                    }
                    let mut c = child.lock().unwrap_or_else(|e| e.into_inner());
                    let exited = matches!(c.try_wait(), Ok(Some(_)));
                    if !exited && start.elapsed() > timeout {
                        let _ = c.kill();
                        let _ = c.wait();
                    } else if !exited {
                        continue;
                    }
                    drop(c);
                    for (path, write) in [(commands, true), (sensors, false)] {
                        std::thread::spawn(move || {
                            let _ = std::fs::OpenOptions::new()
                                .read(!write)
                                .write(write)
                                .open(path);
                        });
                    }
                    return;
                }
            });
        }
        // The firmware opens its trace (commands) first, then the flight record.
        let from_fw = File::open(&commands).map_err(|e| Error::io(&commands, e))?;
        let to_fw = std::fs::OpenOptions::new()
            .write(true)
            .open(&sensors)
            .map_err(|e| Error::io(&sensors, e))?;
        Ok(Self {
            child,
            to_fw: Some(to_fw),
            from_fw,
            done,
        })
    }

    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        match self.to_fw.as_mut() {
            Some(f) => f.write_all(bytes),
            None => Err(std::io::ErrorKind::BrokenPipe.into()),
        }
    }

    fn receive(&mut self, buf: &mut [u8]) -> std::io::Result<()> {
        self.from_fw.read_exact(buf)
    }

    /// Closes the input pipe and waits for the firmware's exit status.
    fn finish(mut self, timeout: Duration) -> Option<i32> {
        self.to_fw = None;
        // Whatever the firmware still writes (nothing after its last step).
        let mut rest = Vec::new();
        let _ = self.from_fw.read_to_end(&mut rest);
        let start = Instant::now();
        let status = loop {
            let mut c = self.child.lock().unwrap_or_else(|e| e.into_inner());
            match c.try_wait() {
                Ok(Some(s)) => break s.code(),
                Ok(None) if start.elapsed() > timeout => {
                    let _ = c.kill();
                    break c.wait().ok().and_then(|s| s.code());
                }
                Ok(None) => {}
                Err(_) => break None,
            }
            drop(c);
            std::thread::sleep(Duration::from_millis(10));
        };
        *self.done.lock().unwrap_or_else(|e| e.into_inner()) = true;
        status
    }
}

/// The FBW on the firmware, as a SIL controller (module header).
struct PilController {
    link: Option<FirmwareLink>,
    steps: u32,
    record: Vec<u8>,
    sent: u32,
    initial: Commands,
    last: Commands,
    error: Option<String>,
}

impl PilController {
    fn fail(&mut self, what: String) {
        if self.error.is_none() {
            self.error = Some(what);
        }
    }
}

impl Controller for PilController {
    fn name(&self) -> &str {
        "fbw-pil"
    }

    fn reset(&mut self, setup: &ControllerSetup<'_>) {
        self.initial = setup.initial_commands;
        self.last = setup.initial_commands;
        let head = record_head(self.steps, &engagement(setup));
        self.record = head.clone();
        if let Some(link) = self.link.as_mut() {
            if let Err(e) = link.send(&head) {
                self.fail(format!("sending the engagement: {e}"));
            }
        }
    }

    fn step(&mut self, _t_s: f64, sensors: &SensorFrame, pilot: &PilotInput) -> Commands {
        if self.error.is_some() || self.sent >= self.steps {
            return self.last;
        }
        let mut step = RecordedStep {
            sensors: cascade_sensors(sensors),
            pilot: cascade_pilot(pilot),
            commands: [f64::NAN; ACTUATORS],
        };
        let mut bytes = vec![0; flight_record::step_bytes()];
        if flight_record::write_step(&step, &mut bytes).is_err() {
            self.fail("flight record step".into());
            return self.last;
        }
        let Some(link) = self.link.as_mut() else {
            return self.last;
        };
        let mut answer = [0u8; 8 * ACTUATORS];
        let exchanged = link.send(&bytes).and_then(|()| link.receive(&mut answer));
        if let Err(e) = exchanged {
            self.fail(format!("firmware link at step {}: {e}", self.sent));
            return self.last;
        }
        let u = match flight_record::read_commands(&answer) {
            Ok(u) => u,
            Err(e) => {
                self.fail(format!("firmware commands at step {}: {e}", self.sent));
                return self.last;
            }
        };
        self.sent += 1;
        step.commands = u;
        let at = self.record.len();
        self.record.resize(at + bytes.len(), 0);
        let _ = flight_record::write_step(&step, &mut self.record[at..]);
        let cmd = plant_commands(&self.initial, &u);
        self.last = cmd;
        cmd
    }

    fn mode(&self) -> &str {
        "pil"
    }
}

/// The commands of every step of a flight record.
fn recorded_commands(record: &[u8]) -> Vec<[f64; ACTUATORS]> {
    let start = flight_record::HEADER_BYTES + flight_record::engagement_bytes();
    let sb = flight_record::step_bytes();
    record
        .get(start..)
        .unwrap_or_default()
        .chunks_exact(sb)
        .filter_map(|c| flight_record::read_step(c).ok())
        .map(|s| s.commands)
        .collect()
}

/// What a PIL run found.
pub struct PilOutcome {
    /// The PIL flight.
    pub pil: RunOutcome,
    /// The same scenario in SIL, double precision.
    pub sil: RunOutcome,
    /// The firmware's exit status (None: killed or unknown).
    pub firmware_status: Option<i32>,
    /// The link's error, if it broke.
    pub link_error: Option<String>,
    /// The firmware's console output.
    pub firmware_log: String,
    /// Steps exchanged.
    pub steps: u32,
    /// The flight record of the PIL flight (inputs sent, the firmware's commands).
    pub record: Vec<u8>,
    /// Command difference PIL − SIL, and the first step above 1e-3.
    pub difference: flight_record::TraceDifference,
}

impl PilOutcome {
    /// The firmware ran to the end and the PIL flight met the scenario's criteria.
    pub fn passed(&self) -> bool {
        self.firmware_status == Some(0) && self.link_error.is_none() && self.pil.passed()
    }
}

/// Flies the first `args.duration` seconds of `s` with the FBW on the firmware, and in
/// SIL (module header); files in `args.out`.
pub fn fly_pil(s: &Scenario, args: &PilArgs) -> Result<PilOutcome> {
    let (short, block) = crate::firmware_inputs::flight_setup(s, args.duration)?;
    if !args.firmware.is_file() {
        return Err(Error::Run(format!(
            "{}: no firmware ELF (build it with scripts/run-firmware-pil)",
            args.firmware.display()
        )));
    }
    let dir = &args.out;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let period_s = s.plant_step_s * s.controller_steps as f64;
    let steps = short.steps().div_ceil(s.controller_steps.max(1));
    let steps = u32::try_from(steps).map_err(|_| Error::Run("too many steps".into()))?;
    let params_path = dir.join("params.tspb");
    std::fs::write(&params_path, &block).map_err(|e| Error::io(&params_path, e))?;

    // SIL reference, double precision, recorded.
    let mut sil_controller = FbwController::new(&s.aircraft, s.controller_mode, period_s)?;
    sil_controller.record();
    let sil = run(&short, &mut sil_controller, &RunOptions::default())?;
    let sil_commands = recorded_commands(&sil_controller.recording());

    // PIL.
    let log_path = dir.join("firmware.log");
    let link = FirmwareLink::start(args, &params_path, dir, &log_path)?;
    let mut controller = PilController {
        link: Some(link),
        steps,
        record: Vec::new(),
        sent: 0,
        initial: Commands::default(),
        last: Commands::default(),
        error: None,
    };
    let pil = run(&short, &mut controller, &RunOptions::default());
    let firmware_status = controller
        .link
        .take()
        .and_then(|l| l.finish(Duration::from_secs_f64(args.timeout.max(1.0))));
    let pil = pil?;
    let firmware_log = std::fs::read_to_string(&log_path).unwrap_or_default();
    let mut record = controller.record;
    if record.len() >= flight_record::HEADER_BYTES {
        let _ = flight_record::write_header(controller.sent, &mut record);
    }
    let record_path = dir.join("flight.tsfr");
    std::fs::write(&record_path, &record).map_err(|e| Error::io(&record_path, e))?;
    let pil_commands = recorded_commands(&record);
    let mut trace = Vec::with_capacity(pil_commands.len() * 8 * ACTUATORS);
    for u in &pil_commands {
        let mut b = [0u8; 8 * ACTUATORS];
        let _ = flight_record::write_commands(u, &mut b);
        trace.extend_from_slice(&b);
    }
    let trace_path = dir.join("trace-fw.bin");
    std::fs::write(&trace_path, &trace).map_err(|e| Error::io(&trace_path, e))?;
    let difference = flight_record::trace_difference(&pil_commands, &sil_commands, 1e-3);
    Ok(PilOutcome {
        pil,
        sil,
        firmware_status,
        link_error: controller.error,
        firmware_log,
        steps: controller.sent,
        record,
        difference,
    })
}

fn criteria_line(o: &RunOutcome) -> String {
    o.criteria
        .iter()
        .map(|c| {
            format!(
                "{} {} (worst {:.3} at {:.2} s)",
                c.name,
                if c.passed { "PASS" } else { "FAIL" },
                c.worst_value,
                c.worst_time_s
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Runs `tiltsim pil`; `Ok(true)` when the firmware ran to the end, the flight met
/// its criteria and (with `--max-sil-difference`) its commands the SIL's.
pub fn pil_command(args: PilArgs) -> Result<bool> {
    let s = Scenario::load(&args.scenario)?;
    let o = fly_pil(&s, &args)?;
    for line in o.firmware_log.lines() {
        if !line.contains("figure ") {
            println!("  | {line}");
        }
    }
    println!(
        "firmware: exit status {}, {} steps exchanged",
        o.firmware_status
            .map_or_else(|| "none (killed)".to_string(), |c| c.to_string()),
        o.steps
    );
    if let Some(e) = &o.link_error {
        println!("link: {e}");
    }
    println!(
        "PIL flight (FBW on the firmware, f32): {}",
        criteria_line(&o.pil)
    );
    println!(
        "SIL flight (FBW on the host, f64):     {}",
        criteria_line(&o.sil)
    );
    let flight_record::TraceDifference {
        largest: d,
        step: k,
        actuator: i,
        first_above: first,
    } = o.difference;
    println!(
        "commands PIL vs SIL: largest difference {d:.3e} (step {k}, actuator {i}); {}",
        first.map_or_else(
            || "within 1e-3 at every step".to_string(),
            |f| format!("first above 1e-3 at step {f}")
        )
    );
    let over = args.max_sil_difference.filter(|m| d > *m || d.is_nan());
    if let Some(m) = over {
        println!("commands PIL vs SIL: {d:.3e} is over --max-sil-difference {m:e}");
    }
    let passed = o.passed() && over.is_none();
    let summary = serde_json::json!({
        "scenario": s.path.display().to_string(),
        "steps": o.steps,
        "firmware_status": o.firmware_status,
        "link_error": o.link_error,
        "figures": firmware_figures(&o.firmware_log)
            .into_iter()
            .map(|(k, v)| (k, serde_json::Value::String(v)))
            .collect::<serde_json::Map<_, _>>(),
        "pil_passed": o.pil.passed(),
        "sil_passed": o.sil.passed(),
        "command_difference": {"largest": d, "step": k, "actuator": i, "first_above_1e-3": first},
        "max_sil_difference": args.max_sil_difference,
        "passed": passed,
    });
    let path = args.out.join("pil.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&summary).unwrap_or_default(),
    )
    .map_err(|e| Error::io(&path, e))?;
    println!("files: {}", args.out.display());
    Ok(passed)
}
