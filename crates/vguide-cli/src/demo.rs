//! `vguide demo`: from a recorded demonstration to a guide, and back to pictures.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use vguide_demo::import::Units;
use vguide_demo::{Guide, ImportOptions, Shape, SynthOptions, synthesise};

/// `vguide demo …`
#[derive(Subcommand)]
pub enum Command {
    /// Turn a recorded demonstration (CSV with t,x,y,z) into a guide file (JSON).
    Import(ImportArgs),
    /// Print a guide's length, duration, speeds and pauses; optionally plot it.
    Inspect(InspectArgs),
    /// Make a synthetic demonstration with tremor, sensor noise and pauses.
    Synth(SynthArgs),
    /// Record a demonstration on a device (a free fixture, the plain proxy): every tick's
    /// position as t,x,y,z in a CSV that `demo import` reads, the session log beside it.
    Record(crate::demo_record::Args),
}

/// Units of positions in a CSV.
#[derive(Clone, Copy, ValueEnum)]
pub enum UnitArg {
    /// Metres.
    M,
    /// Millimetres (device-native recordings).
    Mm,
}

/// Options of `vguide demo import`.
#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct ImportArgs {
    /// Demonstration CSV: a header naming t, x, y, z (s and m, or --units mm); extra columns are ignored.
    pub file: PathBuf,
    /// The guide file to write (JSON).
    #[arg(long, value_name = "GUIDE.json")]
    pub out: PathBuf,
    /// Units of the positions in FILE.
    #[arg(long, value_enum, default_value = "m")]
    pub units: UnitArg,
    /// Position smoothing window (local quadratic / Savitzky-Golay), s.
    #[arg(long, default_value_t = ImportOptions::default().position_window_s)]
    pub position_window: f64,
    /// Speed smoothing window, s.
    #[arg(long, default_value_t = ImportOptions::default().speed_window_s)]
    pub speed_window: f64,
    /// Polynomial degree of both filters (1-3).
    #[arg(long, default_value_t = ImportOptions::default().filter_order)]
    pub filter_order: usize,
    /// A pause is speed below this, m/s ...
    #[arg(long, default_value_t = ImportOptions::default().pause_speed)]
    pub pause_speed: f64,
    /// ... for at least this long, s.
    #[arg(long, default_value_t = ImportOptions::default().pause_min_s)]
    pub pause_min: f64,
    /// Arclength step of the resampled path, m.
    #[arg(long, default_value_t = ImportOptions::default().resample_step_m)]
    pub resample_step: f64,
}

/// Options of `vguide demo inspect`.
#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct InspectArgs {
    /// A guide file from `vguide demo import`.
    pub guide: PathBuf,
    /// Print JSON (length_m, duration_s, samples, speed_mean, speed_max, pauses, …).
    #[arg(long)]
    pub json: bool,
    /// Draw the path in three projections and the speed against arclength, pauses marked.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
}

/// Shapes for `synth`.
#[derive(Clone, Copy, ValueEnum)]
pub enum ShapeArg {
    /// 4 × size along +x.
    Line,
    /// One lap, radius = size.
    Circle,
    /// A figure-eight crossing itself twice.
    Figure8,
    /// Two turns, radius = size.
    Helix,
    /// Five alternating semicircular arcs, like a running stitch.
    Suture,
}

/// Options of `vguide demo synth`.
#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct SynthArgs {
    /// Shape to draw.
    #[arg(long, value_enum)]
    pub shape: ShapeArg,
    /// Sample rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Tremor amplitude (8-12 Hz), mm; sensor noise is half of it, RMS.
    #[arg(long, default_value_t = 0.2)]
    pub noise_mm: f64,
    /// A pause as ARCLENGTH_M:SECONDS (repeatable), e.g. --pause 0.1:1.0.
    #[arg(long, value_name = "S:SECONDS")]
    pub pause: Vec<String>,
    /// Cruise speed, m/s.
    #[arg(long, default_value_t = 0.05)]
    pub speed: f64,
    /// Shape size, m (circle and helix radius; see --shape).
    #[arg(long, default_value_t = 0.05)]
    pub size: f64,
    /// Random seed (the same seed gives the same file).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write positions in mm instead of m.
    #[arg(long, value_enum, default_value = "m")]
    pub units: UnitArg,
    /// The CSV to write (t,x,y,z).
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
}

/// Runs a `demo` subcommand.
pub fn run(command: &Command) -> Result<()> {
    match command {
        Command::Import(a) => import(a),
        Command::Inspect(a) => inspect(a),
        Command::Synth(a) => synth(a),
        Command::Record(a) => crate::demo_record::run(a),
    }
}

fn import(a: &ImportArgs) -> Result<()> {
    let options = ImportOptions {
        units: match a.units {
            UnitArg::M => Units::Metres,
            UnitArg::Mm => Units::Millimetres,
        },
        position_window_s: a.position_window,
        speed_window_s: a.speed_window,
        filter_order: a.filter_order,
        pause_speed: a.pause_speed,
        pause_min_s: a.pause_min,
        resample_step_m: a.resample_step,
        ..ImportOptions::default()
    };
    let guide = vguide_demo::import(&a.file, &options)?;
    guide.save(&a.out)?;
    let s = guide.summary();
    eprintln!(
        "read {} rows ({} exact duplicates dropped); path {:.4} m over {:.3} s, {} pause(s); wrote {}",
        guide.provenance.rows_read,
        guide.provenance.duplicates_dropped,
        s.length_m,
        s.duration_s,
        s.pauses.len(),
        a.out.display()
    );
    Ok(())
}

fn inspect(a: &InspectArgs) -> Result<()> {
    let guide = Guide::load(&a.guide)?;
    let s = guide.summary();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        println!("guide     {}", a.guide.display());
        println!(
            "source    {} ({} Hz, {})",
            guide.provenance.source,
            guide.provenance.sample_rate_hz.round(),
            guide.provenance.source_units
        );
        println!("length    {:.4} m", s.length_m);
        println!("duration  {:.3} s", s.duration_s);
        println!(
            "samples   {} (path: {} points every {} mm)",
            s.samples,
            s.path_points,
            guide.provenance.resample_step_m * 1e3
        );
        println!(
            "speed     min {:.4}  mean {:.4} (while moving)  max {:.4} m/s",
            s.speed_min, s.speed_mean, s.speed_max
        );
        if s.pauses.is_empty() {
            println!("pauses    none");
        }
        for (i, p) in s.pauses.iter().enumerate() {
            println!(
                "pause {}   at s = {:.4} m for {:.3} s",
                i + 1,
                p.s,
                p.dwell_s
            );
        }
    }
    if let Some(path) = &a.plot {
        vguide_report::guide::guide_figure(path, &guide)?;
    }
    Ok(())
}

fn synth(a: &SynthArgs) -> Result<()> {
    let mut pauses = Vec::new();
    for spec in &a.pause {
        let Some((s, d)) = spec.split_once(':') else {
            bail!("--pause {spec:?}: expected ARCLENGTH_M:SECONDS, e.g. 0.1:1.0");
        };
        let s: f64 = s
            .trim()
            .parse()
            .with_context(|| format!("--pause {spec:?}: arclength {s:?} is not a number"))?;
        let d: f64 = d
            .trim()
            .parse()
            .with_context(|| format!("--pause {spec:?}: seconds {d:?} is not a number"))?;
        pauses.push((s, d));
    }
    let options = SynthOptions {
        shape: match a.shape {
            ShapeArg::Line => Shape::Line,
            ShapeArg::Circle => Shape::Circle,
            ShapeArg::Figure8 => Shape::Figure8,
            ShapeArg::Helix => Shape::Helix,
            ShapeArg::Suture => Shape::Suture,
        },
        size: a.size,
        rate_hz: a.rate,
        speed: a.speed,
        noise_m: a.noise_mm * 1e-3,
        pauses,
        seed: a.seed,
        ..SynthOptions::default()
    };
    let synth = synthesise(&options)?;
    let scale = match a.units {
        UnitArg::M => 1.0,
        UnitArg::Mm => 1e3,
    };
    synth.write_csv(&a.out, scale)?;
    // The ground truth on stdout, for scripts and tests.
    println!("{}", serde_json::to_string(&synth.truth)?);
    eprintln!(
        "wrote {} samples to {}",
        synth.truth.samples,
        a.out.display()
    );
    Ok(())
}
