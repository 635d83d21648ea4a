//! The dropcast command line: the only place that talks to the terminal.

use clap::{Parser, Subcommand};
use dropcast::Vec3;
use dropcast::geometry::{Aabb, Targets};
use dropcast::physics::{
    Air, DragLaw, Effects, FlightModel, Liquid, STANDARD_GRAVITY_M_S2, terminal_velocity,
};
use dropcast::scene::{Scene, read_scene};
use dropcast::spray::{self, Accuracy, Birth, Fate, Volume};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "dropcast",
    version,
    about = "Simulator of crop-protection spraying"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write its outputs to a directory.
    Run {
        scene: PathBuf,
        /// Output directory; replaced as a whole when the run succeeds.
        #[arg(long)]
        out: PathBuf,
        /// Override the scene's droplet count.
        #[arg(long)]
        droplets: Option<usize>,
        /// Override the scene's seed.
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Validate a scene and report what would run, without running it.
    Check { scene: PathBuf },
    /// Fly one droplet in still or moving air down to the ground and print JSON.
    Trace(TraceArgs),
}

#[derive(clap::Args)]
struct TraceArgs {
    #[arg(long)]
    diameter_um: f64,
    /// Release height above the ground.
    #[arg(long)]
    height_m: f64,
    /// Start velocity "vx,vy,vz"; at rest by default.
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true)]
    velocity_m_s: Option<Vec3>,
    /// Horizontal wind along +X.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    wind_m_s: f64,
    #[arg(long, default_value_t = Air::default().density_kg_m3)]
    air_density_kg_m3: f64,
    #[arg(long, default_value_t = Air::default().viscosity_pa_s)]
    air_viscosity_pa_s: f64,
    #[arg(long, default_value_t = Liquid::default().density_kg_m3)]
    liquid_density_kg_m3: f64,
    /// Position error allowed per step (at most 0.01).
    #[arg(long, default_value_t = 1e-4)]
    tolerance_m: f64,
    /// Longest step (at most 1).
    #[arg(long, default_value_t = 1.0)]
    max_step_s: f64,
}

fn parse_vector(s: &str) -> Result<Vec3, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|c| c.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| e.to_string())?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vec3::new(*x, *y, *z)),
        _ => Err(format!(
            "expected three finite numbers \"vx,vy,vz\", got \"{s}\""
        )),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            scene,
            out,
            droplets,
            seed,
        } => run(&scene, &out, droplets, seed),
        Command::Check { scene } => check(&scene),
        Command::Trace(args) => trace(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
        Err(Failure::Output(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(1)
        }
    }
}

/// Bad input (exit 2) or a failure to write results (exit 1).
enum Failure {
    Input(String),
    Output(String),
}

fn load(path: &Path, droplets: Option<usize>, seed: Option<u64>) -> Result<Scene, Failure> {
    let mut scene = read_scene(path).map_err(|e| Failure::Input(e.to_string()))?;
    if let Some(n) = droplets {
        if n == 0 || n > u32::MAX as usize {
            return Err(Failure::Input(format!(
                "--droplets must lie in [1, {}], got {n}",
                u32::MAX
            )));
        }
        scene.droplets = n;
    }
    if let Some(s) = seed {
        scene.seed = s;
    }
    Ok(scene)
}

fn run(path: &Path, out: &Path, droplets: Option<usize>, seed: Option<u64>) -> Result<(), Failure> {
    let scene = load(path, droplets, seed)?;
    let bar = ProgressBar::new(scene.droplets as u64).with_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} droplets ({per_sec}, eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let start = Instant::now();
    let run = spray::simulate(&scene, &|n| bar.inc(n as u64));
    let timing = dropcast::report::Timing {
        wall_time_s: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    bar.finish_and_clear();
    let report = dropcast::report::report(&scene, &run, timing);
    dropcast::output::write_run(out, &run, &report).map_err(|e| Failure::Output(e.to_string()))?;
    let s = &report.summary;
    println!(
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
    );
    Ok(())
}

fn check(path: &Path) -> Result<(), Failure> {
    let scene = load(path, None, None)?;
    let e = scene.effects;
    let effects: Vec<&str> = [
        (e.gravity, "gravity"),
        (e.drag, "drag"),
        (e.buoyancy, "buoyancy"),
    ]
    .iter()
    .filter_map(|(on, name)| on.then_some(*name))
    .collect();
    println!("scene `{}` ({}) is valid", scene.name, path.display());
    println!(
        "  {} droplets, seed {}, spray {} s, end {} s",
        scene.droplets, scene.seed, scene.spray_time_s, scene.end_time_s
    );
    println!(
        "  effects: {}",
        if effects.is_empty() {
            "none".to_string()
        } else {
            effects.join(", ")
        }
    );
    if !e.drag && scene.wind_m_s != Vec3::ZERO {
        println!("  note: without drag the wind does not act on droplets");
    }
    println!(
        "  air {} kg/m3, {} Pa s, wind {:?} m/s",
        scene.air.density_kg_m3,
        scene.air.viscosity_pa_s,
        scene.wind_m_s.to_array()
    );
    println!(
        "  accuracy: tolerance {} m, max step {} s",
        scene.accuracy.tolerance_m, scene.accuracy.max_step_s
    );
    for n in &scene.nozzles {
        println!(
            "  nozzle `{}` at {:?} m: `{}` ({}), {:.3} L/min, {} bar, {} supporting points, generation plane {} m below",
            n.name,
            n.position.to_array(),
            n.model.name,
            n.model.provenance,
            n.flow_rate_m3_s * 6e4,
            n.model.pressure_pa / 1e5,
            n.model.points.len(),
            n.model.generation_depth_m
        );
    }
    let targets = Targets::build(&scene.targets, scene.ground_z_m(), scene.domain);
    for (t, name) in targets.names().iter().enumerate() {
        println!(
            "  target `{name}`: {} triangles",
            targets.triangles_of(t).len()
        );
    }
    match scene.ground_z_m {
        Some(z) => println!("  ground at z = {z} m"),
        None => println!("  no ground: droplets leave through the domain floor"),
    }
    if let Some(t) = &scene.transverse {
        println!(
            "  transverse distribution on `{}`, {} mm gutters",
            scene.targets[t.target].name,
            1e3 * t.gutter_width_m
        );
    }
    Ok(())
}

fn trace(a: &TraceArgs) -> Result<(), Failure> {
    let bad = |flag: &str, why: &str| Failure::Input(format!("--{flag} {why}"));
    let positive = |flag: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(bad(flag, "must be a finite number > 0"))
        }
    };
    let diameter_m = 1e-6 * positive("diameter-um", a.diameter_um)?;
    let height_m = positive("height-m", a.height_m)?;
    if !a.wind_m_s.is_finite() {
        return Err(bad("wind-m-s", "must be finite"));
    }
    let air = Air {
        density_kg_m3: positive("air-density-kg-m3", a.air_density_kg_m3)?,
        viscosity_pa_s: positive("air-viscosity-pa-s", a.air_viscosity_pa_s)?,
    };
    let liquid = Liquid {
        density_kg_m3: positive("liquid-density-kg-m3", a.liquid_density_kg_m3)?,
    };
    let tolerance_m = positive("tolerance-m", a.tolerance_m)?;
    if tolerance_m > Accuracy::LOOSEST_TOLERANCE_M {
        return Err(bad(
            "tolerance-m",
            &format!("must be at most {}", Accuracy::LOOSEST_TOLERANCE_M),
        ));
    }
    let max_step_s = positive("max-step-s", a.max_step_s)?;
    if max_step_s > Accuracy::LONGEST_STEP_S {
        return Err(bad(
            "max-step-s",
            &format!("must be at most {}", Accuracy::LONGEST_STEP_S),
        ));
    }
    let effects = Effects {
        gravity: true,
        drag: true,
        buoyancy: false,
    };
    let wind = Vec3::new(a.wind_m_s, 0.0, 0.0);
    let model = FlightModel::new(effects, air, liquid, wind);
    let far = 1e9;
    let domain = Aabb {
        min: Vec3::new(-far, -far, 0.0),
        max: Vec3::new(far, far, far),
    };
    let targets = Targets::build(&[], 0.0, domain);
    let velocity = a.velocity_m_s.unwrap_or(Vec3::ZERO);
    let birth = Birth {
        nozzle: 0,
        time_s: 0.0,
        position: Vec3::new(0.0, 0.0, height_m),
        velocity,
        diameter_m,
        volume: Volume::default(),
    };
    let accuracy = Accuracy {
        tolerance_m,
        max_step_s,
        max_steps: u32::MAX,
    };
    let outcome = spray::fly_one(&model, &targets, &accuracy, &birth, 1e9);
    let landed = outcome.fate == Fate::Ground;
    let vt = terminal_velocity(
        &DragLaw::new(diameter_m, &air, &liquid),
        STANDARD_GRAVITY_M_S2,
    );
    let json = serde_json::json!({
        "diameter_um": a.diameter_um,
        "height_m": height_m,
        "wind_m_s": a.wind_m_s,
        "start_velocity_m_s": velocity.to_array(),
        "terminal_velocity_m_s": vt,
        "landed": landed,
        "flight_time_s": outcome.time_s,
        "drift_m": outcome.position.x,
        "landing_m": [outcome.position.x, outcome.position.y],
        "steps": outcome.steps,
        "rejected_steps": outcome.rejected_steps,
        "tolerance_m": tolerance_m,
        "max_step_s": max_step_s,
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&json).expect("plain JSON")
    );
    Ok(())
}
