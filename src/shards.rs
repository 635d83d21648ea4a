//! A run split into shards for a cluster (`dropcast weights`, `run --shard`, `merge`): the
//! run's weights drawn once, each shard's droplets flown into books of their own, and the
//! books of all shards settled and reported as the whole run's, the same to the bit.

use crate::build;
use crate::error::Error;
use crate::geometry::{Track, World};
use crate::output::{
    OutputFolder, RunIdentity, RunWeights, ShardBooks, ShardManifest, WEIGHTS_FILE, read_shard,
    write_run,
};
use crate::report::{Report, Timing, drift_curve, report};
use crate::run::{RunSettings, load};
use crate::scene::Scene;
use crate::spray::{Shard, SimulatedVolumes, fly, settle};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which run `scene` is, read from the absolute `path` with `settings`: what its shards and
/// weights record, so that a merge reads the scene again as they did.
pub fn identify(
    path: PathBuf,
    settings: &RunSettings,
    scene: &Scene,
) -> Result<RunIdentity, Error> {
    Ok(RunIdentity {
        scene: path,
        settings: settings.settings.clone(),
        droplets: settings.droplets,
        seed: settings.seed,
        inputs_fingerprint: inputs_fingerprint(scene)?,
    })
}

/// Every droplet of the run `scene` is (and of its reference nozzle's, if it has one) drawn
/// once, and their volumes summed nozzle by nozzle, for the run's shards.
pub fn weigh(scene: &Scene, run: RunIdentity) -> Result<RunWeights, Error> {
    let start = Instant::now();
    let (simulated, reference) = draw_weights(scene, scene.with_reference_nozzle().as_ref());
    Ok(RunWeights {
        written_by: RunWeights::writer(&build_fingerprint()?),
        run,
        simulated,
        reference,
        wall_time_s: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    })
}

/// Flies shard `shard` of the run `scene` is (and its reference nozzle's share), its bodies'
/// `tracks` recorded, into books for [`merge`]. With the run's `weights` (from [`weigh`], in
/// a folder) it draws its own droplets only; without, every droplet of the run first, to
/// weigh them.
pub fn fly_shard(
    scene: &Scene,
    tracks: Vec<(String, Track)>,
    run: RunIdentity,
    shard: Shard,
    weights: Option<&Path>,
    watch: &dyn crate::spray::Watch,
) -> Result<(ShardManifest, ShardBooks), Error> {
    let reference = scene.with_reference_nozzle();
    let read = weights.map(|dir| read_weights(dir, &run, scene, reference.as_ref())).transpose()?;
    let weights_read = read.is_some();
    let start = Instant::now();
    // Sums read were checked to fit both runs: a reference's are there when it is flown.
    let (simulated, reference_simulated) = match read {
        Some(w) => (w.simulated, w.reference),
        None => draw_weights(scene, reference.as_ref()),
    };
    let flown = |scene: &Scene, world: World, simulated: &SimulatedVolumes| {
        fly(scene, &world, shard, simulated, watch)
    };
    let books = flown(scene, build::world_from(scene, tracks), &simulated);
    let reference = (reference.as_ref().zip(reference_simulated.as_ref()))
        .map(|(r, s)| flown(r, build::world(r), s));
    if watch.stopped() {
        return Err(crate::error::Stopped.into());
    }
    let manifest = ShardManifest {
        run,
        shard,
        droplets_flown: shard.droplets(scene.droplets()),
        weights_read,
        wall_time_s: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    Ok((manifest, ShardBooks { books, reference }))
}

/// The books of every shard of one run, in `dirs`, added up, settled and reported as the
/// whole run's, and the report written into `out` (claimed only once every shard is read
/// and the run fits the memory `limit`, bytes). Returns the run's scene and report.
///
/// ```
/// use dropcast::{output, run, shards, spray::Shard};
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/flat-plate-500mm.toml");
/// let path = std::path::absolute(path)?;
/// let settings = run::RunSettings { droplets: Some(2000), ..Default::default() };
/// let dir = tempfile::tempdir()?;
/// let mut folders = Vec::new();
/// for i in 0..2 {
///     let run::Prepared { scene, tracks } = run::prepare(&path, &settings, None, &|_| {})?;
///     let id = shards::identify(path.clone(), &settings, &scene)?;
///     let shard = Shard::new(i, 2).expect("shard 0 or 1 of 2");
///     let (manifest, books) = shards::fly_shard(&scene, tracks, id, shard, None, &())?;
///     let out = dir.path().join(format!("shard-{i}"));
///     let folder = output::OutputFolder::claim(&out, scene.inputs())?;
///     output::write_shard(folder, &shards::build_fingerprint()?, &manifest, &books)?;
///     folders.push(out);
/// }
/// let (_, merged) = shards::merge(&folders, &dir.path().join("merged"), None, "merge".into())?;
/// // The same to the bit as the whole run flown at once.
/// let scene = run::load(&path, &settings)?;
/// let whole = run::run(&scene, scene.motion().tracks(scene.end_time_s()), &())?;
/// let deposited = |r: &dropcast::report::Report| r.summary.fates.deposited.all.volume_m3;
/// assert_eq!(deposited(&merged), deposited(&whole));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn merge(
    dirs: &[PathBuf],
    out: &Path,
    limit: Option<u64>,
    invocation: String,
) -> Result<(Scene, Report), Error> {
    let build = build_fingerprint()?;
    let read = |dir: &PathBuf| read_shard(dir, &build).map_err(|e| Error::Input(e.to_string()));
    let mut shards = dirs.iter().map(|dir| read(dir).map(|shard| (dir, shard)));
    let Some(first) = shards.next() else {
        return Err(Error::Input("give the folders of a run's shards, one at least".into()));
    };
    let (_, (first, mut merged)) = first?;
    let count = first.shard.count() as usize;
    let mut from: Vec<Option<&Path>> = vec![None; count];
    from[first.shard.index() as usize] = Some(&dirs[0]);
    let (mut wall_time_s, mut threads) = (first.wall_time_s, first.threads);
    for shard in shards {
        let (dir, (manifest, books)) = shard?;
        if !manifest.same_run(&first) {
            return Err(Error::Input(format!(
                "{} is a shard of another run than {} (scene, settings, input files or shard count differ)",
                dir.display(),
                dirs[0].display()
            )));
        }
        let i = manifest.shard.index() as usize;
        if let Some(other) = from[i].replace(dir) {
            return Err(Error::Input(format!(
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
        return Err(Error::Input(format!(
            "shard {i} of {count} is missing: give the folders of all {count} shards"
        )));
    }
    let run = &first.run;
    let settings =
        RunSettings { settings: run.settings.clone(), droplets: run.droplets, seed: run.seed };
    let scene = load(&run.scene, &settings)?;
    if inputs_fingerprint(&scene)? != run.inputs_fingerprint {
        return Err(Error::Input(format!(
            "the files of {} changed since its shards ran: run the shards again",
            run.scene.display()
        )));
    }
    crate::budget::Footprint::of_run(&scene, 1).fits(&run.scene, limit)?;
    let inputs: Vec<PathBuf> = scene.inputs().iter().chain(dirs).cloned().collect();
    let folder = OutputFolder::claim(out, &inputs)?;
    let world = build::world(&scene);
    let books = settle(&scene, &world, merged.books);
    // The shards' flight times added up: what the run cost, wherever it ran.
    let mut report = report(&scene, &world, &books, Timing { wall_time_s, threads });
    drop((world, books));
    if let (Some(reference), Some(books)) = (scene.with_reference_nozzle(), merged.reference) {
        let world = build::world(&reference);
        let books = settle(&reference, &world, books);
        if let Some(curve) = drift_curve(&reference, &books) {
            report.compare_with_reference(curve);
        }
    }
    let program = crate::provenance::this_program()?;
    let provenance = crate::provenance::Provenance::of(&scene, &settings, invocation, &program)?;
    write_run(folder, &report, &provenance)?;
    Ok((scene, report))
}

/// The simulated volumes of a run and of its reference nozzle's run, if it has one: every
/// droplet of both drawn.
fn draw_weights(
    scene: &Scene,
    reference: Option<&Scene>,
) -> (SimulatedVolumes, Option<SimulatedVolumes>) {
    (SimulatedVolumes::of(scene), reference.map(SimulatedVolumes::of))
}

/// The weights in `dir`, if they are this run's, read as `scene` (with `reference`, its
/// reference nozzle's run).
fn read_weights(
    dir: &Path,
    run: &RunIdentity,
    scene: &Scene,
    reference: Option<&Scene>,
) -> Result<RunWeights, Error> {
    let weights = crate::output::read_weights(dir, &build_fingerprint()?)
        .map_err(|e| Error::Input(e.to_string()))?;
    let file = dir.join(WEIGHTS_FILE);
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
        return Err(Error::Input(format!(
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
        return Err(Error::Input(format!(
            "{}: its sums do not fit the scene's nozzles (one positive sum per nozzle): the file is damaged, run `dropcast weights` again",
            file.display()
        )));
    }
    Ok(weights)
}

/// A hash of the bytes of the files a scene read: a merge tells by it that the shards read
/// the same files.
fn inputs_fingerprint(scene: &Scene) -> Result<String, Error> {
    fingerprint(scene.inputs(), true)
}

/// A hash of this program's own file: shards' books are read back only by the build that
/// wrote them, since their layout follows the code.
pub fn build_fingerprint() -> Result<String, Error> {
    fingerprint(&[crate::provenance::this_program()?], false)
}

/// XXH3 (64 bits) over the files' bytes, with their paths when `with_paths`. The build's
/// own file is tens of MB: hashed a byte at a time (FNV-1a), it cost a shard more than its
/// first pass over the droplets.
fn fingerprint(paths: &[PathBuf], with_paths: bool) -> Result<String, Error> {
    let mut hash = xxhash_rust::xxh3::Xxh3Default::new();
    for path in paths {
        let bytes = crate::input::read_bounded(path, crate::input::OBJ_LIMIT_BYTES)
            .map_err(|e| Error::Input(format!("{}: cannot read: {e}", path.display())))?;
        if with_paths {
            hash.update(path.as_os_str().as_encoded_bytes());
        }
        hash.update(&[0]);
        hash.update(&bytes);
    }
    Ok(format!("{:016x}", hash.digest()))
}
