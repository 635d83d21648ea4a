//! A measured nozzle model given births where its sheet breaks up (`dropcast nozzle
//! calibrate`, or `nozzle fit` with a sheet): the settings checked, the births calibrated
//! to the measuring plane, the file to write, and the plane as the births reproduce it.

use super::{COUNTED, PlanePoint, measuring_plane, within_tolerance, worst_dv_difference};
use crate::error::Error;
use crate::nozzle::{Breakup, BreakupSource, Calibrated, MeasuringAir, NozzleModel, calibrate};
use crate::physics::{Air, Liquid};
use crate::scene::{BirthFile, NearFieldFile, NozzleFile};

/// The sheet a measured model's droplets are born on, and the air it was measured in: what
/// a calibration needs besides the measurements. Each field is a flag of the command
/// (`fan_angle_deg` is `--fan-angle-deg`).
#[derive(Clone, Copy, Debug)]
pub struct SheetSettings {
    /// The fan's nominal angle (the "110" of a 110-03), 1 to 170.
    pub fan_angle_deg: f64,
    /// The air stream along the spray the points were measured in, 0 to 20 m/s.
    pub co_flow_m_s: f64,
    /// The sheet's speed over Bernoulli's, 0.1 to 1 (0.9 when not given).
    pub discharge_coefficient: Option<f64>,
    /// Where the sheet breaks up, along it from the orifice; by default Dombrowski and
    /// Johns's breakup distance from the flow, pressure and fan angle.
    pub breakup_distance_mm: Option<f64>,
}

impl SheetSettings {
    /// The fan angle (rad), co-flow (m/s) and discharge coefficient, each refused outside
    /// its range: a calibration checks its settings before anything runs.
    pub fn check(&self) -> Result<(f64, f64, f64), Error> {
        Ok((
            within("fan-angle-deg", self.fan_angle_deg, 1.0, 170.0)?.to_radians(),
            within("co-flow-m-s", self.co_flow_m_s, 0.0, 20.0)?,
            within("discharge-coefficient", self.discharge_coefficient.unwrap_or(0.9), 0.1, 1.0)?,
        ))
    }
}

/// A flag's value within `[lo, hi]`.
fn within(flag: &str, v: f64, lo: f64, hi: f64) -> Result<f64, Error> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(Error::Input(format!("--{flag} must lie within [{lo}, {hi}], got {v}")))
    }
}

/// A measured model calibrated to be born on its sheet: the file to write, with what
/// produced it.
pub struct SheetCalibration {
    pub written: NozzleFile,
    pub calibrated: Calibrated,
    pub measuring: MeasuringAir,
    /// The measuring plane's depth below the orifice, m.
    pub plane_m: f64,
    /// What the written file's comment says of its births.
    pub comment: String,
}

/// The measuring plane as a calibrated model reproduces it, against the measured model born
/// in it, flown with the same draws.
pub struct ReproducedPlane {
    pub reproduced: Vec<PlanePoint>,
    pub in_plane: Vec<PlanePoint>,
}

impl SheetCalibration {
    /// Calibrates `measured` (as written in `file`, measured in `source`) on the sheet and
    /// in the air `sheet` names.
    pub fn of(
        file: &NozzleFile,
        measured: &NozzleModel,
        sheet: &SheetSettings,
        source: &str,
    ) -> Result<Self, Error> {
        let (fan_angle_rad, co_flow_m_s, cd) = sheet.check()?;
        let (air, liquid) = (Air::default(), Liquid::default());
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
                    fan_angle_rad,
                    speed,
                    &air,
                    &liquid,
                ),
                BreakupSource::DombrowskiJohns,
            ),
        };
        if breakup.distance_m >= measured.generation_depth_m {
            return Err(Error::Input(format!(
                "the sheet breaks {:.1} mm from the orifice, not above the plane {depth_mm:.1} mm below it where {source} was measured: give --breakup-distance-mm",
                1e3 * breakup.distance_m,
            )));
        }
        let measuring = MeasuringAir { air, liquid, co_flow_m_s };
        let calibrated =
            calibrate(measured, breakup, (fan_angle_rad, cd, breakup_source), &measuring);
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
            co_flow_m_s,
        );
        let plane_m = measured.generation_depth_m;
        Ok(Self { written, calibrated, measuring, plane_m, comment })
    }

    /// The plane as `model` (the calibrated file read back) reproduces it, against
    /// `measured` born in it, with `droplets` drawn each way.
    pub fn reproduce_plane(
        &self,
        model: &NozzleModel,
        measured: &NozzleModel,
        droplets: usize,
    ) -> ReproducedPlane {
        let jet = Some(&self.calibrated.jet);
        ReproducedPlane {
            reproduced: measuring_plane(model, jet, &self.measuring, droplets, 1),
            in_plane: measuring_plane(measured, None, &self.measuring, droplets, 1),
        }
    }

    /// The jet's momentum at the measuring plane in the measuring air, N.
    pub fn jet_momentum_n(&self) -> f64 {
        self.calibrated.jet.momentum_flux_n(self.plane_m)
    }
}

impl ReproducedPlane {
    /// One line on how well the calibration `c` reproduced the plane.
    pub fn summary(&self, c: &SheetCalibration) -> String {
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
