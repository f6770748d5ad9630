//! The passive fixture with no hand, over 10 000 random configurations that pass the
//! stability check (`vguide_core::stability::assess`), each from a random initial
//! velocity and stretch, for 1 s. Asserted:
//!
//! - the total energy `E = ½ m |v_m|² + ½ k_r |x_p − x_m|²` one second in is not above
//!   its start by more than 1e-9 J;
//! - the observer agrees with the device: the energy it says the controller delivered,
//!   `−E_obs`, is the device's kinetic-energy gain plus what its damping dissipated (that
//!   loss integrated here in closed form for each tick's held force), to 1e-9 J.
//!
//! Printed, not asserted (the closing note quotes them): the largest transient rise of
//! `E` inside the second, and the largest excess of the port's delivered energy over the
//! spring's initial store. Both come from the held force: within a tick the device moves
//! while the force stays what the spring was at the tick's start.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vguide_core::prelude::*;
use vguide_core::stability::{self, Assessment, SampledDevice};
use vguide_device::passivity::{PassivityMode, PassivityObserver};
use vguide_sim::Scenario;
use vguide_sim::device::{DeviceParams, SimDevice};
use vguide_sim::input::HandInput;

/// Uniform draws in `[lo, hi)` from a seeded stream.
struct Draw(ChaCha8Rng);
impl Draw {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0.random_range(lo..hi)
    }
}

#[derive(Debug, Clone, Copy)]
struct Case {
    mass: f64,
    damping: f64,
    coupling: Coupling,
    params: PassiveParams,
    desired_speed: f64,
    dt: f64,
    velocity: Vector,
    stretch: Vector,
}

fn draw(d: &mut Draw) -> Case {
    let coin = |d: &mut Draw| d.uniform(0.0, 1.0) < 0.5;
    let damping = if coin(d) { 0.0 } else { d.uniform(0.0, 1.0) };
    let coupling_damping = if coin(d) { 0.0 } else { d.uniform(0.0, 2.0) };
    let vector =
        |d: &mut Draw, r: f64| Vector::new(d.uniform(-r, r), d.uniform(-r, r), d.uniform(-r, r));
    Case {
        mass: d.uniform(0.03, 0.5),
        damping,
        coupling: Coupling {
            stiffness: 10f64.powf(d.uniform(1.7, 4.3)),
            damping: d.uniform(0.0, 1.0),
            admittance: d.uniform(0.2, 3.0),
            coupling_damping,
        },
        params: PassiveParams {
            speed_guidance: d.uniform(0.0, 1.0) < 0.8,
            k_v: d.uniform(0.3, 3.0),
            k_sv: d.uniform(0.0, 30.0),
            k_tau: d.uniform(0.1, 1.0),
            k_delta_min: d.uniform(0.01, 0.5),
            k_delta_max: d.uniform(3.0, 10.0),
        },
        desired_speed: d.uniform(0.0, 0.2),
        dt: 10f64.powf(d.uniform(-3.7, -2.0)),
        velocity: vector(d, 0.3),
        stretch: vector(d, 0.002),
    }
}

fn passes_the_check(c: &Case) -> bool {
    let device = SampledDevice {
        mass_kg: c.mass,
        damping_n_s_per_m: c.damping,
        period_s: c.dt,
        delay_ticks: 1,
    };
    !matches!(
        stability::assess(
            &device,
            &Fixture::Passive(c.params),
            &c.coupling,
            c.desired_speed
        ),
        Assessment::Unstable { .. }
    )
}

fn scenario(c: &Case) -> Scenario {
    let line = LineSegment::new(Point::new(-10.0, 0.0, 0.0), Point::new(10.0, 0.0, 0.0)).unwrap();
    let mut controller = vguide_testkit::ControllerBuilder::on(line.into())
        .speed(c.desired_speed.max(1e-9))
        .end_ramp(0.0)
        .fixture(Fixture::Passive(c.params))
        .coupling(c.coupling)
        .max_force(1e9)
        .build();
    let start = Point::new(0.0, 0.001, 0.0);
    controller
        .place_proxy(start - c.stretch, Vector::zeros())
        .unwrap();
    let params = DeviceParams {
        mass: c.mass,
        damping: c.damping,
        coulomb_friction: 0.0,
    };
    Scenario {
        dt: c.dt,
        ticks: (1.0 / c.dt).round() as usize,
        substeps: 1,
        controller,
        device: SimDevice::new(params, start, c.velocity).unwrap(),
        input: HandInput::None,
        warnings: Vec::new(),
        passivity: PassivityObserver::new(PassivityMode::Observe, 0.0),
        force_limit_n: 1e9,
        slave: None,
        weight: vguide_core::path::Vector::zeros(),
        gravity: None,
    }
}

/// `∫ b |v(t)|² dt` over one tick of a mass–damper under the held force `f`, from `v0`:
/// `v(t) = v0 e^{−βt} + (f/m)(1 − e^{−βt})/β`, integrated by 8-point Gauss–Legendre (the
/// integrand is smooth over a tick, βT ≤ 0.4 here).
fn damping_loss(c: &Case, v0: &Vector, f: &Vector) -> f64 {
    const NODES: [(f64, f64); 4] = [
        (0.183_434_642_495_649_8, 0.362_683_783_378_362),
        (0.525_532_409_916_329, 0.313_706_645_877_887_3),
        (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
        (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
    ];
    let (m, b, h) = (c.mass, c.damping, c.dt);
    if b == 0.0 {
        return 0.0;
    }
    let beta = b / m;
    let power = |t: f64| {
        let v = v0 * (-beta * t).exp() + f / m * (-(-beta * t).exp_m1() / beta);
        b * v.norm_squared()
    };
    let mid = 0.5 * h;
    NODES
        .iter()
        .map(|(x, w)| w * (power(mid * (1.0 - x)) + power(mid * (1.0 + x))))
        .sum::<f64>()
        * mid
}

struct Measured {
    net_rise: f64,
    peak_rise: f64,
    excess_over_spring: f64,
    observer_error: f64,
}

fn measure(c: &Case) -> Measured {
    let k_r = c.coupling.stiffness;
    let energy = |v: &Vector, stretch: Vector| {
        0.5 * c.mass * v.norm_squared() + 0.5 * k_r * stretch.norm_squared()
    };
    let e0 = energy(&c.velocity, c.stretch);
    let spring0 = 0.5 * k_r * c.stretch.norm_squared();
    let kinetic0 = 0.5 * c.mass * c.velocity.norm_squared();
    let (mut peak, mut last, mut excess, mut observer_error) = (e0, e0, f64::MIN, 0.0f64);
    let mut loss = 0.0;
    let mut previous: Option<(Vector, Vector)> = None;
    scenario(c).run(|r| {
        if let Some((v0, f)) = previous {
            loss += damping_loss(c, &v0, &f);
        }
        previous = Some((r.vm, r.fcm));
        last = energy(&r.vm, r.xm - r.xp);
        peak = peak.max(last);
        excess = excess.max(-r.e_obs - spring0);
        // e_obs at tick n counts the work of ticks before n, as does `loss`.
        let kinetic_gain = 0.5 * c.mass * r.vm.norm_squared() - kinetic0;
        observer_error = observer_error.max((-r.e_obs - (kinetic_gain + loss)).abs());
    });
    Measured {
        net_rise: last - e0,
        peak_rise: peak - e0,
        excess_over_spring: excess,
        observer_error,
    }
}

#[test]
fn checked_passive_loops_never_gain_energy_over_a_second_and_the_observer_agrees() {
    let mut d = Draw(ChaCha8Rng::seed_from_u64(14));
    let mut cases = Vec::new();
    let mut refused = 0;
    while cases.len() < 10_000 {
        let c = draw(&mut d);
        if passes_the_check(&c) {
            cases.push(c);
        } else {
            refused += 1;
        }
    }
    let results: Vec<(Case, Measured)> = std::thread::scope(|s| {
        let halves: Vec<_> = cases
            .chunks(5000)
            .map(|chunk| {
                s.spawn(move || chunk.iter().map(|c| (*c, measure(c))).collect::<Vec<_>>())
            })
            .collect();
        halves.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    let worst = |f: &dyn Fn(&Measured) -> f64| {
        results
            .iter()
            .map(|(c, m)| (f(m), *c))
            .fold(
                (f64::MIN, None),
                |a, (v, c)| if v > a.0 { (v, Some(c)) } else { a },
            )
    };
    let (net, net_case) = worst(&|m| m.net_rise);
    let (peak, _) = worst(&|m| m.peak_rise);
    let (excess, _) = worst(&|m| m.excess_over_spring);
    let (observer, observer_case) = worst(&|m| m.observer_error);
    println!(
        "10000 configs passed the check ({refused} refused). Over 1 s: largest net rise of E {net:.3e} J; largest transient rise {peak:.3e} J; largest port delivery above the initial spring energy {excess:.3e} J; observer against the device's energy balance: {observer:.3e} J"
    );
    assert!(net <= 1e-9, "energy rose by {net} J over 1 s: {net_case:?}");
    assert!(
        observer <= 1e-9,
        "the observer disagrees with the device by {observer} J: {observer_case:?}"
    );
    assert!(
        refused > 0,
        "the draws reach unstable configs, so the check is exercised"
    );
}
