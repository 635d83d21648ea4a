//! What a run will allocate, estimated from the scene before anything is built, so that a
//! run too large for the machine is refused with the figure instead of aborting later
//! ("memory allocation failed") or being killed after hours.
//!
//! The estimate adds the largest structures a run holds at once: the world (per triangle),
//! the books (one per busy thread and the one they merge into: per triangle, per organ, and
//! the classes of their distributions), and per droplet only what a scene asks to keep
//! (droplets.csv). The sizes of the types come from the compiler, the BVH's from parry's
//! layout. docs/src/robustness.md, "Memory", gives it against measured peak resident memory.

use crate::Vec3;
use crate::report::{DropletRow, FilmRow, GroundCell};
use crate::scene::Scene;
use crate::spray::{
    Birth, BookLayout, Books, OrganBook, Outcome, Rebounds, SpectrumClass, Tally, TriangleDeposit,
    Volume, VolumeSquared,
};
use std::mem::size_of;

/// One line of the estimate: what, how many, and the bytes they take.
#[derive(Clone, Debug, PartialEq)]
pub struct Need {
    pub what: Held,
    pub count: u64,
    pub bytes: u64,
}

/// What a run holds, line by line of the estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Held {
    KeptDroplets,
    BodyPoses,
    Triangles,
    Vertices,
    Organs,
    InstancedPlants,
    Books,
    GroundCells,
}

impl Held {
    /// Its name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Held::KeptDroplets => "kept droplets",
            Held::BodyPoses => "body poses",
            Held::Triangles => "triangles",
            Held::Vertices => "vertices",
            Held::Organs => "organs",
            Held::InstancedPlants => "instanced plants",
            Held::Books => "books",
            Held::GroundCells => "ground cells",
        }
    }

    /// What shrinks it the most.
    fn remedy(self) -> &'static str {
        match self {
            Held::KeptDroplets => "use fewer droplets, or set outputs.droplets = false",
            Held::BodyPoses => "use a longer dynamics.step_ms or a shorter end_time_s",
            Held::Triangles | Held::Vertices => {
                "use fewer or larger triangles (coarser cells, simpler models)"
            }
            Held::Organs | Held::InstancedPlants => "use fewer plants",
            Held::Books => "use fewer threads (RAYON_NUM_THREADS) or coarser outputs",
            Held::GroundCells => "use a larger ground.cell_mm",
        }
    }
}

impl std::fmt::Display for Held {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The memory a run needs, line by line.
#[derive(Clone, Debug, PartialEq)]
pub struct Footprint {
    pub needs: Vec<Need>,
}

/// parry's BVH over f64 boxes: a wide node (two 56-byte nodes) per leaf, parent and leaf
/// indices, and the build's sorting workspace.
const BVH_BYTES_PER_TRIANGLE: u64 = 2 * 56 + 16 + 32;

/// A plant of an instanced canopy: its frame and numbering (64 bytes), its leaf in the
/// plants' BVH, and its entry in the scene (name and placement, about 90 bytes).
const PER_INSTANCE: u64 = 64 + BVH_BYTES_PER_TRIANGLE + 90;

impl Footprint {
    /// The estimate for one run of `scene` on `threads` threads.
    pub fn of_run(scene: &Scene, threads: usize) -> Self {
        let books = threads as u64 + 1;
        let kept = if scene.keep_droplets { scene.droplets as u64 } else { 0 };
        // An instanced canopy holds its models' triangles once, and a box and a frame per
        // plant.
        let instanced =
            |t: &&crate::geometry::Target| t.shape.canopy().is_some_and(|c| c.instanced);
        let canopies = || scene.targets.iter().filter(instanced).filter_map(|t| t.shape.canopy());
        let model_triangles: u64 =
            canopies().flat_map(|c| c.models.iter()).map(|m| m.triangle_count() as u64).sum();
        let model_vertices: u64 =
            canopies().flat_map(|c| c.models.iter()).map(|m| m.vertex_count() as u64).sum();
        let plants: u64 = canopies().map(|c| c.plants.len() as u64).sum();
        let merged = || scene.targets.iter().filter(|t| !instanced(t));
        let triangles: u64 =
            merged().map(|t| t.shape.triangle_count()).sum::<u64>() + model_triangles;
        let organs: u64 = scene
            .targets
            .iter()
            .filter_map(|t| t.shape.canopy())
            .map(|c| c.organ_count() as u64)
            .sum();
        // A canopy's surface is built once and copied into the world's mesh.
        let vertices: u64 = merged()
            .map(|t| t.shape.vertex_count() * if t.shape.canopy().is_some() { 2 } else { 1 })
            .sum::<u64>()
            + model_vertices;
        // The report's rows: a merged canopy lists every organ; an instanced one only those
        // droplets reached, at most one a droplet when every droplet stays where it lands.
        let listed: u64 = scene
            .targets
            .iter()
            .filter_map(|t| t.shape.canopy().map(|c| (instanced(&t), c.organ_count() as u64)))
            .map(|(instanced, organs)| match instanced && !scene.impacts.judged() {
                true => organs.min(scene.droplets as u64),
                false => organs,
            })
            .sum();
        // What reached each organ, and what left it at impacts when they are judged; its
        // runoff's two accounts (in the merged book only, counted in every book here); its
        // place in the world (once).
        let per_organ_once = size_of::<crate::geometry::PlacedOrgan>() + 48;
        let per_organ = size_of::<OrganBook>()
            + if scene.impacts.judged() { size_of::<Rebounds>() } else { 0 }
            + if scene.impacts.runs_off() { 2 * size_of::<Volume>() } else { 0 };
        // Kept droplets, the copy a merge makes of them, and their rows in the report.
        let per_droplet = 2 * size_of::<(Birth, Outcome)>() + size_of::<DropletRow>() + 16;
        // The world's mesh, boxes, areas and maps; the books; the report's triangles and
        // their deposits (for film files or a canopy's top view), and the film files' rows
        // and organ numbers.
        let reported = scene.write_films || organs > 0;
        let per_triangle = size_of::<[u32; 3]>()
            + size_of::<[Vec3; 2]>()
            + size_of::<f64>()
            + 2 * size_of::<u32>()
            + 1
            + books as usize * size_of::<TriangleDeposit>()
            + if reported { size_of::<[Vec3; 3]>() + size_of::<f64>() } else { 0 }
            + if scene.write_films { size_of::<FilmRow>() + size_of::<i64>() } else { 0 };
        // The spectra (generation and one per target) and arrival times in every book.
        let ground_cells =
            scene.ground_map.as_ref().map_or(0, |g| (g.cells[0] * g.cells[1]) as u64);
        // Per cell, beside its tally in each book: its row, its two triangles and their
        // deposits in the report and the top view.
        let per_cell = size_of::<GroundCell>() + 2 * size_of::<[Vec3; 3]>() + 2 * size_of::<f64>();
        // The books' distributions alone: a layout without triangles, organs, ground map,
        // field or deposition over time, whose sizes follow from the layout without
        // allocating them (an estimate must never take what it estimates).
        let layout = BookLayout::sized(scene, 0, 0);
        let bare = crate::spray::BookLayout {
            ground_map: None,
            drift: None,
            deposition: None,
            ..layout.clone()
        };
        let one_book = Books::new(&bare);
        let classes = (one_book.generation.classes.len() * (1 + scene.targets.len())) as u64;
        let distributions = classes * size_of::<SpectrumClass>() as u64
            + one_book.arrival.iter().map(|a| a.flight_log10_s.bins() as u64).sum::<u64>()
                * size_of::<Volume>() as u64
            + one_book
                .transverse
                .as_ref()
                .map_or(0, |t| (t.across.bins() + t.gutters.len()) as u64)
                * size_of::<Volume>() as u64
            // A field's ground line and mast bands (each with its squares), deposition over
            // time in every region (the targets, the ground and the scene's own).
            + layout.drift.as_ref().map_or(0, |d| 2 * d.bins as u64 + 3 * (d.masts * d.bands) as u64)
                * size_of::<Volume>() as u64
            + layout.deposition.as_ref().map_or(0, |d| {
                ((scene.targets.len() + 1 + d.regions.len()) * d.intervals) as u64
            }) * size_of::<Volume>() as u64;
        // Every body's recorded poses (and rapier's own copy while it steps), and the rows
        // of bodies.csv (every 10 ms).
        let motion = &scene.motion;
        let poses = if motion.moves() {
            motion.bodies.len() as u64 * ((scene.end_time_s / motion.step_s).ceil() as u64 + 1)
        } else {
            0
        };
        let pose_rows = if motion.moves() {
            motion.bodies.len() as u64 * ((scene.end_time_s / 0.01).ceil() as u64 + 1)
        } else {
            0
        };
        let per_pose = 2 * size_of::<parry3d_f64::math::Pose>();
        Self {
            needs: vec![
                Need { what: Held::KeptDroplets, count: kept, bytes: kept * per_droplet as u64 },
                Need {
                    what: Held::BodyPoses,
                    count: poses,
                    bytes: poses * per_pose as u64
                        + pose_rows * size_of::<crate::report::PoseRow>() as u64,
                },
                Need {
                    what: Held::Triangles,
                    count: triangles,
                    bytes: triangles * (per_triangle as u64 + BVH_BYTES_PER_TRIANGLE),
                },
                Need {
                    what: Held::Vertices,
                    count: vertices,
                    bytes: vertices * size_of::<Vec3>() as u64,
                },
                Need {
                    what: Held::Organs,
                    count: organs,
                    bytes: organs * (books * per_organ as u64 + per_organ_once as u64)
                        + listed * size_of::<crate::report::OrganRow>() as u64,
                },
                Need { what: Held::InstancedPlants, count: plants, bytes: plants * PER_INSTANCE },
                Need { what: Held::Books, count: books, bytes: books * distributions },
                Need {
                    what: Held::GroundCells,
                    count: ground_cells,
                    bytes: ground_cells
                        * (books * size_of::<(Tally, VolumeSquared)>() as u64 + per_cell as u64),
                },
            ],
        }
    }

    /// Nothing at all: what no run needs.
    pub const NONE: Footprint = Footprint { needs: Vec::new() };

    /// Several runs held at once (a study keeps its reference beside the run it compares).
    pub fn together(runs: impl IntoIterator<Item = Footprint>) -> Self {
        let mut needs: Vec<Need> = Vec::new();
        for run in runs {
            for n in run.needs {
                match needs.iter_mut().find(|m| m.what == n.what) {
                    Some(m) => {
                        m.count += n.count;
                        m.bytes += n.bytes;
                    }
                    None => needs.push(n),
                }
            }
        }
        Self { needs }
    }

    pub fn total_bytes(&self) -> u64 {
        self.needs.iter().map(|n| n.bytes).sum()
    }

    /// Refuses a footprint larger than `limit_bytes`, with the figures.
    pub fn check(&self, limit_bytes: u64) -> Result<(), String> {
        let total = self.total_bytes();
        if total <= limit_bytes {
            return Ok(());
        }
        let parts: Vec<String> = self
            .needs
            .iter()
            .filter(|n| n.count > 0)
            .map(|n| format!("{} {} ({})", n.count, n.what, gigabytes(n.bytes)))
            .collect();
        let largest = self.needs.iter().max_by_key(|n| n.bytes).map_or("", |n| n.what.remedy());
        Err(format!(
            "the run would need about {} of memory ({}), more than the {} it may use; {largest}",
            gigabytes(total),
            parts.join(", "),
            gigabytes(limit_bytes)
        ))
    }
}

/// The memory a run may use: `limit_gb` where the user gives it, else what this process may
/// still take ([`memory_available`]); `None` where none is known.
pub fn memory_limit(limit_gb: Option<f64>) -> Result<Option<u64>, crate::error::Error> {
    match limit_gb {
        Some(gb) if !(gb.is_finite() && gb > 0.0) => Err(crate::error::Error::Input(format!(
            "--memory-limit-gb must be a finite number > 0, got {gb}"
        ))),
        Some(gb) => Ok(Some((gb * 1e9) as u64)),
        None => Ok(memory_available(rayon::current_num_threads())),
    }
}

impl Footprint {
    /// Refuses a footprint beyond `limit` (none known: any fits); `scene` names the scene in
    /// the message.
    pub fn fits(
        &self,
        scene: &std::path::Path,
        limit: Option<u64>,
    ) -> Result<(), crate::error::Error> {
        match limit {
            Some(limit) => self.check(limit).map_err(|e| {
                crate::error::Error::Input(format!(
                    "{}: {e}, or give --memory-limit-gb if the machine has more",
                    scene.display()
                ))
            }),
            None => Ok(()),
        }
    }
}

/// The memory this process may still take: the least of the machine's available memory,
/// what the process's own cgroup and each of its parents allow beyond what they use (a
/// Slurm job's or a Kubernetes pod's limit), and its address-space limit (`ulimit -v`)
/// beyond what it has mapped already. `None` where none of them is known.
pub fn memory_available(threads: usize) -> Option<u64> {
    let read = |path: &str| std::fs::read_to_string(path).ok();
    let machine = read("/proc/meminfo").and_then(|text| kilobytes(&text, "MemAvailable:"));
    let cgroup = read("/proc/self/cgroup").and_then(|text| cgroup_room(&text));
    [machine, cgroup, address_space_room(threads)].into_iter().flatten().min()
}

/// A `/proc` line `key value kB`, in bytes.
fn kilobytes(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

/// The least room left under the memory limits of the cgroup `/proc/self/cgroup` names and
/// of its parents, in cgroup v2 (`0::/path`) or v1 (`N:memory:/path`).
fn cgroup_room(proc_self_cgroup: &str) -> Option<u64> {
    let number = |path: &std::path::Path| -> Option<u64> {
        std::fs::read_to_string(path).ok()?.trim().parse().ok()
    };
    let mut rooms = Vec::new();
    for line in proc_self_cgroup.lines() {
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next()?, parts.next()?, parts.next()?);
        let (root, limit, usage) = match controllers {
            "" => ("/sys/fs/cgroup", "memory.max", "memory.current"),
            c if c.split(',').any(|c| c == "memory") => {
                ("/sys/fs/cgroup/memory", "memory.limit_in_bytes", "memory.usage_in_bytes")
            }
            _ => continue,
        };
        let root = std::path::Path::new(root);
        let mut dir = root.join(path.trim_start_matches('/'));
        // The process's cgroup, then each parent up to the hierarchy's root.
        while dir.starts_with(root) {
            // "max" (no limit) does not parse, and counts as none.
            if let Some(limit) = number(&dir.join(limit)) {
                rooms.push(limit.saturating_sub(number(&dir.join(usage)).unwrap_or(0)));
            }
            if !dir.pop() {
                break;
            }
        }
    }
    rooms.into_iter().min()
}

/// Address space a thread's malloc arena reserves in glibc (64-bit), whatever it uses:
/// under `ulimit -v` it counts as taken.
const ARENA_BYTES: u64 = 64 << 20;

/// What `ulimit -v` (RLIMIT_AS) leaves beyond the address space already mapped, less an
/// arena per thread.
#[cfg(target_os = "linux")]
fn address_space_room(threads: usize) -> Option<u64> {
    let limit = rustix::process::getrlimit(rustix::process::Resource::As).current?;
    let mapped =
        std::fs::read_to_string("/proc/self/status").ok().and_then(|s| kilobytes(&s, "VmSize:"));
    let reserved = mapped.unwrap_or(0) + threads as u64 * ARENA_BYTES;
    Some(limit.saturating_sub(reserved))
}

#[cfg(not(target_os = "linux"))]
fn address_space_room(_: usize) -> Option<u64> {
    None
}

/// Bytes in gigabytes, for messages.
pub fn gigabytes(bytes: u64) -> String {
    format!("{:.2} GB", bytes as f64 / 1e9)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Setting, read_scene_with};

    #[test]
    fn an_instanced_canopy_counts_report_rows_for_the_organs_droplets_can_reach() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/wheat-field-instanced.toml");
        let organs = |droplets: u32, set: &[&str]| {
            let droplets = format!("droplets={droplets}");
            let settings: Vec<Setting> = set
                .iter()
                .chain([&droplets.as_str()])
                .flat_map(|s| Setting::values(s).unwrap())
                .collect();
            let scene = read_scene_with(std::path::Path::new(path), &settings).unwrap();
            let needs = Footprint::of_run(&scene, 1).needs;
            needs.into_iter().find(|n| n.what == Held::Organs).unwrap().bytes
        };
        let row = size_of::<crate::report::OrganRow>() as u64;
        assert_eq!(organs(1003, &[]) - organs(3, &[]), 1000 * row);
        // Judged, a droplet may bounce from organ to organ: every organ has its row.
        let judged = [
            "impacts.model=\"outcomes\"",
            "impacts.surfaces=[{ organs = \"*\", wettability = \"difficult\" }]",
        ];
        assert_eq!(organs(1003, &judged), organs(3, &judged));
        assert!(organs(3, &judged) >= organs(3, &[]) + (1_600_000 - 3) * row);
    }
}
