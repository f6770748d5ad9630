//! The energy tank of the active fixture: with no hand for 60 s, the work the commanded
//! force does on the device (`Σ f_k · (x_{k+1} − x_k)`, summed here from the records)
//! stays within `E_max` plus the trickle over the run, while the same fixture without a
//! tank drags the device the whole time and delivers many times that.

use std::path::Path;

use vguide_sim::ScenarioConfig;
use vguide_sim::runner::Record;

const E_MAX_J: f64 = 0.005;
const TRICKLE_W: f64 = 2e-5;
const DURATION_S: f64 = 60.0;

/// The active fixture with speed guidance on a closed circle (no end to stop at), a
/// damped device that needs steady power to keep moving, no hand.
fn scenario(tank: bool) -> ScenarioConfig {
    let tank = if tank {
        format!("tank_max_j = {E_MAX_J}\ntank_trickle_w = {TRICKLE_W}\n")
    } else {
        String::new()
    };
    let text = format!(
        r#"
[sim]
dt = 0.001
duration = {DURATION_S}
[device]
damping = 0.5
[path]
kind = "circle"
center = [0.0, 0.0, 0.0]
radius = 0.05
[speed]
kind = "constant"
value = 0.05
[fixture]
kind = "active"
k_pf = 5.0
{tank}
[input]
kind = "none"
[initial]
position = [0.05, 0.0, 0.0]
"#
    );
    ScenarioConfig::from_toml_str(&text, Path::new("tank.toml"), Path::new(".")).unwrap()
}

/// Work done on the device by the commanded force, J.
fn delivered(records: &[Record]) -> f64 {
    records
        .windows(2)
        .map(|w| w[0].fcm.dot(&(w[1].xm - w[0].xm)))
        .sum()
}

#[test]
fn the_tank_bounds_the_energy_delivered_with_no_hand() {
    let bound = E_MAX_J + TRICKLE_W * DURATION_S;
    let metered = scenario(true).build().unwrap().run_to_vec();
    let unmetered = scenario(false).build().unwrap().run_to_vec();
    let (with_tank, without) = (delivered(&metered), delivered(&unmetered));
    println!(
        "delivered over {DURATION_S} s: {with_tank:.6} J with the tank (bound {bound:.6} J), {without:.6} J without"
    );
    assert!(
        without > 5.0 * bound,
        "the unmetered drag must need more than the tank holds, or the test shows nothing"
    );
    assert!(
        with_tank <= bound,
        "{with_tank} J delivered exceeds E_max + trickle·t = {bound} J"
    );
    for r in &metered {
        assert!(
            (0.0..=E_MAX_J).contains(&r.tank_j),
            "tank at {} J at t = {}",
            r.tank_j,
            r.t
        );
    }
    assert!(unmetered.iter().all(|r| r.tank_j.is_nan()), "no tank: NaN");
    // The drag stops once the tank is spent: the last 10 s are slow, on the trickle alone.
    let tail = &metered[metered.len() - 10_000..];
    let mean_speed = tail.iter().map(|r| r.vm.norm()).sum::<f64>() / tail.len() as f64;
    let steady = unmetered[unmetered.len() - 1].vm.norm();
    println!(
        "mean speed over the last 10 s: {mean_speed:.5} m/s with the tank, {steady:.5} m/s without"
    );
    // The trickle alone sustains at most √(P / b) against the device's damping.
    assert!(
        mean_speed <= (TRICKLE_W / 0.5_f64).sqrt() * 1.05,
        "{mean_speed} m/s"
    );
    assert!(
        steady > 0.025,
        "without the tank the drag holds at over half of v_d: {steady}"
    );
    // The lateral guidance stays: the device never leaves the circle by more than 2 mm.
    let worst = metered.iter().map(|r| r.path_dist).fold(0.0, f64::max);
    assert!(worst < 2e-3, "left the path by {worst} m");
}
