//! `robofish optimize`: the best gait for this fish under its servos (docs/optimize.md).

use super::UsageError;
use super::output::{out, outln};
use crate::optimize::{
    Constraints, Evaluated, Objective, OptimizeError, OptimizeOutcome, OptimizeSpec, SearchSpace,
    optimize, output,
};
use clap::{Args, ValueEnum};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Candidates swum by default: about 20 s on two cores at the prototype's limits.
pub const DEFAULT_BUDGET: usize = 3000;
/// The budget's range: fewer cannot fill a swarm; more is hours.
pub const BUDGET_RANGE: (usize, usize) = (20, 200_000);
/// `--speed` must be a positive speed a fish of this kind could swim.
pub const MAX_SPEED_M_S: f64 = 20.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ObjectiveArg {
    /// The fastest steady swimming
    Speed,
    /// The lowest cost of transport at --speed U or faster
    Cot,
    /// The front of speed against cost of transport
    SpeedAtCot,
}

#[derive(Clone, Debug, Args)]
pub struct OptimizeArgs {
    /// What to look for
    #[arg(long, value_enum, default_value = "speed")]
    pub objective: ObjectiveArg,
    /// The speed for --objective cot, in m/s
    #[arg(long, value_name = "U", allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Fish description file [default: the built-in profiles/fish-74cm.toml]
    #[arg(long, value_name = "FILE")]
    pub fish: Option<PathBuf>,
    /// Candidate gaits to swim, in all (each a run from rest to its report window)
    #[arg(long, value_name = "N", default_value_t = DEFAULT_BUDGET)]
    pub budget: usize,
    /// servo: the commanded joint rate within the servo's top speed (the motor's torque is
    /// limited in the simulation itself); none: only the operator's limits and the chord fit
    #[arg(long, value_enum, default_value = "servo")]
    pub constraints: Constraints,
    /// Where the CSV, plot, recording, fish file and profile go [default: logs/optimize-YYYYmmdd-HHMMSS]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite an earlier run's results in --out
    #[arg(long)]
    pub force: bool,
    /// The search's random seed: the same seed, the same result
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

fn objective(args: &OptimizeArgs) -> Result<Objective, UsageError> {
    match (args.objective, args.speed) {
        (ObjectiveArg::Cot, None) => Err(UsageError(
            "--objective cot needs --speed U, the speed in m/s to swim at least".into(),
        )),
        (ObjectiveArg::Cot, Some(u)) if !(u > 0.0 && u <= MAX_SPEED_M_S) => Err(UsageError(
            format!("--speed {u}: it must be a speed above 0 and at most {MAX_SPEED_M_S} m/s"),
        )),
        (ObjectiveArg::Cot, Some(u)) => Ok(Objective::Cot { speed_m_s: u }),
        (_, Some(_)) => Err(UsageError(
            "--speed is for --objective cot (the speed to swim at least)".into(),
        )),
        (ObjectiveArg::Speed, None) => Ok(Objective::Speed),
        (ObjectiveArg::SpeedAtCot, None) => Ok(Objective::SpeedAtCot),
    }
}

pub fn run(args: OptimizeArgs) -> anyhow::Result<()> {
    let objective = objective(&args)?;
    let (lo, hi) = BUDGET_RANGE;
    if !(lo..=hi).contains(&args.budget) {
        return Err(UsageError(format!(
            "--budget {}: it must be from {lo} to {hi} candidate gaits",
            args.budget
        ))
        .into());
    }
    let file = super::args::load_fish(args.fish.as_deref())?;
    let spec = OptimizeSpec {
        fish: file.fish.clone(),
        space: SearchSpace::from_limits(&file.limits),
        objective,
        constraints: args.constraints,
        budget: args.budget,
        seed: args.seed,
        live_dt_s: file.dt_s,
    };
    let out = super::output_dir::given_or_dated(args.out.as_deref(), "optimize");
    // Before the search: an unusable folder is found now, not after minutes of work.
    super::output_dir::prepare_reading(
        "--out",
        &out,
        &output::FILE_NAMES,
        args.force,
        super::file_roles::FileRoles::new().reads_if("--fish", args.fish.as_deref()),
    )?;
    let bar = indicatif::ProgressBar::new(args.budget as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} {bar:40} {pos}/{len} candidates  {elapsed_precise}",
        )
        .expect("a valid template"),
    );
    let started = std::time::Instant::now();
    let result = optimize(&spec, &|| bar.inc(1));
    bar.finish_and_clear();
    let outcome = match result {
        Ok(o) => o,
        Err(e @ OptimizeError::NothingFeasible { .. }) => {
            return Err(UsageError(e.to_string()).into());
        }
        Err(e) => return Err(e.into()),
    };
    let wall = started.elapsed().as_secs_f64();
    let summary = summary(&outcome, &file.path.display().to_string(), wall);
    let written = output::write_all(&outcome, &file, &summary, &out)?;
    out!("{summary}");
    outln!(
        "\n  {} files in {}; play the winners with\n    robofish play {} --on sim\n  or swim them at the tank from their presets (keys 1-9) with --fish {}",
        written.len(),
        out.display(),
        out.join("optimized.toml").display(),
        out.join("fish-optimized.toml").display()
    );
    Ok(())
}

fn gait_line(e: &Evaluated) -> String {
    let s = &e.settings;
    let mut line = format!(
        "TBF {:.2} Hz, amplitude {:.3} BL, wavelength {:.2} m, envelope {:.3}",
        s.frequency_hz, s.tail_amplitude_bl, s.wavelength_m, s.envelope_ratio
    );
    if let Some(f) = e.figures {
        let _ = write!(
            line,
            "\n      U {:.3} m/s ({:.2} BL/s), cost of transport {:.3} J/m, commanded rate {:.0} % of the servo's top speed, at the motor's torque limit {:.0} % of the time",
            f.speed_m_s,
            f.speed_bl_s,
            f.cost_of_transport_j_m,
            100.0 * f.command_rate_ratio,
            100.0 * f.torque_limited_share
        );
    }
    line
}

/// What the search found, for the terminal and `summary.txt`.
pub fn summary(o: &OptimizeOutcome, fish: &str, wall_s: f64) -> String {
    let mut s = String::new();
    let feasible = o
        .archive
        .iter()
        .filter(|(_, e)| e.feasible(o.constraints))
        .count();
    let _ = writeln!(
        s,
        "robofish optimize: {:?} under {:?} constraints, fish {fish}, seed {}\n  {} candidates swum ({} feasible, {} on the front) in {wall_s:.1} s on {} threads",
        o.objective,
        o.constraints,
        o.seed,
        o.archive.len(),
        feasible,
        o.front.len(),
        rayon::current_num_threads()
    );
    for w in &o.winners {
        let binding = if w.binding.is_empty() {
            "none (an interior optimum)".to_string()
        } else {
            w.binding
                .iter()
                .map(|b| b.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            s,
            "\n  {} (swum again at the live step, {} ms):",
            w.label,
            w.evaluated.dt_s * 1e3
        );
        let _ = writeln!(s, "    {}", gait_line(&w.evaluated));
        let _ = writeln!(s, "    binding: {binding}");
        if let Some(moved) = &w.moved {
            let _ = writeln!(s, "    moved: {moved}");
        }
        if let Some(g) = o.grid.iter().find(|g| g.label == w.label) {
            let _ = writeln!(s, "    best of the study's grid ({} points):", g.points);
            let _ = writeln!(s, "    {}", gait_line(&g.evaluated));
        }
    }
    s
}
