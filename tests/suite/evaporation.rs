//! Evaporation: a still droplet lives d0^2 / (80 dT) s, a droplet with a non-volatile
//! fraction ends at its residue's diameter, and a scene's books balance exactly, for the
//! dose and for the liquid, with the same bits on any thread count.

use crate::common::{accuracy, at_rest, on_threads, open_air, scene_text, write};
use dropcast::Vec3;
use dropcast::physics::{
    Air, Effects, Evaporation, Liquid, STANDARD_GRAVITY_M_S2, Terms, wet_bulb_depression_k,
};
use dropcast::scene::read_scene;
use dropcast::spray::{Birth, Fate, Outcome, fly_one, simulate};

fn terms(nonvolatile_fraction: f64, gravity: bool) -> (Terms, f64) {
    let liquid = Liquid { nonvolatile_kg_m3: 998.0 * nonvolatile_fraction, ..Liquid::default() };
    let depression = wet_bulb_depression_k(20.0, 50.0);
    let terms = Terms {
        evaporation: Some(Evaporation::new(&Air::default(), liquid.density_kg_m3, depression)),
        ..Terms::of(Effects { gravity, drag: true, ..Effects::default() }, Air::default(), liquid)
    };
    (terms, depression)
}

fn fly(terms: &Terms, diameter_m: f64, nonvolatile_kg: f64, end_time_s: f64) -> Outcome {
    let birth = Birth { nonvolatile_kg, ..at_rest(0, Vec3::new(0.0, 0.0, 1.0), diameter_m) };
    fly_one(terms, Vec3::ZERO, &open_air(), &accuracy(1e-4), (&birth, 1), end_time_s)
}

#[test]
fn a_still_droplet_evaporates_in_d0_squared_over_80_dt() {
    let (terms, depression) = terms(0.0, false);
    // 20 C, 50 %: a wet bulb of 13.8 C.
    assert!((6.0..6.4).contains(&depression), "{depression}");
    for d0_um in [20.0, 50.0, 100.0, 200.0] {
        let o = fly(&terms, d0_um * 1e-6, 0.0, 1e4);
        let lifetime = d0_um * d0_um / (80.0 * depression);
        assert_eq!(o.fate, Fate::Evaporated, "{d0_um} um: {o:?}");
        // The d^2 law is integrated exactly; 5 % is the bound.
        let rel = o.time_s / lifetime - 1.0;
        assert!(rel.abs() < 0.05, "{d0_um} um lived {} s, expected {lifetime} s", o.time_s);
        assert!(o.steps < 200, "{d0_um} um: {} steps", o.steps);
    }
}

#[test]
fn a_falling_droplet_evaporates_faster_and_one_with_residue_stops_at_it() {
    let (falling, depression) = terms(0.0, true);
    // Ventilation: 50 um falls at 7 cm/s (Re 0.24), evaporating 1 + 0.276 Re^0.5 = 1.13
    // times faster than when still, less as it shrinks. The d^2 law integrated here with the
    // droplet always at its terminal speed (Holterman's drag) gives its lifetime.
    let o = fly(&falling, 50e-6, 0.0, 1e4);
    assert_eq!(o.fate, Fate::Evaporated);
    let (air, water) = (Air::default(), Liquid::default());
    let (mut d2, mut lifetime, h): (f64, f64, f64) = (2.5e-9, 0.0, 1e-4);
    while d2 > 1e-14 {
        let d = d2.sqrt();
        let law = dropcast::physics::DragLaw::new(d, &air, &water);
        let fall = dropcast::physics::terminal_velocity(&law, STANDARD_GRAVITY_M_S2);
        d2 -= 80e-12 * depression * (1.0 + 0.276 * law.reynolds(fall).sqrt()) * h;
        lifetime += h;
    }
    let still = 2500.0 / (80.0 * depression);
    // Within 1 %: the droplet starts at rest and lags its terminal speed by milliseconds.
    assert!((o.time_s / lifetime - 1.0).abs() < 0.01, "{} s against {lifetime} s", o.time_s);
    assert!(lifetime < 0.95 * still, "{lifetime} s against {still} s still");
    // 1 % of the volume does not evaporate: the residue is 0.01^(1/3) = 0.215 of d0.
    let (with_residue, _) = terms(0.01, true);
    let d0 = 100e-6;
    let nonvolatile_kg = 0.01 * 998.0 * std::f64::consts::PI / 6.0 * d0 * d0 * d0;
    let o = fly(&with_residue, d0, nonvolatile_kg, 600.0);
    assert_eq!(o.fate, Fate::Airborne, "{o:?}");
    let residue = d0 * 0.01f64.cbrt();
    assert!((o.diameter_m / residue - 1.0).abs() < 1e-9, "{} um", o.diameter_m * 1e6);
}

/// drift-nozzle.toml, small: its air, turbulence and evaporation; `residue` keeps or drops
/// its non-volatile fraction.
fn small_drift(dir: &std::path::Path, residue: bool) -> dropcast::scene::Scene {
    let mut text = scene_text("drift-nozzle.toml")
        .replace("droplets = 100000", "droplets = 1500")
        .replace("end_time_s = 60.0", "end_time_s = 20.0");
    if !residue {
        text = text.replace("nonvolatile_fraction = 0.01", "nonvolatile_fraction = 0.0");
    }
    read_scene(&write(dir, "drift.toml", &text)).unwrap()
}

#[test]
fn books_balance_exactly_with_evaporation_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    for residue in [true, false] {
        let scene = small_drift(dir.path(), residue);
        let world = dropcast::build::world(&scene);
        let one = on_threads(1, || simulate(&scene, &world, &()));
        let two = on_threads(2, || simulate(&scene, &world, &()));
        assert!(one == two, "residue {residue}: the books differ between 1 and 2 threads");
        // Exact to the unit, for the dose and for the liquid with its vapour.
        assert_eq!(one.mass_balance_rel_error(), 0.0);
        assert_eq!(one.liquid.total(), one.emitted.volume);
        let vapour = one.liquid.vapour.m3() / one.emitted.volume.m3();
        assert!(vapour > 0.001, "residue {residue}: {vapour} evaporated");
        if residue {
            assert_eq!(one.evaporated.droplets, 0, "a residue never evaporates");
        } else {
            assert!(one.evaporated.droplets > 0, "fines without residue evaporate");
        }
    }
}
