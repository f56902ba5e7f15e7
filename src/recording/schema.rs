//! Where each record goes in the Rerun data model: entity paths and timelines. Documented for
//! users in `docs/recording.md`.

use super::records::{EventLevel, Record, StaticInfo, TickRecord};
use crate::model::Vec2;
use rerun::RecordingStream;

/// Time since the start of the run (simulated time in simulation).
pub const TIMELINE_TIME: &str = "time";
/// Control tick number.
pub const TIMELINE_TICK: &str = "tick";

pub const EVENTS: &str = "events";

type Result = std::result::Result<(), rerun::RecordingStreamError>;

fn point(v: Vec2) -> [f32; 2] {
    [v.x as f32, v.y as f32]
}

fn scalar(rec: &RecordingStream, path: &str, value: f64) -> Result {
    rec.log(path, &rerun::Scalars::single(value))
}

fn set_time(rec: &RecordingStream, tick: u64, time_s: f64) {
    rec.set_time_sequence(TIMELINE_TICK, tick as i64);
    rec.set_duration_secs(TIMELINE_TIME, time_s);
}

pub fn log_static(rec: &RecordingStream, info: &StaticInfo) -> Result {
    rec.log_static(
        "meta/robofish",
        &rerun::TextDocument::new(format!(
            "robofish {}\nbackend: {}\ncommand line: {}\nfish file: {}",
            info.version, info.backend, info.command_line, info.fish_file_path
        )),
    )?;
    rec.log_static(
        "meta/fish_file",
        &rerun::TextDocument::from_markdown(format!("```toml\n{}\n```", info.fish_file_text)),
    )?;
    Ok(())
}

pub fn log_record(rec: &RecordingStream, record: &Record) -> Result {
    match record {
        Record::Tick(t) => log_tick(rec, t),
        Record::Metrics {
            tick,
            time_s,
            report,
        } => {
            set_time(rec, *tick, *time_s);
            scalar(rec, "metrics/speed_m_s", report.speed_m_s)?;
            scalar(rec, "metrics/speed_bl_s", report.speed_bl_s)?;
            scalar(rec, "metrics/yaw_amplitude_deg", report.yaw_amplitude_deg)?;
            scalar(
                rec,
                "metrics/lighthill_efficiency",
                report.lighthill_efficiency,
            )?;
            if let Some(st) = report.strouhal {
                scalar(rec, "metrics/strouhal", st)?;
            }
            if let Some(eta) = report.froude_efficiency {
                scalar(rec, "metrics/froude_efficiency", eta)?;
            }
            if let Some(cot) = report.cost_of_transport_j_m {
                scalar(rec, "metrics/cost_of_transport_j_m", cot)?;
            }
            Ok(())
        }
        Record::Event {
            tick,
            time_s,
            level,
            text,
        } => {
            set_time(rec, *tick, *time_s);
            let level = match level {
                EventLevel::Info => rerun::TextLogLevel::INFO,
                EventLevel::Warn => rerun::TextLogLevel::WARN,
                EventLevel::Error => rerun::TextLogLevel::ERROR,
            };
            rec.log(
                EVENTS,
                &rerun::TextLog::new(text.as_str()).with_level(level),
            )
        }
    }
}

fn log_tick(rec: &RecordingStream, t: &TickRecord) -> Result {
    set_time(rec, t.tick, t.time_s);
    scalar(rec, "params/frequency_hz", t.frequency_hz)?;
    scalar(rec, "params/tail_amplitude_bl", t.tail_amplitude_bl)?;
    scalar(rec, "params/wavelength_m", t.wavelength_m)?;
    scalar(rec, "params/envelope_ratio", t.envelope_ratio)?;
    scalar(
        rec,
        "params/steering_deg",
        t.steering_command_rad.to_degrees(),
    )?;
    for j in 0..2 {
        let n = j + 1;
        scalar(
            rec,
            &format!("joints/q{n}/command_deg"),
            t.joint_command_rad[j].to_degrees(),
        )?;
        scalar(
            rec,
            &format!("joints/q{n}/actual_deg"),
            t.joint_rad[j].to_degrees(),
        )?;
        scalar(rec, &format!("joints/q{n}/pulse_us"), t.pulse_us[j])?;
    }
    let Some(p) = &t.physics else {
        return Ok(());
    };
    for j in 0..2 {
        let n = j + 1;
        scalar(
            rec,
            &format!("joints/q{n}/rate_rad_s"),
            p.joint_rate_rad_s[j],
        )?;
        scalar(
            rec,
            &format!("joints/q{n}/torque_n_m"),
            p.joint_torque_n_m[j],
        )?;
    }
    scalar(rec, "state/speed_m_s", p.speed_m_s)?;
    scalar(rec, "state/heading_deg", p.heading_rad.to_degrees())?;
    scalar(rec, "state/x_m", p.centre_of_mass_m.x)?;
    scalar(rec, "state/y_m", p.centre_of_mass_m.y)?;
    rec.log(
        "world/fish",
        &rerun::LineStrips2D::new([p.outline_m.map(point)]),
    )?;
    rec.log(
        "world/centre_of_mass",
        &rerun::Points2D::new([point(p.centre_of_mass_m)]),
    )?;
    rec.log(
        "world/tail_tip",
        &rerun::Points2D::new([point(p.tail_tip_m)]),
    )?;
    Ok(())
}
