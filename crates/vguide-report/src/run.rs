//! The figure of a simulated run (`vguide simulate --plot`).

use std::path::Path;

use vguide_sim::Record;

use crate::error::ReportError;
use crate::plot::{self, Panel, Series};

/// Draws master speed, `v_d` and force against time for a simulated run.
pub fn run_figure(path: &Path, records: &[Record]) -> Result<(), ReportError> {
    let step = (records.len() / 4000).max(1);
    let pick = |f: &dyn Fn(&Record) -> f64| -> Vec<(f64, f64)> {
        records.iter().step_by(step).map(|r| (r.t, f(r))).collect()
    };
    plot::draw(
        path,
        &[
            Panel {
                title: "Speed".into(),
                x_label: "time (s)".into(),
                y_label: "speed (m/s)".into(),
                series: vec![
                    Series::solid("master |v_m|", pick(&|r| r.vm.norm()), plot::BLUE),
                    Series::dashed("desired v_d", pick(&|r| r.v_d), plot::GREY),
                ],
                legend_lower_right: false,
            },
            Panel {
                title: "Force".into(),
                x_label: "time (s)".into(),
                y_label: "force (N)".into(),
                series: vec![
                    Series::solid("commanded |f_cm|", pick(&|r| r.fcm.norm()), plot::ORANGE),
                    Series::dashed("hand |f_h|", pick(&|r| r.fh.norm()), plot::GREEN),
                ],
                legend_lower_right: false,
            },
        ],
    )
}
