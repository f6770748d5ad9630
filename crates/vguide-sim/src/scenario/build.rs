//! Validating a scenario's tables into core and simulation objects.

use std::path::{Path as FsPath, PathBuf};

use vguide_core::prelude::*;

use crate::device::{DeviceParams, SimDevice};
use crate::error::{
    SimError, check_finite, check_non_negative, check_positive, check_within, core,
};
use crate::input::{HandInput, PointerHand};

use super::data::{point, unit};
use super::*;

/// Largest hand force a scenario may script, N.
pub const MAX_HAND_FORCE_N: f64 = 100.0;

/// The simulated operator's arclength bins, m (the experiments' default).
const OPERATOR_BIN_M: f64 = 0.005;

/// Everything a simulation run needs, validated.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Servo period, s.
    pub dt: f64,
    /// Number of servo ticks.
    pub ticks: usize,
    /// Device sub-steps per tick.
    pub substeps: usize,
    /// The controller.
    pub controller: Controller,
    /// The simulated master.
    pub device: SimDevice,
    /// The hand.
    pub input: HandInput,
    /// Warnings found while validating (not errors).
    pub warnings: Vec<String>,
    /// The passivity layer at the device port (`[safety] passivity`): observes, or also
    /// damps what the loop generated.
    pub passivity: vguide_device::passivity::PassivityObserver,
    /// The force limit the passivity controller's output is saturated to, N.
    pub force_limit_n: f64,
    /// The slave following the proxy (`[slave]`), if any.
    pub slave: Option<crate::slave::SimSlave>,
    /// The simulated stylus's weight, a force on the device, N.
    pub weight: Vector,
    /// Gravity compensation added to the controller's force before the force limit.
    pub gravity: Option<vguide_core::gravity::GravityModel>,
}

impl ScenarioConfig {
    /// Validates every table and builds the scenario.
    pub fn build(&self) -> Result<Scenario, SimError> {
        let dt = check_positive("sim.dt", self.sim.dt)?;
        let duration = check_positive("sim.duration", self.sim.duration)?;
        if self.sim.substeps == 0 || self.sim.substeps > 10_000 {
            return Err(SimError::OutOfRange {
                key: "sim.substeps".into(),
                value: self.sim.substeps.to_string(),
                range: "an integer in [1, 10000]".into(),
            });
        }
        let ticks = (duration / dt).round() as usize;
        if ticks == 0 || ticks > 100_000_000 {
            return Err(SimError::OutOfRange {
                key: "sim.duration".into(),
                value: vguide_core::range::number(duration),
                range: format!("between dt ({dt}) and 1e8 ticks"),
            });
        }
        let controller = self.build_controller()?;
        let d = &self.device;
        let input = self.build_input(&controller, dt)?;
        // The operator's hand moves with the stylus: its mass rides on the device's.
        let hand_mass = match &input {
            HandInput::Operator(operator) => operator.params().hand_mass,
            _ => 0.0,
        };
        let params = DeviceParams {
            mass: d.mass + hand_mass,
            damping: d.damping,
            coulomb_friction: d.coulomb,
        };
        // A hand-held device: grams to kilograms, moderate damping and friction.
        check_within("device.mass", d.mass, 1e-3, 100.0)?;
        check_within("device.damping", d.damping, 0.0, 1e3)?;
        check_within("device.coulomb", d.coulomb, 0.0, MAX_HAND_FORCE_N)?;
        let registration = self.registration()?;
        let device = SimDevice::new(
            params,
            registration.point_to_device(&point("initial.position", self.initial.position)?),
            registration
                .direction_to_device(&point("initial.velocity", self.initial.velocity)?.coords)
                * registration.scale(),
        )?;
        let mut input = input;
        if let HandInput::Pointer(hand) = &mut input {
            // A damping ratio of 0.7 on the device's mass.
            hand.damping = 1.4 * (hand.stiffness * d.mass).sqrt();
        }
        let mut warnings = self.notes.clone();
        warnings.extend(self.check_stability(&controller, dt, super::PeriodSource::SimDt)?);
        let safety = vguide_device::safety::SafetyConfig::default();
        let passivity = vguide_device::passivity::PassivityObserver::new(
            self.safety.passivity.unwrap_or(safety.passivity),
            crate::error::check_within(
                "safety.max_pc_damping",
                self.safety.max_pc_damping.unwrap_or(safety.max_pc_damping),
                0.0,
                100.0,
            )?,
        );
        Ok(Scenario {
            dt,
            ticks,
            substeps: self.sim.substeps,
            controller,
            device,
            input,
            warnings,
            passivity,
            force_limit_n: self.device.max_force,
            slave: self.slave.as_ref().map(|t| t.build(dt)).transpose()?,
            weight: Vector::new(
                0.0,
                0.0,
                -check_within("device.weight", d.weight, 0.0, 10.0)?,
            ),
            gravity: self.gravity_model()?,
        })
    }

    /// `[device] gravity_compensation`, checked; `None` when not configured.
    pub fn gravity_model(&self) -> Result<Option<vguide_core::gravity::GravityModel>, SimError> {
        self.device
            .gravity_compensation
            .as_ref()
            .map(super::GravitySpec::model)
            .transpose()
    }

    /// The controller alone: path, speed profile, field, fixture, coupling, force limit
    /// (`device.max_force`) and tracking, validated. A session on a real device builds this
    /// and no simulated device.
    pub fn build_controller(&self) -> Result<Controller, SimError> {
        let limit = ForceLimit::new(self.device.max_force).map_err(core("[device]"))?;
        let (fixture, coupling) = self.fixture_and_coupling()?;
        let (path, speed, pauses) = match self.path.kind {
            PathKind::Guide => self.load_guide()?,
            _ => {
                let path = self.build_path()?;
                let speed = self.build_speed(path.length())?;
                (path, speed, PauseSchedule::empty())
            }
        };
        let registration = self.registration()?;
        let (path, speed, pauses) = if registration.is_identity() {
            (path, speed, pauses)
        } else {
            let k = registration.scale();
            (
                path.registered(&registration)
                    .map_err(core("[registration]"))?,
                speed.scaled(k),
                pauses.scaled(k),
            )
        };
        let f = &self.fixture;
        check_non_negative("path.end_ramp", self.path.end_ramp)?;
        let field = GuidanceField::new(path, speed, f.k_c, self.path.end_ramp)
            .map_err(core("[fixture]"))?
            .with_pauses(pauses);
        let tracking = TrackingConfig {
            window_m: check_positive("tracking.window", self.tracking.window)?,
            hysteresis_m: check_non_negative("tracking.hysteresis", self.tracking.hysteresis)?,
            reacquire_distance_m: check_positive(
                "tracking.reacquire_distance",
                self.tracking.reacquire_distance,
            )?,
            reacquire_ticks: self.tracking.reacquire_ticks,
        };
        tracking.validate().map_err(core("[tracking]"))?;
        let field_at = match f.field_at {
            FieldAtConfig::Master => FieldAt::Master,
            FieldAtConfig::Proxy => FieldAt::Proxy,
        };
        let mut controller = Controller::new(field, fixture, coupling, limit, tracking, field_at)
            .map_err(core("[fixture]"))?;
        controller
            .set_speed_filter(f.speed_filter_hz)
            .map_err(core("[fixture]"))?;
        if check_non_negative("fixture.tank_max_j", f.tank_max_j)? > 0.0 {
            let tank =
                EnergyTank::new(f.tank_max_j, f.tank_trickle_w).map_err(core("[fixture]"))?;
            controller.set_energy_tank(Some(tank));
        } else {
            check_non_negative("fixture.tank_trickle_w", f.tank_trickle_w)?;
        }
        Ok(controller)
    }

    /// The `[registration]` table, checked.
    pub fn registration(&self) -> Result<Registration, SimError> {
        let r = &self.registration;
        Registration::new(
            Vector::from(r.translation),
            Vector::from(r.rotation),
            r.scale,
        )
        .map_err(core("[registration]"))
    }

    fn resolve(&self, file: &FsPath) -> PathBuf {
        if file.is_absolute() {
            file.to_path_buf()
        } else {
            self.base_dir.join(file)
        }
    }

    fn load_guide(&self) -> Result<(Path, SpeedProfile, PauseSchedule), SimError> {
        let file = self
            .path
            .file
            .as_ref()
            .ok_or_else(|| SimError::MissingKey {
                key: "path.file".into(),
                context: "path.kind = \"guide\"".into(),
            })?;
        let fraction = check_non_negative("path.min_speed_fraction", self.path.min_speed_fraction)?;
        if fraction > 1.0 {
            return Err(SimError::OutOfRange {
                key: "path.min_speed_fraction".into(),
                value: fraction.to_string(),
                range: "in [0, 1]".into(),
            });
        }
        let path = self.resolve(file);
        let guide = vguide_demo::Guide::load(&path)?;
        let (poly, speed, pauses) = guide
            .to_field_parts(fraction)
            .map_err(core("[path] guide"))?;
        Ok((poly.into(), speed, pauses))
    }

    fn build_path(&self) -> Result<Path, SimError> {
        let p = &self.path;
        let ctx = "[path]";
        Ok(match p.kind {
            PathKind::Line => {
                LineSegment::new(point("path.start", p.start)?, point("path.end", p.end)?)
                    .map_err(core(ctx))?
                    .into()
            }
            PathKind::Circle => Circle::new(
                point("path.center", p.center)?,
                p.radius,
                unit("path.normal", p.normal)?.into_inner(),
            )
            .map_err(core(ctx))?
            .into(),
            PathKind::Helix => Helix::new(
                point("path.center", p.center)?,
                unit("path.normal", p.normal)?.into_inner(),
                p.radius,
                check_within("path.pitch", p.pitch, -1.0, 1.0)?,
                // A helix of more turns than this is no path a hand follows, and its
                // queries would block the servo thread.
                check_within("path.turns", p.turns, 1e-3, 1000.0)?,
            )
            .map_err(core(ctx))?
            .into(),
            PathKind::Guide => self.load_guide()?.0,
            PathKind::Polyline => {
                let file = p.file.as_ref().ok_or_else(|| SimError::MissingKey {
                    key: "path.file".into(),
                    context: "path.kind = \"polyline\"".into(),
                })?;
                load_polyline(&self.resolve(file), p.closed)?.into()
            }
        })
    }

    fn build_speed(&self, length: f64) -> Result<SpeedProfile, SimError> {
        let s = &self.speed;
        let ctx = "[speed]";
        match s.kind {
            SpeedKind::Constant => {
                SpeedProfile::constant(check_non_negative("speed.value", s.value)?)
                    .map_err(core(ctx))
            }
            SpeedKind::Sinusoid => {
                check_non_negative("speed.mean", s.mean)?;
                if s.amplitude.abs() > s.mean {
                    return Err(SimError::OutOfRange {
                        key: "speed.amplitude".into(),
                        value: s.amplitude.to_string(),
                        range: format!(
                            "|amplitude| <= speed.mean ({}) so the speed is never negative",
                            s.mean
                        ),
                    });
                }
                SpeedProfile::sinusoid(s.mean, s.amplitude, s.cycles, s.phase, length)
                    .map_err(core(ctx))
            }
            SpeedKind::Table => SpeedProfile::table(s.s.clone(), s.v.clone()).map_err(core(ctx)),
        }
    }

    /// The `[fixture]` and `[coupling]` tables alone, validated: what a running session
    /// needs to change its fixture or gains.
    pub fn fixture_and_coupling(&self) -> Result<(Fixture, Coupling), SimError> {
        let c = &self.coupling;
        let coupling = Coupling {
            stiffness: c.stiffness,
            damping: c.damping,
            admittance: c.admittance,
            coupling_damping: c.coupling_damping,
        };
        coupling.validate().map_err(core("[coupling]"))?;
        Ok((self.build_fixture()?, coupling))
    }

    /// The fixture, validated by the core; a gain out of range is reported under its
    /// `fixture.` key.
    fn build_fixture(&self) -> Result<Fixture, SimError> {
        let f = &self.fixture;
        let speed_loop = SpeedLoopParams {
            speed_guidance: f.speed_guidance,
            k_pf: f.k_pf,
            f_push: f.f_push,
        };
        let fixture = match f.kind {
            FixtureKind::None => Fixture::None,
            FixtureKind::Free => Fixture::Free,
            FixtureKind::Impedance => Fixture::Impedance(speed_loop),
            FixtureKind::Active => Fixture::Active(speed_loop),
            FixtureKind::Passive => Fixture::Passive(PassiveParams {
                speed_guidance: f.speed_guidance,
                k_v: f.k_v,
                k_sv: f.k_sv,
                k_tau: f.k_tau,
                k_delta_min: f.k_delta_min,
                k_delta_max: f.k_delta_max,
            }),
        };
        fixture.validate().map_err(core("[fixture]"))?;
        Ok(fixture)
    }

    fn build_input(&self, controller: &Controller, dt: f64) -> Result<HandInput, SimError> {
        let tracking = controller.tracker().config();
        let i = &self.input;
        let magnitude = check_within(
            "input.magnitude",
            i.magnitude,
            -MAX_HAND_FORCE_N,
            MAX_HAND_FORCE_N,
        )?;
        let start = check_finite("input.start", i.start)?;
        Ok(match i.kind {
            InputKind::None => HandInput::None,
            InputKind::Step => HandInput::Step {
                magnitude,
                direction: unit("input.direction", i.direction)?,
                start,
            },
            InputKind::Ramp => HandInput::Ramp {
                magnitude,
                direction: unit("input.direction", i.direction)?,
                start,
                duration: check_positive("input.duration", i.duration)?,
            },
            InputKind::Sinusoid => HandInput::Sinusoid {
                magnitude,
                direction: unit("input.direction", i.direction)?,
                start,
                frequency: check_non_negative("input.frequency", i.frequency)?,
                phase: check_finite("input.phase", i.phase)?,
            },
            InputKind::Pointer => HandInput::Pointer(Box::new(PointerHand::new(
                check_within("input.stiffness", i.stiffness, 1.0, 5000.0)?,
                0.0,
                check_within("input.magnitude", magnitude, 0.0, MAX_HAND_FORCE_N)?,
            ))),
            InputKind::Operator => {
                let field = controller.field();
                let path = field.path();
                let mean = field.speed_profile().mean_moving_speed(path.length());
                let params = crate::operator::Population::default().draw(mean, i.seed)?;
                HandInput::Operator(Box::new(crate::operator::Operator::new(
                    params,
                    path,
                    dt,
                    OPERATOR_BIN_M,
                    tracking,
                    i.seed,
                )?))
            }
            InputKind::Tangent => {
                HandInput::tangent(magnitude, start, tracking).map_err(core("[tracking]"))?
            }
            InputKind::Csv => {
                let file = i.file.as_ref().ok_or_else(|| SimError::MissingKey {
                    key: "input.file".into(),
                    context: "input.kind = \"csv\"".into(),
                })?;
                let path = self.resolve(file);
                let rows = read_numeric_csv(&path, 4)?;
                if rows.is_empty() {
                    return Err(SimError::DataFile {
                        path,
                        line: 0,
                        message: "no rows of t,fx,fy,fz".into(),
                    });
                }
                if let Some((line, v)) = rows
                    .iter()
                    .find(|r| r.1[1..4].iter().any(|f| f.abs() > MAX_HAND_FORCE_N))
                {
                    return Err(SimError::DataFile {
                        path,
                        line: *line,
                        message: format!(
                            "force ({}, {}, {}) N: each component must be within ±{MAX_HAND_FORCE_N} N (a hand's force)",
                            v[1], v[2], v[3]
                        ),
                    });
                }
                for w in rows.windows(2) {
                    if w[1].1[0] <= w[0].1[0] {
                        return Err(SimError::DataFile {
                            path,
                            line: w[1].0,
                            message: format!(
                                "time {} is not after the previous row's {}: times must increase",
                                w[1].1[0], w[0].1[0]
                            ),
                        });
                    }
                }
                HandInput::Table {
                    t: rows.iter().map(|r| r.1[0]).collect(),
                    f: rows
                        .iter()
                        .map(|r| Vector::new(r.1[1], r.1[2], r.1[3]))
                        .collect(),
                }
            }
        })
    }
}
