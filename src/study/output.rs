//! What a study leaves behind: a CSV per table, an SVG per plot, one Rerun recording with the
//! same plots, and the terminal summary.

use super::claims::Claim;
use super::runner::{Plot, Row, StudyResults};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

pub fn table_csv(rows: &[Row], x_name: &str) -> String {
    let mut o = format!(
        "curve,swept_{x_name},frequency_hz,tail_amplitude_bl,wavelength_m,envelope_ratio,speed_m_s,speed_bl_s,yaw_amplitude_deg,strouhal,lighthill_efficiency,froude_efficiency,cost_of_transport_j_m,servo_rate_ratio,peak_torque_n_m,torque_limited_share,note\n"
    );
    for r in rows {
        let _ = write!(o, "{},{}", csv_field(&r.curve), r.x);
        match &r.metrics {
            Some(m) => {
                let _ = write!(
                    o,
                    ",{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    m.gait.frequency_hz,
                    m.gait.tail_amplitude_bl,
                    m.gait.wavelength_m,
                    m.gait.envelope_ratio,
                    m.speed_m_s,
                    m.speed_bl_s,
                    m.yaw_amplitude_deg,
                    opt(m.strouhal),
                    m.lighthill_efficiency,
                    opt(m.froude_efficiency),
                    opt(m.cost_of_transport_j_m),
                    m.servo_rate_ratio,
                    m.peak_torque_n_m,
                    m.torque_limited_share
                );
            }
            None => o.push_str(",,,,,,,,,,,,,,"),
        }
        let _ = writeln!(o, ",{}", csv_field(r.note.as_deref().unwrap_or("")));
    }
    o
}

fn x_name(table: &str) -> &'static str {
    match table {
        "amplitude" => "tail_amplitude_bl",
        "wavelength" => "wavelength_m",
        _ => "frequency_hz",
    }
}

pub fn plot_svg(plot: &Plot, path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    crate::config::write::clear_for_new_file(path)?;
    let all: Vec<(f64, f64)> = plot
        .curves
        .iter()
        .flat_map(|(_, c)| c.iter().copied())
        .collect();
    if all.is_empty() {
        return Ok(());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in &all {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    let pad = ((y1 - y0) * 0.08).max(1e-3);
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&plot.title, ("sans-serif", 24))
        .margin(18)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, (y0 - pad).min(0.0f64.max(y0 - pad))..y1 + pad)?;
    chart
        .configure_mesh()
        .x_desc(plot.x_label.as_str())
        .y_desc(plot.y_label.as_str())
        .draw()?;
    for (i, (name, pts)) in plot.curves.iter().enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, 3, colour.filled())))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn gaits_csv(r: &StudyResults) -> Option<(String, String)> {
    let g = r.gaits.as_ref()?;
    let mut summary = String::from(
        "gait,time_to_arrive_s,path_length_m,displacement_30s_m,speed_m_s,cost_of_transport_j_m\n",
    );
    let mut paths = String::from("gait,t_s,x_m,y_m\n");
    for run in [&g.lighthill, &g.sinusoid] {
        let _ = writeln!(
            summary,
            "{},{},{},{},{},{}",
            run.gait,
            opt(run.time_to_arrive_s),
            run.path_length_m,
            run.displacement_30s_m,
            opt(run.speed_m_s),
            opt(run.cost_of_transport_j_m)
        );
        for (k, p) in run.path_m.iter().enumerate() {
            let _ = writeln!(
                paths,
                "{},{:.1},{},{}",
                run.gait,
                k as f64 * 0.1,
                p[0],
                p[1]
            );
        }
    }
    Some((summary, paths))
}

/// The gaits' paths toward the goal as a plot.
fn gaits_plot(r: &StudyResults) -> Option<Plot> {
    let g = r.gaits.as_ref()?;
    let path = |run: &super::runner::GaitRun| run.path_m.iter().map(|p| (p[0], p[1])).collect();
    Some(Plot {
        study: "gaits".into(),
        file_stem: "gaits_paths".into(),
        title: format!(
            "Paths toward the goal ({:.2}, {:.2}) m",
            g.goal_m[0], g.goal_m[1]
        ),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        curves: vec![
            ("Lighthill gait".into(), path(&g.lighthill)),
            ("sinusoid gait".into(), path(&g.sinusoid)),
        ],
    })
}

/// The files [`write_all`] writes whatever studies ran (the tables and plots are named after
/// them): an earlier run in a folder has these.
pub const FIXED_FILE_NAMES: [&str; 3] = ["summary.txt", "results.json", "study.rrd"];

/// Writes every file into `dir`; returns the paths written.
pub fn write_all(r: &StudyResults, claims: &[Claim], dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    let mut written = vec![];
    let mut write = |name: &str, text: &str| -> anyhow::Result<()> {
        let p = dir.join(name);
        crate::config::write::replace_file(&p, text.as_bytes())
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", p.display()))?;
        written.push(p);
        Ok(())
    };
    for (name, rows) in &r.tables {
        write(&format!("{name}.csv"), &table_csv(rows, x_name(name)))?;
    }
    if let Some((summary, paths)) = gaits_csv(r) {
        write("gaits.csv", &summary)?;
        write("gaits_paths.csv", &paths)?;
    }
    write("summary.txt", &summary(r, claims))?;
    write("results.json", &serde_json::to_string_pretty(&(r, claims))?)?;
    let plots: Vec<Plot> = r.plots.iter().cloned().chain(gaits_plot(r)).collect();
    for plot in &plots {
        let p = dir.join(format!("{}.svg", plot.file_stem));
        plot_svg(plot, &p).map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", p.display()))?;
        written.push(p);
    }
    let rrd = dir.join("study.rrd");
    write_recording(&plots, &summary(r, claims), &rrd)?;
    written.push(rrd);
    Ok(written)
}

/// As every robofish recording: how the batch command `command` started (version and command
/// line) in the event log, and its `summary` as the report.
pub fn log_start_and_report(
    rec: &rerun::RecordingStream,
    command: &str,
    summary: &str,
) -> anyhow::Result<()> {
    let command_line = crate::platform::command_line();
    rec.log_static(
        "events",
        &rerun::TextLog::new(format!(
            "started: robofish {} {command}; {command_line}",
            env!("CARGO_PKG_VERSION")
        ))
        .with_level(rerun::TextLogLevel::INFO),
    )?;
    rec.log_static(
        "report",
        &rerun::TextDocument::from_markdown(format!("```text\n{summary}\n```")),
    )?;
    Ok(())
}

/// The same plots in a Rerun recording: each curve a 2D line strip (x, y) under
/// `study/<plot>/<curve>`, and the summary as a text document.
fn write_recording(plots: &[Plot], summary: &str, path: &Path) -> anyhow::Result<()> {
    crate::config::write::clear_for_new_file(path)?;
    let rec = rerun::RecordingStreamBuilder::new("robofish-study").save(path)?;
    rec.log_static("study/summary", &rerun::TextDocument::new(summary))?;
    log_start_and_report(&rec, "study", summary)?;
    for plot in plots {
        for (i, (name, pts)) in plot.curves.iter().enumerate() {
            let strip: Vec<[f32; 2]> = pts.iter().map(|(x, y)| [*x as f32, *y as f32]).collect();
            let colour = Palette99::pick(i).to_rgba();
            let (r, g, b) = (colour.0, colour.1, colour.2);
            rec.log_static(
                format!("study/{}/curve_{i}", plot.file_stem),
                &rerun::LineStrips2D::new([strip.clone()])
                    .with_labels([name.as_str()])
                    .with_colors([rerun::Color::from_rgb(r, g, b)]),
            )?;
            rec.log_static(
                format!("study/{}/curve_{i}/points", plot.file_stem),
                &rerun::Points2D::new(strip).with_colors([rerun::Color::from_rgb(r, g, b)]),
            )?;
        }
    }
    rec.flush_blocking()?;
    Ok(())
}

pub fn summary(r: &StudyResults, claims: &[Claim]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "robofish study: {} ({} runs, {:.0} simulated seconds)",
        r.studies.join(", "),
        r.runs,
        r.simulated_s
    );
    for (name, rows) in &r.tables {
        let failed = rows.iter().filter(|r| r.metrics.is_none()).count();
        let _ = writeln!(
            o,
            "  {name}: {} points{}",
            rows.len(),
            if failed > 0 {
                format!(", {failed} without a result")
            } else {
                String::new()
            }
        );
        let mut curves: Vec<&str> = vec![];
        for row in rows {
            if !curves.contains(&row.curve.as_str()) {
                curves.push(&row.curve);
            }
        }
        for c in curves {
            let best = rows
                .iter()
                .filter(|r| r.curve == c)
                .filter_map(|r| r.metrics.map(|m| (r.x, m)))
                .max_by(|a, b| a.1.speed_bl_s.total_cmp(&b.1.speed_bl_s));
            if let Some((x, m)) = best {
                let _ = writeln!(
                    o,
                    "    {c}: fastest {:.3} BL/s ({:.3} m/s) at {x}",
                    m.speed_bl_s, m.speed_m_s
                );
            }
        }
    }
    if let Some(g) = &r.gaits {
        let _ = writeln!(
            o,
            "  gaits: performance index {}; 30 s from rest {:.2} m (Lighthill) against {:.2} m (sinusoid)",
            g.performance_index
                .map_or("n/a".into(), |p| format!("{:+.1} %", 100.0 * p)),
            g.lighthill.displacement_30s_m,
            g.sinusoid.displacement_30s_m
        );
    }
    let _ = writeln!(o, "\n  the paper's claims against this model:");
    for c in claims {
        let _ = writeln!(
            o,
            "  [{:<9}] {}\n              {}",
            c.verdict.label(),
            c.claim,
            c.evidence
        );
    }
    o
}
