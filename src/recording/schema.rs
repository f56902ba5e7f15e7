//! Where each record goes in the Rerun data model: entity paths, timelines and the blueprint.
//! Documented for users in `docs/recording.md`; change both together.

use super::entities;
use super::records::{EventLevel, PhysicsRecord, Record, StaticInfo, TickRecord};
use crate::model::Vec2;
use crate::model::wave::{BodyWave, WaveFrame};
use crate::sim::SwimSettings;
use rerun::RecordingStream;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintOpts, Horizontal, Spatial2DView, TextLogView,
    TimeSeriesView, Vertical,
};
use std::collections::VecDeque;

/// Time since the start of the run (simulated time in simulation).
pub const TIMELINE_TIME: &str = "time";
/// Control tick number.
pub const TIMELINE_TICK: &str = "tick";
/// Wall-clock time, for runs in real time.
pub const TIMELINE_WALL: &str = "wall_time";

pub use super::entities::EVENTS;
/// Seconds of tail-tip trail drawn behind the fish.
pub const TRAIL_S: f64 = 2.0;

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

/// The layout the viewer opens on.
pub fn blueprint() -> Blueprint {
    Blueprint::new(Vertical::new([
        Horizontal::new([
            Spatial2DView::new("Top view: fish, target wave, trail and path")
                .with_origin("/world")
                .into(),
            Vertical::new([
                TimeSeriesView::new("Speed (m/s)")
                    .with_origin("/state/speed_m_s")
                    .into(),
                TimeSeriesView::new("Heading (deg)")
                    .with_origin("/state/heading_deg")
                    .into(),
            ])
            .into(),
        ])
        .into(),
        Horizontal::new([
            TimeSeriesView::new("Operator parameters")
                .with_origin(format!("/{}", entities::TARGET_PARAMS))
                .into(),
            TimeSeriesView::new("Joints: command vs actual (deg)")
                .with_origin("/joints")
                .with_contents(["+ /joints/*/command_deg", "+ /joints/*/actual_deg"])
                .into(),
            TextLogView::new("Events")
                .with_origin(format!("/{}", entities::EVENTS))
                .into(),
        ])
        .into(),
    ]))
}

/// Turns records into Rerun calls; keeps the little state that drawing needs (the trail).
pub struct SchemaWriter {
    info: StaticInfo,
    trail: VecDeque<(f64, Vec2)>,
}

impl SchemaWriter {
    pub fn new(info: StaticInfo) -> Self {
        Self {
            info,
            trail: VecDeque::new(),
        }
    }

    pub fn log_static(&self, rec: &RecordingStream) -> Result {
        let info = &self.info;
        rec.send_blueprint_opts(&BlueprintOpts {
            blueprint: blueprint(),
            activation: BlueprintActivation::default(),
        })?;
        rec.log_static(
            entities::META_ABOUT,
            &rerun::TextDocument::new(format!(
                "robofish {}\nbackend: {}\ncommand line: {}\nfish file: {}\ntick rate: {} Hz",
                info.version,
                info.backend,
                info.command_line,
                info.fish_file_path,
                info.tick_rate_hz
            )),
        )?;
        rec.log_static(
            entities::META_FISH_FILE,
            &rerun::TextDocument::from_markdown(format!("```toml\n{}\n```", info.fish_file_text)),
        )?;
        Ok(())
    }

    pub fn log(&mut self, rec: &RecordingStream, record: &Record) -> Result {
        match record {
            Record::Tick(t) => self.log_tick(rec, t),
            Record::Metrics {
                tick,
                time_s,
                report,
            } => {
                set_time(rec, *tick, *time_s);
                let r = report;
                scalar(rec, "metrics/speed_m_s", r.speed_m_s)?;
                scalar(rec, "metrics/speed_bl_s", r.speed_bl_s)?;
                scalar(rec, "metrics/yaw_amplitude_deg", r.yaw_amplitude_deg)?;
                scalar(rec, "metrics/lighthill_efficiency", r.lighthill_efficiency)?;
                scalar(rec, "metrics/mean_joint_power_w", r.mean_joint_power_w)?;
                scalar(
                    rec,
                    "metrics/peak_joint_torque_n_m",
                    r.peak_joint_torque_n_m,
                )?;
                for (path, v) in [
                    ("metrics/strouhal", r.strouhal),
                    ("metrics/froude_efficiency", r.froude_efficiency),
                    ("metrics/cost_of_transport_j_m", r.cost_of_transport_j_m),
                ] {
                    if let Some(v) = v {
                        scalar(rec, path, v)?;
                    }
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
            Record::LiveMetrics {
                tick,
                time_s,
                values: v,
            } => {
                set_time(rec, *tick, *time_s);
                scalar(rec, "metrics/speed_m_s", v.speed_m_s)?;
                scalar(rec, "metrics/speed_bl_s", v.speed_bl_s)?;
                scalar(rec, "metrics/yaw_amplitude_deg", v.yaw_amplitude_deg)?;
                scalar(rec, "metrics/mean_joint_power_w", v.mean_power_w)?;
                for (path, x) in [
                    ("metrics/strouhal", v.strouhal),
                    ("metrics/lighthill_efficiency", v.lighthill_efficiency),
                    ("metrics/froude_efficiency", v.froude_efficiency),
                    ("metrics/cost_of_transport_j_m", v.cost_of_transport_j_m),
                ] {
                    if let Some(x) = x {
                        scalar(rec, path, x)?;
                    }
                }
                Ok(())
            }
            Record::Dropped {
                tick,
                time_s,
                count,
            } => {
                set_time(rec, *tick, *time_s);
                scalar(rec, entities::DROPPED_RECORDS, *count as f64)
            }
        }
    }

    /// A parameter set, one scalar per parameter of the table (in its operator unit) and the
    /// gait (0 Lighthill, 1 sinusoid).
    fn log_params(rec: &RecordingStream, prefix: &str, p: &SwimSettings) -> Result {
        for param in crate::model::Param::ALL {
            scalar(rec, &entities::param(prefix, param.key()), param.get(p))?;
        }
        scalar(
            rec,
            &entities::param(prefix, entities::GAIT_KEY),
            f64::from(p.gait as u8),
        )
    }

    fn log_tick(&mut self, rec: &RecordingStream, t: &TickRecord) -> Result {
        set_time(rec, t.tick, t.time_s);
        if let Some(wall) = t.unix_time_s {
            rec.set_timestamp_secs_since_epoch(TIMELINE_WALL, wall);
        }
        Self::log_params(rec, entities::TARGET_PARAMS, &t.target)?;
        Self::log_params(rec, entities::APPLIED_PARAMS, &t.applied)?;
        scalar(rec, entities::SAFETY, f64::from(t.safety_code))?;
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
        if let Some(l) = &t.link {
            // 0 connecting, 1 OK, 2 stale, 3 lost.
            scalar(rec, "link/state", f64::from(l.state as u8))?;
            if let Some(rtt) = l.rtt_ms {
                scalar(rec, "link/rtt_ms", rtt)?;
            }
            scalar(rec, "link/host_rx_errors", l.host_rx_errors as f64)?;
            scalar(rec, "link/board_rx_errors", f64::from(l.board_rx_errors))?;
            scalar(rec, "link/unacknowledged", l.unacknowledged as f64)?;
            scalar(rec, "link/reconnects", l.reconnects as f64)?;
        }
        match &t.physics {
            Some(p) => self.log_physics(rec, t, p),
            None => Ok(()),
        }
    }

    fn log_physics(&mut self, rec: &RecordingStream, t: &TickRecord, p: &PhysicsRecord) -> Result {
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
        scalar(rec, entities::SPEED_M_S, p.head_velocity_m_s.norm())?;
        scalar(rec, entities::HEADING_DEG, p.heading_rad.to_degrees())?;
        scalar(rec, entities::CENTRE_X_M, p.centre_of_mass_m.x)?;
        scalar(rec, entities::CENTRE_Y_M, p.centre_of_mass_m.y)?;
        scalar(rec, "state/vx_m_s", p.head_velocity_m_s.x)?;
        scalar(rec, "state/vy_m_s", p.head_velocity_m_s.y)?;
        let o = p.outline_m;
        rec.log(
            "world/fish/links",
            &rerun::LineStrips2D::new([
                [point(o[0]), point(o[1])],
                [point(o[1]), point(o[2])],
                [point(o[2]), point(o[3])],
            ])
            .with_colors([0xE0E0E0FF, 0x40C0E0FF, 0x40E080FF])
            .with_labels(["head", "body", "tail"]),
        )?;
        let info = &self.info;
        let [_, l1, l2] = info.link_lengths_m;
        let frame = WaveFrame {
            joint1_m: p.joint1_m,
            forward: p.head_forward,
            left: p.head_left,
            theta_rad: p.phase_rad,
        };
        let strip: Vec<[f32; 2]> = BodyWave::of_settings(info.body_length_m, l1 + l2, &t.applied)
            .world_line(l1 + l2, &frame, 32)
            .into_iter()
            .map(point)
            .collect();
        rec.log(
            "world/fish/target_wave",
            &rerun::LineStrips2D::new([strip]).with_colors([0x4060FFFF]),
        )?;
        self.trail.push_back((t.time_s, p.tail_tip_m));
        while self
            .trail
            .front()
            .is_some_and(|(t0, _)| *t0 < t.time_s - TRAIL_S)
        {
            self.trail.pop_front();
        }
        rec.log(
            "world/fish/tail_trail",
            &rerun::LineStrips2D::new([self
                .trail
                .iter()
                .map(|(_, v)| point(*v))
                .collect::<Vec<_>>()])
            .with_colors([0x808080FF]),
        )?;
        rec.log(
            "world/path",
            &rerun::Points2D::new([point(p.centre_of_mass_m)]).with_radii([0.01]),
        )?;
        Ok(())
    }
}
