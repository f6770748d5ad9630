//! The passivity layer in a simulation: the observer's energy against the sum written here
//! from the records (the force held over each tick times that tick's displacement), and
//! the controller on a loop that the stability check refuses (the impedance baseline at
//! k_pf = 150 N·s/m with no hand, run with `unchecked`).

use std::path::Path;

use vguide_device::passivity::PassivityMode;
use vguide_sim::ScenarioConfig;
use vguide_sim::runner::Record;

fn example(name: &str) -> ScenarioConfig {
    ScenarioConfig::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples")
            .join(name),
    )
    .unwrap()
}

/// `−Σ_{k<n} f_k · (x_{k+1} − x_k)` at each tick n.
fn independent_energy(records: &[Record]) -> Vec<f64> {
    let mut e = 0.0;
    let mut out = vec![0.0];
    for w in records.windows(2) {
        e -= w[0].fcm.dot(&(w[1].xm - w[0].xm));
        out.push(e);
    }
    out
}

#[test]
fn the_observer_is_the_held_force_times_each_ticks_displacement() {
    for name in ["passive.toml", "active.toml", "impedance.toml", "free.toml"] {
        let records = example(name).build().unwrap().run_to_vec();
        let want = independent_energy(&records);
        for (r, w) in records.iter().zip(&want) {
            assert!(
                (r.e_obs - w).abs() < 1e-12,
                "{name} at t = {}: {} vs {w}",
                r.t,
                r.e_obs
            );
            assert_eq!(r.pc_damping, 0.0, "observe only by default");
            assert_eq!(r.fcm, r.f_requested, "the force is untouched");
        }
    }
}

fn unstable(mode: PassivityMode) -> Vec<Record> {
    let mut c = example("impedance.toml");
    c.fixture.k_pf = 150.0;
    c.sim.duration = 2.0;
    c.safety.passivity = Some(mode);
    // No hand: what moves the device is the loop alone (it chatters at saturation).
    c.input.kind = vguide_sim::scenario::InputKind::None;
    c.safety.max_pc_damping = Some(100.0);
    assert!(c.build().is_err(), "the check refuses it");
    c.unchecked = true;
    c.build().unwrap().run_to_vec()
}

#[test]
fn the_controller_holds_the_energy_of_a_loop_the_check_refuses() {
    let free = unstable(PassivityMode::Observe);
    let held = unstable(PassivityMode::Control);
    let min = |r: &[Record]| r.iter().map(|r| r.e_obs).fold(f64::INFINITY, f64::min);
    // One tick at the force limit from rest delivers F²T²/(2m) (the exact hold response):
    // what the controller cannot see coming, since it acts on ticks already measured.
    let (f_max, dt, mass) = (3.3, 1e-3, 0.06);
    let one_tick = f_max * f_max * dt * dt / (2.0 * mass);
    let epsilon = 1.1 * one_tick;
    println!(
        "observed energy: at least {:.3e} J observed only, {:.3e} J controlled (ε = {epsilon:.3e} J: 1.1 × one tick at the limit from rest)",
        min(&free),
        min(&held),
    );
    // The loop generates energy: the limit cycle at saturation, and the push to v_d.
    assert!(
        min(&free) < -2.5 * epsilon,
        "the observer sees it: {}",
        min(&free)
    );
    // The controller holds it within a tick's exchange: after the first tick that
    // delivers in deficit it halves the force on each such tick.
    assert!(min(&held) >= -epsilon, "{} < −ε = {}", min(&held), -epsilon);
    assert!(
        held.iter().any(|r| r.pc_scale < 1.0),
        "the controller acted"
    );
    // After it acted the observed energy never fell further by more than rounding.
    let first = held.iter().position(|r| r.pc_scale < 1.0).unwrap();
    let at = held[first].e_obs;
    let lowest_after = min(&held[first..]);
    assert!(
        lowest_after >= at - 0.1 * one_tick,
        "{lowest_after} after {at}"
    );
    assert!(held.iter().all(|r| r.pc_damping <= 100.0
        && r.fcm.norm() <= f_max + 1e-12
        && r.fcm.iter().all(|c| c.is_finite())));
}
