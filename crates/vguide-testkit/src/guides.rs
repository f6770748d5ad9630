//! Guides that make a nearest-point search work hard, shared by the tracking tests and
//! the tick bench.

use vguide_core::prelude::*;

/// An open zigzag: 2 mm amplitude at a 5 mm wavelength over 0.1 m, 2e4 vertices, with
/// many nearly equidistant stretches for a point a few mm off.
pub fn zigzag() -> Polyline {
    let n = 20_000;
    let vertices = (0..n)
        .map(|i| {
            let x = 0.1 * i as f64 / (n - 1) as f64;
            Point::new(x, 0.002 * (x * std::f64::consts::TAU / 0.005).sin(), 0.0)
        })
        .collect();
    Polyline::new(vertices, false).expect("the zigzag's segments are 5 µm long")
}

/// An open hairpin: 1 mm out along x, a U-turn of 50 µm radius, 1 mm back, in 5 µm
/// segments, so that one ±32-segment window can hold both legs, or the turn and a leg.
pub fn hairpin() -> Polyline {
    let (leg, radius, h) = (0.001, 5e-5, 5e-6);
    let mut vertices: Vec<Point> = (0..=(leg / h) as usize)
        .map(|k| Point::new(k as f64 * h, 0.0, 0.0))
        .collect();
    let turn = (std::f64::consts::PI * radius / h) as usize;
    vertices.extend((1..turn).map(|k| {
        let th = std::f64::consts::PI * k as f64 / turn as f64;
        Point::new(leg + radius * th.sin(), radius * (1.0 - th.cos()), 0.0)
    }));
    vertices.extend(
        (0..=(leg / h) as usize).map(|k| Point::new(leg - k as f64 * h, 2.0 * radius, 0.0)),
    );
    Polyline::new(vertices, false).expect("the hairpin's segments are about 5 µm long")
}

/// A wavy closed loop of `n` vertices: radius 50 mm ± 5 mm over 7 lobes, ±10 mm in z
/// over 3 (the tick bench's guide at `n = 1e5`, in 3.3 µm segments).
pub fn wavy_loop(n: usize) -> Polyline {
    let vertices = (0..n)
        .map(|i| {
            let th = std::f64::consts::TAU * i as f64 / n as f64;
            let r = 0.05 + 0.005 * (7.0 * th).sin();
            Point::new(r * th.cos(), r * th.sin(), 0.01 * (3.0 * th).cos())
        })
        .collect();
    Polyline::new(vertices, true).expect("the loop's segments are at least 0.3 mm / n long")
}
