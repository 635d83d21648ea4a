//! The dropcast command line: the only place that talks to the terminal.

use clap::{Parser, Subcommand};
use dropcast::Vec3;
use dropcast::bodies::BodyKind;
use dropcast::budget::{Footprint, gigabytes};
use dropcast::geometry::{Aabb, World};
use dropcast::output::{ClaimError, OutputError, OutputFolder, RunIdentity, RunWeights};
use dropcast::physics::{
    Air, DragLaw, Effects, Liquid, STANDARD_GRAVITY_M_S2, Terms, WindField, terminal_velocity,
};
use dropcast::scene::Accuracy;
use dropcast::scene::{
    LARGEST_DIAMETER_UM, MAX_COORDINATE_M, MAX_WIND_SPEED_M_S, Scene, Setting, motion_warnings,
    nozzle_leaving_domain, read_scene_with, survey,
};
use dropcast::spray::{self, Birth, Fate, Volume};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(name = "dropcast", version, about = "Simulator of crop-protection spraying")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write its outputs to a directory.
    Run {
        #[command(flatten)]
        run: RunArgs,
        /// Fly only shard I of N (I from 0, as Slurm array and Kubernetes job indices
        /// count) and write its books to the output folder, for `dropcast merge`.
        #[arg(long, value_name = "I/N", value_parser = shard)]
        shard: Option<spray::Shard>,
        /// The run's weights, from `dropcast weights` with the same scene and flags: the
        /// shard then draws its own droplets only, not every droplet of the run first.
        #[arg(long, value_name = "DIR", requires = "shard")]
        weights: Option<PathBuf>,
    },
    /// Draw every droplet of a run once, to weigh them (the volume each nozzle's droplets
    /// stand for depends on all their diameters), and write the weights for the run's
    /// shards (`run --shard I/N --weights DIR`). Takes the shards' flags, and refuses what
    /// they would refuse.
    Weights(RunArgs),
    /// Combine the shards of a run (`run --shard I/N`) into the outputs of the whole run,
    /// the same to the bit as a single run's.
    Merge {
        /// The shards' output folders, every shard of the run once.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output folder, as for `run`.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        memory: MemoryArgs,
    },
    /// Run a scene once per case, setting some of its keys, and write a table and figures of
    /// the key outputs against each factor.
    Sweep(SweepArgs),
    /// Validate a scene and report what would run, without running it.
    Check {
        scene: PathBuf,
        #[command(flatten)]
        memory: MemoryArgs,
    },
    /// Fly one droplet in still or moving air down to the ground (or until --end-time-s) and
    /// print JSON.
    Trace(TraceArgs),
    /// Build a crop plant from architecture tables as OBJ, one group per organ.
    Plant(PlantArgs),
    /// Studies of the simulator itself.
    Study {
        #[command(subcommand)]
        command: StudyCommand,
    },
    /// Nozzle models.
    Nozzle {
        #[command(subcommand)]
        command: NozzleCommand,
    },
}

/// A run's scene, output and flags: what `run` and `weights` share.
#[derive(clap::Args)]
struct RunArgs {
    scene: PathBuf,
    /// Output folder: new, empty, or a previous dropcast output, which is replaced as a
    /// whole when the run succeeds.
    #[arg(long)]
    out: PathBuf,
    /// Override the scene's droplet count.
    #[arg(long)]
    droplets: Option<usize>,
    /// Override the scene's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Set a key of the scene file for this run, `KEY=VALUE` (a TOML value, e.g.
    /// `impacts.model=stays` or `liquid.surface_tension_n_m=0.03`). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    settings: Vec<String>,
    #[command(flatten)]
    memory: MemoryArgs,
}

#[derive(clap::Args)]
struct SweepArgs {
    scene: PathBuf,
    /// A factor: a key of the scene file and its values, `KEY=V1,V2,...` (TOML values, e.g.
    /// `air.wind.speed_m_s=1,2,3` or `field.method=direct`). Repeat for more factors.
    #[arg(long = "set", required = true, value_name = "KEY=V1,V2,...")]
    factors: Vec<String>,
    /// Run every combination of the factors' values; without it, one factor at a time with
    /// the others as the scene has them.
    #[arg(long)]
    grid: bool,
    /// Output folder: new, empty, or a previous dropcast output.
    #[arg(long)]
    out: PathBuf,
    /// Override every case's droplet count.
    #[arg(long)]
    droplets: Option<usize>,
    #[command(flatten)]
    memory: MemoryArgs,
}

#[derive(clap::Args)]
struct MemoryArgs {
    /// Memory the run may use, GB (default: what the machine, or its cgroup, has available).
    #[arg(long)]
    memory_limit_gb: Option<f64>,
}

#[derive(Subcommand)]
enum StudyCommand {
    /// What accuracy costs in time: integrators, droplet counts.
    Accuracy(StudyArgs),
    /// The air's effects against their laws: tracers' spread in homogeneous turbulence
    /// against Taylor's, droplets' diameters as they evaporate at 20 C and 50 %.
    Air {
        #[arg(long)]
        out: PathBuf,
        /// Tracers at each time of the dispersion study.
        #[arg(long, default_value_t = 4000)]
        tracers: usize,
    },
}

#[derive(clap::Args)]
struct StudyArgs {
    scene: PathBuf,
    /// Output folder, as for `run`.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    memory: MemoryArgs,
    /// Droplets of the integrator study (every setting flies the same ones).
    #[arg(long, default_value_t = 400)]
    droplets: usize,
    /// Flight time of the integrator study; droplets still in the air then are compared
    /// where they are.
    #[arg(long, default_value_t = 5.0)]
    end_time_s: f64,
    /// Droplets of the ray-against-sphere comparison.
    #[arg(long, default_value_t = 100_000)]
    collision_droplets: usize,
    /// Droplet counts of the statistical study.
    #[arg(long, value_delimiter = ',', default_value = "1000,3000,10000,30000,100000,300000")]
    counts: Vec<usize>,
    /// Seeds per count.
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Droplets of the statistical reference.
    #[arg(long, default_value_t = 1_000_000)]
    reference_droplets: usize,
    /// Droplets of each tolerance run of a turbulent scene (which replaces the integrator
    /// and collision studies: random paths are compared as statistics).
    #[arg(long, default_value_t = 20_000)]
    stochastic_droplets: usize,
}

#[derive(clap::Args)]
struct PlantArgs {
    /// A crop built from its default architecture tables at --bbch.
    #[arg(long, value_enum, required_unless_present = "table", conflicts_with = "table")]
    crop: Option<dropcast::crops::Crop>,
    /// Growth stage on the BBCH scale (wheat 21-69, sugar beet 12-19 and 31-39).
    #[arg(long, required_unless_present = "table", conflicts_with = "table")]
    bbch: Option<u32>,
    /// A leaf architecture table (CSV) to build instead of a crop's (see README, "Canopies").
    #[arg(long)]
    table: Option<PathBuf>,
    /// The shoots table (CSV) that goes with a cereal's --table: main stem and tillers.
    #[arg(long, requires = "table")]
    shoots: Option<PathBuf>,
    /// Varies the plant's details within small ranges.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Writes this many plants, of seeds seed, seed + 1, ..., as FILE-1.obj, FILE-2.obj, ...
    #[arg(long, requires = "out")]
    variants: Option<u32>,
    /// Also draws the plant (of --seed) from the side as an SVG.
    #[arg(long)]
    side_view: Option<PathBuf>,
    /// The OBJ to write; without it the plant is only described.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Subcommand)]
enum NozzleCommand {
    /// Fit a nozzle model from droplet-by-droplet measurements and write a fit report.
    Fit(FitArgs),
    /// Give a measured nozzle model births where its sheet breaks up, calibrated so that
    /// its measuring plane is reproduced, and report the plane as reproduced.
    Calibrate(CalibrateArgs),
}

#[derive(clap::Args)]
struct CalibrateArgs {
    /// The nozzle file whose supporting points were measured.
    file: PathBuf,
    #[command(flatten)]
    sheet: SheetArgs,
    /// The calibrated nozzle file to write.
    #[arg(long)]
    out: PathBuf,
    /// Folder for the report: the plane as reproduced, point by point and class by class.
    #[arg(long)]
    report: PathBuf,
    /// Droplets drawn and flown to the plane for the report, each way (by volume for the
    /// spectra, by number for the speeds).
    #[arg(long, default_value_t = 300_000)]
    check_droplets: usize,
}

/// The sheet a measured model's droplets are born on, and the air it was measured in: what
/// a calibration needs besides the measurements.
#[derive(clap::Args)]
struct SheetArgs {
    /// The fan's nominal angle (the "110" of a 110-03).
    #[arg(long, requires = "co_flow_m_s")]
    fan_angle_deg: Option<f64>,
    /// The air stream along the spray the points were measured in (0 in still air; the
    /// shared VisiSize data were taken in 0.9).
    #[arg(long, requires = "fan_angle_deg")]
    co_flow_m_s: Option<f64>,
    /// The sheet's speed over Bernoulli's, from 0.1 to 1 [default: 0.9].
    #[arg(long, requires = "fan_angle_deg")]
    discharge_coefficient: Option<f64>,
    /// Where the sheet breaks up, along it from the orifice; by default Dombrowski and
    /// Johns's breakup distance from the flow, pressure and fan angle.
    #[arg(long, requires = "fan_angle_deg")]
    breakup_distance_mm: Option<f64>,
}

#[derive(clap::Args)]
struct FitArgs {
    /// Folder of VisiSize individual particle files (.vsp), each with its report (.txt).
    #[arg(long, required_unless_present = "csv", conflicts_with = "csv")]
    visisize: Option<PathBuf>,
    /// VisiSize file names (without extension) that place points along the fan: `{pos}` is
    /// the position, `*` anything, e.g. "43.5-*-11003-{pos}-2".
    #[arg(long, required_unless_present_any = ["manifest", "csv"], conflicts_with = "manifest")]
    pattern: Option<String>,
    /// Or a manifest CSV `file,x_mm,y_mm` that places each VisiSize file.
    #[arg(long)]
    manifest: Option<PathBuf>,
    /// Millimetres per unit of `{pos}` (25.4 for inches).
    #[arg(long, default_value_t = 25.4)]
    pos_unit_mm: f64,
    /// Sign that makes the instrument's angle positive away from the fan centre at
    /// positive positions (-1 for the shared 110-03 data).
    #[arg(long, default_value_t = -1.0, allow_hyphen_values = true)]
    angle_sign: f64,
    /// A plain CSV instead: x_mm,y_mm,diameter_um,speed_m_s,angle_deg[,weight].
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Depth of the measuring plane below the orifice: the model's generation plane.
    #[arg(long)]
    generation_plane_mm: f64,
    #[arg(long)]
    pressure_bar: f64,
    #[arg(long)]
    flow_rate_l_min: f64,
    /// Name of the nozzle model.
    #[arg(long)]
    name: String,
    /// Spread across the fan at its centre; a traverse along the fan does not measure it
    /// (default: 5 % of the generation-plane depth, a 3-degree sheet).
    #[arg(long)]
    sigma_x0_mm: Option<f64>,
    /// Half-width of the fan in the measuring plane (default: one point spacing beyond
    /// the outermost point).
    #[arg(long)]
    y_max_mm: Option<f64>,
    /// A family is chosen by its AIC among those whose DV10, DV50 and DV90 lie within this
    /// much of the weighted sample's; where none does, the closest is chosen.
    #[arg(long, default_value_t = 2.0)]
    dv_tolerance_percent: f64,
    /// The nozzle file to write.
    #[arg(long)]
    out: PathBuf,
    /// Folder for the fit report.
    #[arg(long)]
    report: PathBuf,
    /// Droplets drawn from the fitted model to compare its spectrum with the measurements
    /// (and, with a sheet, flown to its plane, each way).
    #[arg(long, default_value_t = 200_000)]
    check_droplets: usize,
    /// With `--fan-angle-deg` and `--co-flow-m-s`, the fitted model is calibrated as by
    /// `nozzle calibrate`: born where its sheet breaks up, its plane reproduced in the report.
    #[command(flatten)]
    sheet: SheetArgs,
}

#[derive(clap::Args)]
struct TraceArgs {
    /// From 0.1 to 10 000 um (a nozzle's diameter range reaches 10 000).
    #[arg(long)]
    diameter_um: f64,
    /// Release height above the ground, up to 1000 km.
    #[arg(long)]
    height_m: f64,
    /// Start velocity "vx,vy,vz", each at most 1000 m/s; at rest by default.
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true)]
    velocity_m_s: Option<Vec3>,
    /// Horizontal wind along +X, at most 100 m/s either way.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    wind_m_s: f64,
    /// From 0.01 to 100.
    #[arg(long, default_value_t = Air::default().density_kg_m3)]
    air_density_kg_m3: f64,
    /// From 1e-6 to 1e-3.
    #[arg(long, default_value_t = Air::default().viscosity_pa_s)]
    air_viscosity_pa_s: f64,
    /// From 100 to 20 000.
    #[arg(long, default_value_t = Liquid::default().density_kg_m3)]
    liquid_density_kg_m3: f64,
    /// Position error allowed per step (1e-12 to 0.01).
    #[arg(long, default_value_t = 1e-4)]
    tolerance_m: f64,
    /// Longest step (1e-6 to 1).
    #[arg(long, default_value_t = 1.0)]
    max_step_s: f64,
    /// The flight stops here if the droplet has not landed; it is then reported airborne.
    #[arg(long, default_value_t = 3600.0)]
    end_time_s: f64,
    /// Steps after which the flight stops, airborne; a flight that needs more is refused
    /// before it starts.
    #[arg(long, default_value_t = Accuracy::DEFAULT_MAX_STEPS)]
    max_steps: u32,
}

// The ranges of `trace`'s flags that a scene file leaves open (it asks only for positive
// values): beyond them the drag law gives no finite answer, or none about a spray.

/// Below this slip and Brownian motion, which the drag law leaves out, govern a droplet, um.
const SMALLEST_TRACED_UM: f64 = 0.1;
/// From the stratosphere's air to a compressed gas's, kg/m3.
const AIR_DENSITY_KG_M3: [f64; 2] = [0.01, 100.0];
/// Gases' viscosities, Pa s.
const AIR_VISCOSITY_PA_S: [f64; 2] = [1e-6, 1e-3];
/// From a foam's density to beyond mercury's, kg/m3.
const LIQUID_DENSITY_KG_M3: [f64; 2] = [100.0, 20_000.0];
/// Far beyond any nozzle's droplets (tens of m/s), m/s.
const FASTEST_START_M_S: f64 = 1000.0;

fn parse_vector(s: &str) -> Result<Vec3, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|c| c.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| e.to_string())?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vec3::new(*x, *y, *z)),
        _ => Err(format!("expected three finite numbers \"vx,vy,vz\", got \"{s}\"")),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    ignore_file_size_signal();
    let result = match cli.command {
        Command::Run { run: r, shard: None, .. } => run(&r),
        Command::Run { run: r, shard: Some(shard), weights } => {
            run_shard(&r, shard, weights.as_deref())
        }
        Command::Weights(r) => weights(&r),
        Command::Merge { shards, out, memory } => merge(&shards, &out, &memory),
        Command::Sweep(args) => sweep(&args),
        Command::Check { scene, memory } => check(&scene, &memory),
        Command::Trace(args) => trace(&args),
        Command::Plant(args) => plant(&args),
        Command::Study { command: StudyCommand::Accuracy(args) } => study(&args),
        Command::Study { command: StudyCommand::Air { out, tracers } } => air_study(&out, tracers),
        Command::Nozzle { command: NozzleCommand::Fit(args) } => nozzle_fit(&args),
        Command::Nozzle { command: NozzleCommand::Calibrate(args) } => nozzle_calibrate(&args),
    };
    let (code, message) = match result {
        Ok(()) | Err(Failure::Closed) => return ExitCode::SUCCESS,
        Err(Failure::Input(message)) => (2, message),
        Err(Failure::Output(message)) => (1, message),
    };
    // stderr may be closed or full too: the exit code still tells.
    let _ = writeln!(std::io::stderr(), "error: {message}");
    ExitCode::from(code)
}

/// A write past the file-size limit (`ulimit -f`) would kill the process with SIGXFSZ, with
/// no message and its staging folder left behind. Ignored, the write fails with EFBIG,
/// which is reported as any failed write: exit 1, the file named, the previous output kept.
#[cfg(target_os = "linux")]
fn ignore_file_size_signal() {
    // SAFETY: sets one signal's disposition to "ignore" before any other thread exists;
    // no handler is installed, so nothing runs in signal context.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

#[cfg(not(target_os = "linux"))]
fn ignore_file_size_signal() {}

/// The system's allocator, which ends the process with a message instead of an abort when
/// memory runs out: an allocation the estimate missed (reading a scene of a million plants
/// under a tight `ulimit -v`, say) is then an exit 1 that says what happened, and a run
/// stopped so leaves what a killed run leaves (a hidden staging folder without a marker).
struct Allocator;

#[global_allocator]
static ALLOCATOR: Allocator = Allocator;

// SAFETY: every call is passed on to `System` unchanged; only a null result, which `System`
// returns when it has no memory, is turned into the end of the process.
unsafe impl std::alloc::GlobalAlloc for Allocator {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc` is `System.alloc`'s.
        let p = unsafe { std::alloc::System.alloc(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
        // SAFETY: as for `alloc`.
        let p = unsafe { std::alloc::System.alloc_zeroed(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, size: usize) -> *mut u8 {
        // SAFETY: as for `alloc`; `ptr` came from this allocator, that is from `System`.
        let p = unsafe { std::alloc::System.realloc(ptr, layout, size) };
        if p.is_null() {
            out_of_memory(size);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        // SAFETY: `ptr` came from `System` through this allocator, with this layout.
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
}

/// Says that an allocation of `bytes` failed and ends the process with exit 1, allocating
/// nothing on the way (the message is formatted on the stack).
fn out_of_memory(bytes: usize) -> ! {
    struct Line {
        bytes: [u8; 320],
        len: usize,
    }
    impl std::fmt::Write for Line {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            let n = s.len().min(self.bytes.len() - self.len);
            self.bytes[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
            self.len += n;
            Ok(())
        }
    }
    let mut line = Line { bytes: [0; 320], len: 0 };
    let _ = std::fmt::Write::write_fmt(
        &mut line,
        format_args!(
            "error: out of memory: an allocation of {bytes} bytes failed beyond what the run's estimate foresaw; give the process more memory (ulimit -v, the job's allocation) or make the scene smaller\n"
        ),
    );
    // SAFETY: writes bytes of a live stack buffer to standard error, then ends the process
    // at once: nothing that could allocate runs after the allocator failed.
    #[cfg(target_os = "linux")]
    unsafe {
        libc::write(2, line.bytes.as_ptr().cast(), line.len);
        libc::_exit(1)
    }
    #[cfg(not(target_os = "linux"))]
    std::process::abort()
}

/// Why a command stopped.
enum Failure {
    /// Bad input: the scene, a file it names, a flag, or an output path that must not be
    /// replaced (exit 2).
    Input(String),
    /// The outputs could not be written (exit 1).
    Output(String),
    /// Standard output was closed by its reader (`| head`): end quietly.
    Closed,
}

impl From<ClaimError> for Failure {
    fn from(e: ClaimError) -> Self {
        match e {
            ClaimError::Io { .. } => Failure::Output(e.to_string()),
            _ => Failure::Input(e.to_string()),
        }
    }
}

/// Once a command has worked, any failure to put its outputs in place is exit 1, also a
/// folder that changed under it (the claim is made again before the swap).
impl From<OutputError> for Failure {
    fn from(e: OutputError) -> Self {
        Failure::Output(e.to_string())
    }
}

/// Prints a line on standard output; a closed pipe ends the command quietly, any other
/// write error is a failure to write outputs.
macro_rules! say {
    ($($arg:tt)*) => {
        say(format_args!($($arg)*))
    };
}

fn say(line: std::fmt::Arguments) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    out.write_fmt(line).and_then(|()| out.write_all(b"\n")).map_err(|e| {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            Failure::Closed
        } else {
            Failure::Output(format!("standard output: cannot write: {e}"))
        }
    })
}

/// A warning on standard error, which must not stop a run if it cannot be written.
fn warn(message: &str) {
    let _ = writeln!(std::io::stderr(), "warning: {message}");
}

fn load(path: &Path, droplets: Option<usize>, seed: Option<u64>) -> Result<Scene, Failure> {
    load_with(path, &[], droplets, seed)
}

/// As [`load`], with some of the file's keys set (`--set KEY=VALUE`).
fn load_with(
    path: &Path,
    settings: &[String],
    droplets: Option<usize>,
    seed: Option<u64>,
) -> Result<Scene, Failure> {
    let mut set = Vec::new();
    for text in settings {
        match Setting::values(text).map_err(|e| Failure::Input(format!("--set {e}")))?[..] {
            [ref one] => set.push(one.clone()),
            _ => return Err(Failure::Input(format!("--set `{text}`: run takes one value"))),
        }
    }
    let mut scene = read_scene_with(path, &set).map_err(|e| Failure::Input(e.to_string()))?;
    if let Some(n) = droplets {
        droplet_count(&scene, "--droplets", n)?;
        scene = scene.with_droplets(n).expect("checked");
    }
    if let Some(s) = seed {
        scene = scene.with_seed(s);
    }
    Ok(scene)
}

/// Refuses a droplet count the scene cannot run, as the scene itself would.
fn droplet_count(scene: &Scene, flag: &str, n: usize) -> Result<(), Failure> {
    match scene.clone().with_droplets(n) {
        Ok(_) => Ok(()),
        Err(e) => Err(Failure::Input(format!("{flag} {e}"))),
    }
}

/// The memory a run may use: `--memory-limit-gb`, or what the process may still take (the
/// machine, its cgroup, `ulimit -v`); `None` where none is known.
fn memory_limit(m: &MemoryArgs) -> Result<Option<u64>, Failure> {
    if let Some(gb) = m.memory_limit_gb {
        if !(gb.is_finite() && gb > 0.0) {
            return Err(Failure::Input(format!(
                "--memory-limit-gb must be a finite number > 0, got {gb}"
            )));
        }
        return Ok(Some((gb * 1e9) as u64));
    }
    Ok(dropcast::budget::memory_available(rayon::current_num_threads()))
}

/// Refuses a footprint beyond the memory limit; `scene` names the scene in the message.
fn fits(scene: &Path, footprint: &Footprint, limit: Option<u64>) -> Result<(), Failure> {
    match limit {
        Some(limit) => footprint.check(limit).map_err(|e| {
            Failure::Input(format!(
                "{}: {e}, or give --memory-limit-gb if the machine has more",
                scene.display()
            ))
        }),
        None => Ok(()),
    }
}

/// The scene of `r` read from `path` (its own, or made absolute), checked against the
/// memory, its warnings told, and its output folder claimed clear of the scene's files and
/// of what else the command `reads` (a shard's weights).
fn prepare_run(path: &Path, r: &RunArgs, reads: &[PathBuf]) -> Result<Prepared, Failure> {
    let scene = load_with(path, &r.settings, r.droplets, r.seed)?;
    fits(path, &Footprint::of_run(&scene, rayon::current_num_threads()), memory_limit(&r.memory)?)?;
    for w in survey(&scene).warnings {
        warn(&w);
    }
    // The bodies move before the outputs are claimed: a nozzle carried out of the domain is
    // refused while nothing is written.
    let tracks = scene.motion().tracks(scene.end_time_s());
    if let Some(e) = nozzle_leaving_domain(&scene, &tracks) {
        return Err(Failure::Input(format!("{}: {e}", path.display())));
    }
    for w in motion_warnings(&scene, &tracks) {
        warn(&w);
    }
    let inputs: Vec<PathBuf> = scene.inputs().iter().chain(reads).cloned().collect();
    let folder = OutputFolder::claim(&r.out, &inputs)?;
    Ok(Prepared { scene, tracks, folder })
}

/// A run ready to fly: its scene, its bodies' tracks, and its claimed output folder.
struct Prepared {
    scene: Scene,
    tracks: Vec<(String, dropcast::geometry::Track)>,
    folder: OutputFolder,
}

fn progress_bar(droplets: usize) -> ProgressBar {
    ProgressBar::new(droplets as u64).with_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} droplets ({per_sec}, eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    )
}

fn run(r: &RunArgs) -> Result<(), Failure> {
    let Prepared { scene, tracks, folder } = prepare_run(&r.scene, r, &[])?;
    let runs = 1 + scene.has_reference_nozzle() as usize;
    let bar = progress_bar(runs * scene.droplets());
    let report = dropcast::run::run(&scene, tracks, &|n| bar.inc(n as u64));
    bar.finish_and_clear();
    dropcast::output::write_run(folder, &report)?;
    finished(&scene, &report, &r.out)
}

/// Below this many simulated droplets an organ's deposit is warned of as noisy: with n
/// droplets of similar doses its relative error is about 1 / sqrt(n).
const FEW_DROPLETS: u64 = 10;

/// What a finished run prints: its figures, and a warning for droplets stopped early.
fn finished(scene: &Scene, report: &dropcast::report::Report, out: &Path) -> Result<(), Failure> {
    let s = &report.summary;
    let n = &s.numerics;
    if n.droplets_stopped_at_step_limit > 0 {
        warn(&format!(
            "{} droplets ({:.3} % of the emitted volume) were still flying after accuracy.max_steps = {} steps: they were stopped and booked as airborne where they were; raise max_steps or lower end_time_s",
            n.droplets_stopped_at_step_limit,
            100.0 * n.fraction_stopped_at_step_limit,
            scene.accuracy().max_steps
        ));
    }
    let few = report.organs.iter().filter(|o| (1..FEW_DROPLETS).contains(&o.simulated_droplets));
    let (few, reached) = (few.count(), report.organs.iter().filter(|o| o.simulated_droplets > 0));
    if few > 0 {
        warn(&format!(
            "{few} of the {} organs reached rest on fewer than {FEW_DROPLETS} simulated droplets: their volume_ul_se in leaves.csv is a third of their volume or more; run more droplets for them",
            reached.count()
        ));
    }
    say!(
        "{}: {} droplets in {:.2} s ({:.0}/s); deposited {:.1} %, ground {:.1} %, left domain {:.1} %, airborne {:.1} %; outputs in {}",
        s.scene,
        s.droplets_emitted,
        s.wall_time_s,
        s.droplets_per_s,
        100.0 * s.fates.deposited.all.fraction,
        100.0 * s.fates.ground.fraction,
        100.0 * s.fates.left_domain.fraction,
        100.0 * s.fates.airborne.fraction,
        out.display()
    )
}

/// `--shard I/N`: shard I of N, from 0.
fn shard(text: &str) -> Result<spray::Shard, String> {
    let bad = || format!("`{text}`: give I/N, shard I (from 0) of N, e.g. 0/8");
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    spray::Shard::new(i, n).ok_or_else(|| {
        format!("`{text}`: shard {i} of {n} does not exist: I counts from 0 to N - 1")
    })
}

/// A hash of the bytes of the files a scene read (FNV-1a, 64 bits): stable across builds and
/// machines, so that a merge can tell that the shards read the same files.
fn inputs_fingerprint(scene: &Scene) -> Result<String, Failure> {
    fingerprint(scene.inputs(), true)
}

/// A hash of this program's own file: shards' books are read back only by the build that
/// wrote them, since their layout follows the code.
fn build_fingerprint() -> Result<String, Failure> {
    let exe = std::env::current_exe()
        .map_err(|e| Failure::Input(format!("cannot find this program's file: {e}")))?;
    fingerprint(&[exe], false)
}

/// XXH3 (64 bits) over the files' bytes, with their paths when `with_paths`. The build's
/// own file is tens of MB: hashed a byte at a time (FNV-1a), it cost a shard more than its
/// first pass over the droplets.
fn fingerprint(paths: &[PathBuf], with_paths: bool) -> Result<String, Failure> {
    let mut hash = xxhash_rust::xxh3::Xxh3Default::new();
    for path in paths {
        let bytes = dropcast::input::read_bounded(path, dropcast::input::OBJ_LIMIT_BYTES)
            .map_err(|e| Failure::Input(format!("{}: cannot read: {e}", path.display())))?;
        if with_paths {
            hash.update(path.as_os_str().as_encoded_bytes());
        }
        hash.update(&[0]);
        hash.update(&bytes);
    }
    Ok(format!("{:016x}", hash.digest()))
}

/// A scene's path made absolute, as a merge will read it again, so that the inputs' paths
/// of shards, weights and merge hash alike.
fn absolute(path: &Path) -> Result<PathBuf, Failure> {
    std::path::absolute(path).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}

/// Which run `scene` is, read from the absolute `path` with these flags: for its shards and
/// their weights.
fn identify(path: PathBuf, r: &RunArgs, scene: &Scene) -> Result<RunIdentity, Failure> {
    Ok(RunIdentity {
        scene: path,
        settings: r.settings.clone(),
        droplets: r.droplets,
        seed: r.seed,
        inputs_fingerprint: inputs_fingerprint(scene)?,
    })
}

/// `weights`: every droplet of a run drawn once, and their volumes summed nozzle by nozzle,
/// for the run's shards.
fn weights(r: &RunArgs) -> Result<(), Failure> {
    let path = absolute(&r.scene)?;
    let Prepared { scene, folder, .. } = prepare_run(&path, r, &[])?;
    let run = identify(path, r, &scene)?;
    let start = Instant::now();
    let (simulated, reference) = draw_weights(&scene, scene.with_reference_nozzle().as_ref());
    let weights = RunWeights {
        written_by: RunWeights::writer(&build_fingerprint()?),
        run,
        simulated,
        reference,
        wall_time_s: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    dropcast::output::write_weights(folder, &weights)?;
    say!(
        "{}: {} droplets weighed in {:.2} s; weights in {}",
        scene.name(),
        scene.droplets(),
        weights.wall_time_s,
        r.out.display()
    )
}

/// The simulated volumes of a run and of its reference nozzle's run, if it has one: every
/// droplet of both drawn.
fn draw_weights(
    scene: &Scene,
    reference: Option<&Scene>,
) -> (spray::SimulatedVolumes, Option<spray::SimulatedVolumes>) {
    (spray::SimulatedVolumes::of(scene), reference.map(spray::SimulatedVolumes::of))
}

/// The weights in `dir`, if they are this run's, read as `scene` (with `reference`, its
/// reference nozzle's run).
fn read_weights(
    dir: &Path,
    run: &RunIdentity,
    scene: &Scene,
    reference: Option<&Scene>,
) -> Result<RunWeights, Failure> {
    let weights = dropcast::output::read_weights(dir, &build_fingerprint()?)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let file = dir.join(dropcast::output::WEIGHTS_FILE);
    let theirs = &weights.run;
    let differs = [
        (theirs.scene != run.scene, "scene file"),
        (theirs.settings != run.settings, "--set settings"),
        (theirs.droplets != run.droplets, "--droplets"),
        (theirs.seed != run.seed, "--seed"),
        (theirs.inputs_fingerprint != run.inputs_fingerprint, "input files' contents"),
    ];
    let differ: Vec<&str> = differs.iter().filter(|(d, _)| *d).map(|(_, what)| *what).collect();
    if !differ.is_empty() {
        return Err(Failure::Input(format!(
            "{}: the weights of another run (its {} differ): run `dropcast weights` with the shards' scene and flags",
            file.display(),
            differ.join(", ")
        )));
    }
    let fit = weights.simulated.fit(scene)
        && match (&weights.reference, reference) {
            (Some(w), Some(r)) => w.fit(r),
            (None, None) => true,
            _ => false,
        };
    if !fit {
        return Err(Failure::Input(format!(
            "{}: its sums do not fit the scene's nozzles (one positive sum per nozzle): the file is damaged, run `dropcast weights` again",
            file.display()
        )));
    }
    Ok(weights)
}

/// `run --shard`: flies the shard's droplets (and the reference nozzle's) and writes their
/// books, which `merge` settles and reports. With the run's weights it draws its own
/// droplets only; without, every droplet of the run first, to weigh them.
fn run_shard(r: &RunArgs, shard: spray::Shard, weights: Option<&Path>) -> Result<(), Failure> {
    let path = absolute(&r.scene)?;
    let reads = weights.map(Path::to_path_buf);
    let Prepared { scene, tracks, folder } = prepare_run(&path, r, reads.as_slice())?;
    let run = identify(path, r, &scene)?;
    let reference = scene.with_reference_nozzle();
    let read =
        weights.map(|dir| read_weights(dir, &run, &scene, reference.as_ref())).transpose()?;
    let weights_read = read.is_some();
    let droplets_flown = shard.droplets(scene.droplets());
    let bar = progress_bar((1 + reference.is_some() as usize) * droplets_flown);
    let start = Instant::now();
    // Sums read were checked to fit both runs: a reference's are there when it is flown.
    let (simulated, reference_simulated) = match read {
        Some(w) => (w.simulated, w.reference),
        None => draw_weights(&scene, reference.as_ref()),
    };
    let fly = |scene: &Scene, world: World, simulated: &spray::SimulatedVolumes| {
        spray::fly(scene, &world, shard, simulated, &|n| bar.inc(n as u64))
    };
    let books = fly(&scene, scene.world_from(tracks), &simulated);
    let reference =
        (reference.as_ref().zip(reference_simulated.as_ref())).map(|(r, s)| fly(r, r.world(), s));
    bar.finish_and_clear();
    let manifest = dropcast::output::ShardManifest {
        run,
        shard,
        droplets_flown,
        weights_read,
        wall_time_s: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    let books = dropcast::output::ShardBooks { books, reference };
    dropcast::output::write_shard(folder, &build_fingerprint()?, &manifest, &books)?;
    say!(
        "{}: shard {} of {}, {} droplets in {:.2} s; books in {}",
        scene.name(),
        shard.index(),
        shard.count(),
        droplets_flown,
        manifest.wall_time_s,
        r.out.display()
    )
}

/// `merge`: the shards' books added up, settled and reported as the whole run's.
fn merge(dirs: &[PathBuf], out: &Path, memory: &MemoryArgs) -> Result<(), Failure> {
    let build = build_fingerprint()?;
    let read = |dir: &PathBuf| {
        dropcast::output::read_shard(dir, &build).map_err(|e| Failure::Input(e.to_string()))
    };
    let mut shards = dirs.iter().map(|dir| read(dir).map(|shard| (dir, shard)));
    let (_, (first, mut merged)) = shards.next().expect("clap asks for one shard at least")?;
    let count = first.shard.count() as usize;
    let mut from: Vec<Option<&Path>> = vec![None; count];
    from[first.shard.index() as usize] = Some(&dirs[0]);
    let (mut wall_time_s, mut threads) = (first.wall_time_s, first.threads);
    for shard in shards {
        let (dir, (manifest, books)) = shard?;
        if !manifest.same_run(&first) {
            return Err(Failure::Input(format!(
                "{} is a shard of another run than {} (scene, settings, input files or shard count differ)",
                dir.display(),
                dirs[0].display()
            )));
        }
        let i = manifest.shard.index() as usize;
        if let Some(other) = from[i].replace(dir) {
            return Err(Failure::Input(format!(
                "{} and {} are both shard {i} of {count}",
                other.display(),
                dir.display()
            )));
        }
        wall_time_s += manifest.wall_time_s;
        threads = threads.max(manifest.threads);
        merged.books = merged.books.merge(books.books);
        merged.reference = merged.reference.zip(books.reference).map(|(a, b)| a.merge(b));
    }
    if let Some(i) = from.iter().position(Option::is_none) {
        return Err(Failure::Input(format!(
            "shard {i} of {count} is missing: give the folders of all {count} shards"
        )));
    }
    let run = &first.run;
    let scene = load_with(&run.scene, &run.settings, run.droplets, run.seed)?;
    if inputs_fingerprint(&scene)? != run.inputs_fingerprint {
        return Err(Failure::Input(format!(
            "the files of {} changed since its shards ran: run the shards again",
            run.scene.display()
        )));
    }
    fits(&run.scene, &Footprint::of_run(&scene, 1), memory_limit(memory)?)?;
    let inputs: Vec<PathBuf> = scene.inputs().iter().chain(dirs).cloned().collect();
    let folder = OutputFolder::claim(out, &inputs)?;
    let world = scene.world();
    let books = spray::settle(&scene, &world, merged.books);
    // The shards' flight times added up: what the run cost, wherever it ran.
    let timing = dropcast::report::Timing { wall_time_s, threads };
    let mut report = dropcast::report::report(&scene, &world, &books, timing);
    drop((world, books));
    if let (Some(reference), Some(books)) = (scene.with_reference_nozzle(), merged.reference) {
        let world = reference.world();
        let books = spray::settle(&reference, &world, books);
        if let Some(curve) = dropcast::report::drift_curve(&reference, &books) {
            report.compare_with_reference(curve);
        }
    }
    dropcast::output::write_run(folder, &report)?;
    finished(&scene, &report, out)
}

fn sweep(a: &SweepArgs) -> Result<(), Failure> {
    use dropcast::sweep::{self, Factor};
    let mut factors: Vec<Factor> = Vec::new();
    for text in &a.factors {
        let values = dropcast::scene::Setting::values(text)
            .map_err(|e| Failure::Input(format!("--set {e}")))?;
        let key = values[0].key.clone();
        if factors.iter().any(|f| f.key == key) {
            return Err(Failure::Input(format!("--set names `{key}` twice")));
        }
        factors.push(Factor { key, values });
    }
    let refused = |e: sweep::SweepError| Failure::Input(format!("{}: {e}", a.scene.display()));
    let cases = sweep::cases(&factors, a.grid).map_err(refused)?;
    let checked = sweep::check(&a.scene, &cases, a.droplets, rayon::current_num_threads())
        .map_err(refused)?;
    fits(&a.scene, &checked.footprint, memory_limit(&a.memory)?)?;
    let folder = OutputFolder::claim(&a.out, &checked.inputs)?;
    let total = checked.droplets;
    let bar = ProgressBar::new(total as u64).with_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} droplets (eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let start = Instant::now();
    let results =
        sweep::run(&a.scene, &cases, a.droplets, &|n| bar.inc(n as u64)).map_err(refused)?;
    bar.finish_and_clear();
    dropcast::output::write_sweep(folder, &factors, &results)?;
    say!(
        "{}: {} cases, {} droplets in {:.1} s; table and figures in {}",
        a.scene.display(),
        results.len(),
        total,
        start.elapsed().as_secs_f64(),
        a.out.display()
    )
}

fn check(path: &Path, memory: &MemoryArgs) -> Result<(), Failure> {
    let scene = load(path, None, None)?;
    // Sized first: check never holds more than the run's own set-up would, and nothing a
    // run would be refused for.
    let footprint = Footprint::of_run(&scene, rayon::current_num_threads());
    let limit = memory_limit(memory)?;
    let mut verdict = fits(path, &footprint, limit);
    let e = scene.effects();
    // The terms the flight loop is compiled with: exactly the effects the scene lists.
    let effects = scene.terms().names();
    say!("scene `{}` ({}) is valid", scene.name(), path.display())?;
    say!(
        "  {} droplets, seed {}, spray {} s, end {} s",
        scene.droplets(),
        scene.seed(),
        scene.spray_time_s(),
        scene.end_time_s()
    )?;
    say!(
        "  effects: {}",
        if effects.is_empty() { "none".to_string() } else { effects.join(", ") }
    )?;
    let wind = scene.wind();
    if !e.drag && wind != WindField::from(Vec3::ZERO) {
        say!("  note: without drag the wind does not act on droplets")?;
    }
    say!("  air {} kg/m3, {} Pa s", scene.air().density_kg_m3, scene.air().viscosity_pa_s)?;
    match wind {
        WindField::Uniform(w) => say!("  wind uniform, {:?} m/s", w.0.to_array())?,
        WindField::LogProfile(w) => {
            let l = w.layer();
            say!(
                "  wind: log profile, {} m/s at {} m, z0 {} m, d {} m, friction velocity {:.3} m/s{}{}",
                l.reference_speed_m_s,
                l.reference_height_m,
                l.roughness_length_m,
                l.displacement_height_m,
                l.friction_velocity_m_s(),
                match l.inverse_obukhov_length_per_m {
                    0.0 => ", neutral".to_string(),
                    inv => format!(", Obukhov length {} m", 1.0 / inv),
                },
                if l.canopy_height_m > 0.0 {
                    format!(
                        ", canopy {} m with attenuation {}",
                        l.canopy_height_m, l.canopy_attenuation
                    )
                } else {
                    String::new()
                }
            )?;
            let heights = [0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0];
            let speeds: Vec<String> = heights
                .iter()
                .map(|&z| format!("{:.2} m/s at {z} m", w.speed_at_height(z)))
                .collect();
            say!("    {}", speeds.join(", "))?;
        }
    }
    if let Some(t) = scene.turbulence() {
        let ground = scene.ground_z_m();
        let at: Vec<String> = [0.1, 0.5, 2.0, 10.0]
            .iter()
            .map(|&z| {
                let s = t.statistics(ground + z);
                format!(
                    "at {z} m sigma_u,v,w {:.2}, {:.2}, {:.2} m/s, T_w {:.2} s",
                    s.sigma_m_s.x, s.sigma_m_s.y, s.sigma_m_s.z, s.lagrangian_time_s.z
                )
            })
            .collect();
        say!("  turbulence: {}", at.join("; "))?;
    }
    if let Some((t, rh)) = scene.weather() {
        let depression = dropcast::physics::wet_bulb_depression_k(t, rh);
        say!(
            "  air at {t} C, {rh} % relative humidity: wet bulb {:.1} C{}",
            t - depression,
            if scene.evaporation().is_some() {
                format!(
                    "; a still 100 um droplet of water would evaporate in {:.1} s",
                    1e-8 / (dropcast::physics::EVAPORATION_RATE_M2_PER_S_K * depression)
                )
            } else {
                String::new()
            }
        )?;
    }
    say!(
        "  accuracy: {:?} integrator, tolerance {} m, max step {} s, {:?} collisions",
        scene.accuracy().integrator,
        scene.accuracy().tolerance_m,
        scene.accuracy().max_step_s,
        scene.accuracy().collision
    )?;
    let survey = survey(&scene);
    for (k, n) in scene.nozzles().iter().enumerate() {
        let (position, plane) = scene.nozzle_at_start(k);
        say!(
            "  nozzle `{}` at {:?} m (at time zero): `{}` ({}), {:.3} L/min, {} bar, {} supporting points measured {} m below; {}",
            n.name,
            position.to_array(),
            n.model.name,
            n.model.provenance,
            n.flow_rate_m3_s * 6e4,
            n.model.pressure_pa / 1e5,
            n.model.points.len(),
            n.model.generation_depth_m,
            match &n.model.origin {
                dropcast::nozzle::Origin::Plane => "droplets born there".to_string(),
                dropcast::nozzle::Origin::Sheet(near) => format!(
                    "droplets born where the sheet breaks up, {:.1} mm from the orifice ({}), at {:.1} m/s{}",
                    1e3 * near.breakup.distance_m,
                    near.breakup_source.name(),
                    near.breakup.sheet_speed_m_s,
                    if scene.effects().entrained_air {
                        ", in the air the fan entrains"
                    } else {
                        ""
                    }
                ),
            }
        )?;
        for c in &survey.canopies {
            say!(
                "    {:.3} m above the top of canopy `{}`; its births {:.3} m above it",
                position.z - c.bounds.max.z,
                scene.targets()[c.target].name,
                plane.z - c.bounds.max.z
            )?;
        }
    }
    for (t, target) in scene.targets().iter().enumerate() {
        let triangles = target.shape.triangle_count();
        match target.shape.canopy() {
            None => say!("  target `{}`: plate of {triangles} triangles", target.name)?,
            Some(c) => {
                say!(
                    "  target `{}`: canopy of {} plants, {} organs, {triangles} triangles{} ({} zero-area and {} repeated triangles dropped from its model files)",
                    target.name,
                    c.plants.len(),
                    c.organ_count(),
                    if c.instanced {
                        let held: usize = c.models.iter().map(|m| m.triangle_count()).sum();
                        format!(" (instanced: one mesh per model, {held} triangles held)")
                    } else {
                        String::new()
                    },
                    c.degenerate_triangles(),
                    c.duplicate_triangles()
                )?;
                if let Some(s) = survey.canopies.iter().find(|s| s.target == t) {
                    let (lo, hi) = (s.bounds.min, s.bounds.max);
                    say!(
                        "    spans x {:.3} to {:.3} m, y {:.3} to {:.3} m, z {:.3} to {:.3} m: top at z = {:.3} m",
                        lo.x,
                        hi.x,
                        lo.y,
                        hi.y,
                        lo.z,
                        hi.z,
                        hi.z
                    )?;
                }
            }
        }
    }
    let motion = scene.motion();
    for b in &motion.bodies {
        let [roll, pitch, yaw] = dropcast::bodies::roll_pitch_yaw(&b.start).map(f64::to_degrees);
        let kind = match &b.kind {
            BodyKind::Fixed => "fixed".to_string(),
            BodyKind::Kinematic(p) => format!("kinematic: {}", p.describe()),
            BodyKind::Dynamic(d) => format!(
                "dynamic, {} kg{}",
                d.mass_kg,
                d.hinge.map_or(String::new(), |h| format!(
                    ", hinged to `{}` ({} N m/rad, {} N m s/rad)",
                    motion.bodies[h.parent as usize].name,
                    h.stiffness_n_m_per_rad,
                    h.damping_n_m_s_per_rad
                ))
            ),
        };
        say!(
            "  body `{}` at {:?} m, roll/pitch/yaw {:.1}/{:.1}/{:.1} deg: {kind}",
            b.name,
            b.start.translation.to_array(),
            roll,
            pitch,
            yaw
        )?;
    }
    if let Some(t) = &motion.terrain {
        say!(
            "  terrain {} m x {} m around {:?} m, {} mm cells, {} bumps up to {} m",
            t.size_m[0],
            t.size_m[1],
            t.center_m,
            1e3 * t.cell_m,
            t.bumps.len(),
            t.bumps.iter().map(|b| b.height_m).fold(0.0, f64::max)
        )?;
    }
    if motion.moves() && verdict.is_ok() {
        let tracks = motion.tracks(scene.end_time_s());
        say!(
            "  bodies moved over {} s in steps of {} ms",
            scene.end_time_s(),
            1e3 * motion.step_s
        )?;
        for w in motion_warnings(&scene, &tracks) {
            say!("  warning: {w}")?;
        }
        if let Some(e) = nozzle_leaving_domain(&scene, &tracks) {
            verdict = verdict.and(Err(Failure::Input(format!("{}: {e}", path.display()))));
        }
    } else if motion.moves() {
        say!("  bodies not moved: the run would not fit in memory (below)")?;
    }
    match scene.ground() {
        Some(z) => say!("  ground at z = {z} m")?,
        None => say!("  no ground: droplets leave through the domain floor")?,
    }
    if scene.periodic_sides() {
        let size = scene.domain().size();
        say!(
            "  periodic sides: the domain is one {:.3} m x {:.3} m tile of an endless field, nozzles and targets repeated",
            size.x,
            size.y
        )?;
    }
    if let Some(f) = scene.field() {
        let how = match f.method {
            dropcast::scene::FieldMethod::Superposition => format!(
                "superposition: the nozzle at the edge is flown and its deposit shifted to all {}",
                f.nozzles
            ),
            dropcast::scene::FieldMethod::Direct if f.passes > 1 => format!(
                "direct: all {} nozzles flown, in {} passes of {} m one after another, turning at the headland",
                f.nozzles,
                f.passes,
                f.depth_m / f.passes as f64
            ),
            dropcast::scene::FieldMethod::Direct => {
                format!("direct: all {} nozzles flown", f.nozzles)
            }
        };
        say!(
            "  field: a strip {} m deep upwind of the edge at x = 0, {} nozzles {} m apart at {} m, travelling at {} m/s along +Y; {how}",
            f.depth_m,
            f.nozzles,
            f.nozzle_spacing_m,
            f.height_m,
            f.speed_m_s
        )?;
        say!(
            "  collectors {} m wide at {:?} m downwind; masts at {:?} m with {} bands of {} m",
            f.collector_width_m,
            f.collectors_m,
            f.masts_m,
            f.mast_bands,
            f.mast_band_m
        )?;
        if let Some(r) = &f.reference_nozzle {
            say!("  reference nozzle for the drift reduction: `{}`", r.model.name)?;
        }
        let d = scene.domain();
        say!("  domain (from the field): {:?} to {:?} m", d.min.to_array(), d.max.to_array())?;
    }
    if let Some(t) = &scene.transverse() {
        say!(
            "  transverse distribution on `{}`, {} mm gutters",
            scene.targets()[t.target].name,
            1e3 * t.gutter_width_m
        )?;
    }
    say!(
        "  memory: about {} ({}), {}",
        gigabytes(footprint.total_bytes()),
        footprint
            .needs
            .iter()
            .filter(|n| n.count > 0)
            .map(|n| format!("{} {}", n.count, n.what))
            .collect::<Vec<_>>()
            .join(", "),
        limit.map_or("no limit known".to_string(), |l| format!("of {} it may use", gigabytes(l)))
    )?;
    for w in &survey.warnings {
        say!("  warning: {w}")?;
    }
    verdict
}

fn trace(a: &TraceArgs) -> Result<(), Failure> {
    // The scene file's bounds, so that a flag refuses what the scene's key would.
    let within = |flag: &str, v: f64, [lo, hi]: [f64; 2]| {
        if v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(Failure::Input(format!(
                "--{flag} must lie in [{}, {}], got {}",
                plain(lo),
                plain(hi),
                plain(v)
            )))
        }
    };
    let diameter_um = a.diameter_um;
    let diameter_m =
        1e-6 * within("diameter-um", diameter_um, [SMALLEST_TRACED_UM, LARGEST_DIAMETER_UM])?;
    let height_m = a.height_m;
    if !(height_m > 0.0 && height_m <= MAX_COORDINATE_M) {
        return Err(Failure::Input(format!(
            "--height-m must lie in (0, {MAX_COORDINATE_M}], above the ground, got {}",
            plain(height_m)
        )));
    }
    let velocity = a.velocity_m_s.unwrap_or(Vec3::ZERO);
    if velocity.abs().max_element() > FASTEST_START_M_S {
        return Err(Failure::Input(format!(
            "--velocity-m-s must have each component in [-{FASTEST_START_M_S}, {FASTEST_START_M_S}], got {}",
            velocity.to_array().map(plain).join(",")
        )));
    }
    let wind = within("wind-m-s", a.wind_m_s, [-MAX_WIND_SPEED_M_S, MAX_WIND_SPEED_M_S])?;
    let air = Air {
        density_kg_m3: within("air-density-kg-m3", a.air_density_kg_m3, AIR_DENSITY_KG_M3)?,
        viscosity_pa_s: within("air-viscosity-pa-s", a.air_viscosity_pa_s, AIR_VISCOSITY_PA_S)?,
    };
    let liquid = Liquid {
        density_kg_m3: within(
            "liquid-density-kg-m3",
            a.liquid_density_kg_m3,
            LIQUID_DENSITY_KG_M3,
        )?,
        ..Liquid::default()
    };
    let tolerance_m = within(
        "tolerance-m",
        a.tolerance_m,
        [Accuracy::TIGHTEST_TOLERANCE_M, Accuracy::LOOSEST_TOLERANCE_M],
    )?;
    let max_step_s = within(
        "max-step-s",
        a.max_step_s,
        [Accuracy::SHORTEST_MAX_STEP_S, Accuracy::LONGEST_STEP_S],
    )?;
    let end_time_s = a.end_time_s;
    if !(end_time_s.is_finite() && end_time_s > 0.0) {
        return Err(Failure::Input(format!(
            "--end-time-s must be a finite number > 0, got {}",
            plain(end_time_s)
        )));
    }
    if a.max_steps == 0 {
        return Err(Failure::Input("--max-steps must be at least 1".into()));
    }

    let drag = DragLaw::new(diameter_m, &air, &liquid);
    let vt = terminal_velocity(&drag, STANDARD_GRAVITY_M_S2);
    let flight = FlightEstimate::of(height_m, velocity, vt, drag.relaxation_time_s(0.0));
    let flown_s = flight.fall_s.min(end_time_s);
    // No step is longer than max_step_s: a flight that cannot end within max_steps is
    // refused now rather than flown for hours.
    let steps = flown_s / max_step_s;
    if steps > a.max_steps as f64 {
        return Err(Failure::Input(format!(
            "--max-steps {} is too few: the droplet would fly at least {} s ({}), and needs at least {} steps of at most --max-step-s {} s; lengthen --max-step-s (up to {} s), shorten --end-time-s or raise --max-steps",
            a.max_steps,
            shown(flown_s),
            flight.says(height_m, vt, end_time_s),
            shown(steps),
            plain(max_step_s),
            Accuracy::LONGEST_STEP_S,
        )));
    }

    let effects = Effects { gravity: true, drag: true, ..Effects::default() };
    let terms = Terms::of(effects, air, liquid);
    let far = 1e9;
    let domain = Aabb { min: Vec3::new(-far, -far, 0.0), max: Vec3::new(far, far, far) };
    let world = World::build(&[], 0.0, domain);
    let birth = Birth {
        index: 0,
        nozzle: 0,
        time_s: 0.0,
        position: Vec3::new(0.0, 0.0, height_m),
        velocity,
        diameter_m,
        nonvolatile_kg: 0.0,
        volume: Volume::default(),
    };
    let accuracy = Accuracy {
        tolerance_m,
        max_step_s,
        max_steps: a.max_steps,
        integrator: dropcast::physics::Integrator::Exponential,
        collision: dropcast::scene::Collision::Ray,
    };
    let wind = Vec3::new(wind, 0.0, 0.0);
    let outcome = spray::fly_one(&terms, wind, &world, &accuracy, (&birth, 0), end_time_s);
    let landed = outcome.fate == Fate::Ground;
    let position = outcome.position;
    let mut json = serde_json::json!({
        "diameter_um": diameter_um,
        "height_m": height_m,
        "wind_m_s": wind.x,
        "start_velocity_m_s": velocity.to_array(),
        "terminal_velocity_m_s": vt,
        "fate": outcome.fate.name(),
        "landed": landed,
        "flight_time_s": outcome.time_s,
        "drift_m": position.x,
        "position_m": position.to_array(),
        "steps": outcome.steps,
        "rejected_steps": outcome.rejected_steps,
        "stopped_at_step_limit": outcome.stopped && !outcome.diverged,
        "tolerance_m": tolerance_m,
        "max_step_s": max_step_s,
        "end_time_s": end_time_s,
        "max_steps": a.max_steps,
    });
    if landed {
        json["landing_m"] = serde_json::json!([position.x, position.y]);
    }
    // serde_json writes a NaN as null: no reader could tell it from a missing value.
    if !all_finite(&json) {
        return Err(Failure::Input(format!(
            "the flight gave no finite answer with these flags: {json}"
        )));
    }
    say!("{}", serde_json::to_string_pretty(&json).expect("plain JSON"))
}

/// How long a traced droplet takes to fall, at the least, for the step estimate made
/// before it flies.
struct FlightEstimate {
    fall_s: f64,
    /// The distance a droplet started down faster than its terminal velocity covers while it
    /// slows to it, m.
    overshoot_m: f64,
}

impl FlightEstimate {
    /// A droplet is never faster down than its terminal velocity `vt` but for what a faster
    /// start carries it in its relaxation time `tau_s` (at rest, the longest); rising or
    /// blown sideways only lengthens the fall.
    fn of(height_m: f64, velocity: Vec3, vt: f64, tau_s: f64) -> Self {
        let overshoot_m = ((-velocity.z - vt).max(0.0) * tau_s).min(height_m);
        let rest_m = height_m - overshoot_m;
        let fall_s = if vt > 0.0 { rest_m / vt } else { f64::INFINITY };
        Self { fall_s, overshoot_m }
    }

    /// Where the estimate comes from, for a message.
    fn says(&self, height_m: f64, vt: f64, end_time_s: f64) -> String {
        let fall = if self.fall_s.is_finite() {
            format!("at least {} s", shown(self.fall_s))
        } else {
            "forever".into()
        };
        let start = if self.overshoot_m > 0.0 {
            format!(" less the {} m its start speed carries it", shown(self.overshoot_m))
        } else {
            String::new()
        };
        format!(
            "its fall of {} m{start} at its terminal velocity of {} m/s takes {fall}, and --end-time-s is {} s",
            plain(height_m),
            shown(vt),
            plain(end_time_s)
        )
    }
}

/// A value the user gave, as they would have typed it: `1e-300`, not 300 digits.
fn plain(v: f64) -> String {
    let s = v.to_string();
    if s.len() <= 12 { s } else { format!("{v:e}") }
}

/// An estimate to four figures: `3600`, `4.013e6`.
fn shown(v: f64) -> String {
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return if a == 0.0 || !a.is_finite() { v.to_string() } else { format!("{v:.3e}") };
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// Whether every number in `v` is finite.
fn all_finite(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => false,
        serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        serde_json::Value::Array(a) => a.iter().all(all_finite),
        serde_json::Value::Object(o) => o.values().all(all_finite),
        _ => true,
    }
}

fn nozzle_fit(a: &FitArgs) -> Result<(), Failure> {
    use dropcast::fit::{
        FitSettings, Layout, fit_nozzle, read_plain_csv, read_visisize_dir, sample_model_spectrum,
    };
    let bad = |flag: &str, why: &str| Failure::Input(format!("--{flag} {why}"));
    let positive = |flag: &str, v: f64| {
        if v.is_finite() && v > 0.0 { Ok(v) } else { Err(bad(flag, "must be a finite number > 0")) }
    };
    let depth_m = 1e-3 * positive("generation-plane-mm", a.generation_plane_mm)?;
    let sheet = a.sheet.checked()?;
    let input = |e: dropcast::fit::MeasurementError| Failure::Input(e.to_string());
    let (points, range_m, source) = match (&a.visisize, &a.csv) {
        (Some(dir), _) => {
            let sign = match a.angle_sign {
                1.0 | -1.0 => a.angle_sign,
                _ => return Err(bad("angle-sign", "must be 1 or -1")),
            };
            let layout = match (&a.pattern, &a.manifest) {
                (Some(pattern), _) => {
                    let unit_m = 1e-3 * positive("pos-unit-mm", a.pos_unit_mm)?;
                    Layout::from_pattern(pattern, unit_m, sign).map_err(|e| bad("pattern", &e))?
                }
                (None, Some(manifest)) => Layout::from_manifest(manifest, sign).map_err(input)?,
                (None, None) => unreachable!("clap requires a pattern or a manifest"),
            };
            let (points, range) = read_visisize_dir(dir, &layout).map_err(input)?;
            (points, range, dir.display().to_string())
        }
        (None, Some(csv)) => {
            let (points, range) = read_plain_csv(csv).map_err(input)?;
            (points, range, csv.display().to_string())
        }
        (None, None) => unreachable!("clap requires one input"),
    };
    let settings = FitSettings {
        name: a.name.clone(),
        provenance: format!(
            "fitted by `dropcast nozzle fit` (dropcast {}) from {} measuring points in {source}",
            env!("CARGO_PKG_VERSION"),
            points.len()
        ),
        pressure_bar: positive("pressure-bar", a.pressure_bar)?,
        flow_rate_l_min: positive("flow-rate-l-min", a.flow_rate_l_min)?,
        generation_depth_m: depth_m,
        y_max_m: a.y_max_mm.map(|y| positive("y-max-mm", y).map(|y| 1e-3 * y)).transpose()?,
        sigma_x0_m: a
            .sigma_x0_mm
            .map_or(Ok(0.05 * depth_m), |s| positive("sigma-x0-mm", s).map(|s| 1e-3 * s))?,
        range_m,
        dv_tolerance: 1e-2 * positive("dv-tolerance-percent", a.dv_tolerance_percent)?,
    };
    if a.check_droplets == 0 {
        return Err(bad("check-droplets", "must be at least 1"));
    }
    let inputs: Vec<PathBuf> =
        [&a.visisize, &a.csv, &a.manifest].into_iter().flatten().cloned().collect();
    // Refused before the fit, not after it.
    let report = OutputFolder::claim(&a.report, &inputs)?;
    dropcast::output::claim_file(&a.out, &inputs)?;
    let fit = fit_nozzle(&points, &settings);
    let fitted = format!(
        "Nozzle model `{}`, {}.\nEach point's diameter distribution is the family of lowest AIC among those within {} % of the measured DV10, DV50 and DV90; see the fit report.",
        a.name, settings.provenance, a.dv_tolerance_percent
    );
    // The model is renamed into place only after it reads back and its report is written,
    // so a failed fit leaves no model behind.
    let mut said = String::new();
    dropcast::output::write_file(&a.out, &inputs, |staging| -> Result<(), Failure> {
        write_model(staging, &a.out, &fit.file, &fitted)?;
        let measured = read_back(staging, "fitted")?;
        let spectrum = sample_model_spectrum(&measured, a.check_droplets, 1);
        let worst = fit.points.iter().filter_map(|p| p.worst_dv_error()).reduce(f64::max);
        let pooled = fit.pooled.dv(0.5);
        said = format!(
            "{} points fitted; worst DV10/DV50/DV90 difference from the instrument {}; pooled DV50 {:.1} um measured, {:.1} um sampled from the model ({:+.2} %)",
            fit.points.len(),
            worst.map_or("n/a (no instrument report)".to_string(), |w| format!(
                "{:.2} %",
                100.0 * w
            )),
            1e6 * pooled,
            1e6 * spectrum.dv(0.5),
            100.0 * (spectrum.dv(0.5) / pooled - 1.0),
        );
        let Some(sheet) = &sheet else {
            return Ok(dropcast::output::write_fit_report(report, &fit, &spectrum, None)?);
        };
        let calibration = Calibration::of(&fit.file, &measured, sheet, &source)?;
        let comment = format!("{fitted}\n{}", calibration.comment);
        write_model(staging, &a.out, &calibration.written, &comment)?;
        let plane = calibration.reproduce_plane(
            &read_back(staging, "calibrated")?,
            &measured,
            a.check_droplets,
        );
        dropcast::output::write_fit_report(
            report,
            &fit,
            &spectrum,
            Some(&plane.report(&calibration)),
        )?;
        said = format!("{said}; {}", plane.summary(&calibration));
        Ok(())
    })?;
    say!("{said}; model in {}, report in {}", a.out.display(), a.report.display())
}

fn nozzle_calibrate(a: &CalibrateArgs) -> Result<(), Failure> {
    use dropcast::nozzle::Origin;
    let Some(sheet) = a.sheet.checked()? else {
        return Err(Failure::Input("needs --fan-angle-deg and --co-flow-m-s".into()));
    };
    if a.check_droplets == 0 {
        return Err(Failure::Input("--check-droplets must be at least 1".into()));
    }
    let inputs = vec![a.file.clone()];
    let report = OutputFolder::claim(&a.report, &inputs)?;
    dropcast::output::claim_file(&a.out, &inputs)?;
    let (file, measured) = dropcast::scene::read_nozzle_file_as_written(&a.file)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let measured = measured.born_at(Origin::Plane);
    let calibration = Calibration::of(&file, &measured, &sheet, &a.file.display().to_string())?;
    let mut said = String::new();
    dropcast::output::write_file(&a.out, &inputs, |staging| -> Result<(), Failure> {
        write_model(staging, &a.out, &calibration.written, &calibration.comment)?;
        let plane = calibration.reproduce_plane(
            &read_back(staging, "calibrated")?,
            &measured,
            a.check_droplets,
        );
        dropcast::output::write_plane_report(report, &plane.report(&calibration))?;
        said = plane.summary(&calibration);
        Ok(())
    })?;
    say!("{said}; model in {}, report in {}", a.out.display(), a.report.display())
}

fn write_model(
    staging: &Path,
    out: &Path,
    file: &dropcast::scene::NozzleFile,
    comment: &str,
) -> Result<(), Failure> {
    dropcast::scene::write_nozzle_file(staging, file, comment)
        .map_err(|e| Failure::Output(format!("{}: cannot write: {e}", out.display())))
}

fn read_back(staging: &Path, what: &str) -> Result<dropcast::nozzle::NozzleModel, Failure> {
    dropcast::scene::read_nozzle_file(staging)
        .map_err(|e| Failure::Output(format!("the {what} model does not read back: {e}")))
}

/// A calibration's settings, checked.
struct Sheet {
    fan_angle_rad: f64,
    co_flow_m_s: f64,
    discharge_coefficient: f64,
    breakup_distance_mm: Option<f64>,
}

fn within(flag: &str, v: f64, lo: f64, hi: f64) -> Result<f64, Failure> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(Failure::Input(format!("--{flag} must lie within [{lo}, {hi}], got {v}")))
    }
}

impl SheetArgs {
    /// The sheet, when its angle and the measuring air are given (clap requires both
    /// together).
    fn checked(&self) -> Result<Option<Sheet>, Failure> {
        let (Some(fan_angle_deg), Some(co_flow_m_s)) = (self.fan_angle_deg, self.co_flow_m_s)
        else {
            return Ok(None);
        };
        Ok(Some(Sheet {
            fan_angle_rad: within("fan-angle-deg", fan_angle_deg, 1.0, 170.0)?.to_radians(),
            co_flow_m_s: within("co-flow-m-s", co_flow_m_s, 0.0, 20.0)?,
            discharge_coefficient: within(
                "discharge-coefficient",
                self.discharge_coefficient.unwrap_or(0.9),
                0.1,
                1.0,
            )?,
            breakup_distance_mm: self.breakup_distance_mm,
        }))
    }
}

/// A measured model given births on its sheet: the file to write, with what produced it.
struct Calibration {
    written: dropcast::scene::NozzleFile,
    calibrated: dropcast::nozzle::Calibrated,
    measuring: dropcast::nozzle::MeasuringAir,
    /// The measuring plane's depth below the orifice, m.
    plane_m: f64,
    comment: String,
}

/// The measuring plane as a calibrated model reproduces it, against the measured model born
/// in it, flown with the same draws.
struct Plane {
    reproduced: Vec<dropcast::fit::PlanePoint>,
    in_plane: Vec<dropcast::fit::PlanePoint>,
}

impl Calibration {
    /// Calibrates `measured` (as written in `file`, measured in `source`) in the air
    /// `sheet` names.
    fn of(
        file: &dropcast::scene::NozzleFile,
        measured: &dropcast::nozzle::NozzleModel,
        sheet: &Sheet,
        source: &str,
    ) -> Result<Self, Failure> {
        use dropcast::nozzle::{Breakup, BreakupSource, MeasuringAir};
        use dropcast::scene::{BirthFile, NearFieldFile};
        let (air, liquid) = (Air::default(), Liquid::default());
        let cd = sheet.discharge_coefficient;
        let speed = Breakup::sheet_speed_m_s(measured.pressure_pa, cd, &liquid);
        let depth_mm = 1e3 * measured.generation_depth_m;
        let (breakup, breakup_source) = match sheet.breakup_distance_mm {
            Some(mm) => {
                let mm = within("breakup-distance-mm", mm, 1e-3, depth_mm)?;
                (Breakup { distance_m: 1e-3 * mm, sheet_speed_m_s: speed }, BreakupSource::Stated)
            }
            None => (
                Breakup::dombrowski_johns(
                    measured.flow_rate_m3_s,
                    sheet.fan_angle_rad,
                    speed,
                    &air,
                    &liquid,
                ),
                BreakupSource::DombrowskiJohns,
            ),
        };
        if breakup.distance_m >= measured.generation_depth_m {
            return Err(Failure::Input(format!(
                "the sheet breaks {:.1} mm from the orifice, not above the plane {depth_mm:.1} mm below it where {source} was measured: give --breakup-distance-mm",
                1e3 * breakup.distance_m,
            )));
        }
        let measuring = MeasuringAir { air, liquid, co_flow_m_s: sheet.co_flow_m_s };
        let calibrated = dropcast::nozzle::calibrate(
            measured,
            breakup,
            (sheet.fan_angle_rad, cd, breakup_source),
            &measuring,
        );
        let near = &calibrated.near_field;
        let mut written = file.clone();
        written.near_field = Some(NearFieldFile::new(near));
        for (p, b) in written.points.iter_mut().zip(&near.births) {
            p.birth = Some(BirthFile::new(b));
        }
        let comment = format!(
            "Its droplets are born where the sheet breaks up ({:.1} mm from the orifice, {}), calibrated (dropcast {}) from {} so that, flown in the {} m/s co-flow it was measured in with the air the fan entrains, they cross its measuring plane as measured; see the calibration report.",
            1e3 * near.breakup.distance_m,
            near.breakup_source.name(),
            env!("CARGO_PKG_VERSION"),
            source,
            sheet.co_flow_m_s,
        );
        let plane_m = measured.generation_depth_m;
        Ok(Self { written, calibrated, measuring, plane_m, comment })
    }

    fn reproduce_plane(
        &self,
        model: &dropcast::nozzle::NozzleModel,
        measured: &dropcast::nozzle::NozzleModel,
        droplets: usize,
    ) -> Plane {
        use dropcast::fit::measuring_plane;
        let jet = Some(&self.calibrated.jet);
        Plane {
            reproduced: measuring_plane(model, jet, &self.measuring, droplets, 1),
            in_plane: measuring_plane(measured, None, &self.measuring, droplets, 1),
        }
    }

    fn jet_momentum_n(&self) -> f64 {
        self.calibrated.jet.momentum_flux_n(self.plane_m)
    }
}

impl Plane {
    fn report<'a>(&'a self, c: &'a Calibration) -> dropcast::output::PlaneReport<'a> {
        dropcast::output::PlaneReport {
            near_field: &c.calibrated.near_field,
            jet_momentum_n: c.jet_momentum_n(),
            iterations: c.calibrated.iterations,
            reproduced: &self.reproduced,
            in_plane: &self.in_plane,
        }
    }

    fn summary(&self, c: &Calibration) -> String {
        use dropcast::output::{COUNTED, within_tolerance, worst_dv_difference};
        let points_within = (self.reproduced.iter().zip(&self.in_plane))
            .filter(|(p, q)| worst_dv_difference(p, q) <= 0.03)
            .count();
        let counted: Vec<_> = (self.reproduced.iter().flat_map(|p| &p.classes))
            .filter(|c| c.droplets >= COUNTED)
            .collect();
        let classes_within = counted
            .iter()
            .filter(|c| within_tolerance(c.diameter_m, c.measured_m_s, c.reproduced_m_s))
            .count();
        let near = &c.calibrated.near_field;
        format!(
            "sheet breaks up {:.1} mm from the orifice ({}) at {:.1} m/s; births and jet settled in {} iterations (jet {:.3} N at the plane); DV10/DV50/DV90 within 3 % of the measured model's at {points_within} of {} points; mean speeds within 5 % (10 % below 100 um) in {classes_within} of {} classes of at least {COUNTED} droplets",
            1e3 * near.breakup.distance_m,
            near.breakup_source.name(),
            near.breakup.sheet_speed_m_s,
            c.calibrated.iterations,
            c.jet_momentum_n(),
            self.reproduced.len(),
            counted.len(),
        )
    }
}

fn plant(a: &PlantArgs) -> Result<(), Failure> {
    let outputs: Vec<PathBuf> = match (&a.out, a.variants) {
        (None, _) => Vec::new(),
        (Some(out), None) => vec![out.clone()],
        (_, Some(0)) => return Err(Failure::Input("--variants must be at least 1".into())),
        (_, Some(n)) if n > 1000 => {
            return Err(Failure::Input("--variants must be at most 1000".into()));
        }
        (Some(out), Some(n)) => (1..=n).map(|i| numbered(out, i)).collect(),
    };
    let inputs: Vec<PathBuf> = a.table.iter().chain(&a.shoots).cloned().collect();
    for out in outputs.iter().chain(&a.side_view) {
        dropcast::output::claim_file(out, &inputs)?;
    }
    let (architecture, what) = match (&a.table, a.crop, a.bbch) {
        (Some(table), _, _) => {
            let arch = dropcast::scene::read_plant_table(table, a.shoots.as_deref())
                .map_err(|e| Failure::Input(e.to_string()))?;
            let shoots = a.shoots.as_ref().map_or(String::new(), |s| {
                format!(" and {}", s.file_name().unwrap_or_default().to_string_lossy())
            });
            let name = table.file_name().unwrap_or_default().to_string_lossy();
            (arch, format!("table {name}{shoots}"))
        }
        (None, Some(crop), Some(bbch)) => {
            let stages = dropcast::scene::default_tables(crop);
            let arch = dropcast::crops::at_stage(crop, &stages, bbch).map_err(Failure::Input)?;
            (arch, format!("{crop:?} at BBCH {bbch}"))
        }
        _ => unreachable!("clap requires --table or --crop and --bbch"),
    };
    let first = dropcast::crops::build(&architecture, what.clone(), a.seed);
    if let Some(svg) = &a.side_view {
        let title = format!("{what}, seed {}", a.seed);
        dropcast::output::write_side_view(svg, &first.model, &title)?;
    }
    plant_figures(&first, &what, a.seed)?;
    for (i, out) in outputs.iter().enumerate() {
        let seed = a.seed + i as u64;
        let plant = dropcast::crops::build(&architecture, what.clone(), seed);
        let comment = format!(
            "{what}, seed {seed}: generated by dropcast {} (`dropcast plant`). Metres, Z up.",
            env!("CARGO_PKG_VERSION")
        );
        dropcast::output::write_plant(out, &plant.model, &comment)?;
        say!("written to {}", out.display())?;
    }
    if let Some(svg) = &a.side_view {
        say!("side view written to {}", svg.display())?;
    }
    Ok(())
}

/// `FILE.obj` as `FILE-i.obj`.
fn numbered(path: &Path, i: u32) -> PathBuf {
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    let name = match path.extension() {
        Some(ext) => format!("{stem}-{i}.{}", ext.to_string_lossy()),
        None => format!("{stem}-{i}"),
    };
    path.with_file_name(name)
}

/// What `dropcast plant` prints of the plant it built: per leaf of the main stem (of a
/// rosette, per leaf) its blade, where it starts and how far its midrib reaches out.
fn plant_figures(plant: &dropcast::crops::Plant, what: &str, seed: u64) -> Result<(), Failure> {
    let m = &plant.model;
    say!(
        "{what}, seed {seed}: {} organs, {} triangles, {:.1} cm2 of surface (one side), {:.3} m tall",
        m.organs.len(),
        m.triangle_count(),
        1e4 * plant.area_m2(),
        plant.height_m()
    )?;
    let rosette = plant.leaves.first().is_some_and(|l| !l.organ.starts_with("main."));
    let base = if rosette { "blade_base_height_cm" } else { "collar_height_cm" };
    say!("{:<24} {:>15} {:>20} {:>19}", "leaf", "blade_length_cm", base, "midrib_extent_ratio")?;
    for l in &plant.leaves {
        say!(
            "{:<24} {:>15.1} {:>20.1} {:>19.2}",
            l.organ,
            100.0 * l.blade_length_m,
            100.0 * l.base_height_m,
            l.midrib_extent
        )?;
    }
    Ok(())
}

fn air_study(out: &Path, tracers: usize) -> Result<(), Failure> {
    if tracers == 0 {
        return Err(Failure::Input("--tracers must be at least 1".into()));
    }
    let folder = OutputFolder::claim(out, &[])?;
    let start = Instant::now();
    let taylor = dropcast::study::taylor(tracers);
    for r in &taylor {
        let _ = writeln!(
            std::io::stderr(),
            "  t {:>8.4} s  variance {:.4e} m2 (+- {:.1e})  Taylor {:.4e} m2  ({:+.1} %)",
            r.time_s,
            r.variance_m2,
            r.variance_se_m2,
            r.taylor_m2,
            100.0 * (r.variance_m2 / r.taylor_m2 - 1.0)
        );
    }
    let drying = dropcast::study::evaporation_paths();
    dropcast::output::write_air_study(folder, &taylor, &drying)?;
    say!("air study in {:.1} s; outputs in {}", start.elapsed().as_secs_f64(), out.display())
}

fn study(a: &StudyArgs) -> Result<(), Failure> {
    use dropcast::study::{collisions, count_law, droplet_counts, integrators, tolerances};
    let scene = load(&a.scene, None, None)?;
    if a.repeats == 0 {
        return Err(Failure::Input("--repeats must be at least 1".into()));
    }
    for (flag, n) in [
        ("--droplets", a.droplets),
        ("--collision-droplets", a.collision_droplets),
        ("--reference-droplets", a.reference_droplets),
        ("--stochastic-droplets", a.stochastic_droplets),
    ]
    .into_iter()
    .chain(a.counts.iter().map(|&n| ("--counts", n)))
    {
        droplet_count(&scene, flag, n)?;
    }
    if !(a.end_time_s.is_finite() && a.end_time_s > 0.0) {
        return Err(Failure::Input("--end-time-s must be a finite number > 0".into()));
    }
    // The statistical study holds its reference beside each run it compares.
    let threads = rayon::current_num_threads();
    let largest = a
        .counts
        .iter()
        .copied()
        .chain([a.droplets, a.collision_droplets, a.stochastic_droplets])
        .max();
    // The integrator and collision studies keep every droplet to compare landings.
    let with = |n: usize| {
        let s = scene.clone().with_droplets(n).expect("checked above");
        Footprint::of_run(&s.keeping_droplets(), threads)
    };
    let footprint = Footprint::together([with(a.reference_droplets), with(largest.unwrap_or(1))]);
    fits(&a.scene, &footprint, memory_limit(&a.memory)?)?;
    let folder = OutputFolder::claim(&a.out, scene.inputs())?;
    let start = Instant::now();
    let show = |r: &dropcast::study::StudyRow| {
        let _ = writeln!(
            std::io::stderr(),
            "  {:<10} {:<11?} {:>9.1e}  {:>8.3} s  landing error {:>9}  transverse L1 {:>8}  leaves {:>8}  drift 5 m {:>9}  20 m {:>9}  stopped {}",
            r.study,
            r.integrator,
            r.setting,
            r.wall_time_s,
            r.landing_error_mean_m.map_or("-".into(), |e| format!("{e:.2e}")),
            r.transverse_l1.map_or("-".into(), |e| format!("{e:.4}")),
            r.leaf_error.map_or("-".into(), |e| format!("{e:.4}")),
            r.drift_5m_percent_per_m.map_or("-".into(), |e| format!("{e:.4}")),
            r.drift_20m_percent_per_m.map_or("-".into(), |e| format!("{e:.4}")),
            r.stopped
        );
    };
    let refused = |e: dropcast::scene::SceneChange| Failure::Input(e.to_string());
    let mut rows = if scene.turbulence().is_some() {
        tolerances(&scene, a.stochastic_droplets, &show).map_err(refused)?
    } else {
        let mut rows = integrators(&scene, a.droplets, a.end_time_s, &show).map_err(refused)?;
        rows.extend(collisions(&scene, a.collision_droplets, &show).map_err(refused)?);
        rows
    };
    let counts = droplet_counts(&scene, &a.counts, a.repeats, a.reference_droplets, &show)
        .map_err(refused)?;
    let laws: Vec<_> = [
        count_law(&counts, "transverse_l1", |r| r.transverse_l1),
        count_law(&counts, "leaf_error", |r| r.leaf_error),
        count_law(&counts, "drift_5m_error", |r| r.drift_5m_error),
        count_law(&counts, "drift_20m_error", |r| r.drift_20m_error),
    ]
    .into_iter()
    .flatten()
    .collect();
    rows.extend(counts);
    dropcast::output::write_study(folder, &rows, &laws)?;
    for law in &laws {
        say!(
            "{}: error ~ N^{:.2}; {:.0} droplets for 5 %, {:.0} for 2 %",
            law.metric,
            law.slope,
            law.droplets_for_5_percent,
            law.droplets_for_2_percent
        )?;
    }
    say!(
        "study of {} finished in {:.1} s; outputs in {}",
        scene.name(),
        start.elapsed().as_secs_f64(),
        a.out.display()
    )
}
