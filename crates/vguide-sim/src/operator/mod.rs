//! A simulated operator: a compliant hand that drives the device along the path at the
//! speed it believes is right, reacts to what it feels after a delay, is noisy and
//! trembles, and learns the speed between passes.
//!
//! The equations and where each default comes from are in `docs/operator-model.md`.
//! In short, with `s_e` the arclength of the intended hand position `x_e`:
//!
//! ```text
//! v_int  = max(0, v̂(s_e) − c_f · c(t − τ_d))          intended speed after the felt cue
//! c      = r − (R̂ + B̂ · v_t)                           resistance beyond the expected
//! ṡ_e    = v_int − (s_e − s_h) / τ_a                   intent re-anchored to the hand
//! x_e    = p(s_e) + tremor,   ẋ_e = v_int · t(s_e)
//! f_vol  = K_h (x_e − x) + B_h (ẋ_e − ẋ) + (R̂ + B̂ v_int) t(s_e)
//! f_h    = f_vol + σ |f_vol| ξ(t)                       signal-dependent noise
//! ```
//!
//! `r = −f_dev · t(s_h)` is the resistance the device's own force puts up along the path,
//! `v_t` the hand's speed along it, and `R̂ + B̂ v` the resistance the operator expects,
//! fitted (least squares) on a familiarisation pass. Between passes `v̂` moves toward the speed experienced in each arclength bin (or
//! toward the displayed target when there is one) by the learning rate.

use std::f64::consts::TAU;

use nalgebra::Unit;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use vguide_core::path::{Curve, Locator, Path, Point, Vector};
use vguide_core::speed::SpeedProfile;
use vguide_core::tracking::{Tracker, TrackerStep, TrackingConfig};

use crate::error::SimError;
use vguide_core::range::{Range, check};

mod oscillator;
mod population;
use oscillator::Oscillator;
pub use population::{OperatorParams, Population, Spread};

/// What an operator takes from a pass when it ends.
#[derive(Debug, Clone, Copy)]
pub enum PassLesson<'a> {
    /// Nothing (the believed profile stays).
    Nothing,
    /// Familiarisation: fit the resistance `R̂ + B̂ v` and expect it from now on.
    Familiarise,
    /// Learn toward the speed felt in each bin.
    FeltSpeed,
    /// Learn toward the displayed target speed.
    Shown(&'a SpeedProfile),
}

/// A simulated operator on one path. The per-tick method [`Operator::force`] does not
/// allocate.
#[derive(Debug, Clone)]
pub struct Operator {
    params: OperatorParams,
    dt: f64,
    path_length: f64,
    closed: bool,
    bin_length: f64,
    /// `1 / bin_length`, so that a tick's two bin lookups multiply instead of dividing.
    bins_per_m: f64,
    believed: Vec<f64>,
    bin_time: Vec<f64>,
    bin_distance: Vec<f64>,
    expected_load: (f64, f64),
    tracker: Tracker,
    /// Hand progress along the path since the pass started (unwrapped), m.
    progress: f64,
    last_s: f64,
    /// Intent progress (same coordinate as `progress`), m.
    intent: f64,
    /// Where the intended point's last lookup on the path anchored
    /// ([`Curve::point_and_tangent_from`]): on a circle, an angle to turn from.
    intent_anchor: Locator,
    cue: Vec<f64>,
    cue_head: usize,
    noise_state: Vector,
    noise_alpha: f64,
    noise_scale: f64,
    tremor_direction: Unit<Vector>,
    /// `sin(2π f_tr t + φ)` at this tick's `t`.
    tremor: Oscillator,
    rng: ChaCha8Rng,
    fit: [f64; 5],
    pass_started: bool,
}

/// Another tracker's update of the hand's position, for [`Operator::force_tracked`].
#[derive(Debug, Clone, Copy)]
pub struct Tracked<'a> {
    /// That tracker before its update.
    pub before: &'a TrackerStep,
    /// That tracker after it.
    pub after: &'a Tracker,
    /// The (wrapped) arclength it found, m.
    pub s: f64,
    /// The path's unit tangent there.
    pub tangent: Unit<Vector>,
}

/// The bin of `bins` that holds `q` bins from the start (`q` truncated, at least the
/// first, at most the last; NaN in the first). Through `u32`, since there are at most
/// 100,000 bins: a shorter saturating conversion than to `usize`, with the same bin.
#[inline]
fn bin_index(q: f64, bins: usize) -> usize {
    (q as u32 as usize).min(bins - 1)
}

/// Three standard normal draws from `rng`, x then y then z. The draw has this one call
/// site, so it inlines here: called three times a tick, it stayed a call each.
fn standard_normals(rng: &mut ChaCha8Rng) -> Vector {
    let mut draws = [0.0; 3];
    for draw in &mut draws {
        *draw = rng.sample(StandardNormal);
    }
    Vector::from(draws)
}

impl Operator {
    /// A fresh operator for `path`, ticking every `dt` seconds, believing
    /// `params.initial_speed` everywhere, in bins of `bin_length` metres. `seed` drives the
    /// noise and tremor.
    pub fn new(
        params: OperatorParams,
        path: &Path,
        dt: f64,
        bin_length: f64,
        tracking: TrackingConfig,
        seed: u64,
    ) -> Result<Self, SimError> {
        params.validate()?;
        check("sim.dt", dt, Range::Closed(1e-6, 0.1))?;
        let length = path.length();
        check("protocol.bin_length", bin_length, Range::Positive)?;
        let bins = ((length / bin_length).ceil() as usize).clamp(1, 100_000);
        let delay_ticks = (params.reaction_delay / dt).round() as usize;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let direction = standard_normals(&mut rng);
        let tremor_direction = Unit::try_new(direction, 1e-9).unwrap_or(Vector::x_axis());
        let tremor_phase = rng.random_range(0.0..TAU);
        let noise_alpha = 1.0 - (-TAU * params.noise_bandwidth_hz * dt).exp();
        // Whole bins fill the path: each no longer than requested.
        let bin_m = length / bins as f64;
        Ok(Self {
            params,
            dt,
            path_length: length,
            closed: path.is_closed(),
            bin_length: bin_m,
            bins_per_m: 1.0 / bin_m,
            believed: vec![params.initial_speed; bins],
            bin_time: vec![0.0; bins],
            bin_distance: vec![0.0; bins],
            expected_load: (0.0, 0.0),
            tracker: Tracker::new(tracking).map_err(|source| SimError::Core {
                context: "[tracking]".into(),
                source,
            })?,
            progress: 0.0,
            last_s: 0.0,
            intent: 0.0,
            intent_anchor: Locator::None,
            cue: vec![0.0; delay_ticks + 1],
            cue_head: 0,
            noise_state: Vector::zeros(),
            noise_alpha,
            // A first-order low-pass of white noise of variance (2 − α)/α has unit variance.
            noise_scale: ((2.0 - noise_alpha) / noise_alpha).sqrt(),
            tremor_direction,
            tremor: Oscillator::new(tremor_phase, TAU * params.tremor_frequency * dt),
            rng,
            fit: [0.0; 5],
            pass_started: false,
        })
    }

    /// The operator's parameters.
    pub fn params(&self) -> &OperatorParams {
        &self.params
    }

    /// The believed speed at arclength `s`, m/s.
    pub fn believed_speed(&self, s: f64) -> f64 {
        self.believed[self.bin(s)]
    }

    /// The believed profile, one speed per bin of [`Operator::bin_length`], m/s.
    pub fn believed_profile(&self) -> &[f64] {
        &self.believed
    }

    /// Length of one arclength bin, m.
    pub fn bin_length(&self) -> f64 {
        self.bin_length
    }

    /// The resistance the operator expects, `(R̂ N, B̂ N·s/m)`: `R̂ + B̂ v`.
    pub fn expected_load(&self) -> (f64, f64) {
        self.expected_load
    }

    /// Hand progress along the path since the pass started, m (grows past `L` on a closed
    /// path).
    pub fn progress(&self) -> f64 {
        self.progress
    }

    /// Forgets what was learnt of the speed: back to the initial guess everywhere (the
    /// expected load is kept).
    pub fn reset_belief(&mut self) {
        let v0 = self.params.initial_speed;
        self.believed.iter_mut().for_each(|v| *v = v0);
    }

    #[inline(always)]
    fn bin(&self, s: f64) -> usize {
        let s = if self.closed {
            // `rem_euclid` without its `fmod` for the first 64 laps either side.
            vguide_core::lap::rem_euclid(s, self.path_length)
        } else {
            s.clamp(0.0, self.path_length)
        };
        bin_index(s * self.bins_per_m, self.believed.len())
    }

    /// The operator's own tracker of the hand on the path.
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// True once a pass has started.
    pub fn pass_started(&self) -> bool {
        self.pass_started
    }

    /// Starts a pass with the hand at `x`: the intent starts where the hand is, the cue
    /// history and the pass statistics are cleared. Learning is kept.
    pub fn start_pass(&mut self, path: &Path, x: &Point) {
        self.pass_started = true;
        self.tracker.reset();
        let p = self.tracker.update(path, x);
        self.last_s = p.s;
        self.progress = 0.0;
        self.intent = 0.0;
        self.intent_anchor = Locator::None;
        self.cue.iter_mut().for_each(|c| *c = 0.0);
        self.cue_head = 0;
        self.noise_state = Vector::zeros();
        self.clear_pass_statistics();
    }

    fn clear_pass_statistics(&mut self) {
        self.bin_time.iter_mut().for_each(|v| *v = 0.0);
        self.bin_distance.iter_mut().for_each(|v| *v = 0.0);
        self.fit = [0.0; 5];
    }

    /// The hand force on a device at `x` moving at `v` whose motors push with
    /// `device_force`, for the tick that starts now, N. Advances the operator's state by one
    /// tick.
    pub fn force(&mut self, path: &Path, x: &Point, v: &Vector, device_force: &Vector) -> Vector {
        let projection = self.tracker.update(path, x);
        let hand_tangent = path.tangent_at(&projection);
        self.force_at(path, x, v, device_force, projection.s, hand_tangent)
    }

    /// [`Operator::force`] with the hand's place on the path taken from another tracker's
    /// update of the same `x` on the same path, when the operator's own tracker was in step
    /// with it beforehand: the result is exactly `force`'s, without a second search. Falls
    /// back to `force` when the trackers are not in step.
    pub fn force_tracked(
        &mut self,
        path: &Path,
        (x, v, device_force): (&Point, &Vector, &Vector),
        tracked: &Tracked<'_>,
    ) -> Vector {
        if !self.tracker.in_step_with(tracked.before) {
            return self.force(path, x, v, device_force);
        }
        self.tracker.follow(tracked.before, tracked.after);
        self.force_at(path, x, v, device_force, tracked.s, tracked.tangent)
    }

    /// One tick with the hand at arclength `s` (wrapped), tangent `hand_tangent` there.
    fn force_at(
        &mut self,
        path: &Path,
        x: &Point,
        v: &Vector,
        device_force: &Vector,
        s: f64,
        hand_tangent: Unit<Vector>,
    ) -> Vector {
        let dt = self.dt;
        let p = &self.params;
        let l = self.path_length;

        // Where the hand is on the path, unwrapped across a closed path's seam.
        let mut ds = s - self.last_s;
        if self.closed {
            ds = vguide_core::lap::unwrap_step(ds, l);
        }
        self.last_s = s;
        self.progress += ds;
        let v_t = v.dot(hand_tangent.as_ref());

        // Pass statistics: time and distance per bin. What the hand does now answers a cue
        // felt `τ_d` ago, so it is credited to where that cue was felt (feedback-error
        // learning): next time the correction comes early enough.
        let bin = self.bin(s - v_t.max(0.0) * p.reaction_delay);
        self.bin_time[bin] += dt;
        self.bin_distance[bin] += ds.max(0.0);

        // The intent: believed speed, less the delayed cue, re-anchored to the hand.
        let s_start = self.start_offset();
        let intent_s = s_start + self.intent;
        let delayed_cue = self.cue[self.cue_head];
        let at_end = !self.closed && intent_s >= l;
        let v_int = if at_end {
            0.0
        } else {
            (self.believed[self.bin(intent_s)] - p.cue_compliance * delayed_cue).max(0.0)
        };
        self.intent += dt * (v_int - (self.intent - self.progress) / p.reanchor_time);
        if !self.closed {
            self.intent = self.intent.min(l - s_start);
        }
        let s_e = s_start + self.intent;
        let tremor = self.tremor_direction.as_ref() * (p.tremor_amplitude * self.tremor.next());
        let (on_path, tangent_e, anchor) = path.point_and_tangent_from(s_e, self.intent_anchor);
        self.intent_anchor = anchor;
        let x_e = on_path + tremor;
        let v_e = tangent_e.as_ref() * v_int;
        // Feedforward: the hand pre-compensates the resistance it expects at the intended
        // speed (an internal model of the load), so only the unexpected part stretches it.
        let (r0, b_hat) = self.expected_load;
        // It goes with the intended motion and stops when the operator means to stop.
        let feedforward = if v_int > 0.0 {
            tangent_e.as_ref() * (r0 + b_hat * v_int)
        } else {
            Vector::zeros()
        };
        let voluntary = (x_e - x) * p.hand_stiffness + (v_e - v) * p.hand_damping + feedforward;

        // Signal-dependent noise: band-limited, standard deviation σ·|f_vol|.
        let white = standard_normals(&mut self.rng) * self.noise_scale;
        self.noise_state += (white - self.noise_state) * self.noise_alpha;
        let noise = self.noise_state * (p.motor_noise * voluntary.norm());

        // The cue the operator will respond to `τ_d` from now: the device's resistance along
        // the path beyond what it expects at this speed.
        let resistance = -device_force.dot(hand_tangent.as_ref());
        self.cue[self.cue_head] = resistance - r0 - b_hat * v_t;
        // The ring's next slot, without an integer division.
        self.cue_head = if self.cue_head + 1 == self.cue.len() {
            0
        } else {
            self.cue_head + 1
        };
        for (acc, x) in self
            .fit
            .iter_mut()
            .zip([1.0, v_t, resistance, v_t * v_t, v_t * resistance])
        {
            *acc += x;
        }
        voluntary + noise
    }

    /// Arclength where the current pass started.
    fn start_offset(&self) -> f64 {
        self.last_s - self.progress
    }

    /// Ends a pass (on a closed path: a lap) and learns from it as `lesson` says. The hand
    /// keeps going; the pass statistics start afresh.
    pub fn end_pass(&mut self, lesson: PassLesson<'_>) {
        let eta = self.params.learning_rate;
        match lesson {
            PassLesson::Nothing => {}
            PassLesson::Familiarise => {
                let [n, sv, sr, svv, svr] = self.fit;
                if n > 0.0 {
                    let var = svv / n - (sv / n).powi(2);
                    let b = if var > 1e-12 {
                        (svr / n - sv * sr / (n * n)) / var
                    } else {
                        0.0
                    };
                    self.expected_load = (sr / n - b * sv / n, b);
                }
            }
            PassLesson::FeltSpeed => {
                for i in 0..self.believed.len() {
                    if self.bin_time[i] > 0.0 && self.bin_distance[i] > 0.0 {
                        let felt = self.bin_distance[i] / self.bin_time[i];
                        self.believed[i] += eta * (felt - self.believed[i]);
                    }
                }
            }
            PassLesson::Shown(target) => {
                for i in 0..self.believed.len() {
                    if self.bin_time[i] > 0.0 {
                        let shown = target.at((i as f64 + 0.5) * self.bin_length);
                        self.believed[i] += eta * (shown - self.believed[i]);
                    }
                }
            }
        }
        self.clear_pass_statistics();
    }
}

#[cfg(test)]
mod tests {
    use super::bin_index;

    #[test]
    fn bin_index_matches_the_usize_conversion() {
        let specials = [
            f64::NAN,
            -f64::NAN,
            f64::NEG_INFINITY,
            -1.5,
            -0.0,
            0.0,
            f64::MIN_POSITIVE,
            0.999_999,
            1.0,
            41.5,
            99_999.0,
            99_999.999,
            100_000.0,
            4_294_967_295.0,
            4_294_967_296.5,
            1e300,
            f64::INFINITY,
        ];
        for bins in [1, 2, 37, 100_000] {
            for q in specials {
                assert_eq!(
                    bin_index(q, bins),
                    (q as usize).min(bins - 1),
                    "q = {q}, {bins} bins"
                );
            }
        }
    }
}
