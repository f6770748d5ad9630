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
    println!(
        "observed energy: at least {:.3e} J observed only, {:.3e} J controlled",
        min(&free),
        min(&held),
    );
    // The loop generates energy: the limit cycle at saturation, and the push to v_d.
    assert!(min(&free) < -1e-4, "the observer sees it: {}", min(&free));
    // The controller takes back part of it. Not all: in a chatter at the sampling
    // frequency the velocity at a tick's start says little about the tick's displacement,
    // so a damper on it cannot cancel each tick's exchange (a known limit of the
    // observer/controller pair, reported in docs/method.md).
    assert!(min(&held) > min(&free), "{} vs {}", min(&held), min(&free));
    assert!(
        held.iter().any(|r| r.pc_damping > 0.0),
        "the controller acted"
    );
    assert!(
        held.iter()
            .all(|r| r.pc_damping <= 100.0 && r.fcm.norm() <= 3.3 + 1e-12)
    );
    assert!(held.iter().all(|r| r.fcm.iter().all(|c| c.is_finite())));
}
