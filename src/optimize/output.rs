//! What `robofish optimize` writes: every candidate as CSV, the front as SVG and as a Rerun
//! recording, the winners as presets in a copy of the fish file and as a profile ready to play.

use super::{Evaluated, OptimizeOutcome, Winner};
use crate::config::FishFile;
use crate::config::fish_file::MAX_PRESETS;
use crate::config::profile::{Interpolation, Keyframe, Profile};
use crate::model::{GaitKind, Param};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Presets written by an earlier run start with this, and are replaced.
pub const PRESET_PREFIX: &str = "opt ";

/// Every candidate, one row each.
pub fn points_csv(outcome: &OptimizeOutcome) -> String {
    let mut o = String::from(
        "phase,frequency_hz,tail_amplitude_bl,wavelength_m,envelope_ratio,dt_s,swims,speed_m_s,speed_bl_s,cost_of_transport_j_m,mean_joint_power_w,command_rate_ratio,torque_ratio,torque_limited_share,feasible,on_front,refused\n",
    );
    let on_front = |e: &Evaluated| outcome.front.iter().any(|f| f.settings == e.settings);
    for (phase, e) in &outcome.archive {
        let s = &e.settings;
        let _ = write!(
            o,
            "{phase},{},{},{},{},{},",
            s.frequency_hz, s.tail_amplitude_bl, s.wavelength_m, s.envelope_ratio, e.dt_s
        );
        match &e.figures {
            Some(f) => {
                let _ = write!(
                    o,
                    "true,{},{},{},{},{},{},{},",
                    f.speed_m_s,
                    f.speed_bl_s,
                    f.cost_of_transport_j_m,
                    f.mean_joint_power_w,
                    f.command_rate_ratio,
                    f.torque_ratio,
                    f.torque_limited_share
                );
            }
            None => o.push_str("false,,,,,,,,"),
        }
        let refused = e.refused.as_deref().unwrap_or("").replace('"', "'");
        let _ = writeln!(
            o,
            "{},{},\"{refused}\"",
            e.feasible(outcome.constraints),
            on_front(e)
        );
    }
    o
}

/// Speed against cost of transport: every feasible candidate, the infeasible ones that swam,
/// the front, the winners and the study grid's best.
pub fn front_svg(outcome: &OptimizeOutcome, path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    crate::config::write::clear_for_new_file(path)?;
    let swam: Vec<(&Evaluated, (f64, f64))> = outcome
        .archive
        .iter()
        .filter_map(|(_, e)| {
            e.figures
                .map(|f| (e, (f.speed_m_s, f.cost_of_transport_j_m)))
        })
        .collect();
    if swam.is_empty() {
        return Ok(());
    }
    let x1 = swam.iter().map(|(_, p)| p.0).fold(0.0, f64::max) * 1.05;
    let cot_of_front = outcome
        .front
        .iter()
        .filter_map(|e| e.figures.map(|f| f.cost_of_transport_j_m))
        .fold(0.0, f64::max);
    // Infeasible points can cost far more: the plot keeps to where the front is.
    let y1 = (cot_of_front * 1.6).max(0.1);
    let root = SVGBackend::new(path, (960, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "robofish optimize: speed against cost of transport",
            ("sans-serif", 22),
        )
        .margin(18)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x1, 0.0..y1)?;
    chart
        .configure_mesh()
        .x_desc("steady speed U (m/s)")
        .y_desc("cost of transport P/U (J/m)")
        .draw()?;
    let grey = RGBColor(170, 170, 170);
    let pink = RGBColor(235, 150, 150);
    let inside = |p: &(f64, f64)| p.1 <= y1;
    chart
        .draw_series(
            swam.iter()
                .filter(|(e, p)| !e.feasible(outcome.constraints) && inside(p))
                .map(|(_, p)| Cross::new(*p, 3, pink.stroke_width(1))),
        )?
        .label("swam, beyond the servo's limits")
        .legend(move |(x, y)| Cross::new((x + 10, y), 3, pink.stroke_width(1)));
    chart
        .draw_series(
            swam.iter()
                .filter(|(e, p)| e.feasible(outcome.constraints) && inside(p))
                .map(|(_, p)| Circle::new(*p, 2, grey.filled())),
        )?
        .label("feasible")
        .legend(move |(x, y)| Circle::new((x + 10, y), 2, grey.filled()));
    let front: Vec<(f64, f64)> = outcome
        .front
        .iter()
        .filter_map(|e| e.figures.map(|f| (f.speed_m_s, f.cost_of_transport_j_m)))
        .collect();
    chart
        .draw_series(LineSeries::new(front.clone(), BLUE.stroke_width(2)))?
        .label("front (fastest for its cost)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(
            outcome
                .winners
                .iter()
                .filter_map(|w| {
                    w.evaluated
                        .figures
                        .map(|f| (f.speed_m_s, f.cost_of_transport_j_m))
                })
                .map(|p| TriangleMarker::new(p, 8, RED.filled())),
        )?
        .label("winners (at the live step)")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, RED.filled()));
    chart
        .draw_series(
            outcome
                .grid
                .iter()
                .filter_map(|g| {
                    g.evaluated
                        .figures
                        .map(|f| (f.speed_m_s, f.cost_of_transport_j_m))
                })
                .map(|p| {
                    Rectangle::new(
                        [
                            (p.0 - x1 * 0.006, p.1 - y1 * 0.01),
                            (p.0 + x1 * 0.006, p.1 + y1 * 0.01),
                        ],
                        GREEN.filled(),
                    )
                }),
        )?
        .label("best of the study's grid")
        .legend(|(x, y)| Rectangle::new([(x + 6, y - 4), (x + 14, y + 4)], GREEN.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// A winner's preset name, as the TUI lists it.
fn preset_name(w: &Winner) -> String {
    format!("{PRESET_PREFIX}{}", w.label)
}

/// The fish file's text with the winners as presets: the presets of an earlier run replaced,
/// the operator's own kept (as many as fit beside the winners in keys 1 to 9). Comments and
/// layout survive (the file is edited, not re-written).
pub fn fish_with_presets(file: &FishFile, winners: &[Winner]) -> anyhow::Result<String> {
    let mut doc: toml_edit::DocumentMut = file.text.parse()?;
    let mut kept = toml_edit::ArrayOfTables::new();
    if let Some(existing) = doc.get("presets").and_then(|p| p.as_array_of_tables()) {
        for t in existing.iter() {
            let ours = t
                .get("name")
                .and_then(|n| n.as_str())
                .is_some_and(|n| n.starts_with(PRESET_PREFIX));
            if !ours && kept.len() + winners.len() < MAX_PRESETS {
                kept.push(t.clone());
            }
        }
    }
    for w in winners.iter().take(MAX_PRESETS) {
        let s = &w.evaluated.settings;
        let mut t = toml_edit::Table::new();
        t["name"] = toml_edit::value(preset_name(w));
        t["frequency_hz"] = toml_edit::value(s.frequency_hz);
        t["tail_amplitude_bl"] = toml_edit::value(s.tail_amplitude_bl);
        t["wavelength_m"] = toml_edit::value(s.wavelength_m);
        t["envelope_ratio"] = toml_edit::value(s.envelope_ratio);
        kept.push(t);
    }
    doc.insert("presets", toml_edit::Item::ArrayOfTables(kept));
    Ok(doc.to_string())
}

/// A profile that swims each winner in turn for `hold_s`, fastest first.
pub fn winners_profile(winners: &[Winner], fish_file_name: &str, hold_s: f64) -> Profile {
    let mut keyframes = vec![];
    for (i, w) in winners.iter().enumerate() {
        let s = &w.evaluated.settings;
        let mut k = Keyframe::at(i as f64 * hold_s);
        // The winners' settings are already at the written precision (`evaluate::rounded`).
        k.set(Param::Frequency, s.frequency_hz);
        k.set(Param::Amplitude, s.tail_amplitude_bl);
        k.set(Param::Wavelength, s.wavelength_m);
        k.set(Param::EnvelopeRatio, s.envelope_ratio);
        k.set(Param::Steering, 0.0);
        k.gait = Some(GaitKind::Lighthill);
        keyframes.push(k);
    }
    keyframes.push(Keyframe::at(winners.len() as f64 * hold_s));
    Profile {
        name: "optimized".into(),
        description: format!(
            "The gaits robofish optimize found, {hold_s} s each: {}.",
            winners
                .iter()
                .map(|w| w.label.as_str())
                .collect::<Vec<_>>()
                .join("; ")
        ),
        fish: Some(PathBuf::from(fish_file_name)),
        interpolation: Interpolation::Hold,
        looped: false,
        keyframes,
        route_m: vec![],
    }
}

/// The files [`write_all`] writes, by name.
pub const FILE_NAMES: [&str; 7] = [
    "points.csv",
    "summary.txt",
    "results.json",
    "fish-optimized.toml",
    "optimized.toml",
    "front.svg",
    "optimize.rrd",
];

/// Writes everything into `dir` and returns the files written.
pub fn write_all(
    outcome: &OptimizeOutcome,
    file: &FishFile,
    summary: &str,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    let mut written = vec![];
    let mut put = |name: &str, bytes: &[u8]| -> anyhow::Result<()> {
        let path = dir.join(name);
        crate::config::write::replace_file(&path, bytes)
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
        written.push(path);
        Ok(())
    };
    put("points.csv", points_csv(outcome).as_bytes())?;
    put("summary.txt", summary.as_bytes())?;
    put(
        "results.json",
        serde_json::to_string_pretty(outcome)?.as_bytes(),
    )?;
    let fish_name = "fish-optimized.toml";
    let fish_text = fish_with_presets(file, &outcome.winners)?;
    // The copy must be a fish file robofish reads, with the winners as its presets.
    let fish_copy = FishFile::parse(&dir.join(fish_name), &fish_text)
        .map_err(|e| anyhow::anyhow!("the fish file with the winners does not validate: {e}"))?;
    put(fish_name, fish_text.as_bytes())?;
    let profile = winners_profile(&outcome.winners, fish_name, 30.0);
    let profile_text = profile.to_toml();
    Profile::parse(
        &dir.join("optimized.toml"),
        &profile_text,
        &fish_copy.fish,
        &fish_copy.limits,
    )
    .map_err(|e| anyhow::anyhow!("the profile of the winners does not validate: {e}"))?;
    put("optimized.toml", profile_text.as_bytes())?;
    let svg = dir.join("front.svg");
    front_svg(outcome, &svg).map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", svg.display()))?;
    written.push(svg);
    let rrd = dir.join("optimize.rrd");
    write_recording(outcome, summary, &rrd)?;
    written.push(rrd);
    Ok(written)
}

/// The same in a Rerun recording: every candidate as a point under `optimize/feasible` or
/// `optimize/infeasible`, the front as a line strip, the winners and the grid's best labelled
/// (the grid's labels on hover), and the summary as the report. A point sits at (U in m/s,
/// minus the cost of transport in J/m): Rerun's 2D view draws y downward, so the minus puts the
/// costlier gaits higher, as in `front.svg`.
fn write_recording(outcome: &OptimizeOutcome, summary: &str, path: &Path) -> anyhow::Result<()> {
    crate::config::write::clear_for_new_file(path)?;
    let rec = rerun::RecordingStreamBuilder::new("robofish-optimize").save(path)?;
    crate::study::output::log_start_and_report(&rec, "optimize", summary)?;
    let at = |e: &Evaluated| {
        e.figures
            .map(|f| [f.speed_m_s as f32, -f.cost_of_transport_j_m as f32])
    };
    let (ok, beyond): (Vec<&Evaluated>, Vec<&Evaluated>) = outcome
        .archive
        .iter()
        .map(|(_, e)| e)
        .filter(|e| e.figures.is_some())
        .partition(|e| e.feasible(outcome.constraints));
    rec.log_static(
        "optimize/feasible",
        &rerun::Points2D::new(ok.iter().filter_map(|e| at(e)))
            .with_colors([rerun::Color::from_rgb(150, 150, 150)])
            .with_radii([0.004]),
    )?;
    rec.log_static(
        "optimize/infeasible",
        &rerun::Points2D::new(beyond.iter().filter_map(|e| at(e)))
            .with_colors([rerun::Color::from_rgb(230, 140, 140)])
            .with_radii([0.004]),
    )?;
    rec.log_static(
        "optimize/front",
        &rerun::LineStrips2D::new([outcome.front.iter().filter_map(at).collect::<Vec<_>>()])
            .with_colors([rerun::Color::from_rgb(40, 80, 220)]),
    )?;
    let label = |e: &Evaluated, what: &str| {
        let s = &e.settings;
        format!(
            "{what}: {:.2} Hz, {:.3} BL, {:.2} m, r {:.3}",
            s.frequency_hz, s.tail_amplitude_bl, s.wavelength_m, s.envelope_ratio
        )
    };
    rec.log_static(
        "optimize/winners",
        &rerun::Points2D::new(outcome.winners.iter().filter_map(|w| at(&w.evaluated)))
            .with_labels(
                outcome
                    .winners
                    .iter()
                    .map(|w| label(&w.evaluated, &w.label)),
            )
            .with_colors([rerun::Color::from_rgb(220, 40, 40)])
            .with_radii([0.01]),
    )?;
    rec.log_static(
        "optimize/grid_best",
        &rerun::Points2D::new(outcome.grid.iter().filter_map(|g| at(&g.evaluated)))
            .with_labels(
                outcome
                    .grid
                    .iter()
                    .map(|g| label(&g.evaluated, &format!("grid, {}", g.label))),
            )
            .with_colors([rerun::Color::from_rgb(40, 160, 60)])
            .with_radii([0.008])
            .with_show_labels(false),
    )?;
    rec.flush_blocking()?;
    Ok(())
}
