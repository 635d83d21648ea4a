//! The world the droplets fly through: fixed targets merged into one mesh (one BVH, one cast
//! per step: the measured fastest path), the targets of each moving body in one mesh in the
//! body's frame, the ground plane and the domain bounds; and the query the flight asks of
//! them: where does a segment, travelled between two times, first meet something?
//!
//! A moving body's mesh is never moved: the segment is moved into the body's frame at its
//! two times, as a renderer does with a moving primitive. An instanced canopy is not merged:
//! its plants share their models' meshes (`instances.rs`).

use super::instances::{Instances, ModelFilm};
use super::mesh::Mesh;
use super::tile::Tile;
use super::{Aabb, Curtains, Organ, Placement, Target, TargetShape, Track};
use crate::Vec3;
use parry3d_f64::math::Pose;
use std::ops::Range;

/// The first thing a segment meets, as the fraction of the segment travelled to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Crossing {
    Surface(Contact),
    Ground { fraction: f64 },
    Exit { fraction: f64 },
}

/// Where a segment met a target's surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    pub triangle: u32,
    pub fraction: f64,
    /// Met from the side opposite the front normal.
    pub backface: bool,
    /// Unit normal of the side met, pointing back toward where the segment came from.
    pub normal: Vec3,
    /// The surface's own velocity at the contact, m/s (zero on fixed targets).
    pub surface_velocity_m_s: Vec3,
}

/// The targets a moving body carries: their mesh in the body's frame, the body, and the
/// first of their triangles in the world's numbering.
struct CarriedMesh {
    mesh: Mesh,
    body: u32,
    first_triangle: u32,
    /// The box the mesh sweeps over the run, in the world.
    swept: Aabb,
    /// The largest acceleration of any of its points over the run, m/s^2.
    largest_acceleration_m_s2: f64,
}

/// An organ in the world's triangle numbering.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedOrgan {
    pub target: u32,
    pub organ: Organ,
    /// Its triangles share their film books with the same organ of every plant of their
    /// model (an instanced canopy's): its own deposit is in its organ book only.
    pub shares_films: bool,
}

/// An instanced canopy target and where its film books start.
struct InstancedCanopy {
    plants: Instances,
    target: u32,
    first_film: u32,
}

/// Triangles are numbered fixed targets first (with those of bodies that never move), then
/// the targets of each moving body, then the instanced canopies; each target's triangles
/// are one contiguous range. Film books are numbered as triangles up to the instanced
/// canopies, whose model triangles have one each.
pub struct World {
    fixed: Mesh,
    carried: Vec<CarriedMesh>,
    instanced: Vec<InstancedCanopy>,
    /// Every body's motion over the run, and its name.
    bodies: Vec<(String, Track)>,
    /// Per triangle outside the instanced canopies: these four.
    triangle_target: Vec<u32>,
    /// Each triangle's organ (index into `organs`), or `NO_ORGAN`.
    triangle_organ: Vec<u32>,
    areas_m2: Vec<f64>,
    /// Whether each triangle's front face looks up (its normal has z >= 0) at time zero.
    front_up: Vec<bool>,
    ranges: Vec<Range<u32>>,
    names: Vec<String>,
    organs: Vec<PlacedOrgan>,
    ground_z: f64,
    /// The box of every target surface over the run (moving ones over their sweeps); `None`
    /// without targets.
    surfaces: Option<Aabb>,
    domain: Aabb,
    /// The masts' curtains the flights are watched through; none in most scenes.
    curtains: Curtains,
    /// Periodic sides, when the scene asks for them.
    tile: Option<Tile>,
}

/// A triangle outside any organ (a plate's).
pub const NO_ORGAN: u32 = u32::MAX;

/// One mesh as it is being gathered.
#[derive(Default)]
struct Gather {
    vertices: Vec<Vec3>,
    indices: Vec<[u32; 3]>,
}

impl World {
    /// Builds the meshes of targets at rest. `ground_z` is the ground's height, or -inf
    /// without ground.
    pub fn build(targets: &[Target], ground_z: f64, domain: Aabb) -> Self {
        Self::with_bodies(targets, Vec::new(), ground_z, domain)
    }

    /// Builds the targets' meshes, with the named bodies' tracks that carried targets (and
    /// nozzles) follow.
    ///
    /// # Panics
    /// If a target names a body that is not there.
    pub fn with_bodies(
        targets: &[Target],
        bodies: Vec<(String, Track)>,
        ground_z: f64,
        domain: Aabb,
    ) -> Self {
        // Which mesh each target joins: the fixed one (None), with its pose there, or that of
        // its moving body.
        let still: Vec<bool> = bodies.iter().map(|(_, track)| track.is_still()).collect();
        let instanced = |t: &Target| t.shape.canopy().is_some_and(|c| c.instanced);
        let group = |t: &Target| match t.placement {
            Placement::Fixed => (None, Pose::IDENTITY),
            Placement::Carried { body } if still[body as usize] => {
                (None, bodies[body as usize].1.pose_at(0.0))
            }
            Placement::Carried { body } => (Some(body), Pose::IDENTITY),
        };
        let mut ranges = vec![0..0; targets.len()];
        let (mut triangle_target, mut organs) = (Vec::new(), Vec::new());
        let mut gathers: Vec<(Option<u32>, u32, Gather)> = Vec::new();
        let moving = (0..bodies.len() as u32).map(Some);
        for key in std::iter::once(None).chain(moving) {
            let first = triangle_target.len() as u32;
            let mut gather = Gather::default();
            for (t, target) in targets.iter().enumerate() {
                let (g, pose) = group(target);
                if g != key || instanced(target) {
                    continue;
                }
                let mesh = target.shape.mesh();
                let start = triangle_target.len() as u32;
                let offset = gather.vertices.len() as u32;
                gather.vertices.extend(mesh.vertices.iter().map(|&v| pose.transform_point(v)));
                gather.indices.extend(mesh.triangles.iter().map(|f| f.map(|i| i + offset)));
                let last = start + mesh.triangles.len() as u32;
                triangle_target.resize(last as usize, t as u32);
                ranges[t] = start..last;
                organs.extend(mesh.organs.iter().map(|o| PlacedOrgan {
                    target: t as u32,
                    organ: Organ {
                        triangles: o.triangles.start + start..o.triangles.end + start,
                        ..o.clone()
                    },
                    shares_films: false,
                }));
            }
            if key.is_none() || !gather.indices.is_empty() {
                gathers.push((key, first, gather));
            }
        }
        // Instanced canopies, after every merged triangle; their organs' numbers follow the
        // merged ones' (sorted below with them, keeping their order within a target).
        let explicit = triangle_target.len() as u32;
        let (mut next_triangle, mut next_film) = (explicit, explicit);
        let mut instanced_canopies = Vec::new();
        for (t, target) in targets.iter().enumerate() {
            let (TargetShape::Canopy(canopy), true) = (&target.shape, instanced(target)) else {
                continue;
            };
            assert_eq!(target.placement, Placement::Fixed, "an instanced canopy is fixed");
            let plants = Instances::new(canopy, next_triangle);
            organs.extend(plants.organs(canopy).map(|organ| PlacedOrgan {
                target: t as u32,
                organ,
                shares_films: true,
            }));
            ranges[t] = plants.triangles();
            next_triangle = plants.triangles().end;
            let first_film = next_film;
            next_film += plants.film_count();
            instanced_canopies.push(InstancedCanopy { plants, target: t as u32, first_film });
        }
        // Organs in the order of the scene's targets, as reports list them.
        organs.sort_by_key(|o: &PlacedOrgan| (o.target, o.organ.triangles.start));
        // An instanced canopy's organs are numbered from its first in that order.
        for c in &mut instanced_canopies {
            let first = organs.partition_point(|o| o.target < c.target) as u32;
            c.plants.number_organs_from(first);
        }

        let mut triangle_organ = vec![NO_ORGAN; triangle_target.len()];
        for (k, o) in organs.iter().enumerate().filter(|(_, o)| !o.shares_films) {
            let r = &o.organ.triangles;
            triangle_organ[r.start as usize..r.end as usize].fill(k as u32);
        }
        // Normals as at time zero, in the world's frame.
        let normals: Vec<Vec3> = gathers
            .iter()
            .flat_map(|(key, _, g)| {
                let pose = key.map_or(Pose::IDENTITY, |b| bodies[b as usize].1.pose_at(0.0));
                g.indices.iter().map(move |&[a, b, c]| {
                    let [a, b, c] = [a, b, c].map(|i| g.vertices[i as usize]);
                    pose.transform_vector((b - a).cross(c - a))
                })
            })
            .collect();
        let mut gathers = gathers.into_iter();
        let (_, _, fixed) = gathers.next().expect("the fixed mesh is always gathered");
        let mut world = Self {
            fixed: Mesh::new(fixed.vertices, fixed.indices),
            carried: gathers
                .map(|(body, first_triangle, g)| {
                    let body = body.expect("moving");
                    let track = &bodies[body as usize].1;
                    let own = Aabb::around(g.vertices.iter().copied());
                    let swept =
                        track.samples().map(|(_, p)| own.transformed(p)).reduce(Aabb::union);
                    CarriedMesh {
                        swept: swept.expect("a track has a pose"),
                        largest_acceleration_m_s2: track.largest_acceleration(&own.corners()),
                        mesh: Mesh::new(g.vertices, g.indices),
                        body,
                        first_triangle,
                    }
                })
                .collect(),
            instanced: instanced_canopies,
            bodies,
            triangle_target,
            triangle_organ,
            areas_m2: normals.iter().map(|n| 0.5 * n.length()).collect(),
            front_up: normals.iter().map(|n| n.z >= 0.0).collect(),
            ranges,
            names: targets.iter().map(|t| t.name.clone()).collect(),
            organs,
            ground_z,
            surfaces: None,
            domain,
            curtains: Curtains::default(),
            tile: None,
        };
        let fixed = world.fixed.bounds().into_iter();
        let carried = world.carried.iter().map(|c| c.swept);
        let instanced = world.instanced.iter().filter_map(|c| c.plants.bounds());
        world.surfaces = fixed.chain(carried).chain(instanced).reduce(Aabb::union);
        world
    }

    /// The same world with periodic sides: the domain is one tile of an endless field, and
    /// a droplet that leaves through a side flies on into the next copy (`tile.rs`).
    ///
    /// # Panics
    /// With targets on moving bodies: their paths would leave the tile.
    pub fn with_periodic_sides(mut self) -> Self {
        assert!(self.carried.is_empty(), "periodic sides with moving targets");
        let targets = self
            .fixed
            .bounds()
            .into_iter()
            .chain(self.instanced.iter().filter_map(|c| c.plants.bounds()));
        self.tile = Some(Tile::new(&self.domain, targets.reduce(Aabb::union)));
        self
    }

    /// Where a point of the endless plane lies in the tile (itself, without periodic sides).
    #[inline]
    pub fn fold(&self, p: Vec3) -> Vec3 {
        match &self.tile {
            Some(tile) => p + tile.fold(p),
            None => p,
        }
    }

    /// The same world with curtains that watch the droplets' paths.
    pub fn with_curtains(mut self, curtains: Curtains) -> Self {
        self.curtains = curtains;
        self
    }

    pub fn curtains(&self) -> &Curtains {
        &self.curtains
    }

    /// Every body, with its name and its motion over the run.
    pub fn bodies(&self) -> &[(String, Track)] {
        &self.bodies
    }

    /// The motion of body `b`.
    pub fn track(&self, b: u32) -> &Track {
        &self.bodies[b as usize].1
    }

    /// The longest step, s, a segment `from -> to` may take near the moving targets whose
    /// swept boxes it reaches (infinite when it reaches none): over it no such target's path
    /// bends further than `tolerance_m` from a straight line. A step's segment is cast in a
    /// body's frame between the body's poses at the step's two times, which follows the
    /// relative motion exactly when the body moves straight over the step; bounding the bend
    /// keeps a turning or swaying target from letting a droplet through.
    #[inline]
    pub fn longest_step_s(&self, from: Vec3, to: Vec3, tolerance_m: f64) -> f64 {
        if self.carried.is_empty() {
            return f64::INFINITY;
        }
        let segment = Aabb::around([from, to]);
        self.carried
            .iter()
            .filter(|c| c.largest_acceleration_m_s2 > 0.0 && c.swept.overlaps(&segment))
            // A path bending at `a` leaves its chord by at most a h^2 / 8.
            .map(|c| (8.0 * tolerance_m / c.largest_acceleration_m_s2).sqrt())
            .fold(f64::INFINITY, f64::min)
    }

    /// How far `p` is from anything a droplet could meet there: the ground, or the box of
    /// the targets' surfaces (zero inside it; with periodic sides, the height above or
    /// below it, since the targets repeat sideways). A bound, not a distance to the nearest
    /// triangle: one box test per step.
    #[inline]
    pub fn clearance_m(&self, p: Vec3) -> f64 {
        let ground = p.z - self.ground_z;
        let Some(b) = &self.surfaces else { return ground };
        let below = (b.min - p).max(Vec3::ZERO);
        let above = (p - b.max).max(Vec3::ZERO);
        let gap = if self.tile.is_some() { below.z + above.z } else { (below + above).length() };
        ground.min(gap)
    }

    /// The first crossing of the segment `from -> to`, travelled from time `t0` to `t1`: a
    /// target surface, the ground, or the domain boundary; `None` when the segment stays
    /// clear. On a tie the surface wins.
    #[inline]
    pub fn first_crossing(&self, from: Vec3, to: Vec3, t0: f64, t1: f64) -> Option<Crossing> {
        self.first_crossing_with(from, to, t0, t1, Segment)
    }

    /// As [`World::first_crossing`], for a ball of `radius` swept along the segment: a surface
    /// is met where the ball first touches it (the ground and the boundary still by its
    /// centre).
    pub fn first_crossing_ball(
        &self,
        from: Vec3,
        to: Vec3,
        t0: f64,
        t1: f64,
        radius: f64,
    ) -> Option<Crossing> {
        self.first_crossing_with(from, to, t0, t1, Ball(radius))
    }

    #[inline(always)]
    fn first_crossing_with(
        &self,
        from: Vec3,
        to: Vec3,
        t0: f64,
        t1: f64,
        probe: impl Probe,
    ) -> Option<Crossing> {
        if let Some(tile) = &self.tile {
            return self.first_crossing_in_tile(tile, from, to, probe);
        }
        let (bounds, mut best) = self.first_crossing_bounds(from, to, 3);
        let step = to - from;
        let mut hit = self.cast_fixed(probe, from, step, &mut best);
        for body in &self.carried {
            let track = self.track(body.body);
            let (pose0, pose1) = (track.pose_at(t0), track.pose_at(t1));
            let local_from = pose0.inverse_transform_point(from);
            let local_step = pose1.inverse_transform_point(to) - local_from;
            if let Some((local, fraction)) = probe.mesh(&body.mesh, local_from, local_step, best) {
                best = fraction;
                let segment = (local_from, local_step);
                hit = Some(body.contact(local, fraction, segment, (pose0, pose1), t1 - t0));
            }
        }
        hit.map(Crossing::Surface).or(bounds)
    }

    /// The nearest fixed target (merged or instanced) the segment meets before `best`, which
    /// it lowers to the contact's fraction.
    #[inline(always)]
    fn cast_fixed(
        &self,
        probe: impl Probe,
        from: Vec3,
        step: Vec3,
        best: &mut f64,
    ) -> Option<Contact> {
        let mut hit = probe.mesh(&self.fixed, from, step, *best).map(|(triangle, fraction)| {
            *best = fraction;
            let [a, b, c] = self.fixed.triangle(triangle);
            fixed_contact(triangle, fraction, (b - a).cross(c - a), step)
        });
        for canopy in &self.instanced {
            if let Some((triangle, fraction)) = probe.plants(&canopy.plants, from, step, *best) {
                *best = fraction;
                let front = canopy.plants.front_normal(triangle);
                hit = Some(fixed_contact(triangle, fraction, front, step));
            }
        }
        hit
    }

    /// As [`World::first_crossing_with`] with periodic sides, for fixed targets: the segment
    /// piece by piece between the sides it crosses, each piece moved into the tile and cast
    /// there and at the neighbouring copies that targets reach into.
    fn first_crossing_in_tile(
        &self,
        tile: &Tile,
        from: Vec3,
        to: Vec3,
        probe: impl Probe,
    ) -> Option<Crossing> {
        let (bounds, last) = self.first_crossing_bounds(from, to, 1);
        let step = to - from;
        let mut shift = tile.fold(from);
        loop {
            let piece = from + shift;
            let (side, wrap) = tile.side_crossed(piece, step);
            let mut best = side.min(last);
            let mut hit = None;
            for copy in tile.copies() {
                hit = self.cast_fixed(probe, piece + copy, step, &mut best).or(hit);
            }
            if hit.is_some() || side >= last {
                return hit.map(Crossing::Surface).or(bounds);
            }
            shift += wrap;
        }
    }

    /// The instanced canopy a triangle beyond the merged ones belongs to.
    #[inline]
    fn instanced_canopy(&self, triangle: u32) -> &InstancedCanopy {
        let c = self.instanced.iter().rfind(|c| c.plants.triangles().start <= triangle);
        c.expect("every triangle is numbered")
    }

    /// Whether a triangle is merged (has its own row in the per-triangle tables).
    #[inline(always)]
    fn merged(&self, triangle: u32) -> bool {
        (triangle as usize) < self.triangle_target.len()
    }

    pub fn target_of(&self, triangle: u32) -> u32 {
        match self.merged(triangle) {
            true => self.triangle_target[triangle as usize],
            false => self.instanced_canopy(triangle).target,
        }
    }

    /// The organ (index into [`World::organs`]) a triangle belongs to, or [`NO_ORGAN`].
    #[inline]
    pub fn organ_of(&self, triangle: u32) -> u32 {
        match self.merged(triangle) {
            true => self.triangle_organ[triangle as usize],
            false => self.instanced_canopy(triangle).plants.organ_of(triangle),
        }
    }

    /// The film book (index into `Books::triangles`) a deposit on a triangle adds to: the
    /// triangle's own, or on an instanced canopy its model triangle's.
    #[inline]
    pub fn film_of(&self, triangle: u32) -> u32 {
        match self.merged(triangle) {
            true => triangle,
            false => {
                let c = self.instanced_canopy(triangle);
                c.first_film + c.plants.film_of(triangle)
            }
        }
    }

    /// How many film books the world's triangles add to.
    pub fn film_count(&self) -> usize {
        self.triangle_target.len()
            + self.instanced.iter().map(|c| c.plants.film_count() as usize).sum::<usize>()
    }

    /// An instanced canopy's models, with what their films need, and the canopy's first
    /// film book; `None` for other targets.
    pub fn model_films(&self, target: u32) -> Option<(Vec<ModelFilm>, u32)> {
        let c = self.instanced.iter().find(|c| c.target == target)?;
        Some((c.plants.model_films(), c.first_film))
    }

    /// Organ `k`'s area and its lowest and highest z at time zero.
    pub fn organ_extent(&self, k: usize) -> (f64, [f64; 2]) {
        let o = &self.organs[k];
        if o.shares_films {
            let c = self.instanced_canopy(o.organ.triangles.start);
            return c.plants.organ_extent(k as u32);
        }
        let mut z = [f64::INFINITY, f64::NEG_INFINITY];
        let mut area = 0.0;
        for t in o.organ.triangles.clone() {
            area += self.area_m2(t);
            for p in self.triangle(t) {
                z = [z[0].min(p.z), z[1].max(p.z)];
            }
        }
        (area, z)
    }

    /// The box droplets fly in.
    pub fn domain(&self) -> Aabb {
        self.domain
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The triangles of target `t`, as a range of triangle indices.
    pub fn triangles_of(&self, t: usize) -> Range<u32> {
        self.ranges[t].clone()
    }

    pub fn triangle_count(&self) -> usize {
        self.instanced
            .last()
            .map_or(self.triangle_target.len(), |c| c.plants.triangles().end as usize)
    }

    pub fn area_m2(&self, triangle: u32) -> f64 {
        match self.merged(triangle) {
            true => self.areas_m2[triangle as usize],
            false => self.instanced_canopy(triangle).plants.area_m2(triangle),
        }
    }

    /// Whether a hit on the given side of a triangle lands on its upper side (the side whose
    /// outward normal points up, at rest).
    #[inline]
    pub fn is_upper_side(&self, triangle: u32, backface: bool) -> bool {
        let up = match self.merged(triangle) {
            true => self.front_up[triangle as usize],
            false => self.instanced_canopy(triangle).plants.front_up(triangle),
        };
        up != backface
    }

    /// Every organ of every canopy target, in the order of the scene's targets.
    pub fn organs(&self) -> &[PlacedOrgan] {
        &self.organs
    }

    /// Corner positions of a triangle at time zero, in the world's frame.
    pub fn triangle(&self, triangle: u32) -> [Vec3; 3] {
        let fixed = self.fixed.triangle_count() as u32;
        if triangle < fixed {
            return self.fixed.triangle(triangle);
        }
        if !self.merged(triangle) {
            return self.instanced_canopy(triangle).plants.triangle(triangle);
        }
        let c = self.carried.iter().rfind(|c| c.first_triangle <= triangle).expect("numbered");
        let pose = self.track(c.body).pose_at(0.0);
        c.mesh.triangle(triangle - c.first_triangle).map(|v| pose.transform_point(v))
    }

    /// The first of the ground and the domain boundary that the segment crosses, and the
    /// fraction of the segment a surface must be met within to come first (1 when neither
    /// is crossed). The boundary is the domain's faces across the last `axes` of x, y, z:
    /// all three, or only the top and bottom (periodic sides).
    #[inline]
    fn first_crossing_bounds(&self, from: Vec3, to: Vec3, axes: usize) -> (Option<Crossing>, f64) {
        let mut first = None;
        let mut best = 1.0;
        let inside =
            (3 - axes..3).all(|a| (self.domain.min[a]..=self.domain.max[a]).contains(&to[a]));
        if !inside {
            best = exit_fraction(&self.domain, from, to - from, 3 - axes);
            first = Some(Crossing::Exit { fraction: best });
        }
        if to.z <= self.ground_z {
            let fraction = ((from.z - self.ground_z) / (from.z - to.z)).clamp(0.0, 1.0);
            if fraction <= best {
                best = fraction;
                first = Some(Crossing::Ground { fraction });
            }
        }
        (first, best)
    }
}

impl CarriedMesh {
    /// A hit on the body's `local` triangle, found with the segment in the body's frame; the
    /// normal and the surface's velocity are the world's at the contact.
    fn contact(
        &self,
        local: u32,
        fraction: f64,
        (local_from, local_step): (Vec3, Vec3),
        (pose0, pose1): (Pose, Pose),
        dt: f64,
    ) -> Contact {
        let [a, b, c] = self.mesh.triangle(local);
        let (backface, normal) = side_met((b - a).cross(c - a), local_step);
        // The body's point that was met, and how far the body carried it over the step.
        let point = local_from + local_step * fraction;
        let moved = pose1.transform_point(point) - pose0.transform_point(point);
        Contact {
            triangle: self.first_triangle + local,
            fraction,
            backface,
            normal: pose1.transform_vector(normal),
            surface_velocity_m_s: if dt > 0.0 { moved / dt } else { Vec3::ZERO },
        }
    }
}

/// A hit on a fixed triangle of front normal `front` at `fraction` of `step`, on the side
/// the step comes from.
#[inline]
fn fixed_contact(triangle: u32, fraction: f64, front: Vec3, step: Vec3) -> Contact {
    let (backface, normal) = side_met(front, step);
    Contact { triangle, fraction, backface, normal, surface_velocity_m_s: Vec3::ZERO }
}

/// What a crossing is looked for with: the segment itself, or a ball swept along it.
trait Probe: Copy {
    fn mesh(self, mesh: &Mesh, from: Vec3, step: Vec3, best: f64) -> Option<(u32, f64)>;
    fn plants(self, plants: &Instances, from: Vec3, step: Vec3, best: f64) -> Option<(u32, f64)>;
}

#[derive(Clone, Copy)]
struct Segment;

/// Its radius, m.
#[derive(Clone, Copy)]
struct Ball(f64);

impl Probe for Segment {
    #[inline(always)]
    fn mesh(self, mesh: &Mesh, from: Vec3, step: Vec3, best: f64) -> Option<(u32, f64)> {
        mesh.cast_segment(from, step, best)
    }
    #[inline(always)]
    fn plants(self, plants: &Instances, from: Vec3, step: Vec3, best: f64) -> Option<(u32, f64)> {
        plants.cast_segment(from, step, best)
    }
}

impl Probe for Ball {
    fn mesh(self, mesh: &Mesh, from: Vec3, step: Vec3, best: f64) -> Option<(u32, f64)> {
        mesh.cast_ball(from, step, self.0, best)
    }
    fn plants(self, plants: &Instances, from: Vec3, step: Vec3, best: f64) -> Option<(u32, f64)> {
        plants.cast_ball(from, step, self.0, best)
    }
}

/// Which side of a triangle of front normal `front` a step meets, and that side's unit normal.
#[inline]
fn side_met(front: Vec3, step: Vec3) -> (bool, Vec3) {
    let backface = front.dot(step) > 0.0;
    let unit = front.normalize_or_zero();
    (backface, if backface { -unit } else { unit })
}

/// Fraction of `step` at which a segment starting inside `domain` leaves it through a face
/// across an axis from `first_axis` on.
fn exit_fraction(domain: &Aabb, from: Vec3, step: Vec3, first_axis: usize) -> f64 {
    let mut fraction: f64 = 1.0;
    for axis in first_axis..3 {
        let (p, d) = (from[axis], step[axis]);
        let bound = if d > 0.0 { domain.max[axis] } else { domain.min[axis] };
        if d != 0.0 {
            fraction = fraction.min(((bound - p) / d).max(0.0));
        }
    }
    fraction
}
