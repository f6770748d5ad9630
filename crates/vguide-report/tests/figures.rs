//! The figures' arithmetic: bands across subjects against quantiles worked by hand, the
//! equal-aspect axes of the guide view, trial axes, and tick labels.

use vguide_experiment::TraceSample;
use vguide_report::bands::{BINS, quantile, spread};
use vguide_report::plot::{Aspect, Panel, Series, axis_ranges, data_range, tidy};

fn constant_trace(y: f64) -> Vec<TraceSample> {
    (0..1000)
        .map(|k| TraceSample {
            t: k as f64 * 1e-3,
            s: k as f64 * 1e-3,
            v: y,
            v_d: 0.5,
        })
        .collect()
}

#[test]
fn quantiles_interpolate_between_order_statistics() {
    let v = [1.0, 2.0, 3.0, 4.0, 10.0];
    assert_eq!(quantile(&v, 0.0), 1.0);
    assert_eq!(quantile(&v, 0.25), 2.0);
    assert_eq!(quantile(&v, 0.5), 3.0);
    assert_eq!(quantile(&v, 0.75), 4.0);
    assert_eq!(quantile(&v, 1.0), 10.0);
    // Four values: the median halfway between the middle two, the quartiles at 1.75 and
    // 3.25 of the way (type 7: position q (n − 1)).
    let w = [0.0, 1.0, 2.0, 6.0];
    assert_eq!(quantile(&w, 0.5), 1.5);
    assert_eq!(quantile(&w, 0.25), 0.75);
    assert_eq!(quantile(&w, 0.75), 3.0);
}

#[test]
fn a_band_is_the_median_and_quartiles_across_traces_in_every_bin() {
    let traces: Vec<Vec<TraceSample>> = [3.0, 1.0, 10.0, 2.0, 4.0]
        .into_iter()
        .map(constant_trace)
        .collect();
    let refs: Vec<&[TraceSample]> = traces.iter().map(Vec::as_slice).collect();
    let band = spread(&refs, (0.0, 1.0), &|p| Some((p.s, p.v)));
    assert_eq!(band.median.len(), BINS, "every bin holds samples");
    for (m, q) in band.median.iter().zip(&band.iqr) {
        assert_eq!(m.1, 3.0);
        assert_eq!((q.1, q.2), (2.0, 4.0));
        assert_eq!(m.0, q.0);
    }
    // Bin centres run across the range.
    assert!((band.median[0].0 - 0.5 / BINS as f64).abs() < 1e-12);
}

#[test]
fn a_trace_is_averaged_within_each_bin_before_the_median() {
    // y = x sampled finely: a bin's value is the mean of its samples, about its centre.
    let trace: Vec<TraceSample> = (0..12_000)
        .map(|k| {
            let x = (k as f64 + 0.5) / 12_000.0;
            TraceSample {
                t: x,
                s: x,
                v: x,
                v_d: 0.0,
            }
        })
        .collect();
    let band = spread(&[trace.as_slice()], (0.0, 1.0), &|p| Some((p.s, p.v)));
    for (x, y) in &band.median {
        assert!((x - y).abs() < 1e-9, "bin at {x}: {y}");
    }
    // Samples the pick skips, or outside the range, do not count.
    let half = spread(&[trace.as_slice()], (0.0, 1.0), &|p| {
        (p.s < 0.5).then_some((p.s, p.v))
    });
    assert_eq!(half.median.len(), BINS / 2);
}

fn panel(points: Vec<(f64, f64)>, aspect: Aspect) -> Panel {
    let mut p = Panel::new(
        "t",
        "x",
        "y",
        vec![Series::solid("a", points, vguide_report::plot::BLUE)],
    );
    p.aspect = aspect;
    p
}

#[test]
fn equal_aspect_gives_one_scale_to_both_axes_and_a_least_span() {
    let pixels = (400.0, 300.0);
    let wave: Vec<(f64, f64)> = (0..=200)
        .map(|k| (k as f64, 30.0 * (k as f64 / 16.0).sin()))
        .collect();
    let p = panel(wave, Aspect::Equal { min_span: 10.0 });
    let ((x0, x1), (y0, y1)) = axis_ranges(&p, pixels);
    assert!(((x1 - x0) / pixels.0 - (y1 - y0) / pixels.1).abs() < 1e-12);
    let ((dx0, dx1), (dy0, dy1)) = data_range(&p);
    assert!(
        x0 <= dx0 && dx1 <= x1 && y0 <= dy0 && dy1 <= y1,
        "the data fits"
    );
    // A flat axis with micrometre noise keeps at least the least span, not the noise's.
    let flat: Vec<(f64, f64)> = (0..100)
        .map(|k| (k as f64 * 1e-3, 1e-6 * (k % 3) as f64))
        .collect();
    let p = panel(flat, Aspect::Equal { min_span: 10.0 });
    let ((x0, x1), (y0, y1)) = axis_ranges(&p, pixels);
    assert!(x1 - x0 >= 10.0 && y1 - y0 >= 10.0, "{x0} {x1} {y0} {y1}");
    assert!(((x1 - x0) / pixels.0 - (y1 - y0) / pixels.1).abs() < 1e-12);
}

#[test]
fn trial_axes_end_half_a_trial_beyond_the_first_and_last() {
    let mut p = panel((1..=10).map(|k| (k as f64, 1.0)).collect(), Aspect::Free);
    p.integer_x = true;
    let ((x0, x1), _) = axis_ranges(&p, (800.0, 300.0));
    assert_eq!((x0, x1), (0.5, 10.5));
}

#[test]
fn tick_labels_are_short() {
    assert_eq!(tidy(0.366_666_666), "0.3667");
    assert_eq!(tidy(40.0), "40");
    assert_eq!(tidy(2.5), "2.5");
    assert_eq!(tidy(-0.0125), "−0.0125");
    assert_eq!(tidy(1234.56), "1235");
    assert_eq!(tidy(0.0), "0");
    assert_eq!(tidy(-1e-20), "0", "no minus zero");
}
