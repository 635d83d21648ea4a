//! Births on the sheet calibrated to the measuring plane, and the air the fan entrains.
//!
//! A measured model says what crosses its plane: where, how large, how fast. Born at breakup
//! instead, each droplet must still get there. For every supporting point and every diameter
//! class of its speed table, a representative droplet leaves the sheet at the breakup
//! distance and is flown, with the simulator's own drag, gravity and exponential step, through
//! the air the nozzle was measured in (the tunnel's co-flow and the jet the fan itself drives);
//! its birth speed and the tilt of its ray are solved so that it crosses the plane at the
//! point, at the measured mean speed. The spread of the birth speed is the measured spread
//! carried back through the same flight's sensitivity.
//!
//! The jet depends on the droplets and the droplets on the jet: the momentum the
//! representative droplets give the air (each weighted by the liquid mass flow its point and
//! class carry) makes a [`FanJet`], the droplets are solved again in it, until the jet's
//! momentum at the plane changes by less than 0.5 %. Two-way in the mean: the droplets give
//! the air what they lose, and lose less in the air they set moving.
//!
//! A representative droplet is one of many: its class's droplets are born faster and slower,
//! and a slow fine is bent in by the air far more than a fast one is carried out. So the
//! whole spray is then drawn and flown to the plane, and each class's birth speed and tilt
//! are corrected by what its droplets still miss there, in speed and in place.

use super::{Breakup, BreakupSource, DiameterTable};
use super::{Draw, NearField, NozzleModel, Origin, SheetBirth};
use crate::Vec3;
use crate::physics::{
    Air, BodyForce, Drag, Droplet, FanJet, Liquid, Motion, STANDARD_GRAVITY_M_S2, State, Stream,
    Wind,
};
use rand::SeedableRng;
use rayon::prelude::*;

/// The air a nozzle was measured in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuringAir {
    pub air: Air,
    pub liquid: Liquid,
    /// The instrument's air stream along the spray (downward), m/s.
    pub co_flow_m_s: f64,
}

/// A calibrated near field with the jet it was calibrated in and how it came out.
#[derive(Clone, Debug)]
pub struct Calibrated {
    pub near_field: NearField,
    /// The jet in the measuring air, at the last iteration.
    pub jet: FanJet,
    /// Iterations of births and jet until the jet held still.
    pub iterations: usize,
    /// The last iteration's change of the jet's momentum at the plane, relative.
    pub change: f64,
}

/// The distances the jet is tabulated at: from the breakup to [`JET_REACH_M`].
const DISTANCES: usize = 40;
/// Beyond this the droplets' lost momentum is no longer followed (the jet carries on with
/// what it has, falling as 1/s), m: farther than any boom stands above its target.
pub const JET_REACH_M: f64 = 3.0;
/// Angles of the jet's table across the fan.
const ANGLES: usize = 41;
/// Longest flight followed for the jet's momentum, s.
const LONGEST_FLIGHT_S: f64 = 20.0;
/// The position error a calibration flight's step may make, m.
const STEP_TOLERANCE_M: f64 = 2e-6;
/// Birth speeds searched, relative to the sheet's.
const SPEED_RANGE: [f64; 2] = [0.25, 1.25];
/// How near its point a representative droplet must cross the plane, m, and how near its
/// measured speed, m/s.
const AIM_TOLERANCE_M: f64 = 1e-4;
const SPEED_TOLERANCE_M_S: f64 = 0.01;
const MAX_ITERATIONS: usize = 12;
const CONVERGED: f64 = 0.005;

/// Solves the births of `model` on the sheet broken at `breakup`, in `measuring` air.
pub fn calibrate(
    model: &NozzleModel,
    breakup: Breakup,
    (fan_angle_rad, discharge_coefficient, breakup_source): (f64, f64, BreakupSource),
    measuring: &MeasuringAir,
) -> Calibrated {
    let classes = Classes::of(model, measuring.air, measuring.liquid, measuring.co_flow_m_s);
    let mut solved: Vec<Vec<RowBirth>> = classes
        .rows
        .iter()
        .map(|rows| {
            rows.iter()
                .map(|_| RowBirth {
                    speed_m_s: breakup.sheet_speed_m_s,
                    sd_m_s: 0.0,
                    offset_rad: 0.0,
                    sensitivity: 1.0,
                    lever_m: 0.0,
                })
                .collect()
        })
        .collect();
    let mut jet: Option<FanJet> = None;
    let (mut iterations, mut change) = (0, f64::INFINITY);
    while iterations < MAX_ITERATIONS && change > CONVERGED {
        iterations += 1;
        let air = FanAir::new(measuring.co_flow_m_s, jet.as_ref());
        solved = (0..model.points.len())
            .into_par_iter()
            .map(|j| {
                classes.rows[j]
                    .iter()
                    .map(|row| solve_row(Course { model, breakup, measuring, air }, j, row))
                    .collect()
            })
            .collect();
        let given = classes.momentum(model, breakup, measuring, air, &solved);
        let next = classes.jet(model, breakup, &given, measuring.air, jet.as_ref());
        change = moved_at_plane(model, &next, jet.as_ref());
        jet = Some(next);
    }
    let jet = jet.expect("at least one iteration");
    let near_field = |solved: &[Vec<RowBirth>]| NearField {
        breakup,
        fan_angle_rad,
        discharge_coefficient,
        breakup_source,
        co_flow_m_s: measuring.co_flow_m_s,
        births: births(&classes, solved),
    };
    // What the representative droplets cannot see: the blend of two points' births, their
    // spread in speed (a slow fine is bent in by the co-flow far more than a fast one is
    // carried out), the neighbours of a class. Each round draws the whole spray, flies it to
    // the plane, and moves each class's birth speed by what its class still misses in speed
    // there, and its tilt by how far the droplets drawn for its point land beside it.
    for round in 0..REFINEMENTS {
        let drawn = model.born_at(Origin::Sheet(near_field(&solved)));
        let droplets = (REFINING_DROPLETS_PER_POINT * solved.len() as f64).round() as usize;
        let seed = round as u64;
        let plane = class_speeds(&drawn, Some(&jet), measuring, droplets, seed);
        let aimed = aim_misses(&drawn, &jet, measuring, droplets, seed + REFINEMENTS as u64);
        let [slowest, fastest] = SPEED_RANGE.map(|f| f * breakup.sheet_speed_m_s);
        for (j, rows) in solved.iter_mut().enumerate() {
            let [lo, hi] = offset_range(model, j);
            for ((birth, class), aimed) in rows.iter_mut().zip(&plane[j]).zip(&aimed[j]) {
                if class.droplets >= REFINING_LEAST {
                    let miss = class.measured_m_s - class.reproduced_m_s;
                    let moved = birth.speed_m_s + miss / birth.sensitivity.max(0.2);
                    birth.speed_m_s = moved.clamp(slowest, fastest);
                }
                if aimed.droplets >= REFINING_LEAST && birth.lever_m > LEAST_LEVER_M {
                    let turn =
                        (-aimed.outward_m / birth.lever_m).clamp(-LARGEST_TURN, LARGEST_TURN);
                    birth.offset_rad = (birth.offset_rad + turn).clamp(lo, hi);
                }
            }
        }
    }
    Calibrated { near_field: near_field(&solved), jet, iterations, change }
}

/// Rounds of [`calibrate`]'s correction through the whole spray, the droplets each draws per
/// supporting point (200 000 for the 33 points of the shared data), and the fewest droplets
/// a class needs to be corrected.
const REFINEMENTS: usize = 3;
const REFINING_DROPLETS_PER_POINT: f64 = 200_000.0 / 33.0;
const REFINING_LEAST: usize = 50;
/// A round turns a class's birth ray by at most this, rad, and not at all where a turn
/// hardly moves the crossing (less than this many metres per radian).
const LARGEST_TURN: f64 = 0.1;
const LEAST_LEVER_M: f64 = 1e-3;

/// How far beside their point the droplets drawn for one class of it cross the plane.
#[derive(Clone, Copy, Debug, Default)]
struct AimMiss {
    droplets: usize,
    /// Mean distance outward (away from the fan's centre) from the place drawn for, m.
    outward_m: f64,
}

/// Per point, per class of its speed table: where `droplets` drawn by number for the point
/// (nearest it) and flown to the plane cross it, against where they were drawn for.
fn aim_misses(
    model: &NozzleModel,
    jet: &FanJet,
    measuring: &MeasuringAir,
    droplets: usize,
    seed: u64,
) -> Vec<Vec<AimMiss>> {
    let key = Stream::key_of(seed);
    let depth = model.generation_depth_m;
    let landed: Vec<(usize, f64, f64)> = (0..droplets)
        .into_par_iter()
        .filter_map(|i| {
            let mut rng = Stream::new(key, i as u64);
            let (x, y, _, _) = model.draw_place(&mut rng.clone(), Draw::ByNumber);
            let (b, _) = model.sample_by(&mut rng, Draw::ByNumber);
            let start = State { position: b.position, velocity: b.velocity };
            let a = fly_to_plane(measuring, Some(jet), b.diameter_m, start, depth)?;
            let outward = (a.position.y - y) * y.signum();
            Some((model.nearest_two(x, y)[0].0, b.diameter_m, outward))
        })
        .collect();
    let mut misses: Vec<Vec<AimMiss>> =
        model.points.iter().map(|p| vec![AimMiss::default(); p.speed.rows().len()]).collect();
    for (j, d, outward) in landed {
        let rows = model.points[j].speed.rows();
        let m = &mut misses[j][class_of(rows, d)];
        m.droplets += 1;
        m.outward_m += outward;
    }
    for m in misses.iter_mut().flatten() {
        m.outward_m /= m.droplets.max(1) as f64;
    }
    misses
}

/// The births of solved classes, as a near field's tables.
fn births(classes: &Classes, solved: &[Vec<RowBirth>]) -> Vec<SheetBirth> {
    classes
        .rows
        .iter()
        .zip(solved)
        .map(|(rows, solved)| {
            let d: Vec<f64> = rows.iter().map(|r| r.diameter_m).collect();
            SheetBirth {
                speed: DiameterTable::new(
                    d.clone(),
                    solved.iter().map(|s| s.speed_m_s).collect(),
                    solved.iter().map(|s| s.sd_m_s).collect(),
                ),
                ray_offset: DiameterTable::new(
                    d.clone(),
                    solved.iter().map(|s| s.offset_rad).collect(),
                    vec![0.0; d.len()],
                ),
            }
        })
        .collect()
}

/// The jet a model with births on the sheet drives in still air moving at `co_flow_m_s`
/// (zero in a scene: its wind adds to the jet), iterated with its droplets as in
/// [`calibrate`], the births held. `None` for a model born in its plane.
pub fn induced_jet(
    model: &NozzleModel,
    air: Air,
    liquid: Liquid,
    co_flow_m_s: f64,
) -> Option<FanJet> {
    let Origin::Sheet(near) = &model.origin else { return None };
    let classes = Classes::of(model, air, liquid, near.co_flow_m_s);
    let measuring = MeasuringAir { air, liquid, co_flow_m_s };
    let solved: Vec<Vec<RowBirth>> = classes
        .rows
        .iter()
        .zip(&near.births)
        .map(|(rows, b)| {
            rows.iter()
                .map(|r| RowBirth {
                    speed_m_s: b.speed.at(r.diameter_m, 0.0),
                    sd_m_s: 0.0,
                    offset_rad: b.ray_offset.at(r.diameter_m, 0.0),
                    sensitivity: 1.0,
                    lever_m: 0.0,
                })
                .collect()
        })
        .collect();
    let mut jet: Option<FanJet> = None;
    for _ in 0..MAX_ITERATIONS {
        let air_now = FanAir::new(co_flow_m_s, jet.as_ref());
        let given = classes.momentum(model, near.breakup, &measuring, air_now, &solved);
        let next = classes.jet(model, near.breakup, &given, air, jet.as_ref());
        let change = moved_at_plane(model, &next, jet.as_ref());
        jet = Some(next);
        if change < CONVERGED {
            break;
        }
    }
    jet
}

/// How much an iteration moved the jet's momentum at the measuring plane, relative to the
/// new jet's: the fixed point's measure of convergence.
fn moved_at_plane(model: &NozzleModel, next: &FanJet, previous: Option<&FanJet>) -> f64 {
    let plane = model.generation_depth_m;
    let before = previous.map_or(0.0, |j| j.momentum_flux_n(plane));
    (next.momentum_flux_n(plane) - before).abs() / next.momentum_flux_n(plane)
}

/// Where and how fast a droplet born in `start` (nozzle frame) crosses the plane `depth_m`
/// below the orifice, flown as the calibration flies, in `measuring` air with `jet`.
fn fly_to_plane(
    measuring: &MeasuringAir,
    jet: Option<&FanJet>,
    diameter_m: f64,
    start: State,
    depth_m: f64,
) -> Option<State> {
    let air = FanAir::new(measuring.co_flow_m_s, jet);
    fly(measuring, air, diameter_m, start, Until::Plane(depth_m))
        .arrival
        .map(|a| State { position: a.position, velocity: a.velocity })
}

/// The mean speed of one diameter class of a point's speed table, as the spray crossing the
/// measuring plane near the point shows it.
#[derive(Clone, Copy, Debug)]
pub struct ClassSpeed {
    /// Mean diameter of the droplets reproduced in the class, m (the table's, for none).
    pub diameter_m: f64,
    pub droplets: usize,
    /// The point's mean speed at that diameter, m/s.
    pub measured_m_s: f64,
    /// The reproduced droplets' mean speed in the plane of the instrument's images (along
    /// and down the fan), m/s.
    pub reproduced_m_s: f64,
}

/// A droplet crossing the measuring plane: where along the fan, its diameter, its speed in
/// the instrument's image plane, and how many droplets drawn by number it stands for.
#[derive(Clone, Copy, Debug)]
pub struct Crossing {
    pub y_m: f64,
    pub diameter_m: f64,
    pub speed_m_s: f64,
    pub importance: f64,
}

/// Draws `droplets` births of `model` (as `draw` says) from stream `seed`, and flies each
/// to the measuring plane in `measuring` air with `jet`.
pub fn crossings(
    model: &NozzleModel,
    jet: Option<&FanJet>,
    measuring: &MeasuringAir,
    (droplets, seed): (usize, u64),
    draw: Draw,
) -> Vec<Crossing> {
    let depth = model.generation_depth_m;
    let key = Stream::key_of(seed);
    (0..droplets)
        .into_par_iter()
        .filter_map(|i| {
            let mut rng = Stream::new(key, i as u64);
            let (b, importance) = model.sample_by(&mut rng, draw);
            let start = State { position: b.position, velocity: b.velocity };
            fly_to_plane(measuring, jet, b.diameter_m, start, depth).map(|a| Crossing {
                y_m: a.position.y,
                diameter_m: b.diameter_m,
                speed_m_s: a.velocity.y.hypot(a.velocity.z),
                importance,
            })
        })
        .collect()
}

/// How far along the fan a crossing may lie from a point and still count for it: half the
/// points' median spacing (everything, for one point), m.
pub fn point_reach_m(model: &NozzleModel) -> f64 {
    let ys: Vec<f64> = model.points.iter().map(|p| p.position_m[1]).collect();
    super::median_spacing_m(&ys).map_or(f64::INFINITY, |g| 0.5 * g)
}

/// Per point, per class of its speed table, the mean speed of `droplets` drawn by number
/// and flown to the plane, against the table's.
pub fn class_speeds(
    model: &NozzleModel,
    jet: Option<&FanJet>,
    measuring: &MeasuringAir,
    droplets: usize,
    seed: u64,
) -> Vec<Vec<ClassSpeed>> {
    let crossed = crossings(model, jet, measuring, (droplets, seed), Draw::ByNumber);
    let reach = point_reach_m(model);
    (0..model.points.len())
        .map(|j| {
            let p = &model.points[j];
            let near: Vec<&Crossing> =
                crossed.iter().filter(|c| (c.y_m - p.position_m[1]).abs() <= reach).collect();
            let rows = p.speed.rows();
            (0..rows.len())
                .map(|i| {
                    let [lo, hi] = class_edges(rows, i);
                    let inside: Vec<&&Crossing> =
                        near.iter().filter(|c| (lo..hi).contains(&c.diameter_m)).collect();
                    let n = inside.len().max(1) as f64;
                    let diameter_m = if inside.is_empty() {
                        rows[i][0]
                    } else {
                        inside.iter().map(|c| c.diameter_m).sum::<f64>() / n
                    };
                    ClassSpeed {
                        diameter_m,
                        droplets: inside.len(),
                        measured_m_s: p.speed.at(diameter_m, 0.0),
                        reproduced_m_s: inside.iter().map(|c| c.speed_m_s).sum::<f64>() / n,
                    }
                })
                .collect()
        })
        .collect()
}

/// The class of a speed table that diameter `d` falls in (see [`class_edges`]).
fn class_of(rows: &[[f64; 3]], d: f64) -> usize {
    (0..rows.len()).find(|&i| d < class_edges(rows, i)[1]).unwrap_or(rows.len() - 1)
}

/// A speed table's class `i` as diameters: between the geometric midpoints to its
/// neighbours, the outer classes as wide on their open side.
fn class_edges(rows: &[[f64; 3]], i: usize) -> [f64; 2] {
    let mid = |a: usize, b: usize| (rows[a][0] * rows[b][0]).sqrt();
    let d = rows[i][0];
    let n = rows.len();
    if n == 1 {
        return [0.0, f64::INFINITY];
    }
    let lo = if i > 0 { mid(i - 1, i) } else { d * d / mid(0, 1) };
    let hi = if i + 1 < n { mid(i, i + 1) } else { d * d / mid(n - 2, n - 1) };
    [lo, hi]
}

/// The representative droplets: per point, one per diameter class of its speed table, with
/// the liquid mass flow it stands for.
struct Classes {
    rows: Vec<Vec<Class>>,
    /// How the jet's momentum spreads along the fan, as (angle, relative momentum per
    /// angle): from the air speed the finest measured droplets show, where they do.
    air_shape: Option<Vec<(f64, f64)>>,
}

/// Droplets this small have forgotten their birth by the measuring plane (their relaxation
/// length at sheet speed is a few centimetres) and move with the air: tracers of the jet.
const TRACER_DIAMETER_M: f64 = 120e-6;

#[derive(Clone, Copy, Debug)]
struct Class {
    diameter_m: f64,
    /// Mean and spread of the measured speed, m/s.
    speed_m_s: f64,
    sd_m_s: f64,
    /// Liquid mass flow, kg/s.
    mass_flow_kg_s: f64,
}

/// A class's solved birth.
#[derive(Clone, Copy, Debug)]
struct RowBirth {
    speed_m_s: f64,
    sd_m_s: f64,
    offset_rad: f64,
    /// How much the arrival speed changes per unit of birth speed.
    sensitivity: f64,
    /// How far outward the crossing moves per radian of tilt, m.
    lever_m: f64,
}

/// Places drawn to share the flow among the points.
const SHARE_DRAWS: usize = 40_000;
const QUANTILES: usize = 2000;

impl Classes {
    /// The classes of `model`, whose points were measured in an air stream of
    /// `measured_co_flow_m_s`.
    fn of(model: &NozzleModel, air: Air, liquid: Liquid, measured_co_flow_m_s: f64) -> Self {
        let points = &model.points;
        // Droplets drawn by number nearest each point, times their mean volume there.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut count = vec![0.0; points.len()];
        for _ in 0..SHARE_DRAWS {
            let (x, y, _, _) = model.draw_place(&mut rng, Draw::ByNumber);
            count[model.nearest_two(x, y)[0].0] += 1.0;
        }
        let volumes: Vec<Vec<f64>> = points
            .iter()
            .map(|p| {
                let rows = p.speed.rows();
                let mut v = vec![0.0; rows.len()];
                for k in 0..QUANTILES {
                    let d = p.diameter.quantile((k as f64 + 0.5) / QUANTILES as f64);
                    v[class_of(rows, d)] += d * d * d;
                }
                v
            })
            .collect();
        let shares: Vec<f64> =
            count.iter().zip(&volumes).map(|(c, v)| c * v.iter().sum::<f64>()).collect();
        let total: f64 = shares.iter().sum();
        let mass_flow = model.flow_rate_m3_s * liquid.density_kg_m3;
        let rows = points
            .iter()
            .zip(&volumes)
            .zip(&shares)
            .map(|((p, v), share)| {
                let in_point: f64 = v.iter().sum();
                p.speed
                    .rows()
                    .iter()
                    .zip(v)
                    .map(|(&[d, mean, sd], vi)| Class {
                        diameter_m: d,
                        speed_m_s: mean,
                        sd_m_s: sd,
                        mass_flow_kg_s: mass_flow * share / total * vi / in_point,
                    })
                    .collect()
            })
            .collect();
        Self { rows, air_shape: air_shape(model, air, liquid, measured_co_flow_m_s) }
    }

    /// The momentum each point's droplets give the air within each of the jet's distances,
    /// N: per point, per distance.
    fn momentum(
        &self,
        model: &NozzleModel,
        breakup: Breakup,
        measuring: &MeasuringAir,
        air: FanAir,
        solved: &[Vec<RowBirth>],
    ) -> Vec<Vec<f64>> {
        let distances = distances(breakup);
        (0..self.rows.len())
            .into_par_iter()
            .map(|j| {
                let mut given = vec![0.0; DISTANCES];
                for (class, birth) in self.rows[j].iter().zip(&solved[j]) {
                    let place = representative_place(model, j);
                    let start =
                        birth_state(model, breakup, place, birth.speed_m_s, birth.offset_rad);
                    let f = fly(measuring, air, class.diameter_m, start, Until::Reach(&distances));
                    for (g, per_kg) in given.iter_mut().zip(&f.given) {
                        *g += class.mass_flow_kg_s * per_kg;
                    }
                }
                given
            })
            .collect()
    }

    /// The jet of the points' momentum: per unit angle along the fan, on an even grid of
    /// angles, scaled at each distance so that the grid carries exactly what the droplets
    /// gave. From the second iteration on, half way from the previous jet, which damps the
    /// droplets' and the jet's swing about their fixed point.
    fn jet(
        &self,
        model: &NozzleModel,
        breakup: Breakup,
        given: &[Vec<f64>],
        air: Air,
        previous: Option<&FanJet>,
    ) -> FanJet {
        let depth = model.generation_depth_m;
        let psi: Vec<f64> = model.points.iter().map(|p| p.position_m[1].atan2(depth)).collect();
        let edge = model.footprint.y_max_m.atan2(depth);
        let angles: Vec<f64> =
            (0..ANGLES).map(|a| -edge + 2.0 * edge * a as f64 / (ANGLES - 1) as f64).collect();
        let step = angles[1] - angles[0];
        // Each point's momentum per angle over its cell, between the midpoints to its
        // neighbours (the outer ones reaching the fan's edges).
        let order = {
            let mut o: Vec<usize> = (0..psi.len()).collect();
            o.sort_by(|&a, &b| psi[a].total_cmp(&psi[b]));
            o
        };
        let sorted: Vec<f64> = order.iter().map(|&j| psi[j]).collect();
        let width = |n: usize| {
            let lo = if n == 0 { -edge } else { 0.5 * (sorted[n - 1] + sorted[n]) };
            let hi = if n + 1 == sorted.len() { edge } else { 0.5 * (sorted[n] + sorted[n + 1]) };
            (hi - lo).max(1e-9)
        };
        let distances = distances(breakup);
        let mut table = vec![vec![0.0; DISTANCES]; ANGLES];
        for k in 0..DISTANCES {
            let exact: f64 = given.iter().map(|g| g[k]).sum();
            let mut nodes = vec![(-edge, 0.0)];
            match &self.air_shape {
                Some(shape) => nodes.extend(shape.iter().copied()),
                None => nodes.extend(
                    order.iter().enumerate().map(|(n, &j)| (psi[j], given[j][k] / width(n))),
                ),
            }
            nodes.push((edge, 0.0));
            let at = |a: f64| {
                let i = nodes.partition_point(|n| n.0 <= a).clamp(1, nodes.len() - 1);
                let ((a0, g0), (a1, g1)) = (nodes[i - 1], nodes[i]);
                if a1 > a0 { g0 + (a - a0) / (a1 - a0) * (g1 - g0) } else { g1 }
            };
            let column: Vec<f64> = angles.iter().map(|&a| at(a)).collect();
            let on_grid =
                step * (column.iter().sum::<f64>() - 0.5 * (column[0] + column[ANGLES - 1]));
            let scale = if on_grid > 0.0 { exact / on_grid } else { 0.0 };
            for (a, g) in column.iter().enumerate() {
                let new = g * scale;
                table[a][k] = match previous {
                    Some(p) => 0.5 * (new + p.momentum_n_per_rad(a, distances[k])),
                    None => new,
                };
            }
        }
        FanJet::new(angles, distances, &table, air.density_kg_m3)
    }
}

/// The jet's spread along the fan from its tracers: at every point whose finest class is a
/// tracer, the air speed it shows (its speed less its terminal velocity and the co-flow),
/// squared (the jet's speed goes as the root of its momentum). `None` without two tracers.
fn air_shape(
    model: &NozzleModel,
    air: Air,
    liquid: Liquid,
    co_flow_m_s: f64,
) -> Option<Vec<(f64, f64)>> {
    let depth = model.generation_depth_m;
    let mut shape: Vec<(f64, f64)> = model
        .points
        .iter()
        .filter_map(|p| {
            let [d, speed, _] = *p.speed.rows().first()?;
            (d <= TRACER_DIAMETER_M).then(|| {
                let law = crate::physics::DragLaw::new(d, &air, &liquid);
                let settling = crate::physics::terminal_velocity(&law, STANDARD_GRAVITY_M_S2);
                let jet = (speed - settling - co_flow_m_s).max(0.0);
                (p.position_m[1].atan2(depth), jet * jet)
            })
        })
        .collect();
    shape.sort_by(|a, b| a.0.total_cmp(&b.0));
    (shape.len() >= 2).then_some(shape)
}

fn distances(breakup: Breakup) -> Vec<f64> {
    let s0 = breakup.distance_m;
    (0..DISTANCES)
        .map(|k| s0 * (JET_REACH_M / s0).powf(k as f64 / (DISTANCES - 1) as f64))
        .collect()
}

/// A representative droplet's state at breakup: on the ray through `place` in the measuring
/// plane, tilted by `offset_rad`, at `speed_m_s` along it, as the model draws births.
fn birth_state(
    model: &NozzleModel,
    breakup: Breakup,
    [x, y]: [f64; 2],
    speed_m_s: f64,
    offset_rad: f64,
) -> State {
    let r = x.hypot(y);
    let outward = if r > 0.0 { Vec3::new(x / r, y / r, 0.0) } else { Vec3::Y };
    let angle = (r / model.generation_depth_m).atan() + offset_rad;
    let direction = outward * angle.sin() - Vec3::Z * angle.cos();
    State { position: direction * breakup.distance_m, velocity: direction * speed_m_s }
}

/// Where a droplet of `diameter_m` born toward `place` at `speed_m_s` on a ray tilted by
/// `offset_rad` crosses the measuring plane.
fn arrival(
    course: Course,
    place: [f64; 2],
    diameter_m: f64,
    (speed_m_s, offset_rad): (f64, f64),
) -> Option<Arrival> {
    let Course { model, breakup, measuring, air } = course;
    let s = birth_state(model, breakup, place, speed_m_s, offset_rad);
    fly(measuring, air, diameter_m, s, Until::Plane(model.generation_depth_m)).arrival
}

/// What a calibration flight from the sheet to the measuring plane flies through.
#[derive(Clone, Copy)]
struct Course<'a> {
    model: &'a NozzleModel,
    breakup: Breakup,
    measuring: &'a MeasuringAir,
    air: FanAir<'a>,
}

/// The tilt of the birth ray, off the straight ray through point `j`, that brings a droplet
/// of `diameter_m` born at `speed_m_s` to the point.
fn aim(course: Course, j: usize, diameter_m: f64, speed_m_s: f64) -> f64 {
    let place = representative_place(course.model, j);
    let target_r = place[0].hypot(place[1]);
    let miss = |o: f64| {
        arrival(course, place, diameter_m, (speed_m_s, o))
            .map_or(f64::NAN, |a| a.position.x.hypot(a.position.y) - target_r)
    };
    let [lo, hi] = offset_range(course.model, j);
    root(miss, lo, hi, AIM_TOLERANCE_M)
}

/// The tilts searched for point `j`'s births: from the fan's axis to 1.4 rad off it, rad.
fn offset_range(model: &NozzleModel, j: usize) -> [f64; 2] {
    let place = representative_place(model, j);
    let geometric = (place[0].hypot(place[1]) / model.generation_depth_m).atan();
    [-geometric, (1.4 - geometric).max(0.0)]
}

/// Solves one class's birth: for a birth speed, the tilt of the ray that brings the droplet
/// to its point; the birth speed whose droplet, so aimed, arrives at the measured speed;
/// then the spread, and how far a change of tilt moves the arrival.
fn solve_row(course: Course, j: usize, class: &Class) -> RowBirth {
    let place = representative_place(course.model, j);
    let d = class.diameter_m;
    let arrive = |speed: f64, offset: f64| arrival(course, place, d, (speed, offset));
    let in_image = |a: &Arrival| a.velocity.y.hypot(a.velocity.z);
    let sheet = course.breakup.sheet_speed_m_s;
    let [slowest, fastest] = SPEED_RANGE.map(|f| f * sheet);
    let slow = |v: f64| {
        let offset = aim(course, j, d, v);
        arrive(v, offset).map_or(f64::NAN, |a| in_image(&a) - class.speed_m_s)
    };
    let speed = root(slow, slowest, fastest, SPEED_TOLERANCE_M_S);
    let offset = aim(course, j, d, speed);
    // The measured spread carried back through the arrival's sensitivity to the birth speed
    // (where the air has erased the birth speed, no wider than a third of it).
    let (dv, tilt) = (0.02 * speed, 0.01);
    let (moved, tilted, here) =
        (arrive(speed + dv, offset), arrive(speed, offset + tilt), arrive(speed, offset));
    let sensitivity = match (moved, &here) {
        (Some(a), Some(b)) => (in_image(&a) - in_image(b)) / dv,
        _ => 0.0,
    };
    let radius = |a: &Arrival| a.position.x.hypot(a.position.y);
    let lever_m = match (tilted, &here) {
        (Some(a), Some(b)) => (radius(&a) - radius(b)) / tilt,
        _ => 0.0,
    };
    let sd_m_s = (class.sd_m_s / sensitivity.max(1e-3)).min(speed / 3.0);
    RowBirth { speed_m_s: speed, sd_m_s, offset_rad: offset, sensitivity, lever_m }
}

/// Where point `j`'s representative droplets cross the plane: at the point, one standard
/// deviation of the footprint across the fan off its centre line, so that their mean over the
/// footprint's spread is right to second order (the jet is weaker off the centre line).
fn representative_place(model: &NozzleModel, j: usize) -> [f64; 2] {
    let f = &model.footprint;
    let y = model.points[j].position_m[1];
    let x = f.sigma_x0_m * (1.0 - (y / f.y_max_m).powi(2)).max(0.0).sqrt();
    [x, y]
}

/// A root of `f` in [lo, hi] by the Illinois variant of false position, starting from the
/// bracket; the end nearer a root when `f` does not change sign (a target out of reach).
/// NaN (no arrival) counts as overshooting the high end.
fn root(f: impl Fn(f64) -> f64, lo: f64, hi: f64, tolerance: f64) -> f64 {
    let value = |x: f64| {
        let v = f(x);
        if v.is_nan() { f64::INFINITY } else { v }
    };
    let (mut a, mut b) = (lo, hi);
    let (mut fa, mut fb) = (value(a), value(b));
    if fa.signum() == fb.signum() {
        return if fa.abs() < fb.abs() { a } else { b };
    }
    let mut side = 0;
    for _ in 0..40 {
        let c = if fa.is_finite() && fb.is_finite() {
            (a * fb - b * fa) / (fb - fa)
        } else {
            0.5 * (a + b)
        };
        let fc = value(c);
        if fc.abs() < tolerance || (b - a).abs() < 1e-9 {
            return c;
        }
        if fc.signum() == fb.signum() {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    0.5 * (a + b)
}

/// The air of a calibration flight: the co-flow along the spray and the fan's jet.
#[derive(Clone, Copy, Debug)]
struct FanAir<'a> {
    co_flow: Vec3,
    jet: Option<&'a FanJet>,
}

impl<'a> FanAir<'a> {
    fn new(co_flow_m_s: f64, jet: Option<&'a FanJet>) -> Self {
        Self { co_flow: Vec3::new(0.0, 0.0, -co_flow_m_s), jet }
    }
}

impl Wind for FanAir<'_> {
    #[inline]
    fn velocity_at(&self, position: Vec3, _: f64) -> Vec3 {
        self.co_flow + self.jet.map_or(Vec3::ZERO, |j| j.velocity_at(position))
    }
}

/// Where a calibration flight ends.
enum Until<'d> {
    /// Crossing the plane this far below the orifice.
    Plane(f64),
    /// Beyond the farthest of these distances from the orifice, recording the momentum
    /// given to the air within each.
    Reach(&'d [f64]),
}

struct Arrival {
    position: Vec3,
    velocity: Vec3,
}

struct Flight {
    arrival: Option<Arrival>,
    /// Momentum given to the air along the radius from the orifice, per kg of droplet,
    /// within each distance of [`Until::Reach`], m/s.
    given: Vec<f64>,
}

/// Flies one droplet in `air` with gravity and drag, steps chosen by the exponential step's
/// own error estimate.
fn fly(
    measuring: &MeasuringAir,
    air: FanAir,
    diameter_m: f64,
    start: State,
    until: Until,
) -> Flight {
    let drag = Drag { air: measuring.air, liquid: measuring.liquid };
    let motion = Motion { terms: (BodyForce::GRAVITY, drag), wind: air };
    let droplet = Droplet::new(start, diameter_m, 0.0, Stream::new([0; 8], 0));
    let frozen = motion.freeze(&droplet, Vec3::ZERO);
    let gravity = Vec3::new(0.0, 0.0, -STANDARD_GRAVITY_M_S2);
    let (mut state, mut t, mut h) = (start, 0.0, 1e-5);
    let distances: &[f64] = match until {
        Until::Reach(d) => d,
        Until::Plane(_) => &[],
    };
    let mut given = vec![0.0; distances.len()];
    let (mut next, mut total) = (0, 0.0);
    while t < LONGEST_FLIGHT_S {
        let step = motion.relax(&frozen, &state, t, h);
        if step.error_m > STEP_TOLERANCE_M && h > 1e-9 {
            h *= 0.5;
            continue;
        }
        let after = step.state;
        match until {
            Until::Plane(depth) => {
                if after.position.z <= -depth {
                    let f = (-depth - state.position.z) / (after.position.z - state.position.z);
                    let arrival = Arrival {
                        position: state.position + (after.position - state.position) * f,
                        velocity: state.velocity + (after.velocity - state.velocity) * f,
                    };
                    return Flight { arrival: Some(arrival), given };
                }
            }
            Until::Reach(_) => {
                let middle = 0.5 * (state.position + after.position);
                let radial = middle / middle.length();
                // What drag took from the droplet, the air got.
                total -= (after.velocity - state.velocity - gravity * h).dot(radial);
                let s = after.position.length();
                while next < distances.len() && s >= distances[next] {
                    given[next] = total;
                    next += 1;
                }
                if next == distances.len() {
                    break;
                }
            }
        }
        state = after;
        t += h;
        h = (h * 1.5).min(0.05);
    }
    given[next..].iter_mut().for_each(|g| *g = total);
    Flight { arrival: None, given }
}
