//! Closed-form references for the 1-DOF systems of method §6, used to check the simulation
//! and to overlay on the reproduced figures. Nothing here runs the servo tick.

use vguide_core::fixture::{Coupling, PassiveParams};

/// A linear 1-DOF proxy–master system
/// `ẋ_p = a (x_m − x_p) + c v_d`, `m ẍ_m = k_r (x_p − x_m) + f_h − b_m ẋ_m`,
/// which is the active fixture with speed guidance (and the passive fixture linearised
/// with its gain frozen).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearProxySystem {
    /// Master mass, kg.
    pub mass: f64,
    /// Master viscous damping, N·s/m.
    pub master_damping: f64,
    /// Coupling stiffness `k_r`, N/m.
    pub stiffness: f64,
    /// Proxy rate `a`, 1/s.
    pub a: f64,
    /// Desired-speed gain `c`.
    pub c: f64,
}

impl LinearProxySystem {
    /// The active fixture with speed guidance: `a = k_s k_r / (1 + k_s (b + k_pf))`,
    /// `c = k_s k_pf / (1 + k_s (b + k_pf))`.
    pub fn active(mass: f64, master_damping: f64, coupling: &Coupling, k_pf: f64) -> Self {
        let den = 1.0 + coupling.admittance * (coupling.damping + k_pf);
        Self {
            mass,
            master_damping,
            stiffness: coupling.stiffness,
            a: coupling.admittance * coupling.stiffness / den,
            c: coupling.admittance * k_pf / den,
        }
    }

    /// The passive fixture with its speed gain frozen at `k_delta`, moving forward:
    /// `a = k_r g / (1 + g b)` with `g = k_s k_δ`, `c = 0`.
    pub fn passive_frozen(
        mass: f64,
        master_damping: f64,
        coupling: &Coupling,
        k_delta: f64,
    ) -> Self {
        let g = coupling.admittance * k_delta;
        Self {
            mass,
            master_damping,
            stiffness: coupling.stiffness,
            a: coupling.stiffness * g / (1.0 + g * coupling.damping),
            c: 0.0,
        }
    }

    /// The passive fixture linearised at its forward fixed point `v_ss` under the hand
    /// force `f_h`, with the speed gain's dependence on the proxy speed included. With
    /// `G(v) = g/(1 + g b)`, `g = k_s k_δ(v)` and the spring force `f = f_h − b_m v_ss`,
    /// the proxy law `v_p = G(v_p) f` gives `∂v_p/∂f = G / (1 − f G'(v_ss))`, so
    /// `a = k_r G / (1 − f G')`. `G'` is taken by a central difference of
    /// [`PassiveParams::speed_gain`] (zero where `k_δ` sits on a clamp). Freezing `k_δ`
    /// instead (`passive_frozen`) drops the `f G'` term: with `k_δ = e^{−v}` it makes the
    /// loop look overdamped (ζ ≈ 1.06 at Table I) when it is slightly underdamped (≈ 0.89).
    pub fn passive_linearised(
        mass: f64,
        master_damping: f64,
        coupling: &Coupling,
        params: &PassiveParams,
        (hand_force, desired_speed, v_ss): (f64, f64, f64),
    ) -> Self {
        let big_g = |v: f64| {
            let g = coupling.admittance * params.speed_gain(desired_speed, v);
            g / (1.0 + g * coupling.damping)
        };
        let h = 1e-6 * v_ss.abs().max(1e-3);
        let slope = (big_g(v_ss + h) - big_g(v_ss - h)) / (2.0 * h);
        let f = hand_force - master_damping * v_ss;
        Self {
            mass,
            master_damping,
            stiffness: coupling.stiffness,
            a: coupling.stiffness * big_g(v_ss) / (1.0 - f * slope),
            c: 0.0,
        }
    }

    /// Natural frequency `ω_n = √(k_r/m)`, rad/s.
    pub fn natural_frequency(&self) -> f64 {
        (self.stiffness / self.mass).sqrt()
    }

    /// Damping ratio `ζ = a / (2 ω_n)` of `G(s) = (s + a)/(m s² + m a s + k_r)` (no master
    /// damping).
    pub fn damping_ratio(&self) -> f64 {
        self.a / (2.0 * self.natural_frequency())
    }

    /// Steady master speed for a constant hand force and desired speed, m/s.
    pub fn steady_speed(&self, hand_force: f64, desired_speed: f64) -> f64 {
        // 0 = −k_r e + f_h − b_m v and v = a e + c v_d.
        (self.a * hand_force / self.stiffness + self.c * desired_speed)
            / (1.0 + self.a * self.master_damping / self.stiffness)
    }

    /// Master velocity at time `t` after the hand force and desired speed step on, from
    /// rest with the proxy at the master. Exact: the state `[e = x_m − x_p, v]` obeys
    /// `ẏ = A y + u`, so `y(t) = y_ss + e^{At}(y₀ − y_ss)`.
    pub fn step_velocity(&self, hand_force: f64, desired_speed: f64, t: f64) -> f64 {
        let (m, k, a) = (self.mass, self.stiffness, self.a);
        let matrix = [[-a, 1.0], [-k / m, -self.master_damping / m]];
        let v_ss = self.steady_speed(hand_force, desired_speed);
        let e_ss = (hand_force - self.master_damping * v_ss) / k;
        let y0 = [-e_ss, -v_ss];
        let phi = expm2(matrix, t);
        v_ss + phi[1][0] * y0[0] + phi[1][1] * y0[1]
    }
}

/// `e^{At}` for a real 2×2 matrix, in closed form:
/// `e^{τt/2} [ch(μt) I + sh(μt)/μ (A − τ/2 I)]`, `μ² = τ²/4 − det A`, with the trigonometric
/// form for complex `μ`.
pub fn expm2(a: [[f64; 2]; 2], t: f64) -> [[f64; 2]; 2] {
    let half_trace = 0.5 * (a[0][0] + a[1][1]);
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let mu2 = half_trace * half_trace - det;
    let (ch, sh_over_mu) = if mu2.abs() < 1e-12 * (half_trace * half_trace + det.abs()).max(1e-300)
    {
        (1.0, t)
    } else if mu2 > 0.0 {
        let mu = mu2.sqrt();
        ((mu * t).cosh(), (mu * t).sinh() / mu)
    } else {
        let w = (-mu2).sqrt();
        ((w * t).cos(), (w * t).sin() / w)
    };
    let scale = (half_trace * t).exp();
    let n = [
        [a[0][0] - half_trace, a[0][1]],
        [a[1][0], a[1][1] - half_trace],
    ];
    [
        [
            scale * (ch + sh_over_mu * n[0][0]),
            scale * sh_over_mu * n[0][1],
        ],
        [
            scale * sh_over_mu * n[1][0],
            scale * (ch + sh_over_mu * n[1][1]),
        ],
    ]
}

/// Steady speed of the 1-DOF passive fixture under a constant hand force `f_h` along
/// (`f_h > 0`) or against (`f_h < 0`) the preferred direction, on a master with viscous
/// damping `b_m`. Solves `v = g(v) f / (1 + g(v) b)` with `g = k_s k_δ(v)` (times `k_τ`
/// backwards) and `f = f_h − b_m v` by bisection. Returns the signed speed.
pub fn passive_steady_speed(
    coupling: &Coupling,
    params: &PassiveParams,
    hand_force: f64,
    desired_speed: f64,
    master_damping: f64,
) -> f64 {
    let sign = hand_force.signum();
    let f_h = hand_force.abs();
    let residual = |v: f64| {
        let k_delta = params.speed_gain(desired_speed, v);
        let mut g = coupling.admittance * k_delta;
        if sign < 0.0 {
            g *= params.k_tau;
        }
        g * (f_h - master_damping * v) / (1.0 + g * coupling.damping) - v
    };
    // residual(0) >= 0 and residual(v) < 0 for v beyond the undamped free speed.
    let (mut lo, mut hi) = (
        0.0,
        f_h * coupling.admittance * params.k_delta_max.max(params.k_v) + 1e-12,
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    sign * 0.5 * (lo + hi)
}
