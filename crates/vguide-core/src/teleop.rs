//! Teleoperation through the proxy: a slave device follows the proxy (not the hand) through
//! a second virtual spring, with motion scaling, force scaling and a tremor filter on the
//! way from proxy to slave.
//!
//! ```text
//! x_sd = o_s + scale · (LPF(x_p) − o_p)            slave set-point (o: the two origins)
//! f_s  = K_s (x_sd − x_s) + B_s (ẋ_sd − ẋ_s)       the second spring, on the slave
//! f_p  = force_scale · f_env                       the environment's force on the slave,
//!                                                  reflected onto the proxy
//! ```
//!
//! The proxy update takes `f_p` as one more force beside the coupling spring's, so the
//! guidance field, the fixtures and the semi-implicit solve are unchanged. In free motion
//! nothing is reflected and the user feels the fixture alone; in contact the user feels
//! `force_scale` times the contact force (in the steady state the spring's force equals
//! it). What is reflected is the environment's force, not the spring's: the spring also
//! carries the slave arm's own damping and inertia, and fed back through the tremor
//! filter's delay into the proxy's admittance that is a delayed viscous drag of loop gain
//! `k_s · force_scale · (b_arm + B_s)`, 7 in the first test, which diverged.
//!
//! The low-pass `LPF` is a fourth-order Butterworth (two biquads, bilinear transform,
//! coefficients fixed at construction). At 10 Hz with a 4 Hz cutoff it passes
//! `1/sqrt(1 + (10/4)^8)`, −31.8 dB; slow motion arrives late by its group delay at DC,
//! `2.6131 / (2π f_c)`: 104 ms at 4 Hz. In contact that delay sits inside the force loop:
//! keep the filter off, or `force_scale` small, for stiff contact.

use crate::error::{CoreError, CoreResult, non_negative, positive};
use crate::path::{Point, Vector};

/// The quality factors of a fourth-order Butterworth's two sections.
const BUTTERWORTH_Q: [f64; 2] = [0.541_196_100_146_197, 1.306_562_964_876_376_6];

/// One second-order low-pass section, direct form II transposed, per axis.
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    z: [Vector; 2],
}

impl Biquad {
    /// The bilinear-transform low-pass at `cutoff_hz` (pre-warped) with quality `q`.
    fn low_pass(cutoff_hz: f64, q: f64, dt_s: f64) -> Self {
        let k = (std::f64::consts::PI * cutoff_hz * dt_s).tan();
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
            z: [Vector::zeros(); 2],
        }
    }

    /// Holds the section at the steady state of input `x` (unity DC gain).
    fn settle(&mut self, x: &Vector) {
        self.z[1] = x * (self.b[2] - self.a[1]);
        self.z[0] = x * (self.b[1] - self.a[0]) + self.z[1];
    }

    fn step(&mut self, x: &Vector) -> Vector {
        let y = x * self.b[0] + self.z[0];
        self.z[0] = x * self.b[1] - y * self.a[0] + self.z[1];
        self.z[1] = x * self.b[2] - y * self.a[1];
        y
    }
}

/// The tremor filter on the path from proxy to slave: a fourth-order Butterworth low-pass
/// per axis, or nothing at a cutoff of 0.
#[derive(Debug, Clone, Copy)]
pub struct TremorFilter {
    sections: Option<[Biquad; 2]>,
    cutoff_hz: f64,
    settled: bool,
}

impl TremorFilter {
    /// A filter at `cutoff_hz` (0: off) for a servo period `dt_s`. The cutoff must lie
    /// below the Nyquist frequency, `1 / (2 dt)`.
    pub fn new(cutoff_hz: f64, dt_s: f64) -> CoreResult<Self> {
        non_negative("tremor_filter_hz", cutoff_hz)?;
        positive("dt", dt_s)?;
        if cutoff_hz >= 0.5 / dt_s {
            return Err(CoreError::OutOfRange {
                name: "tremor_filter_hz",
                value: cutoff_hz,
                range: "below the Nyquist frequency 1/(2 dt)",
            });
        }
        let sections =
            (cutoff_hz > 0.0).then(|| BUTTERWORTH_Q.map(|q| Biquad::low_pass(cutoff_hz, q, dt_s)));
        Ok(Self {
            sections,
            cutoff_hz,
            settled: false,
        })
    }

    /// The delay with which slow motion comes through: the group delay at DC,
    /// `(1/Q₁ + 1/Q₂) / (2π f_c)`, s (0 when off).
    pub fn lag_s(&self) -> f64 {
        if self.sections.is_none() {
            return 0.0;
        }
        BUTTERWORTH_Q.iter().map(|q| 1.0 / q).sum::<f64>()
            / (std::f64::consts::TAU * self.cutoff_hz)
    }

    /// The filtered value of `x`; the first call holds the filter at `x` (no start-up
    /// transient).
    pub fn step(&mut self, x: &Vector) -> Vector {
        let Some(sections) = self.sections.as_mut() else {
            return *x;
        };
        if !self.settled {
            for s in sections.iter_mut() {
                s.settle(x);
            }
            self.settled = true;
        }
        let y = sections[0].step(x);
        sections[1].step(&y)
    }
}

/// The second spring and the scalings between proxy and slave, checked once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlaveGains {
    /// Slave displacement per proxy displacement (0.2: a 5:1 reduction).
    pub scale: f64,
    /// The share of the environment's force on the slave reflected onto the proxy.
    pub force_scale: f64,
    /// Stiffness of the second spring `K_s`, N/m.
    pub stiffness: f64,
    /// Damping of the second spring `B_s`, N·s/m.
    pub damping: f64,
}

impl SlaveGains {
    /// Checks `scale > 0`, `force_scale >= 0`, `stiffness > 0`, `damping >= 0`.
    pub fn validate(&self) -> CoreResult<()> {
        positive("slave.scale", self.scale)?;
        non_negative("slave.force_scale", self.force_scale)?;
        positive("slave.stiffness", self.stiffness)?;
        non_negative("slave.damping", self.damping)?;
        Ok(())
    }
}

/// The coupling of a slave to the proxy: set-points from the filtered proxy, the second
/// spring's force on the slave, and the environment's force reflected onto the proxy.
#[derive(Debug, Clone, Copy)]
pub struct SlaveCoupling {
    gains: SlaveGains,
    filter: TremorFilter,
    /// `(o_p, o_s)`: the proxy and slave positions when the coupling engaged.
    origins: Option<(Point, Point)>,
    last_setpoint: Option<Point>,
}

/// What the coupling asks of the slave in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlaveCommand {
    /// The slave's set-point, m.
    pub setpoint: Point,
    /// Its velocity, m/s.
    pub setpoint_velocity: Vector,
    /// The second spring's force on the slave, N.
    pub force: Vector,
}

impl SlaveCoupling {
    /// A coupling with `gains`, filtering at `tremor_filter_hz` (0: off) for period `dt_s`.
    pub fn new(gains: SlaveGains, tremor_filter_hz: f64, dt_s: f64) -> CoreResult<Self> {
        gains.validate()?;
        Ok(Self {
            gains,
            filter: TremorFilter::new(tremor_filter_hz, dt_s)?,
            origins: None,
            last_setpoint: None,
        })
    }

    /// The gains.
    pub fn gains(&self) -> &SlaveGains {
        &self.gains
    }

    /// The tremor filter's lag for slow motion, s.
    pub fn lag_s(&self) -> f64 {
        self.filter.lag_s()
    }

    /// One tick: the set-point for proxy position `x_p`, and the second spring's force for
    /// a slave at `x_s` moving at `v_s`. The first call fixes the two origins.
    pub fn step(&mut self, x_p: &Point, x_s: &Point, v_s: &Vector, dt_s: f64) -> SlaveCommand {
        let (o_p, o_s) = *self.origins.get_or_insert((*x_p, *x_s));
        let filtered = self.filter.step(&(x_p - o_p));
        let setpoint = o_s + filtered * self.gains.scale;
        let setpoint_velocity = match self.last_setpoint {
            Some(prev) if dt_s > 0.0 => (setpoint - prev) / dt_s,
            _ => Vector::zeros(),
        };
        self.last_setpoint = Some(setpoint);
        let force = (setpoint - x_s) * self.gains.stiffness
            + (setpoint_velocity - v_s) * self.gains.damping;
        SlaveCommand {
            setpoint,
            setpoint_velocity,
            force,
        }
    }

    /// The force on the proxy for an environment force `contact` on the slave, N.
    pub fn reaction(&self, contact: &Vector) -> Vector {
        contact * self.gains.force_scale
    }
}
