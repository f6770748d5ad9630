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
