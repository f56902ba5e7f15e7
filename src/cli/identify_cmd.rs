//! `robofish identify`: the simulator fitted to this fish from its measured runs, and `identify
//! plan`, the profile that makes the coefficients identifiable.

use super::UsageError;
use super::output::{out, outln};
use crate::config::FishFile;
use crate::identify::coefficients::{Candidate, Coefficient, DEFAULT_FIT};
use crate::identify::report::{self, Report};
use crate::identify::{FitSettings, RunData, fit, held_out, plan, shooting, uncertainty};
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct IdentifyArgs {
    #[command(subcommand)]
    pub plan: Option<IdentifyCommand>,
    /// Runs to fit: recordings with a measured fish (a live session with --camera, or a track
    /// imported with `track import FILE --to RUN.rrd`)
    #[arg(value_name = "RUN", required = true)]
    pub runs: Vec<PathBuf>,
    /// The coefficients to fit, comma-separated: cn, ct, added-mass, lighthill, servo-lag,
    /// servo-speed, servo-torque, camera-delay [default: cn,ct,added-mass,lighthill,camera-delay]
    #[arg(long, value_name = "LIST")]
    pub fit: Option<String>,
    /// Runs kept out of the fit, on which the fitted simulator is judged
    #[arg(long = "hold-out", value_name = "RUN", num_args = 1..)]
    pub hold_out: Vec<PathBuf>,
    /// Where the report, the fitted fish file and the plots go [default:
    /// logs/identify-YYYYmmdd-HHMMSS]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite an earlier fit's results in --out
    #[arg(long)]
    pub force: bool,
    /// The multiple-shooting windows' length (s), 0.5 to 20
    #[arg(
        long,
        value_name = "S",
        default_value_t = 2.0,
        allow_negative_numbers = true
    )]
    pub window: f64,
    /// Candidates a particle swarm tries for a second start (Levenberg-Marquardt always starts
    /// from the fish file's values too; the better end is kept); 0: none, at most 20000
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub global_evaluations: usize,
    /// The particle swarm's seed
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[derive(Clone, Debug, Subcommand)]
pub enum IdentifyCommand {
    /// Write a profile whose segments make the coefficients identifiable at the tank.
    Plan(PlanArgs),
}

#[derive(Clone, Debug, Args)]
pub struct PlanArgs {
    /// Fish description file [default: the built-in profiles/fish-74cm.toml]
    #[arg(long, value_name = "FILE")]
    pub fish: Option<PathBuf>,
    /// The tank file: its floor's longer side bounds a straight segment
    #[arg(long, value_name = "FILE", conflicts_with = "run_m")]
    pub tank: Option<PathBuf>,
    /// The straight run the tank allows (m) without a tank file
    #[arg(
        long = "run-m",
        value_name = "M",
        default_value_t = 2.5,
        allow_negative_numbers = true
    )]
    pub run_m: f64,
    /// The profile to write
    #[arg(
        long,
        value_name = "FILE",
        default_value = "profiles/identify-plan.toml"
    )]
    pub out: PathBuf,
    /// Replace an existing profile there
    #[arg(long)]
    pub force: bool,
}

/// The most candidates `--global-evaluations` may ask of the swarm.
pub const MAX_GLOBAL_EVALUATIONS: usize = 20_000;

/// The files a fit writes in its folder.
pub const RESULT_FILES: [&str; 6] = [
    "report.txt",
    "report.json",
    "fish-identified.toml",
    "coefficients.svg",
    "speeds.svg",
    "identify.rrd",
];

pub fn run(args: IdentifyArgs) -> anyhow::Result<()> {
    if let Some(IdentifyCommand::Plan(p)) = args.plan {
        return plan_cmd(p);
    }
    let fitted = match &args.fit {
        Some(list) => Coefficient::parse_list(list).map_err(UsageError)?,
        None => DEFAULT_FIT.to_vec(),
    };
    if !(0.5..=20.0).contains(&args.window) {
        return Err(UsageError(format!(
            "--window {}: the windows are 0.5 to 20 s long",
            args.window
        ))
        .into());
    }
    if args.global_evaluations > MAX_GLOBAL_EVALUATIONS {
        return Err(UsageError(format!(
            "--global-evaluations {}: from 0 to {MAX_GLOBAL_EVALUATIONS} candidates (each swims \
             every window of every run; 20000 is hours)",
            args.global_evaluations
        ))
        .into());
    }
    for h in &args.hold_out {
        if args.runs.iter().any(|r| super::file_roles::same_file(r, h)) {
            return Err(UsageError(format!(
                "--hold-out {}: it is also a run to fit; a run held out must be one the fit \
                 does not see",
                h.display()
            ))
            .into());
        }
    }
    let out_dir = super::output_dir::given_or_dated(args.out.as_deref(), "identify");
    // No result may land on a run it reads (`--out` the runs' own folder is fine): checked
    // before a run is read.
    super::file_roles::FileRoles::new()
        .reads_all("RUN", args.runs.iter().map(PathBuf::as_path))
        .reads_all("--hold-out", args.hold_out.iter().map(PathBuf::as_path))
        .writes_in("--out", &out_dir, &RESULT_FILES)
        .check_against_inputs()?;
    let read = |paths: &[PathBuf]| -> anyhow::Result<Vec<RunData>> {
        paths
            .iter()
            .map(|p| RunData::read(p).map_err(|e| UsageError(e.to_string()).into()))
            .collect()
    };
    let runs = read(&args.runs)?;
    let held = read(&args.hold_out)?;
    let every: Vec<RunData> = runs.iter().chain(&held).cloned().collect();
    crate::identify::run_data::one_fish(&every).map_err(|e| UsageError(e.to_string()))?;
    let first = &runs[0];
    for r in &runs {
        if shooting::windows(std::slice::from_ref(r), args.window).is_empty() {
            return Err(UsageError(format!(
                "{}: its measured fish ({:.1} s, {} frames) gives no window of {} s with frames \
                 about its start; give longer runs or a shorter --window",
                r.name,
                r.measured_span_s(),
                r.measured.len(),
                args.window
            ))
            .into());
        }
    }
    super::output_dir::prepare("--out", &out_dir, &RESULT_FILES, args.force)?;
    let nominal = Candidate::of(first.fish.clone());
    let windows = shooting::windows(&runs, args.window);
    let settings = FitSettings {
        global_evaluations: args.global_evaluations,
        seed: args.seed,
        ..FitSettings::default()
    };
    let started = std::time::Instant::now();
    outln!(
        "fitting {} to {} run(s), {} windows of {} s",
        fitted
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", "),
        runs.len(),
        windows.len(),
        args.window
    );
    let result = fit(&nominal, &fitted, &runs, &windows, &settings, &|s| {
        eprintln!("  {s}");
    })?;
    let wall_s = started.elapsed().as_secs_f64();
    let assessed = uncertainty::assess(&result, &runs, &windows);
    let judged_on = if held.is_empty() { &runs } else { &held };
    let held_out = held_out::evaluate(&result.best, &nominal, judged_on);
    let names = |v: &[RunData]| v.iter().map(|r| r.name.clone()).collect();
    let report = Report::new(
        &result,
        assessed,
        held_out,
        (names(&runs), names(&held)),
        args.window,
        windows.len(),
        wall_s,
    );
    let text = report.text();
    let fish_file: FishFile = first.fish_file.clone().unwrap_or_else(FishFile::prototype);
    let fish_text = report::fitted_fish_file(&fish_file, &result, &out_dir.join(RESULT_FILES[2]))
        .map_err(|e| anyhow::anyhow!("the fitted fish file does not validate: {e}"))?;
    let put = |name: &str, bytes: &[u8]| -> anyhow::Result<()> {
        let path = out_dir.join(name);
        crate::config::write::replace_file(&path, bytes)
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))
    };
    put(RESULT_FILES[0], text.as_bytes())?;
    put(
        RESULT_FILES[1],
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    put(RESULT_FILES[2], fish_text.as_bytes())?;
    put(
        RESULT_FILES[3],
        report::coefficients_svg(&report)
            .map_err(|e| anyhow::anyhow!("coefficients.svg: {e}"))?
            .as_bytes(),
    )?;
    put(
        RESULT_FILES[4],
        report::speeds_svg(&report)
            .map_err(|e| anyhow::anyhow!("speeds.svg: {e}"))?
            .as_bytes(),
    )?;
    let predicted = crate::identify::predicted::predicted_runs(
        &result.best,
        &nominal,
        &runs,
        &held,
        args.window,
    );
    write_recording(
        &out_dir.join(RESULT_FILES[5]),
        &crate::identify::predicted::recording(&predicted, format!("```\n{text}\n```")),
    )?;
    out!("{text}");
    outln!(
        "\n  {} files in {}; the fish file swum with is unchanged",
        RESULT_FILES.len(),
        out_dir.display()
    );
    Ok(())
}

/// Writes the fit's recording at `path` (a regular file of an earlier fit there is replaced:
/// the folder was prepared for it).
fn write_recording(
    path: &Path,
    w: &crate::recording::fit_recording::FitRecording,
) -> anyhow::Result<()> {
    use crate::recording::output_file::OwnedFile;
    let mut owned = OwnedFile::create(path, crate::recording::Existing::Replace)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    if let Err(e) = crate::recording::fit_recording::write(w, owned.file()) {
        owned.remove();
        anyhow::bail!("cannot write {}: {e}", path.display());
    }
    Ok(())
}

fn plan_cmd(args: PlanArgs) -> anyhow::Result<()> {
    super::file_roles::FileRoles::new()
        .reads_if("--fish", args.fish.as_deref())
        .reads_if("--tank", args.tank.as_deref())
        .writes("--out", &args.out)
        .check(args.force)?;
    let file = super::args::load_fish(args.fish.as_deref())?;
    let (lo, hi) = (0.5, 100.0);
    let run_m = match &args.tank {
        Some(t) => {
            let tank = crate::config::tank_file::TankFile::load(t)
                .map_err(|e| UsageError(e.to_string()))?;
            let run_m = tank.floor_m.0.max(tank.floor_m.1);
            if !(lo..=hi).contains(&run_m) {
                return Err(UsageError(format!(
                    "--tank {}: its floor is {} x {} m, and a plan needs a longer side of \
                     {lo} to {hi} m to swim its straight segments in",
                    t.display(),
                    tank.floor_m.0,
                    tank.floor_m.1
                ))
                .into());
            }
            run_m
        }
        None => args.run_m,
    };
    if !(lo..=hi).contains(&run_m) {
        return Err(UsageError(format!(
            "--run-m {run_m}: the straight run the tank allows is {lo} to {hi} m"
        ))
        .into());
    }
    let (segments, notes) = plan::fit_to_tank(&file.fish, plan::segments(), run_m);
    let fish_path = (!file.builtin).then(|| file.path.clone());
    let profile = plan::profile(&file.fish, &segments, fish_path.as_deref());
    let text = profile.to_toml();
    // What is written must be a profile robofish plays.
    crate::config::profile::Profile::parse(&args.out, &text, &file.fish, &file.limits)
        .map_err(|e| anyhow::anyhow!("the plan does not validate as a profile: {e}"))?;
    super::output::write_out(&args.out, args.force, text.as_bytes(), "--out")?;
    outln!(
        "wrote {} ({:.0} s, {} segments, each followed by a {:.0} s rest)",
        args.out.display(),
        profile.duration_s(),
        segments.len(),
        plan::REST_S
    );
    for s in &segments {
        outln!(
            "  {:<11} {:.1} Hz {:.2} BL {:+3.0} deg {:>3.0} s  pins {}",
            s.what,
            s.frequency_hz,
            s.tail_amplitude_bl,
            s.steering_deg,
            s.duration_s,
            s.pins
        );
    }
    for n in &notes {
        outln!("  shortened to stay in the tank: {n}");
    }
    outln!(
        "  open loop: nothing steers the fish away from the walls; aim it down the tank's length \
         before each straight segment, and stop it (Space) if it heads for a wall. Record each \
         segment with the camera and give the runs to `robofish identify`."
    );
    Ok(())
}
