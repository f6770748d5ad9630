//! The stability check's one-tick map and spectral radius, against computations written
//! here from scratch: one tick stepped directly from the physics (the proxy's semi-implicit
//! step, the held force, the device integrated by RK4 in 2 000 sub-steps), and the
//! eigenvalues from the characteristic polynomial (Faddeev–LeVerrier) and its roots
//! (Durand–Kerner), over random configurations.

use nalgebra::{Matrix4, Vector4};
use proptest::prelude::*;
use vguide_core::stability::{AxisFeedback, SampledDevice};

/// One tick from the state `[x_m, v_m, x_p, x_m⁻, v_m⁻]`, stepped directly.
fn direct_tick(d: &SampledDevice, fb: AxisFeedback, s: [f64; 5]) -> [f64; 5] {
    let [x, v, xp, x_prev, v_prev] = s;
    let (x_seen, v_seen) = if d.delay_ticks == 0 {
        (x, v)
    } else {
        (x_prev, v_prev)
    };
    let t = d.period_s;
    let (force, xp_next) = match fb {
        AxisFeedback::Open => (0.0, xp),
        AxisFeedback::Velocity { gain } => (-gain * v_seen, xp),
        AxisFeedback::Proxy {
            admittance,
            stiffness,
            coupling_damping,
        } => {
            // x_p⁺ = x_p + T a k_r (x̃ − x_p⁺), solved for x_p⁺.
            let xp_next =
                (xp + t * admittance * stiffness * x_seen) / (1.0 + t * admittance * stiffness);
            let vp = (xp_next - xp) / t;
            (
                stiffness * (xp_next - x_seen) + coupling_damping * (vp - v_seen),
                xp_next,
            )
        }
    };
    let accel = |v: f64| (force - d.damping_n_s_per_m * v) / d.mass_kg;
    let n = 2000;
    let h = t / f64::from(n);
    let (mut xi, mut vi) = (x, v);
    for _ in 0..n {
        let (k1x, k1v) = (vi, accel(vi));
        let (k2x, k2v) = (vi + 0.5 * h * k1v, accel(vi + 0.5 * h * k1v));
        let (k3x, k3v) = (vi + 0.5 * h * k2v, accel(vi + 0.5 * h * k2v));
        let (k4x, k4v) = (vi + h * k3v, accel(vi + h * k3v));
        xi += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        vi += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    [xi, vi, xp_next, x, v]
}

/// `[v_m, x_p − x_m, x_m − x_m⁻, v_m⁻]` of a full state.
fn relative(s: [f64; 5]) -> Vector4<f64> {
    Vector4::new(s[1], s[2] - s[0], s[0] - s[3], s[4])
}

type C = (f64, f64);
fn mul(a: C, b: C) -> C {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}
fn div(a: C, b: C) -> C {
    let n = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / n, (a.1 * b.0 - a.0 * b.1) / n)
}

/// The eigenvalues' largest modulus: the characteristic polynomial by Faddeev–LeVerrier,
/// its roots by Durand–Kerner.
fn radius_from_polynomial(a: &Matrix4<f64>) -> f64 {
    // λ⁴ + c1 λ³ + c2 λ² + c3 λ + c4.
    let mut m = Matrix4::<f64>::zeros();
    let mut c = [1.0; 5];
    for k in 1..=4 {
        m = a * m + Matrix4::identity() * c[k - 1];
        c[k] = -(a * m).trace() / k as f64;
    }
    let p = |z: C| {
        let mut acc = (1.0, 0.0);
        for &ck in &c[1..] {
            acc = mul(acc, z);
            acc.0 += ck;
        }
        acc
    };
    let scale = 1.0 + c[1..].iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut roots: Vec<C> = (0..4)
        .map(|i| {
            let th = 0.4 + std::f64::consts::FRAC_PI_2 * f64::from(i);
            (scale * 0.9 * th.cos(), scale * 0.9 * th.sin())
        })
        .collect();
    for _ in 0..2000 {
        for i in 0..4 {
            let mut den = (1.0, 0.0);
            for j in 0..4 {
                if i != j {
                    den = mul(den, (roots[i].0 - roots[j].0, roots[i].1 - roots[j].1));
                }
            }
            let step = div(p(roots[i]), den);
            roots[i] = (roots[i].0 - step.0, roots[i].1 - step.1);
        }
    }
    roots.iter().map(|r| r.0.hypot(r.1)).fold(0.0, f64::max)
}

fn feedback() -> impl Strategy<Value = AxisFeedback> {
    prop_oneof![
        (1e-4f64..10.0, 10.0f64..1e5, 0.0f64..2.0).prop_map(|(a, k, b)| AxisFeedback::Proxy {
            admittance: a,
            stiffness: k,
            coupling_damping: b,
        }),
        (0.0f64..500.0).prop_map(|g| AxisFeedback::Velocity { gain: g }),
        Just(AxisFeedback::Open),
    ]
}

fn device() -> impl Strategy<Value = SampledDevice> {
    (0.01f64..1.0, 0.0f64..2.0, 1e-4f64..1e-2, 0u32..=1).prop_map(|(m, b, t, d)| SampledDevice {
        mass_kg: m,
        damping_n_s_per_m: b,
        period_s: t,
        delay_ticks: d,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn the_map_is_one_tick_of_the_physics(
        d in device(),
        fb in feedback(),
        s in prop::array::uniform5(-0.01f64..0.01),
    ) {
        let s = [s[0], s[1] * 10.0, s[2], s[3], s[4] * 10.0];
        let want = relative(direct_tick(&d, fb, s));
        let got = d.one_tick_map(fb) * relative(s);
        let scale = 1.0 + want.amax();
        // The proxy's stretch is not part of the state without a proxy.
        let rows: &[usize] = if matches!(fb, AxisFeedback::Proxy { .. }) { &[0, 1, 2, 3] } else { &[0, 2, 3] };
        for &i in rows {
            prop_assert!((got[i] - want[i]).abs() < 1e-9 * scale, "row {i}: {} vs {}", got[i], want[i]);
        }
    }

    #[test]
    fn the_spectral_radius_matches_the_characteristic_polynomial(d in device(), fb in feedback()) {
        let a = d.one_tick_map(fb);
        let want = radius_from_polynomial(&a);
        let got = d.spectral_radius(fb);
        prop_assert!((got - want).abs() < 1e-6 * want.max(1.0), "{got} vs {want}");
    }
}

mod teleop {
    use vguide_core::stability::SampledDevice;
    use vguide_core::stability::teleop::{ReflectionLoop, SlaveLoop};

    fn spring(k: f64, b_s: f64, arm_damping: f64) -> SlaveLoop {
        SlaveLoop {
            arm: SampledDevice {
                mass_kg: 0.2,
                damping_n_s_per_m: arm_damping,
                period_s: 1e-3,
                delay_ticks: 0,
            },
            stiffness: k,
            damping: b_s,
        }
    }

    /// The same loop by hand: on `(v, e)`, `e = x_sd − x`, the force `K e − B v` held over
    /// the tick on a mass–damper, whose exact solution is `v⁺ = r v + s f`,
    /// `Δx = p v + q f`; the larger root of the 2×2 map's characteristic polynomial.
    fn by_hand(k: f64, b_s: f64, b: f64) -> f64 {
        let (m, t) = (0.2_f64, 1e-3_f64);
        let (r, s, p, q) = if b == 0.0 {
            (1.0, t / m, t, t * t / (2.0 * m))
        } else {
            let d = (-b * t / m).exp();
            let reach = (1.0 - d) * m / b;
            (d, (1.0 - d) / b, reach, (t - reach) / b)
        };
        // v⁺ = (r − s B) v + s K e;  e⁺ = e − (p − q B) v − q K e.
        let (a11, a12, a21, a22) = (r - s * b_s, s * k, -(p - q * b_s), 1.0 - q * k);
        let (tr, det) = (a11 + a22, a11 * a22 - a12 * a21);
        let disc = tr * tr / 4.0 - det;
        if disc < 0.0 {
            det.sqrt()
        } else {
            (tr / 2.0).abs() + disc.sqrt()
        }
    }

    #[test]
    fn the_second_spring_on_the_arm_matches_the_2x2_map_worked_by_hand() {
        for (k, b_s, b) in [
            (500.0, 5.0, 2.0),
            (5e4, 0.0, 0.0),
            (2e5, 5.0, 2.0),
            (1e6, 50.0, 2.0),
            (3e6, 5.0, 0.0),
        ] {
            let got = spring(k, b_s, b).radius();
            let want = by_hand(k, b_s, b);
            assert!(
                (got - want).abs() < 1e-7,
                "K {k}, B {b_s}, b {b}: {got} vs {want}"
            );
        }
        // Undamped, the held spring feeds energy in at any stiffness (det = 1 + K T²/2m).
        assert!(!spring(5e4, 0.0, 0.0).is_stable());
        assert!(spring(500.0, 5.0, 2.0).is_stable());
        // The limit found is where the radius crosses 1.
        let limit = spring(1e7, 5.0, 2.0).stiffness_limit(1e7).unwrap();
        assert!(by_hand(limit * 0.999, 5.0, 2.0) < 1.0);
        assert!(by_hand(limit * 1.001, 5.0, 2.0) > 1.0);
    }

    /// `ẋ = −g x(t − τ)` stepped finely: whether it has grown after 40 delays.
    fn delayed_loop_grows(g: f64, tau: f64) -> bool {
        let h = tau / 200.0;
        let mut x = vec![1.0; 201];
        for _ in 0..(40 * 200) {
            let next = x[x.len() - 1] - h * g * x[x.len() - 201];
            x.push(next);
        }
        let tail = &x[x.len() - 400..];
        tail.iter().fold(0.0_f64, |a, v| a.max(v.abs())) > 1.0
    }

    #[test]
    fn the_reflection_margin_is_one_at_the_delayed_loops_limit() {
        let at = |force_scale: f64| ReflectionLoop {
            spring: 500.0,
            wall: 5000.0,
            scale: 1.0,
            force_scale,
            admittance: 0.8,
            delay_s: 0.105,
        };
        // Springs in series, times the two scales.
        let k = 500.0 * 5000.0 / 5500.0;
        assert!((at(0.5).reflected_stiffness() - 0.5 * k).abs() < 1e-9);
        let limit = at(1.0).force_scale_limit();
        assert!((at(limit).margin() - 1.0).abs() < 1e-12);
        // The margin's limit is the delay equation's: decay at 0.9 of it, growth at 1.1.
        for (share, grows) in [(0.9, false), (1.1, true)] {
            let g = 0.8 * at(share * limit).reflected_stiffness();
            assert_eq!(
                delayed_loop_grows(g, 0.105),
                grows,
                "at {share} of the limit"
            );
        }
        assert_eq!(at(0.0).force_scale_limit() * 0.0, 0.0);
        assert!(at(1.0).margin() > 0.0);
    }
}
