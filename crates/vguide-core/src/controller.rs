//! One servo tick (method §5): tracked projection, field, fixture, semi-implicit proxy
//! update, coupling force, saturation and the non-finite guard. Allocation-free.

use crate::error::CoreResult;
use crate::field::{FieldSample, GuidanceField};
use crate::fixture::{Coupling, Fixture};
use crate::limits::{Fault, ForceLimit, all_finite, all_finite_each};
use crate::path::{Curve, Path, Point, Vector};
use crate::pause::PauseClock;
use crate::tank::{EnergyTank, StepWork};
use crate::tracking::{Tracker, TrackerStep, TrackingConfig};

/// Where the guidance field is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FieldAt {
    /// At the master (device) position, as in the paper.
    #[default]
    Master,
    /// At the proxy position.
    Proxy,
}

/// The device's state read at the start of a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MasterSample {
    /// Tool-tip position, m.
    pub position: Point,
    /// Tool-tip velocity, m/s.
    pub velocity: Vector,
}

/// What one tick produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOutput {
    /// Force to command to the device, N (finite and saturated; zero on a fault).
    pub force: Vector,
    /// True when the force was scaled down to the limit.
    pub saturated: bool,
    /// Proxy position after the tick, m (the master's, for fixtures without a proxy).
    pub proxy_position: Point,
    /// Proxy velocity over the tick, m/s.
    pub proxy_velocity: Vector,
    /// The field this tick used.
    pub field: FieldSample,
    /// The latched fault, if any.
    pub fault: Option<Fault>,
    /// What the energy tank holds after the tick, J (NaN without a tank).
    pub tank_j: f64,
}

/// The complete per-tick controller: field + fixture + proxy + limits.
///
/// ```
/// use vguide_core::prelude::*;
/// let line = LineSegment::new(Point::origin(), Point::new(1.0, 0.0, 0.0)).unwrap();
/// let field = GuidanceField::new(line.into(), SpeedProfile::constant(0.1).unwrap(), 0.0, 0.01).unwrap();
/// let fixture = Fixture::Active(SpeedLoopParams { speed_guidance: true, k_pf: 5.0, f_push: 0.0 });
/// let mut c = Controller::new(field, fixture, Coupling::TABLE_I, ForceLimit::new(3.0).unwrap(),
///     TrackingConfig::default(), FieldAt::Master).unwrap();
/// let out = c.tick(&MasterSample { position: Point::new(0.5, 0.0, 0.0), velocity: Vector::zeros() }, 1e-3);
/// // The active fixture pulls a resting master forward along the path.
/// assert!(out.force.x > 0.0 && out.fault.is_none());
/// ```
#[derive(Debug, Clone)]
pub struct Controller {
    field: GuidanceField,
    fixture: Fixture,
    coupling: Coupling,
    limit: ForceLimit,
    field_at: FieldAt,
    tracker: Tracker,
    pause_clock: PauseClock,
    proxy: Option<(Point, Vector)>,
    /// `v̂_p`, the proxy speed the passive fixture's gain sees, m/s.
    proxy_speed_estimate: f64,
    /// The first-order low-pass on `v̂_p`.
    speed_filter: SpeedFilter,
    tank: Option<EnergyTank>,
    fault: Option<Fault>,
}

impl Controller {
    /// Builds a controller, validating the fixture, coupling and tracking parameters.
    pub fn new(
        field: GuidanceField,
        fixture: Fixture,
        coupling: Coupling,
        limit: ForceLimit,
        tracking: TrackingConfig,
        field_at: FieldAt,
    ) -> CoreResult<Self> {
        fixture.validate()?;
        coupling.validate()?;
        Ok(Self {
            field,
            fixture,
            coupling,
            limit,
            field_at,
            tracker: Tracker::new(tracking)?,
            pause_clock: PauseClock::default(),
            proxy: None,
            proxy_speed_estimate: 0.0,
            speed_filter: SpeedFilter::new(0.0),
            tank: None,
            fault: None,
        })
    }

    /// The guidance field.
    pub fn field(&self) -> &GuidanceField {
        &self.field
    }
    /// The fixture.
    pub fn fixture(&self) -> &Fixture {
        &self.fixture
    }
    /// The coupling.
    pub fn coupling(&self) -> &Coupling {
        &self.coupling
    }
    /// The force limit.
    pub fn limit(&self) -> &ForceLimit {
        &self.limit
    }
    /// The tracker (for its `s*` and re-acquisition count).
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }
    /// What decides the tracker's answers ([`Tracker::step`]) before a tick, when that
    /// tick will track the master's position (not the proxy's); `None` otherwise. No
    /// allocation.
    pub fn tick_tracker(&self) -> Option<TrackerStep> {
        let tracks_master = self.field_at == FieldAt::Master || !self.fixture.uses_proxy();
        tracks_master.then(|| self.tracker.step())
    }
    /// True while a demonstrated pause's dwell holds `v_d` at zero.
    pub fn in_pause(&self) -> bool {
        self.pause_clock.in_dwell()
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Low-pass filters the proxy speed `v̂_p` that the passive fixture's speed gain uses,
    /// with a first-order filter of `cutoff_hz` (finite, `>= 0`; 0 uses the raw speed of the
    /// last tick, as the paper does). With a steep `k_sv` the raw feedback can ring at the
    /// servo rate; a cutoff of 10–30 Hz removes that.
    pub fn set_speed_filter(&mut self, cutoff_hz: f64) -> CoreResult<()> {
        self.speed_filter =
            SpeedFilter::new(crate::error::non_negative("speed_filter_hz", cutoff_hz)?);
        Ok(())
    }

    /// Meters the proxy's push through an energy tank (`None`: unbounded, as in the
    /// paper). The tank limits only the velocity bias of the active fixture; the other
    /// fixtures have none and only fill it.
    pub fn set_energy_tank(&mut self, tank: Option<EnergyTank>) {
        self.tank = tank;
    }

    /// The energy tank, if any.
    pub fn energy_tank(&self) -> Option<&EnergyTank> {
        self.tank.as_ref()
    }

    fn tank_level(&self) -> f64 {
        self.tank.map_or(f64::NAN, |t| t.level_j())
    }

    /// Replaces the fixture after validating it (the proxy state is kept).
    pub fn set_fixture(&mut self, fixture: Fixture) -> CoreResult<()> {
        fixture.validate()?;
        self.fixture = fixture;
        Ok(())
    }

    /// Replaces the coupling after validating it.
    pub fn set_coupling(&mut self, coupling: Coupling) -> CoreResult<()> {
        coupling.validate()?;
        self.coupling = coupling;
        Ok(())
    }

    /// Places the proxy (for starting a simulation from a stretched spring). Rejects
    /// non-finite values. Without it the proxy starts at the master on the first tick.
    pub fn place_proxy(&mut self, position: Point, velocity: Vector) -> Result<(), Fault> {
        if !all_finite(&position.coords) || !all_finite(&velocity) {
            return Err(Fault::NonFiniteInput {
                quantity: "proxy state",
            });
        }
        self.proxy = Some((position, velocity));
        self.proxy_speed_estimate = velocity.norm();
        Ok(())
    }

    /// Clears a latched fault. The proxy restarts at the master and the path is
    /// re-acquired on the next tick.
    pub fn reset(&mut self) {
        self.fault = None;
        self.proxy = None;
        self.proxy_speed_estimate = 0.0;
        self.tracker.reset();
        self.pause_clock.reset();
    }

    fn latch(&mut self, fault: Fault, master: &MasterSample) -> TickOutput {
        self.fault.get_or_insert(fault);
        let position = if all_finite(&master.position.coords) {
            master.position
        } else {
            Point::origin()
        };
        TickOutput {
            force: Vector::zeros(),
            saturated: false,
            proxy_position: self.proxy.map_or(position, |p| p.0),
            proxy_velocity: Vector::zeros(),
            field: self.idle_sample(&position),
            fault: self.fault,
            tank_j: self.tank_level(),
        }
    }

    fn idle_sample(&self, x: &Point) -> FieldSample {
        let s = self.tracker.s().unwrap_or(0.0);
        let nearest = crate::path::Curve::point(self.field.path(), s);
        let tangent = crate::path::Curve::tangent(self.field.path(), s);
        FieldSample {
            s,
            nearest,
            tangent,
            correction: nearest - x,
            direction: tangent,
            desired_speed: 0.0,
            push_factor: self.field.end_factor(s),
        }
    }

    /// The semi-implicit proxy update for the tick: `x_p⁺ = x_p + T·ẋ_p(k_r (x_m − x_p⁺))`,
    /// solved exactly per axis of the frame (δ_d, complement) frozen for the tick, with the
    /// velocity bias scaled by the energy tank where there is one. Returns the coupling
    /// force on the device, the proxy's new position and velocity, and the work the step
    /// did through the coupling (J).
    fn proxy_step(
        &self,
        master: &MasterSample,
        x_p: &Point,
        field: &FieldSample,
        dt_s: f64,
        external: &Vector,
    ) -> (Vector, Point, Vector, f64) {
        let (k_r, b_c) = (self.coupling.stiffness, self.coupling.coupling_damping);
        // A force on the proxy beside the coupling spring's (a slave's reaction) acts as a
        // shift of the spring's stretch: the semi-implicit solve is otherwise unchanged.
        let stretch = if *external == Vector::zeros() {
            master.position - x_p
        } else {
            master.position - x_p + external / k_r
        };
        let law = self
            .fixture
            .proxy_law(
                &self.coupling,
                field,
                &(stretch * k_r),
                self.proxy_speed_estimate,
            )
            .unwrap_or(crate::fixture::ProxyLaw {
                parallel_gain: 0.0,
                perpendicular_gain: 0.0,
                parallel_bias: 0.0,
            });
        let d = field.direction.as_ref();
        let e_par = stretch.dot(d);
        let e_perp = stretch - d * e_par;
        let a_par = dt_s * k_r * law.parallel_gain;
        let a_perp = dt_s * k_r * law.perpendicular_gain;
        let step_perp = e_perp * (a_perp / (1.0 + a_perp));
        let beta = self.tank.map_or(1.0, |tank| {
            let v_par = master.velocity.dot(d);
            let k = k_r + b_c / dt_s;
            let parallel = StepWork {
                s0: a_par * e_par / (1.0 + a_par),
                s1: dt_s * law.parallel_bias / (1.0 + a_par),
                k,
                j: k_r * e_par + b_c * v_par,
            };
            let v_perp = master.velocity - d * v_par;
            let perpendicular_j =
                k * step_perp.norm_squared() - (e_perp * k_r + v_perp * b_c).dot(&step_perp);
            tank.bias_scale(&parallel, perpendicular_j, dt_s)
        });
        // Without a tank β is exactly 1, and this is the step the controller always took.
        let step_par = (a_par * e_par + dt_s * law.parallel_bias * beta) / (1.0 + a_par);
        let step = d * step_par + step_perp;
        let x_next = x_p + step;
        let v_next = step / dt_s;
        let force = (x_next - master.position) * k_r + (v_next - master.velocity) * b_c;
        (force, x_next, v_next, force.dot(&step))
    }

    /// Runs one servo tick of period `dt_s` seconds for the master state read at its start.
    pub fn tick(&mut self, master: &MasterSample, dt_s: f64) -> TickOutput {
        self.tick_with_proxy_force(master, dt_s, &Vector::zeros())
    }

    /// One tick with `external` acting on the proxy beside the coupling spring (a slave's
    /// reaction through the second spring, N; see [`crate::teleop`]). Fixtures without a
    /// proxy ignore it.
    pub fn tick_with_proxy_force(
        &mut self,
        master: &MasterSample,
        dt_s: f64,
        external: &Vector,
    ) -> TickOutput {
        if self.fault.is_some() {
            return self.latch(self.fault.unwrap_or(Fault::InvalidPeriod), master);
        }
        if !all_finite_each([&master.position.coords, &master.velocity]) {
            let quantity = match all_finite(&master.position.coords) {
                true => "master velocity",
                false => "master position",
            };
            return self.latch(Fault::NonFiniteInput { quantity }, master);
        }
        if !dt_s.is_finite() {
            return self.latch(Fault::NonFiniteInput { quantity: "period" }, master);
        }
        if dt_s <= 0.0 {
            return self.latch(Fault::InvalidPeriod, master);
        }
        let (x_p, _) = *self.proxy.get_or_insert((master.position, Vector::zeros()));
        let x_field = match self.field_at {
            FieldAt::Master => master.position,
            FieldAt::Proxy if self.fixture.uses_proxy() => x_p,
            FieldAt::Proxy => master.position,
        };
        let guide = self.field.path();
        let field = crate::path::dispatch!(guide, shape => sense(
            shape,
            &self.field,
            (&mut self.tracker, &mut self.pause_clock),
            &x_field,
            dt_s,
        ));

        let (raw_force, proxy_position, proxy_velocity, work_j) =
            if let Some(force) = self.fixture.direct_force(&field, &master.velocity) {
                (force, master.position, master.velocity, 0.0)
            } else {
                self.proxy_step(master, &x_p, &field, dt_s, external)
            };

        if !all_finite_each([&raw_force, &proxy_position.coords, &proxy_velocity]) {
            let quantity = match all_finite(&raw_force) {
                true => "proxy state",
                false => "force",
            };
            return self.latch(Fault::NonFiniteOutput { quantity }, master);
        }
        self.proxy = Some((proxy_position, proxy_velocity));
        if let Some(tank) = self.tank.as_mut() {
            tank.settle(work_j, dt_s);
        }
        self.proxy_speed_estimate =
            self.speed_filter
                .update(self.proxy_speed_estimate, proxy_velocity.norm(), dt_s);
        let (force, saturated) = self.limit.saturate(&raw_force);
        TickOutput {
            force,
            saturated,
            proxy_position,
            proxy_velocity,
            field,
            fault: None,
            tank_j: self.tank_level(),
        }
    }
}

/// The tick's sensing on the field's path, handed in as the shape it holds: the tracker's
/// projection of `x`, the field there, and the demonstrated pauses' factor on its speed
/// and push. The shape is resolved once a tick, so that each call on the path inlines
/// for it rather than matching on [`Path`] again.
fn sense<C: Curve>(
    path: &C,
    field: &GuidanceField,
    (tracker, pause_clock): (&mut Tracker, &mut PauseClock),
    x: &Point,
    dt_s: f64,
) -> FieldSample {
    let projection = tracker.update(path, x);
    let mut sample = field.evaluate_on(path, x, &projection);
    let pause_factor = pause_clock.update(
        field.pauses(),
        sample.s,
        dt_s,
        path.length(),
        path.is_closed(),
    );
    sample.desired_speed *= pause_factor;
    sample.push_factor *= pause_factor;
    sample
}

/// The first-order low-pass on the proxy speed, its gain kept for the last period (the
/// servo period rarely changes, and `exp` costs about 50 instructions a tick).
#[derive(Debug, Clone, Copy)]
struct SpeedFilter {
    /// Cutoff, Hz (0: the raw last-tick speed).
    cutoff_hz: f64,
    /// The period `alpha` was computed for, s (NaN: none yet).
    period_s: f64,
    alpha: f64,
}

impl SpeedFilter {
    fn new(cutoff_hz: f64) -> Self {
        Self {
            cutoff_hz,
            period_s: f64::NAN,
            alpha: 0.0,
        }
    }
    /// The estimate after one period `dt_s` from `estimate`, the new raw `speed` read
    /// (the raw speed itself with no cutoff).
    fn update(&mut self, estimate: f64, speed: f64, dt_s: f64) -> f64 {
        if self.cutoff_hz > 0.0 {
            estimate + self.gain(dt_s) * (speed - estimate)
        } else {
            speed
        }
    }
    /// `1 − exp(−2π f_c T)` for the period `dt_s`.
    fn gain(&mut self, dt_s: f64) -> f64 {
        if dt_s != self.period_s {
            self.alpha = 1.0 - (-std::f64::consts::TAU * self.cutoff_hz * dt_s).exp();
            self.period_s = dt_s;
        }
        self.alpha
    }
}

#[cfg(test)]
mod tests {
    use super::SpeedFilter;

    /// The kept gain is always the one of the period asked for, as the period changes.
    #[test]
    fn the_speed_filter_gain_follows_the_period() {
        let mut filter = SpeedFilter::new(20.0);
        let exact = |dt: f64| 1.0 - (-std::f64::consts::TAU * 20.0 * dt).exp();
        for dt in [1e-3, 1e-3, 2e-3, 2e-3, 5e-4, 1e-3] {
            assert_eq!(filter.gain(dt), exact(dt), "period {dt}");
        }
    }
}
