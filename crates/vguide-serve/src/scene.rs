//! What the page draws: the path in the device's frame with the target speed along it, the
//! workspace, the device, the fixture and its gains.

use serde_json::{Value, json};
use vguide_core::controller::Controller;
use vguide_core::path::{Curve, Path};
use vguide_demo::Guide;
use vguide_device::device::Workspace;
use vguide_session::SessionHandle;
use vguide_sim::ScenarioConfig;
use vguide_sim::scenario::{PathKind, SpeedKind};

/// Most path samples sent to the page.
pub const MAX_SCENE_POINTS: usize = 2000;

/// The fixture table as the page shows it.
pub fn fixture_json(s: &ScenarioConfig) -> Value {
    let f = &s.fixture;
    json!({
        "kind": f.kind,
        "speed_guidance": f.speed_guidance,
        "k_tau": f.k_tau, "k_sv": f.k_sv, "k_pf": f.k_pf, "k_c": f.k_c,
        "stiffness": s.coupling.stiffness,
    })
}

/// Samples `path` at up to [`MAX_SCENE_POINTS`] arclengths: `(s, points)`.
fn samples(path: &Path) -> (Vec<f64>, Vec<[f64; 3]>) {
    let n = ((path.length() / 0.0005) as usize).clamp(2, MAX_SCENE_POINTS);
    (0..n)
        .map(|i| {
            let s = path.length() * i as f64 / (n - 1) as f64;
            let p = path.point(s);
            (s, [p.x, p.y, p.z])
        })
        .unzip()
}

/// A label for the target profile (`results.csv`'s `profile`).
pub fn profile_label(s: &ScenarioConfig) -> String {
    match s.path.kind {
        PathKind::Guide => s
            .path
            .file
            .as_ref()
            .and_then(|f| f.file_stem())
            .map_or("guide".into(), |f| format!("guide:{}", f.to_string_lossy())),
        _ => match s.speed.kind {
            SpeedKind::Constant => format!("constant {} m/s", s.speed.value),
            other => format!("{other:?}").to_lowercase(),
        },
    }
}

/// The scene message.
pub fn scene(s: &ScenarioConfig, controller: &Controller, session: &SessionHandle) -> Value {
    let field = controller.field();
    let path = field.path();
    let (arclength, points) = samples(path);
    let v_d: Vec<f64> = arclength
        .iter()
        .map(|&x| field.speed_profile().at(x) * field.end_factor(x))
        .collect();
    let caps = session.capabilities();
    let config = session.config();
    json!({
        "type": "scene",
        "points": points,
        "s": arclength,
        "v_d": v_d,
        "length": path.length(),
        "closed": path.is_closed(),
        "workspace": {"min": caps.workspace.min.coords.as_slice(), "max": caps.workspace.max.coords.as_slice()},
        "device": config.backend.name(),
        "model": caps.model,
        "rate_hz": config.rate_hz,
        "pointer": session.pointer().is_some(),
        "profile": profile_label(s),
        "fixture": fixture_json(s),
        "log": config.log.display().to_string(),
        "conditions": vguide_experiment::protocol::Condition::all().iter().map(|c| c.name()).collect::<Vec<_>>(),
    })
}

/// Checks that every point of `path` (sampled every millimetre, at most 10 000 points) is
/// inside the workspace; the error names the worst point and by how much it is out.
pub fn check_fits(path: &Path, w: &Workspace) -> Result<(), String> {
    let n = ((path.length() / 0.001) as usize).clamp(2, 10_000);
    let mut worst: Option<(f64, f64)> = None;
    for i in 0..n {
        let s = path.length() * i as f64 / (n - 1) as f64;
        let p = path.point(s);
        let out = (0..3)
            .map(|k| (w.min[k] - p[k]).max(p[k] - w.max[k]).max(0.0))
            .fold(0.0, f64::max);
        if out > 0.0 && worst.is_none_or(|(o, _)| out > o) {
            worst = Some((out, s));
        }
    }
    match worst {
        None => Ok(()),
        Some((out, s)) => Err(format!(
            "placed here, the path leaves the device's workspace: at s = {:.1} mm it is {:.1} mm outside [{:.0}, {:.0}] x [{:.0}, {:.0}] x [{:.0}, {:.0}] mm; move the stylus towards the middle and place again",
            s * 1e3,
            out * 1e3,
            w.min.x * 1e3,
            w.max.x * 1e3,
            w.min.y * 1e3,
            w.max.y * 1e3,
            w.min.z * 1e3,
            w.max.z * 1e3
        )),
    }
}

/// A guide as the page previews it: points and the demonstrated speed, thinned.
pub fn guide_preview(g: &Guide) -> Value {
    let step = (g.points.len() / MAX_SCENE_POINTS).max(1);
    let points: Vec<_> = g.points.iter().step_by(step).collect();
    let speed: Vec<_> = g.speed.iter().step_by(step).collect();
    json!({
        "points": points,
        "v_d": speed,
        "length": g.length_m,
        "duration": g.duration_s,
        "pauses": g.pauses.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use vguide_core::path::{LineSegment, Point};

    #[test]
    fn a_path_outside_the_workspace_is_refused_with_the_worst_point() {
        let w = Workspace {
            min: Point::new(-0.1, -0.1, -0.1),
            max: Point::new(0.1, 0.1, 0.1),
        };
        let inside: Path =
            LineSegment::new(Point::new(-0.05, 0.0, 0.0), Point::new(0.05, 0.0, 0.0))
                .unwrap()
                .into();
        assert!(check_fits(&inside, &w).is_ok());
        let out: Path = LineSegment::new(Point::new(0.0, 0.0, 0.0), Point::new(0.13, 0.0, 0.0))
            .unwrap()
            .into();
        let e = check_fits(&out, &w).unwrap_err();
        assert!(e.contains("at s = 130.0 mm it is 30.0 mm outside"), "{e}");
    }
}
