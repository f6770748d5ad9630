//! # vguide-report
//!
//! What a person reads from vguide, written by library functions that every front end
//! calls: figures ([`plot`], PNG or SVG with DejaVu Sans embedded; [`heat_map`] with its colour bar), the paper's section V
//! reproduced from Table I ([`reproduce`]), an experiment's `results.csv`, `summary.md`
//! and figures ([`study`]), a sweep's CSV, ranking and heat map ([`sweep`]), and the
//! plots of a guide ([`guide`]) and of a simulated run ([`run`]).

pub mod axes;
pub mod bands;
pub mod error;
pub mod guide;
pub mod heat_map;
pub mod plot;
pub mod reproduce;
pub mod run;
pub mod study;
pub mod study_figures;
pub mod sweep;

pub use error::ReportError;
