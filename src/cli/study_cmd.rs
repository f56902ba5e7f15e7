//! `robofish study`: the paper's parameter studies on the simulator.

use super::output::{out, outln};
use crate::study::{Grid, StudyName, claims, output, run_studies};
use clap::Args;
use std::path::PathBuf;

#[derive(Clone, Debug, Args)]
pub struct StudyArgs {
    /// Studies to run: gaits, tbf, amplitude, yaw, wavelength, efficiency [default: all]
    #[arg(value_name = "NAME", value_parser = |s: &str| s.parse::<StudyName>())]
    pub names: Vec<StudyName>,
    /// Where the CSVs, plots, recording and summary go [default: logs/study-YYYYmmdd-HHMMSS]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite an earlier run's results in --out
    #[arg(long)]
    pub force: bool,
    /// Fish description file [default: the built-in profiles/fish-74cm.toml]
    #[arg(long, value_name = "FILE")]
    pub fish: Option<PathBuf>,
    /// A reduced grid: the same shapes at a fraction of the runs
    #[arg(long)]
    pub quick: bool,
}

pub fn run(args: StudyArgs) -> anyhow::Result<()> {
    let file = super::args::load_fish(args.fish.as_deref())?;
    let mut names = if args.names.is_empty() {
        StudyName::ALL.to_vec()
    } else {
        args.names.clone()
    };
    names.sort();
    names.dedup();
    let grid = if args.quick {
        Grid::reduced()
    } else {
        Grid::full()
    };
    let out = super::output_dir::given_or_dated(args.out.as_deref(), "study");
    // Before the studies: an unusable folder is found now, not after the runs.
    super::output_dir::prepare_reading(
        "--out",
        &out,
        &output::FIXED_FILE_NAMES,
        args.force,
        super::file_roles::FileRoles::new().reads_if("--fish", args.fish.as_deref()),
    )?;
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {bar:40} {pos} runs  {elapsed_precise}")
            .expect("a valid template"),
    );
    let started = std::time::Instant::now();
    let results = run_studies(&file.fish, &names, &grid, &|n| {
        bar.set_length(bar.length().unwrap_or(0).max(n as u64));
        bar.set_position(n as u64);
    });
    bar.finish_and_clear();
    let results = results.map_err(|e| {
        let fish = if file.builtin {
            "the built-in fish file".to_string()
        } else {
            file.path.display().to_string()
        };
        anyhow::Error::new(e).context(format!("{fish}: its fish cannot be studied"))
    })?;
    let wall = started.elapsed().as_secs_f64();
    let claims = claims::evaluate(&results);
    let written = output::write_all(&results, &claims, &out)?;
    out!("{}", output::summary(&results, &claims));
    outln!(
        "\n  wall time {wall:.2} s on {} threads; {} files in {}",
        rayon::current_num_threads(),
        written.len(),
        out.display()
    );
    Ok(())
}
