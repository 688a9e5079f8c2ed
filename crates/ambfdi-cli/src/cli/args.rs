//! Command-line arguments (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Model-based fault detection and isolation for flexible rotors on active magnetic bearings.
#[derive(Debug, Parser)]
#[command(name = "ambfdi", version, about, long_about = None)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the embedded default rig file, or check a rig file.
    Rig(RigArgs),
    /// Build the closed loop and report its stability and modes.
    Model(ModelArgs),
    /// Modes over a range of speeds.
    Campbell(CampbellArgs),
    /// Stationary correlations (Lyapunov + harmonic).
    Covariance(CovarianceArgs),
    /// Time-domain simulation to CSV.
    Simulate(SimulateArgs),
    /// Windowed correlations of a CSV record.
    Correlate(CorrelateArgs),
    /// Train a detector (networks, thresholds, signatures) on the healthy model.
    Train(TrainArgs),
    /// Print the compatibility equations of the bearing axes.
    Equations(EquationsArgs),
    /// Diagnose a recorded CSV file with a trained detector.
    Detect(DetectArgs),
    /// Watch a stream of samples: a decision per window, alarms with a calibrated false-alarm rate.
    Monitor(MonitorArgs),
    /// Publish a record of one machine as sample blocks to NATS JetStream (needs the `nats`
    /// feature).
    Publish(PublishArgs),
    /// Learn the machine's healthy state from its own healthy records (baseline, thresholds).
    Commission(CommissionArgs),
    /// The paper's study (Tables 3-5) on the embedded rig, published values beside ours.
    Reproduce(ReproduceArgs),
    /// Measure the speed figures (model, Lyapunov, simulation, training, study) on this machine.
    Bench(BenchArgs),
    /// Figures and an HTML page: the rig, its modes, its detector and (with --data) a diagnosis.
    Report(ReportArgs),
}

/// `ambfdi bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Shorter runs (skips the dense 1600-state eigen-solve and the 1000-state Lyapunov solve).
    #[arg(long)]
    pub quick: bool,
    /// Not taken: bench measures fixed workloads on the embedded reference rig, so that its
    /// figures compare across machines (an error says so).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Print every figure with its aim, the thread count and the load as JSON.
    #[arg(long)]
    pub json: bool,
    /// Only the online-monitoring figures (throughput, false alarms, detection delays).
    #[arg(long)]
    pub monitor: bool,
}

/// `ambfdi report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// A detector written by `ambfdi train` (its rig is used when --config is absent); one is
    /// trained for the report when absent.
    #[arg(long, value_name = "D.json")]
    pub detector: Option<std::path::PathBuf>,
    /// A record (CSV in the `simulate` format) to diagnose and show.
    #[arg(long, value_name = "F.csv")]
    pub data: Option<std::path::PathBuf>,
    /// Measurement view of the record's bearing displacements (and of the simulated ones):
    /// `true` or `sensor`; default: the record's sidecar's, else `true`.
    #[arg(long)]
    pub view: Option<String>,
    /// Window length (s) for the record; the calibration window when absent.
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    pub window: Option<f64>,
    /// A channel map for the record of --data (see `detect --map`).
    #[arg(long, value_name = "M.toml")]
    pub map: Option<std::path::PathBuf>,
    /// Seed of the short simulations shown (and of the training, when one is trained).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Give vibration amplitudes (unbalance response, spectra) peak-to-peak instead of 0-peak.
    #[arg(long)]
    pub pk_pk: bool,
    /// Output directory: index.html (self-contained) and every figure as SVG and PNG.
    #[arg(long, value_name = "DIR")]
    pub out: std::path::PathBuf,
}

/// `ambfdi train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// Seed of the training set, the restarts and the calibration records.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Number of training samples (10 to 100000).
    #[arg(long)]
    pub samples: Option<u64>,
    #[command(flatten)]
    pub inject: InjectArgs,
    /// Output detector file (JSON); `-` writes it to standard output (the summary then goes to
    /// standard error).
    #[arg(long, value_name = "detector.json")]
    pub out: std::path::PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `ambfdi equations`.
#[derive(Debug, Args)]
pub struct EquationsArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// One axis (e.g. z1); all AMB axes when absent.
    #[arg(long)]
    pub axis: Option<String>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `ambfdi detect`.
#[derive(Debug, Args)]
pub struct DetectArgs {
    /// The detector file written by `ambfdi train`.
    #[arg(long, value_name = "D.json")]
    pub detector: std::path::PathBuf,
    /// The record (CSV in the `simulate` format).
    #[arg(long, value_name = "F.csv")]
    pub data: std::path::PathBuf,
    /// Measurement view of the record's bearing displacements: `true` or `sensor`; default: the
    /// record's sidecar's, else `true`.
    #[arg(long)]
    pub view: Option<String>,
    /// Window length (s); the calibration window when absent.
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    pub window: Option<f64>,
    /// Running speed of the record (rpm); default: the map's keyphasor or speed column, else the
    /// record's sidecar's, else the detector rig's.
    #[arg(long, allow_negative_numbers = true, value_name = "RPM")]
    pub speed: Option<f64>,
    /// A channel map (TOML): which column is which physical signal, in which unit; the record is
    /// then in the sensor view, and the detector's signals are derived from it.
    #[arg(long, value_name = "M.toml")]
    pub map: Option<std::path::PathBuf>,
    /// Exit with the verdict: 0 healthy, 1 fault, 3 ambiguous, 4 inconclusive, 5 out of
    /// envelope, 6 unusable record (errors stay 2).
    #[arg(long)]
    pub exit_status: bool,
    /// Check the detector against this rig file.
    #[arg(long, value_name = "FILE")]
    pub config: Option<std::path::PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `ambfdi commission`.
#[derive(Debug, Args)]
pub struct CommissionArgs {
    /// The detector file written by `ambfdi train`.
    #[arg(long, value_name = "D.json")]
    pub detector: std::path::PathBuf,
    /// A healthy record of the machine (repeat for several).
    #[arg(long, value_name = "H.csv", required = true)]
    pub data: Vec<std::path::PathBuf>,
    /// A channel map (TOML) for the records (see `detect --map`).
    #[arg(long, value_name = "M.toml")]
    pub map: Option<std::path::PathBuf>,
    /// Measurement view of the records' bearing displacements: `true` or `sensor`.
    #[arg(long)]
    pub view: Option<String>,
    /// Running speed of the records (rpm); default: the map's keyphasor, the sidecar's, the rig's.
    #[arg(long, allow_negative_numbers = true, value_name = "RPM")]
    pub speed: Option<f64>,
    /// Model updating before the baseline: fit these parameters to the healthy injected records
    /// (comma-separated: youngs_modulus, disc_mass (every disc), disc_mass_K, structural_beta, kz).
    #[arg(long, value_name = "LIST")]
    pub fit: Option<String>,
    /// With --fit: write the updated rig file here (needs --config, the detector's rig file).
    #[arg(long, value_name = "F.toml")]
    pub rig_out: Option<std::path::PathBuf>,
    /// The rig file the detector was trained from (for --rig-out).
    #[arg(long, value_name = "RIG.toml")]
    pub config: Option<std::path::PathBuf>,
    /// The commissioned detector to write.
    #[arg(long, value_name = "D2.json")]
    pub out: std::path::PathBuf,
    /// Print the baseline, the thresholds and the warnings as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `ambfdi reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Windows per case (2 to 200).
    #[arg(long, default_value_t = 8)]
    pub windows: usize,
    /// Not taken: the study compares with the paper's published values, which belong to the
    /// embedded reference rig (an error says so).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Print the machine-readable form.
    #[arg(long)]
    pub json: bool,
    /// Write reproduce.md and reproduce.json into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// Save the trained detector to this file as well.
    #[arg(long, value_name = "D.json")]
    pub save_detector: Option<std::path::PathBuf>,
    /// Write the report (index.html and every figure as SVG and PNG) into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<std::path::PathBuf>,
}

/// `ambfdi covariance`.
#[derive(Debug, Args)]
pub struct CovarianceArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// Speed (rpm).
    #[arg(long, allow_negative_numbers = true, value_name = "RPM")]
    pub speed: Option<f64>,
    /// Noise level (% of the reference unbalance force).
    #[arg(long, allow_negative_numbers = true, value_name = "PCT")]
    pub noise: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `ambfdi simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// Duration (s); the rig file's [simulation] duration_s, else 4.
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    pub duration: Option<f64>,
    /// Sample rate (Hz); the rig file's [simulation] rate_hz, else 10000.
    #[arg(long, allow_negative_numbers = true, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Noise level (%).
    #[arg(long, allow_negative_numbers = true, value_name = "PCT")]
    pub noise: Option<f64>,
    /// Speed (rpm).
    #[arg(long, allow_negative_numbers = true, value_name = "RPM")]
    pub speed: Option<f64>,
    /// Seed of the random generator; the rig file's [simulation] seed, else 1.
    #[arg(long)]
    pub seed: Option<u64>,
    /// `all`, or a comma-separated list of state labels (default: y, z at every node, bearing
    /// velocities, controller states).
    #[arg(long, value_name = "all|LIST")]
    pub channels: Option<String>,
    /// Measurement view of the bearing displacements: `true` or `sensor`.
    #[arg(long, default_value = "true")]
    pub view: String,
    /// A fault, e.g. `sensor-gain:z1=16000` (repeatable; added to the rig file's [[fault]]).
    #[arg(long = "fault", value_name = "KIND:LOC=VALUE")]
    pub faults: Vec<String>,
    /// Start the faults at this time (s): the healthy loop until then, the faulty one after,
    /// the state carried over (a stream that goes from healthy to faulty).
    #[arg(long, allow_negative_numbers = true, value_name = "T")]
    pub fault_at: Option<f64>,
    #[command(flatten)]
    pub inject: InjectArgs,
    /// Write the record as a real machine's logger would: sensor outputs (V, the sensor view),
    /// coil currents (mA), test signals (V), probes (um), a keyphasor (V) and a time column (s),
    /// with the channel map that reads it (see --map).
    #[arg(long)]
    pub physical: bool,
    /// With --physical: where to write the channel map (default: `F.map.toml` beside the record).
    #[arg(long, value_name = "M.toml")]
    pub map: Option<std::path::PathBuf>,
    /// Output record, in the format of its extension: .csv, .bin (this tool's binary format),
    /// .mat (MATLAB level 5), .h5 (HDF5), .parquet (with the `parquet` feature); a `.meta.json`
    /// sidecar is written beside it. `-` streams CSV to standard output (no sidecar).
    #[arg(long, value_name = "F.csv|F.bin|F.mat|F.h5|F.parquet")]
    pub out: std::path::PathBuf,
    /// Record format instead of the extension's: csv, bin, mat, mat73 (MATLAB v7.3), h5, parquet.
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<String>,
    /// Write a CSV file larger than 2 GiB (estimated from duration, rate and channels).
    #[arg(long)]
    pub force: bool,
}

/// `ambfdi correlate`.
#[derive(Debug, Args)]
pub struct CorrelateArgs {
    /// The record (native layout `t,<channels>`, or any columns with --map).
    #[arg(long, value_name = "F.csv")]
    pub data: std::path::PathBuf,
    /// A channel map: the record's signals are then the map's, in SI units.
    #[arg(long, value_name = "M.toml")]
    pub map: Option<std::path::PathBuf>,
    /// Window length (s).
    #[arg(
        long,
        allow_negative_numbers = true,
        default_value_t = 4.0,
        value_name = "S"
    )]
    pub window: f64,
    /// Channels to use (comma-separated; default all).
    #[arg(long, value_name = "LIST")]
    pub channels: Option<String>,
    /// Also lagged correlations up to this lag (s), by FFT (JSON output).
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    pub max_lag: Option<f64>,
    /// Pairs for the lagged correlations, `a:b,c:d` (default: each channel with itself).
    #[arg(long, value_name = "a:b,...")]
    pub pairs: Option<String>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Not taken: correlate reads only the record, and no rig is involved (an error says so).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// Test-signal injection options (active diagnosis, beyond the paper).
#[derive(Debug, Args, Clone, Default)]
pub struct InjectArgs {
    /// Inject the test signals of method.md section 11 into these AMB axes, e.g. `z1,z4`
    /// (overrides the rig file's [injection] axes).
    #[arg(long, value_name = "AXES", value_delimiter = ',')]
    pub inject: Vec<String>,
    /// Size of the test signals: % of the RMS unbalance vibration at each injected axis.
    #[arg(long, allow_negative_numbers = true, value_name = "PCT")]
    pub inject_level: Option<f64>,
}

/// The rig file option shared by all subcommands.
#[derive(Debug, Args, Clone)]
pub struct ConfigArg {
    /// Rig file (TOML); the embedded reference rig when absent.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// `ambfdi rig`.
#[derive(Debug, Args)]
pub struct RigArgs {
    /// `default` prints the embedded rig file; `check` builds a rig file as `simulate` and
    /// `train` do (faults, closed loop and its stability over the training speeds, test signals,
    /// detector tables) and summarises it; `from-ross ROTOR.toml|.json` converts a rotor saved by
    /// ROSS (`rotor.save`) to a rig file.
    #[arg(value_parser = ["default", "check", "from-ross"])]
    pub action: String,
    /// The rig file to check, or the ROSS rotor file (`from-ross`).
    #[arg(value_name = "FILE")]
    pub file: Option<PathBuf>,
    /// Write the converted rig file here instead of printing it (`from-ross`).
    #[arg(long, value_name = "RIG.toml")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArg,
}

/// `ambfdi model`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// Speed (rpm); the rig's operating speed when absent.
    #[arg(long, allow_negative_numbers = true, value_name = "RPM")]
    pub speed: Option<f64>,
    /// Print JSON instead of a readable summary.
    #[arg(long)]
    pub json: bool,
    /// Write the matrices (M, C, K, G, A, B) as JSON to this file (`-`: standard output).
    #[arg(long, value_name = "FILE")]
    pub export: Option<PathBuf>,
    /// Only the N lowest oscillatory modes (shift-invert Arnoldi on the banded dynamic
    /// stiffness, fast on large models); stability is then not checked.
    #[arg(long, value_name = "N")]
    pub modes: Option<usize>,
}

/// `ambfdi campbell`.
#[derive(Debug, Args)]
pub struct CampbellArgs {
    #[command(flatten)]
    pub config: ConfigArg,
    /// Speed range FROM:TO:STEP (rpm).
    #[arg(long, value_name = "FROM:TO:STEP")]
    pub speeds: String,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Only the N lowest oscillatory modes at each speed (shift-invert Arnoldi); stability is
    /// then not checked.
    #[arg(long, value_name = "N")]
    pub modes: Option<usize>,
}

/// `ambfdi monitor`.
#[derive(Debug, Args)]
pub struct MonitorArgs {
    /// The detector file written by `ambfdi train` (with --nats: of every machine).
    #[arg(long, value_name = "D.json", required_unless_present = "fleet")]
    pub detector: Option<std::path::PathBuf>,
    /// The stream: a CSV file (`t`, then the channels, as `simulate` writes them; or any columns
    /// with --map), or `-` for standard input; read as the samples arrive.
    #[arg(long, value_name = "FILE|-", required_unless_present = "nats")]
    pub data: Option<std::path::PathBuf>,
    /// Run as one instance of a fleet monitor on this NATS JetStream server (`nats://host:4222`)
    /// until interrupted, instead of reading --data (needs the `nats` feature).
    #[arg(long, value_name = "URL", conflicts_with_all = ["data", "map", "follow", "view", "window"])]
    pub nats: Option<String>,
    /// With --nats: the subject prefix (`P.<machine>.samples` in, `.windows`, `.alarms` out).
    #[arg(long, value_name = "P", default_value = "ambfdi", requires = "nats")]
    pub prefix: String,
    /// With --nats: the fleet file (machine -> detector and map; a default detector).
    #[arg(
        long,
        value_name = "FLEET.toml",
        requires = "nats",
        conflicts_with = "detector"
    )]
    pub fleet: Option<std::path::PathBuf>,
    /// With --nats: the lease time to live (s): a dead instance's machines are taken over after
    /// this long (set by the first instance of a prefix).
    #[arg(long, value_name = "S", default_value_t = 10.0, requires = "nats")]
    pub lease_ttl: f64,
    /// A channel map (TOML): which column is which physical signal, in which unit; the stream is
    /// then in the sensor view and the detector's signals are derived from it (a keyphasor or
    /// speed column is not read: the map's fixed speed, else the detector rig's).
    #[arg(long, value_name = "M.toml")]
    pub map: Option<std::path::PathBuf>,
    /// Keep reading at the end of the file (a file that grows), polling every 100 ms.
    #[arg(long)]
    pub follow: bool,
    /// Target mean time between false alarms (h), which sets the CUSUM thresholds.
    #[arg(
        long,
        default_value_t = 1000.0,
        allow_negative_numbers = true,
        value_name = "H"
    )]
    pub false_alarm_hours: f64,
    /// Measurement view of the stream's bearing displacements: `true` or `sensor`.
    #[arg(long)]
    pub view: Option<String>,
    /// Window length (s); the calibration window when absent.
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    pub window: Option<f64>,
    /// One JSON object per line (windows, alarms, clears) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `ambfdi publish`.
#[derive(Debug, Args)]
pub struct PublishArgs {
    /// The NATS server (`nats://host:4222`).
    #[arg(long, value_name = "URL")]
    pub nats: String,
    /// The subject prefix: blocks go to `P.<machine>.samples`.
    #[arg(long, value_name = "P", default_value = "ambfdi")]
    pub prefix: String,
    /// The machine's name (letters, digits, `_`, `-`).
    #[arg(long, value_name = "M")]
    pub machine: String,
    /// The record (CSV, .mat, HDF5, Parquet with that feature).
    #[arg(long, value_name = "FILE")]
    pub data: std::path::PathBuf,
    /// A channel map (TOML) of the record: where its time is (the blocks carry the file's
    /// column names; the monitor's fleet file gives the machine its map).
    #[arg(long, value_name = "M.toml")]
    pub map: Option<std::path::PathBuf>,
    /// Publish at the record's own pace, as a live machine would.
    #[arg(long)]
    pub realtime: bool,
    /// Rows per block.
    #[arg(long, value_name = "N", default_value_t = 1000)]
    pub rows_per_block: usize,
}
