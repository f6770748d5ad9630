//! `[input] kind = "operator"`: the experiments' simulated operator as a scenario's hand.
//! It is drawn from the default population by `seed` (the same subject as
//! `Population::default().draw`), its hand's mass rides on the device, it stops at an open
//! path's end, and it answers what it feels: a resisting fixture slows it.

use std::path::Path;

use vguide_sim::ScenarioConfig;
use vguide_sim::operator::Population;

fn scenario(fixture: &str, seed: u64) -> ScenarioConfig {
    let text = format!(
        r#"
[sim]
duration = 8.0
[path]
kind = "line"
start = [0.0, 0.0, 0.0]
end = [0.15, 0.0, 0.0]
[speed]
kind = "constant"
value = 0.05
[fixture]
kind = "{fixture}"
[input]
kind = "operator"
seed = {seed}
"#
    );
    ScenarioConfig::from_toml_str(&text, Path::new("op.toml"), Path::new(".")).unwrap()
}

#[test]
fn the_operator_is_the_populations_subject_and_its_hand_mass_rides_on_the_device() {
    let built = scenario("none", 7).build().unwrap();
    let subject = Population::default().draw(0.05, 7).unwrap();
    let mass = built.device.params().mass;
    assert!(
        (mass - (0.06 + subject.hand_mass)).abs() < 1e-12,
        "device mass {mass} against 0.06 + {}",
        subject.hand_mass
    );
}

#[test]
fn the_operator_stops_at_the_end_of_an_open_path() {
    let records = scenario("none", 1).build().unwrap().run_to_vec();
    let last = records.last().unwrap();
    let peak = records.iter().map(|r| r.vm.norm()).fold(0.0, f64::max);
    println!(
        "peak speed {peak:.4} m/s; at 8 s: s = {:.4} m, speed {:.5} m/s",
        last.s,
        last.vm.norm()
    );
    assert!(peak > 0.02, "it moved: {peak}");
    assert!(
        (last.s - 0.15).abs() < 2e-3,
        "it stopped at the end: s = {}",
        last.s
    );
    assert!(last.vm.norm() < 2e-3, "and stays: {} m/s", last.vm.norm());
}

#[test]
fn the_operator_slows_against_a_fixture_that_resists() {
    let mean_speed = |fixture: &str| {
        let records = scenario(fixture, 1).build().unwrap().run_to_vec();
        let moving = &records[500..2500];
        moving.iter().map(|r| r.vm.norm()).sum::<f64>() / moving.len() as f64
    };
    let (free, resisted) = (mean_speed("none"), mean_speed("passive"));
    println!(
        "mean speed 0.5-2.5 s: {free:.4} m/s freehand, {resisted:.4} m/s under the passive fixture"
    );
    assert!(resisted < 0.9 * free, "{resisted} against {free}");
}
