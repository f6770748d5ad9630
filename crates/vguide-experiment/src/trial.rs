//! One trial in closed loop: device + operator + fixture, with the measures of method §7.

use vguide_core::controller::MasterSample;
use vguide_core::path::{Curve, Vector};
use vguide_core::speed::{SpeedCursor, SpeedProfile};
use vguide_sim::Scenario;
use vguide_sim::device::{DeviceParams, SimDevice};
use vguide_sim::operator::{Operator, PassLesson, Tracked};

/// The measures of one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialMetrics {
    /// method §7's `Err = ∫ |v_d(s) − v_u(s)| ds` over the path (per lap on a closed path,
    /// averaged), m²/s.
    pub err: f64,
    /// RMS over time of `|ẋ| − v_d(s)`, m/s.
    pub rms_speed_err: f64,
    /// Mean distance from the path, m.
    pub mean_path_dev: f64,
    /// Largest distance from the path, m.
    pub max_path_dev: f64,
    /// Time to finish, s (the timeout when not completed).
    pub duration: f64,
    /// The operator reached the end (or finished the laps) before the timeout and no fault
    /// latched.
    pub completed: bool,
    /// `Err` of the first lap (open paths: the whole trial), m²/s.
    pub err_first_lap: f64,
    /// `Err` of the last lap, m²/s.
    pub err_last_lap: f64,
}

/// One sample of a recorded trace (every [`TRACE_EVERY`] ticks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceSample {
    /// Time, s.
    pub t: f64,
    /// Progress along the path, m.
    pub s: f64,
    /// Device speed, m/s.
    pub v: f64,
    /// Target speed at the device's arclength, m/s.
    pub v_d: f64,
}

/// Ticks between trace samples.
pub const TRACE_EVERY: usize = 10;

/// What a trial needs besides the operator.
pub struct TrialSetup<'a> {
    /// The controller and device template (cloned per trial).
    pub template: &'a Scenario,
    /// The measured target profile (the field's, without its end ramp or pauses).
    pub target: &'a SpeedProfile,
    /// Laps on a closed path; 1 on an open one.
    pub laps: usize,
    /// Stop after this long, s.
    pub timeout: f64,
    /// What the operator learns at the end of each pass or lap.
    pub lesson: PassLesson<'a>,
}

/// Arclength before an open path's end at which a trial counts as finished, m.
pub const END_TOLERANCE_M: f64 = 0.002;

/// The running measures of a trial.
#[derive(Default)]
struct Measures {
    err: f64,
    lap_err: f64,
    first_lap: Option<f64>,
    last_lap: f64,
    sq_speed_err: f64,
    dev_sum: f64,
    dev_max: f64,
    laps_done: usize,
    last_progress: f64,
}

impl Measures {
    /// One tick: eq. 23 over forward progress, the squared speed error, the deviation.
    fn push(&mut self, progress: f64, speed: f64, v_d: f64, deviation: f64) {
        let ds = (progress - self.last_progress).max(0.0);
        self.last_progress = self.last_progress.max(progress);
        self.lap_err += (v_d - speed).abs() * ds;
        self.sq_speed_err += (speed - v_d).powi(2);
        self.dev_sum += deviation;
        self.dev_max = self.dev_max.max(deviation);
    }

    /// Closes a lap.
    fn end_lap(&mut self) {
        self.laps_done += 1;
        self.first_lap.get_or_insert(self.lap_err);
        self.last_lap = self.lap_err;
        self.err += self.lap_err;
        self.lap_err = 0.0;
    }

    /// The trial's metrics. An open path counts as one lap, as does a closed one timed out
    /// inside its first lap (the partial lap is reported).
    fn finish(mut self, closed: bool, ticks: usize, dt: f64, completed: bool) -> TrialMetrics {
        if !closed || self.laps_done == 0 {
            self.err = self.lap_err;
            self.first_lap = Some(self.lap_err);
            self.last_lap = self.lap_err;
            self.laps_done = 1;
        }
        let n = ticks.max(1) as f64;
        TrialMetrics {
            err: self.err / self.laps_done as f64,
            rms_speed_err: (self.sq_speed_err / n).sqrt(),
            mean_path_dev: self.dev_sum / n,
            max_path_dev: self.dev_max,
            duration: ticks as f64 * dt,
            completed,
            err_first_lap: self.first_lap.unwrap_or(0.0),
            err_last_lap: self.last_lap,
        }
    }
}

/// The trial's scenario: the template with the device at rest at the path's start, its
/// mass including the operator's hand.
fn trial_scenario(template: &Scenario, operator: &Operator) -> Scenario {
    let mut scenario = template.clone();
    let start = scenario.controller.field().path().point(0.0);
    let base = *scenario.device.params();
    scenario.device = SimDevice::new(
        DeviceParams {
            mass: base.mass + operator.params().hand_mass,
            ..base
        },
        start,
        Vector::zeros(),
    )
    .expect("a valid device with a hand's non-negative mass added is valid");
    scenario
}

/// Runs one trial from rest at the path's start; appends a trace when `trace` is given.
pub fn run_trial(
    setup: &TrialSetup<'_>,
    operator: &mut Operator,
    mut trace: Option<&mut Vec<TraceSample>>,
) -> TrialMetrics {
    let mut scenario = trial_scenario(setup.template, operator);
    let dt = scenario.dt;
    let path = scenario.controller.field().path().clone();
    let (length, closed) = (path.length(), path.is_closed());
    operator.start_pass(&path, &path.point(0.0));
    let goal = if closed {
        length * setup.laps as f64
    } else {
        length - END_TOLERANCE_M
    };
    let max_ticks = (setup.timeout / dt).ceil() as usize;
    let mut m = Measures::default();
    let (mut ticks, mut completed, mut faulted) = (0usize, false, false);
    // Where the target speed's last lookup landed: the next starts there.
    let mut target_cursor = SpeedCursor::default();
    while ticks < max_ticks {
        let master = MasterSample {
            position: scenario.device.position(),
            velocity: scenario.device.velocity(),
        };
        let before = scenario.controller.tick_tracker();
        let out = scenario.controller.tick(&master, dt);
        faulted |= out.fault.is_some();
        let state = (&master.position, &master.velocity, &out.force);
        // The operator's hand is the master: where the controller's tracker found it is
        // where the operator's own would, whenever the two were in step.
        let hand = match before {
            Some(before) if out.fault.is_none() => {
                let tracked = Tracked {
                    before: &before,
                    after: scenario.controller.tracker(),
                    s: out.field.s,
                    tangent: out.field.tangent,
                };
                operator.force_tracked(&path, state, &tracked)
            }
            _ => operator.force(&path, state.0, state.1, state.2),
        };
        scenario
            .device
            .step(&(out.force + hand), dt, scenario.substeps);
        ticks += 1;

        let progress = operator.progress();
        let v_d = setup
            .target
            .at_from(path.wrap(progress), &mut target_cursor);
        let speed = master.velocity.norm();
        m.push(progress, speed, v_d, out.field.correction.norm());
        if let Some(buf) = trace.as_deref_mut() {
            if ticks % TRACE_EVERY == 0 {
                buf.push(TraceSample {
                    t: ticks as f64 * dt,
                    s: progress,
                    v: speed,
                    v_d,
                });
            }
        }
        if closed && m.last_progress >= length * (m.laps_done + 1) as f64 {
            m.end_lap();
            operator.end_pass(setup.lesson);
        }
        if faulted {
            break;
        }
        if m.last_progress >= goal {
            completed = true;
            break;
        }
    }
    if !closed {
        operator.end_pass(setup.lesson);
    }
    m.finish(closed, ticks, dt, completed && !faulted)
}
