//! Steps 3–6 of the import pipeline (see [`import`](crate::import)), one function per
//! stage: check for motion, smooth the positions, estimate the speed, find the pauses,
//! collapse them, resample in arclength, trim the ends, and map the pauses onto the
//! resampled guide.

use crate::error::DemoError;
use crate::guide::{FORMAT, Guide, GuidePause, Provenance, VERSION};
use crate::import::{Demonstration, ImportOptions};
use crate::smooth::{half_window_for, smooth};

type P3 = [f64; 3];

fn distance(a: &P3, b: &P3) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn sub(a: &P3, b: &P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: &P3, b: &P3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn demo_error(demo: &Demonstration, message: String) -> DemoError {
    DemoError::Demonstration {
        path: demo.source.clone(),
        message,
    }
}

/// Largest motion a hand-held device makes, m (the diagonal of its bounding box).
pub const MAX_EXTENT_M: f64 = 3.0;
/// Fastest mean moving speed of a hand-held motion, m/s.
pub const MAX_MEAN_SPEED: f64 = 3.0;

fn units_hint(demo: &Demonstration) -> &'static str {
    if demo.units == crate::import::Units::Metres {
        ": is the file in millimetres? Import it with --units mm"
    } else {
        ""
    }
}

/// Refuses a mean moving speed no hand makes.
fn check_speed(
    demo: &Demonstration,
    speed: &[f64],
    options: &ImportOptions,
) -> Result<(), DemoError> {
    let moving: Vec<f64> = speed
        .iter()
        .copied()
        .filter(|v| *v >= options.pause_speed)
        .collect();
    let mean = moving.iter().sum::<f64>() / moving.len().max(1) as f64;
    if mean > MAX_MEAN_SPEED {
        return Err(demo_error(
            demo,
            format!(
                "the motion moves at {mean:.2} m/s on average, faster than a hand guides a stylus ({MAX_MEAN_SPEED} m/s){}",
                units_hint(demo)
            ),
        ));
    }
    Ok(())
}

/// Refuses a demonstration whose bounding box is smaller than `min_extent_m` or larger than
/// a hand-held device reaches.
fn check_motion(demo: &Demonstration, options: &ImportOptions) -> Result<(), DemoError> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &demo.p {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let extent = distance(&lo, &hi);
    if extent > MAX_EXTENT_M {
        return Err(demo_error(
            demo,
            format!(
                "the motion spans {extent:.1} m, more than a hand-held haptic device reaches ({MAX_EXTENT_M} m){}",
                units_hint(demo)
            ),
        ));
    }
    if extent < options.min_extent_m {
        return Err(demo_error(
            demo,
            format!(
                "the demonstration never moves: all samples lie within {:.3} mm (needs at least {:.3} mm)",
                extent * 1e3,
                options.min_extent_m * 1e3
            ),
        ));
    }
    Ok(())
}

/// Speed: central differences of the smoothed positions, then smoothed in turn.
fn speed_of(t: &[f64], smoothed: &[P3], options: &ImportOptions) -> Vec<f64> {
    let n = t.len();
    let raw_speed: Vec<[f64; 1]> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            [distance(&smoothed[b], &smoothed[a]) / (t[b] - t[a])]
        })
        .collect();
    let half = half_window_for(t, options.speed_window_s);
    smooth(t, &raw_speed, half, options.filter_order)
        .into_iter()
        .map(|v| v[0].max(0.0))
        .collect()
}

/// A run of still samples: first and last index, dwell, and whether it lies inside the
/// motion (stillness at the very start or end is waiting, not a pause along the path).
#[derive(Debug, Clone, Copy)]
struct StillRun {
    start: usize,
    end: usize,
    dwell_s: f64,
    interior: bool,
}

/// The time and settle correction where the speed crosses the threshold between samples
/// `a` and `b`. The crossing is interpolated, then moved inward by the time the speed takes
/// from the threshold to zero, extrapolated linearly from its slope (v_th / |dv/dt|): the
/// smoothed speed meets zero about linearly, so the dwell counts the time still, not the
/// slow-down around it.
fn crossing(t: &[f64], speed: &[f64], a: usize, b: usize, options: &ImportOptions) -> (f64, f64) {
    let (va, vb) = (speed[a], speed[b]);
    let slope = (vb - va) / (t[b] - t[a]);
    let u = if (vb - va).abs() > 0.0 {
        ((options.pause_speed - va) / (vb - va)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let settle = if slope.abs() > 0.0 {
        (options.pause_speed / slope.abs()).min(t[b] - t[a] + 0.5 * options.pause_min_s)
    } else {
        0.0
    };
    (t[a] + u * (t[b] - t[a]), settle)
}

/// Pauses: runs below the threshold lasting at least `pause_min_s`.
fn find_pauses(t: &[f64], speed: &[f64], options: &ImportOptions) -> Vec<StillRun> {
    let n = t.len();
    let mut runs = Vec::new();
    let mut i = 0;
    while i < n {
        if speed[i] < options.pause_speed {
            let start = i;
            while i + 1 < n && speed[i + 1] < options.pause_speed {
                i += 1;
            }
            let end = i;
            let (t0, t1) = match (start > 0, end + 1 < n) {
                (true, true) => {
                    let (c0, s0) = crossing(t, speed, start - 1, start, options);
                    let (c1, s1) = crossing(t, speed, end, end + 1, options);
                    (c0 + s0, (c1 - s1).max(c0 + s0))
                }
                (false, _) => (t[0], t[end]),
                (_, false) => (t[start], t[n - 1]),
            };
            if t1 - t0 >= options.pause_min_s {
                runs.push(StillRun {
                    start,
                    end,
                    dwell_s: t1 - t0,
                    interior: start > 0 && end + 1 < n,
                });
            }
        }
        i += 1;
    }
    runs
}

/// The path with every pause collapsed.
struct Collapsed {
    points: Vec<P3>,
    speed: Vec<f64>,
    /// (index into `points`, dwell).
    pauses: Vec<(usize, f64)>,
}

/// Collapses each interior pause to its mean point (speed 0, with its dwell); waiting before
/// the motion starts the path where the motion does; stillness after it is dropped (its
/// mean can sit behind the last moving sample through filter lag, and would end the path
/// with a reversal).
fn collapse_pauses(smoothed: &[P3], speed: &[f64], runs: &[StillRun]) -> Collapsed {
    let n = smoothed.len();
    let mut out = Collapsed {
        points: Vec::with_capacity(n),
        speed: Vec::with_capacity(n),
        pauses: Vec::new(),
    };
    let mut runs = runs.iter().peekable();
    let mut i = 0;
    while i < n {
        if let Some(run) = runs.next_if(|r| r.start == i) {
            let count = (run.end - run.start + 1) as f64;
            let mut mean = [0.0; 3];
            for p in &smoothed[run.start..=run.end] {
                for k in 0..3 {
                    mean[k] += p[k] / count;
                }
            }
            if run.interior {
                out.pauses.push((out.points.len(), run.dwell_s));
                out.points.push(mean);
                out.speed.push(0.0);
            } else if run.start == 0 {
                out.points.push(smoothed[run.end]);
                out.speed.push(speed[run.end]);
            }
            i = run.end + 1;
            continue;
        }
        out.points.push(smoothed[i]);
        out.speed.push(speed[i]);
        i += 1;
    }
    out
}

/// Cumulative chord lengths of a polyline, starting at 0.
fn chord_arclength(points: &[P3]) -> Vec<f64> {
    let mut s = Vec::with_capacity(points.len());
    s.push(0.0);
    for w in points.windows(2) {
        let last = *s.last().unwrap_or(&0.0);
        s.push(last + distance(&w[0], &w[1]));
    }
    s
}

/// Arclength targets every `step` up to `total`, ending exactly at the path's end without
/// a sliver of a last segment (its direction would be mostly noise).
fn resample_targets(total: f64, step: f64) -> Vec<f64> {
    let count = (total / step).floor() as usize;
    let mut targets: Vec<f64> = (0..=count).map(|k| k as f64 * step).collect();
    let remainder = total - targets[targets.len() - 1];
    if remainder > 0.5 * step || targets.len() < 3 {
        targets.push(total);
    } else if let Some(last) = targets.last_mut() {
        *last = total;
    }
    targets
}

/// Points and speeds interpolated at the arclength targets.
fn resample(path: &Collapsed, cum: &[f64], targets: &[f64]) -> (Vec<P3>, Vec<f64>) {
    let mut points = Vec::with_capacity(targets.len());
    let mut v = Vec::with_capacity(targets.len());
    let mut j = 0;
    for &s in targets {
        while j + 2 < cum.len() && cum[j + 1] < s {
            j += 1;
        }
        let len = cum[j + 1] - cum[j];
        let u = if len > 0.0 {
            ((s - cum[j]) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (a, b) = (&path.points[j], &path.points[j + 1]);
        points.push([
            a[0] + u * (b[0] - a[0]),
            a[1] + u * (b[1] - a[1]),
            a[2] + u * (b[2] - a[2]),
        ]);
        v.push(path.speed[j] + u * (path.speed[j + 1] - path.speed[j]));
    }
    (points, v)
}

/// Removes the next-to-end points (at both ends, from all three lists) while the end
/// segment is shorter than `min_len` or turns back on the one before it. The ends of a
/// motion wiggle as it slows (above the pause threshold, so not still); this makes the
/// guide start and end heading the way the motion did.
fn trim_ends(points: &mut Vec<P3>, v: &mut Vec<f64>, targets: &mut Vec<f64>, min_len: f64) {
    let bad = |a: &P3, b: &P3, c: &P3| {
        // Segment b→c is the end one; a→b the one before it.
        distance(b, c) < min_len || dot(&sub(c, b), &sub(b, a)) < 0.0
    };
    while points.len() > 3 {
        let n = points.len();
        if !bad(&points[n - 3], &points[n - 2], &points[n - 1]) {
            break;
        }
        points.remove(n - 2);
        v.remove(n - 2);
        targets.remove(n - 2);
    }
    while points.len() > 3 {
        if !bad(&points[2], &points[1], &points[0]) {
            break;
        }
        points.remove(1);
        v.remove(1);
        targets.remove(1);
    }
}

/// The pauses at their arclength on the resampled guide (`s`, chords), from their
/// arclength on the collapsed path (`cum`) through the resampling targets.
fn map_pauses(pauses: &[(usize, f64)], cum: &[f64], targets: &[f64], s: &[f64]) -> Vec<GuidePause> {
    let to_resampled = |s_orig: f64| {
        let k = targets
            .partition_point(|&x| x <= s_orig)
            .saturating_sub(1)
            .min(targets.len() - 2);
        let u = ((s_orig - targets[k]) / (targets[k + 1] - targets[k])).clamp(0.0, 1.0);
        s[k] + u * (s[k + 1] - s[k])
    };
    pauses
        .iter()
        .map(|&(idx, dwell)| GuidePause {
            s: to_resampled(cum[idx]),
            dwell_s: dwell,
        })
        .collect()
}

fn provenance(demo: &Demonstration, options: &ImportOptions, step: f64) -> Provenance {
    let rate = 1.0 / {
        let mut periods: Vec<f64> = demo.t.windows(2).map(|w| w[1] - w[0]).collect();
        let mid = periods.len() / 2;
        *periods.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    let order = options.filter_order;
    Provenance {
        source: demo.source.display().to_string(),
        source_units: demo.units.name().into(),
        sample_rate_hz: rate,
        rows_read: demo.rows_read,
        duplicates_dropped: demo.duplicates_dropped,
        position_filter: format!(
            "local polynomial regression (Savitzky-Golay on timestamps), degree {order}"
        ),
        position_window_s: options.position_window_s,
        speed_window_s: options.speed_window_s,
        filter_order: order,
        pause_speed_m_per_s: options.pause_speed,
        pause_min_s: options.pause_min_s,
        resample_step_m: step,
        created_by: concat!("vguide ", env!("CARGO_PKG_VERSION")).into(),
    }
}

/// Runs steps 3–6 on a validated demonstration.
pub fn build_guide(demo: &Demonstration, options: &ImportOptions) -> Result<Guide, DemoError> {
    options.validate()?;
    check_motion(demo, options)?;
    let t = &demo.t;
    let half = half_window_for(t, options.position_window_s);
    let smoothed = smooth(t, &demo.p, half, options.filter_order);
    let speed = speed_of(t, &smoothed, options);
    check_speed(demo, &speed, options)?;
    let collapsed = collapse_pauses(&smoothed, &speed, &find_pauses(t, &speed, options));
    let cum = chord_arclength(&collapsed.points);
    let total = *cum.last().unwrap_or(&0.0);
    if collapsed.points.len() < 2 || total < options.min_extent_m {
        return Err(demo_error(
            demo,
            format!(
                "nothing is left of the path once the still parts are removed ({:.3} mm): the demonstration never moves faster than --pause-speed = {} m/s for long",
                total * 1e3,
                options.pause_speed
            ),
        ));
    }
    let step = options.resample_step_m.min(total / 2.0);
    let mut targets = resample_targets(total, step);
    let (mut points, mut v) = resample(&collapsed, &cum, &targets);
    trim_ends(&mut points, &mut v, &mut targets, 0.5 * step);
    // Arclength as the resampled polyline measures it (chords), so that the guide's `s`
    // and the polyline built from it agree exactly.
    let s = chord_arclength(&points);
    let pauses = map_pauses(&collapsed.pauses, &cum, &targets, &s);
    Ok(Guide {
        format: FORMAT.into(),
        version: VERSION,
        length_m: *s.last().unwrap_or(&0.0),
        duration_s: t[t.len() - 1] - t[0],
        samples: t.len(),
        s,
        points,
        speed: v,
        pauses,
        provenance: provenance(demo, options, step),
    })
}
