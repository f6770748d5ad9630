//! Is the configured sampled loop stable? The exact one-tick map of device, coupling,
//! proxy and fixture, linear along each axis of the fixture's frame, with the force held
//! over the tick and one tick of measurement delay (a real device's position is a tick
//! old by the time its force acts), at the fixture's worst-case gains.
//!
//! Per axis, with `T` the period, `m` and `b_m` the device's mass and damping, `k_r` and
//! `b_c` the coupling, `a` the proxy's admittance on that axis (m/(N·s)) and the state
//! `z = [v_m, x_p − x_m, x_m − x_m⁻, v_m⁻]` (`⁻`: one tick earlier):
//!
//! - the controller sees `x̃ = x_m⁻`, `ṽ = v_m⁻`, so the stretch it sees is
//!   `ẽ = x̃ − x_p = −(z₁ + z₂)`;
//! - the semi-implicit proxy step moves `x_p` by `c ẽ`, `c = T k_r a / (1 + T k_r a)`;
//! - the force held over the tick is `f = k_r (c − 1) ẽ + b_c (c ẽ / T − ṽ)`;
//! - the device moves exactly under the held force: `v_m⁺ = r v_m + s f`,
//!   `Δx = p v_m + q f` (the mass–damper's zero-order-hold solution).
//!
//! The velocity-feedback baseline (impedance) has `f = −k_pf ṽ` and no proxy. A pure
//! translation of everything is a rest state, so it is left out of `z`; the map's
//! spectral radius is then below 1 exactly when small motions die out, 1 for a free mass
//! that keeps its speed, and above 1 when the loop feeds energy in.

pub mod teleop;

use nalgebra::Matrix4;

use crate::fixture::{Coupling, Fixture};

/// The device and the sampling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledDevice {
    /// Device mass, kg.
    pub mass_kg: f64,
    /// Device viscous damping, N·s/m.
    pub damping_n_s_per_m: f64,
    /// Servo period, s.
    pub period_s: f64,
    /// Ticks between reading the device and the force acting (0 or 1).
    pub delay_ticks: u32,
}

/// What closes the loop on one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AxisFeedback {
    /// Nothing: the device alone.
    Open,
    /// The proxy with admittance `a` (m/(N·s)) behind a coupling spring and damper.
    Proxy {
        /// The proxy's admittance on this axis, m/(N·s).
        admittance: f64,
        /// `k_r`, N/m.
        stiffness: f64,
        /// `b_c`, N·s/m.
        coupling_damping: f64,
    },
    /// Force from the measured velocity: `f = −k ṽ` (the impedance baseline's `k_pf`).
    Velocity {
        /// `k`, N·s/m.
        gain: f64,
    },
}

impl SampledDevice {
    /// `(r, s, p, q)`: `v⁺ = r v + s f`, `Δx = p v + q f` over one period.
    fn hold(&self) -> (f64, f64, f64, f64) {
        let (m, b, t) = (self.mass_kg, self.damping_n_s_per_m, self.period_s);
        let beta_t = b / m * t;
        if beta_t < 1e-9 {
            return (1.0, t / m, t, t * t / (2.0 * m));
        }
        let decay = (-beta_t).exp();
        let reach = -(-beta_t).exp_m1() * m / b; // (1 − e^{−βT}) / β
        (decay, (1.0 - decay) / b, reach, (t - reach) / b)
    }

    /// The one-tick map of `z` for `feedback`.
    pub fn one_tick_map(&self, feedback: AxisFeedback) -> Matrix4<f64> {
        let (r, s, p, q) = self.hold();
        let t = self.period_s;
        // Rows of f, and of the seen stretch ẽ, as combinations of z.
        let (seen_e, seen_v) = if self.delay_ticks == 0 {
            ([0.0, -1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
        } else {
            ([0.0, -1.0, -1.0, 0.0], [0.0, 0.0, 0.0, 1.0])
        };
        let (force, proxy_step) = match feedback {
            AxisFeedback::Open => ([0.0; 4], [0.0; 4]),
            AxisFeedback::Velocity { gain } => (seen_v.map(|c| -gain * c), [0.0; 4]),
            AxisFeedback::Proxy {
                admittance,
                stiffness,
                coupling_damping,
            } => {
                let a = t * stiffness * admittance;
                let c = a / (1.0 + a);
                // k_r (c − 1) written as −k_r / (1 + a): exact for any stiffness.
                let on_e = -stiffness / (1.0 + a) + coupling_damping * c / t;
                let f = [0, 1, 2, 3].map(|i| on_e * seen_e[i] - coupling_damping * seen_v[i]);
                (f, seen_e.map(|e| c * e))
            }
        };
        let unit = |i: usize| [0, 1, 2, 3].map(|j| f64::from(u8::from(i == j)));
        let v_row = [0, 1, 2, 3].map(|j| r * unit(0)[j] + s * force[j]);
        let dx_row = [0, 1, 2, 3].map(|j| p * unit(0)[j] + q * force[j]);
        // The stretch: the proxy's step less the device's.
        let e_row = [0, 1, 2, 3].map(|j| unit(1)[j] + proxy_step[j] - dx_row[j]);
        let e_row = if matches!(feedback, AxisFeedback::Proxy { .. }) {
            e_row
        } else {
            [0.0; 4]
        };
        Matrix4::from_rows(&[v_row.into(), e_row.into(), dx_row.into(), unit(0).into()])
    }

    /// The spectral radius of the one-tick map; infinite where the map is not finite or
    /// its eigenvalues do not converge (the check then refuses, never hangs).
    pub fn spectral_radius(&self, feedback: AxisFeedback) -> f64 {
        let map = self.one_tick_map(feedback);
        if !map.iter().all(|v| v.is_finite()) {
            return f64::INFINITY;
        }
        match nalgebra::linalg::Schur::try_new(map, f64::EPSILON, 10_000) {
            Some(schur) => schur.complex_eigenvalues().iter().map(|l| l.norm()).fold(
                0.0,
                // NaN counts as unbounded (f64::max would drop it).
                |a, n| if n.is_nan() { f64::INFINITY } else { a.max(n) },
            ),
            None => f64::INFINITY,
        }
    }
}

/// Above this, a loop is unstable (1 itself is a free mass keeping its speed).
pub const UNSTABLE_ABOVE: f64 = 1.0 + 1e-9;

/// The largest `x` in `(lo, hi]` for which `stable(x)` holds, where it holds at `lo` and
/// fails at `hi` (bisection to a relative 1e-6).
pub fn largest_stable(lo: f64, hi: f64, stable: impl Fn(f64) -> bool) -> f64 {
    let (mut lo, mut hi) = (lo, hi.min(f64::MAX));
    // 2 000 halvings take any finite interval to its last bit.
    for _ in 0..2000 {
        if (hi - lo) <= 1e-6 * hi.abs().max(1e-300) {
            break;
        }
        let mid = lo + 0.5 * (hi - lo);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The axes a fixture's gains can hold the loop in: the extremes of its admittance along
/// and across `δ_d`, or its velocity feedback. For the passive fixture with speed
/// guidance, `k_δ` ranges from its floor `k_δ,min` (reached whenever the proxy runs
/// `ln(k_v/k_δ,min)/k_sv` faster than `v_d`) to its value at rest
/// (`v̂_p = 0`: `k_v·exp(k_sv·v_d,max)`), clamped; each with and without `k_τ`. The floor
/// counts: a loop unstable there feeds the proxy's speed, which holds it at the floor
/// (measured: a config stable at `k_v` and unstable at its floor ran away to 10¹⁵ J).
pub fn worst_case_axes(
    fixture: &Fixture,
    coupling: &Coupling,
    max_desired_speed: f64,
) -> [AxisFeedback; 4] {
    let (k_s, b) = (coupling.admittance, coupling.damping);
    let proxy = |g: f64| AxisFeedback::Proxy {
        admittance: g / (1.0 + g * b),
        stiffness: coupling.stiffness,
        coupling_damping: coupling.coupling_damping,
    };
    match fixture {
        Fixture::None => [AxisFeedback::Open; 4],
        Fixture::Impedance(p) if p.speed_guidance => [AxisFeedback::Velocity { gain: p.k_pf }; 4],
        Fixture::Impedance(_) => [AxisFeedback::Open; 4],
        Fixture::Free => [proxy(k_s); 4],
        Fixture::Active(p) if p.speed_guidance => {
            // Along δ_d the speed loop adds k_pf to the proxy's damping.
            let along = AxisFeedback::Proxy {
                admittance: k_s / (1.0 + k_s * (b + p.k_pf)),
                stiffness: coupling.stiffness,
                coupling_damping: coupling.coupling_damping,
            };
            [along, proxy(k_s), along, proxy(k_s)]
        }
        Fixture::Active(_) => [proxy(k_s); 4],
        Fixture::Passive(p) => {
            let lo = if p.speed_guidance && p.k_sv > 0.0 {
                p.k_delta_min.min(p.speed_gain(1.0, 1.0))
            } else {
                p.speed_gain(1.0, 1.0)
            };
            let hi = p.speed_gain(max_desired_speed.max(0.0), 0.0);
            [
                proxy(k_s * lo),
                proxy(k_s * hi),
                proxy(k_s * lo * p.k_tau),
                proxy(k_s * hi * p.k_tau),
            ]
        }
    }
}

/// The largest spectral radius over a fixture's worst-case axes, and the axis.
pub fn worst_radius(
    device: &SampledDevice,
    fixture: &Fixture,
    coupling: &Coupling,
    max_desired_speed: f64,
) -> (f64, AxisFeedback) {
    worst_case_axes(fixture, coupling, max_desired_speed)
        .into_iter()
        .map(|axis| (device.spectral_radius(axis), axis))
        .fold(
            (0.0, AxisFeedback::Open),
            |a, b| if b.0 > a.0 { b } else { a },
        )
}

/// What the check found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Assessment {
    /// Stable with room: the destabilising gain may grow by a quarter and more.
    Stable {
        /// The worst spectral radius.
        radius: f64,
    },
    /// Stable, but within a quarter of the limit.
    NearLimit {
        /// The worst spectral radius.
        radius: f64,
        /// The gain's limit, in its unit (N·s/m for `k_pf`, N/m for `k_r`).
        limit: f64,
    },
    /// Unstable: small motions grow.
    Unstable {
        /// The worst spectral radius.
        radius: f64,
        /// The largest stable value of the destabilising gain (`k_pf` for the impedance
        /// baseline, `k_r` otherwise), where lowering it helps.
        gain_limit: Option<f64>,
        /// The longest stable period, s, where shortening it helps.
        period_limit: Option<f64>,
        /// The passive fixture's `k_δ` floor above which the loop is stable, where the
        /// floor is what makes it unstable and raising it (up to `k_v`) helps.
        floor_limit: Option<f64>,
    },
}

/// Which gain the check varies: `k_pf` for velocity feedback, `k_r` for the proxy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Knob {
    /// The impedance baseline's `k_pf`.
    VelocityGain,
    /// The coupling stiffness `k_r`.
    CouplingStiffness,
}

/// The gain the check varies for this fixture, and its present value.
pub fn knob(fixture: &Fixture, coupling: &Coupling) -> (Knob, f64) {
    match fixture {
        Fixture::Impedance(p) => (Knob::VelocityGain, p.k_pf),
        _ => (Knob::CouplingStiffness, coupling.stiffness),
    }
}

fn with_knob(fixture: &Fixture, coupling: &Coupling, value: f64) -> (Fixture, Coupling) {
    match fixture {
        Fixture::Impedance(p) => {
            let mut p = *p;
            p.k_pf = value;
            (Fixture::Impedance(p), *coupling)
        }
        _ => {
            let mut c = *coupling;
            c.stiffness = value;
            (*fixture, c)
        }
    }
}

/// Checks the loop of `fixture` and `coupling` on `device`, for desired speeds up to
/// `max_desired_speed`.
pub fn assess(
    device: &SampledDevice,
    fixture: &Fixture,
    coupling: &Coupling,
    max_desired_speed: f64,
) -> Assessment {
    let radius_at = |d: &SampledDevice, value: f64| {
        let (f, c) = with_knob(fixture, coupling, value);
        worst_radius(d, &f, &c, max_desired_speed).0
    };
    let (_, value) = knob(fixture, coupling);
    let radius = radius_at(device, value);
    if radius <= UNSTABLE_ABOVE {
        if value > 0.0 && radius_at(device, 1.25 * value) > UNSTABLE_ABOVE {
            let limit = largest_stable(value, 1.25 * value, |v| {
                radius_at(device, v) <= UNSTABLE_ABOVE
            });
            return Assessment::NearLimit { radius, limit };
        }
        return Assessment::Stable { radius };
    }
    let gain_limit = (radius_at(device, 0.0) <= UNSTABLE_ABOVE)
        .then(|| largest_stable(0.0, value, |v| radius_at(device, v) <= UNSTABLE_ABOVE));
    let at_period = |t: f64| SampledDevice {
        period_s: t,
        ..*device
    };
    let tiny = device.period_s * 1e-6;
    let period_limit = (radius_at(&at_period(tiny), value) <= UNSTABLE_ABOVE).then(|| {
        largest_stable(tiny, device.period_s, |t| {
            radius_at(&at_period(t), value) <= UNSTABLE_ABOVE
        })
    });
    Assessment::Unstable {
        radius,
        gain_limit,
        period_limit,
        floor_limit: floor_limit(device, fixture, coupling, max_desired_speed),
    }
}

/// The passive fixture's `k_δ,min` above which the loop is stable, where there is one
/// between the present floor and `k_v`.
fn floor_limit(
    device: &SampledDevice,
    fixture: &Fixture,
    coupling: &Coupling,
    max_desired_speed: f64,
) -> Option<f64> {
    let Fixture::Passive(p) = fixture else {
        return None;
    };
    let stable_with = |floor: f64| {
        let f = Fixture::Passive(crate::fixture::PassiveParams {
            k_delta_min: floor,
            ..*p
        });
        worst_radius(device, &f, coupling, max_desired_speed).0 <= UNSTABLE_ABOVE
    };
    let top = p.k_v.min(p.k_delta_max);
    (top > p.k_delta_min && !stable_with(p.k_delta_min) && stable_with(top))
        .then(|| largest_stable(p.k_delta_min, top, |f| !stable_with(f)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table_i(delay_ticks: u32) -> SampledDevice {
        SampledDevice {
            mass_kg: 0.06,
            damping_n_s_per_m: 0.0,
            period_s: 1e-3,
            delay_ticks,
        }
    }

    #[test]
    fn velocity_feedback_meets_the_known_limits() {
        // Without delay: |1 − kT/m| < 1, so k < 2m/T = 120 N·s/m.
        let d = table_i(0);
        assert!(d.spectral_radius(AxisFeedback::Velocity { gain: 119.0 }) < 1.0);
        assert!(d.spectral_radius(AxisFeedback::Velocity { gain: 121.0 }) > 1.0);
        // With one tick of delay: λ² − λ + kT/m = 0, so k < m/T = 60 N·s/m.
        let d = table_i(1);
        let limit = largest_stable(0.0, 1000.0, |k| {
            d.spectral_radius(AxisFeedback::Velocity { gain: k }) <= UNSTABLE_ABOVE
        });
        assert!((limit - 60.0).abs() < 1e-3, "{limit}");
    }

    #[test]
    fn a_free_mass_is_marginal_and_damping_makes_it_stable() {
        assert!((table_i(1).spectral_radius(AxisFeedback::Open) - 1.0).abs() < 1e-12);
        let damped = SampledDevice {
            damping_n_s_per_m: 0.5,
            ..table_i(1)
        };
        let r = damped.spectral_radius(AxisFeedback::Open);
        assert!((r - (-0.5f64 / 0.06 * 1e-3).exp()).abs() < 1e-12, "{r}");
    }

    #[test]
    fn the_passive_fixture_at_table_i_gains_passes_with_stiff_couplings() {
        // With a k_δ floor of 0.01 it fails at 1 kHz: across the path k_s k_δ,min k_τ =
        // 0.0025 m/(N·s) is below the held spring's break-even T/(2m) = 0.0083 on 60 g.
        // The floor that fixes it lies between 0.1 (radius 1.00002) and 0.12 (0.9995).
        use crate::fixture::{Coupling, Fixture, PassiveParams};
        let fixture = Fixture::Passive(PassiveParams::TABLE_I);
        {
            let low = PassiveParams {
                k_delta_min: 0.01,
                ..PassiveParams::TABLE_I
            };
            let coupling = Coupling::TABLE_I;
            let a = assess(&table_i(1), &Fixture::Passive(low), &coupling, 0.1);
            let Assessment::Unstable {
                floor_limit: Some(floor),
                ..
            } = a
            else {
                panic!("{a:?}")
            };
            assert!(floor > 0.1 && floor < 0.12, "{floor}");
            let raised = PassiveParams {
                k_delta_min: floor * 1.01,
                ..low
            };
            assert!(!matches!(
                assess(&table_i(1), &Fixture::Passive(raised), &coupling, 0.1),
                Assessment::Unstable { .. }
            ));
        }
        for (k_r, t) in [(200.0, 1e-3), (2e5, 1e-3), (2e4, 1e-4)] {
            let coupling = Coupling {
                stiffness: k_r,
                damping: 0.35,
                admittance: 1.0,
                coupling_damping: 0.0,
            };
            let d = SampledDevice {
                period_s: t,
                ..table_i(1)
            };
            let a = assess(&d, &fixture, &coupling, 0.1);
            assert!(
                matches!(a, Assessment::Stable { .. }),
                "k_r {k_r} at {t} s: {a:?}"
            );
        }
    }

    #[test]
    fn the_radius_is_right_at_the_corners_of_the_validated_ranges() {
        // λ² − λ + kT/m = 0 with kT/m = 1e4 · 0.1 / 1e-3 = 1e6: |λ| = 1000.
        let d = SampledDevice {
            mass_kg: 1e-3,
            damping_n_s_per_m: 0.0,
            period_s: 0.1,
            delay_ticks: 1,
        };
        let r = d.spectral_radius(AxisFeedback::Velocity { gain: 1e4 });
        assert!((r - 1000.0).abs() < 1e-6 * 1000.0, "{r}");
        let stiff = AxisFeedback::Proxy {
            admittance: 1e4,
            stiffness: 1e7,
            coupling_damping: 1e3,
        };
        assert!(d.spectral_radius(stiff).is_finite());
    }
}
