//! The status bar, by priority: the safety state and the link come first and are never dropped;
//! what does not fit is shortened, then dropped, from the lowest priority up (tick lateness,
//! the recording's file name, ...).

use super::app::App;
use crate::control::Safety;
use crate::tank::link::LinkState;
use ratatui::style::Stylize;
use ratatui::text::Span;

/// One part of the bar: its full and short forms, and how much it matters (0 most).
struct Segment {
    priority: u8,
    full: Vec<Span<'static>>,
    short: Option<Vec<Span<'static>>>,
    /// Never dropped (the safety state, the link).
    essential: bool,
}

fn width(spans: &[Span]) -> usize {
    spans.iter().map(|s| s.content.chars().count()).sum()
}

fn safety_span(s: Safety) -> Span<'static> {
    let label = format!(" {} ", s.label());
    match s {
        Safety::Armed => label.black().on_green().bold(),
        Safety::Disarmed => label.black().on_yellow().bold(),
        Safety::EStopped => label.white().on_red().bold(),
    }
}

fn human_bytes(b: u64) -> String {
    match b {
        0..1_000 => format!("{b} B"),
        1_000..1_000_000 => format!("{:.1} kB", b as f64 / 1e3),
        _ => format!("{:.1} MB", b as f64 / 1e6),
    }
}

fn segments(app: &App) -> Vec<Segment> {
    let seg = |priority, full: Vec<Span<'static>>, short: Option<Vec<Span<'static>>>| Segment {
        priority,
        full,
        short,
        essential: false,
    };
    let mut out = vec![
        seg(
            4,
            vec![
                " robofish ".bold().cyan(),
                format!("{} ", app.backend).into(),
            ],
            Some(vec![format!(" {} ", app.backend).cyan()]),
        ),
        Segment {
            priority: 0,
            full: vec![safety_span(app.safety())],
            short: None,
            essential: true,
        },
    ];
    let latest = app.latest.as_ref();
    if let Some(l) = latest.and_then(|s| s.telemetry.link.as_ref()) {
        let style = |t: String| match l.state {
            LinkState::Ok => t.green(),
            LinkState::Lost => t.white().on_red(),
            _ => t.yellow(),
        };
        let rtt = l.rtt_ms.map_or("-".into(), |r| format!("{r:.1} ms"));
        out.push(Segment {
            priority: 1,
            full: vec![style(format!(
                " link {} rtt {rtt} err {}/{} ",
                l.state.label(),
                l.host_rx_errors,
                l.board_rx_errors
            ))],
            short: Some(vec![style(format!(" link {} {rtt} ", l.state.label()))]),
            essential: true,
        });
        let board = if l.board_estop {
            "board E-STOP"
        } else if l.board_armed {
            "board armed"
        } else {
            "board disarmed"
        };
        out.push(seg(2, vec![format!(" {board} ").into()], None));
    }
    if let Some(g) = &app.guidance
        && let Some(seg) = loop_segment(g)
    {
        out.push(seg);
    }
    if let Some(c) = &app.camera {
        out.push(camera_segment(c));
    }
    let time = latest.map_or(0.0, |s| s.time_s);
    out.push(seg(
        5,
        vec![format!(" t {time:7.2} s ").into()],
        Some(vec![format!(" {time:.0} s ").into()]),
    ));
    if let Some(p) = latest.and_then(|s| s.playback.as_ref()) {
        out.push(seg(
            3,
            vec![
                format!(
                    " profile '{}' {:.1}/{:.1} s{} ",
                    p.name,
                    p.elapsed_s,
                    p.duration_s,
                    if p.paused { " PAUSED" } else { "" }
                )
                .cyan(),
            ],
            Some(vec![
                format!(
                    " profile {:.0}/{:.0} s{} ",
                    p.elapsed_s,
                    p.duration_s,
                    if p.paused { " PAUSED" } else { "" }
                )
                .cyan(),
            ]),
        ));
    } else if let Some((p, _, _)) = &app.pending_profile {
        out.push(seg(
            6,
            vec![format!(" profile '{}' loaded: arm to play ", p.name).cyan()],
            Some(vec![" profile loaded ".cyan()]),
        ));
    }
    if app.profile_recording.is_some() {
        out.push(seg(3, vec![" REC profile ".red().bold()], None));
    }
    if let Some(s) = latest
        && s.dropped_records > 0
    {
        out.push(seg(
            3,
            vec![format!(" {} records dropped ", s.dropped_records).yellow()],
            None,
        ));
    }
    let size = app.recording_bytes.map(human_bytes);
    let recording = match (&app.recording, &size) {
        (Some(p), Some(b)) => seg(
            7,
            vec![format!(" rec {} ({b}) ", p.display()).into()],
            Some(vec![format!(" rec {b} ").into()]),
        ),
        (Some(p), None) => seg(
            7,
            vec![format!(" rec {} ", p.display()).into()],
            Some(vec![" rec ".into()]),
        ),
        (None, _) => seg(
            7,
            vec![" not recording ".into()],
            Some(vec![" no rec ".into()]),
        ),
    };
    out.push(recording);
    // The p99 of the last seconds, not a maximum since the start: one stall long ago says
    // nothing about the loop now.
    let recent: Vec<f64> = app.recent_lateness_us.iter().map(|(_, l)| *l).collect();
    let p99_ms = crate::live::timing::Percentiles::of(&recent).p99_us / 1e3;
    let rt = match &app.loop_priority {
        Some(p @ crate::live::priority::LoopPriority::RealTime(_)) => format!(" ({})", p.label()),
        _ => String::new(),
    };
    out.push(seg(
        8,
        vec![format!(" tick late p99 {p99_ms:.2} ms{rt} ").into()],
        Some(vec![format!(" p99 {p99_ms:.1} ms ").into()]),
    ));
    // A loop the system would not raise competes with everything else: say so.
    if let Some(p @ crate::live::priority::LoopPriority::Normal(_)) = &app.loop_priority {
        out.push(seg(
            7,
            vec![format!(" {} ", p.label()).yellow()],
            Some(vec![" normal prio ".yellow()]),
        ));
    }
    out
}

/// The closed loop's mode while it is not the operator's (never dropped: the operator must
/// see who steers): the held heading, the waypoint, TRACKING LOST, FENCE STOP.
fn loop_segment(g: &super::guidance_state::LiveGuidance) -> Option<Segment> {
    use crate::control::guidance::Mode;
    let mode = g.mode();
    let label = mode.label();
    let full = match mode {
        Mode::Manual => return None,
        // The hold's label names its heading already; a route's says where it heads now.
        Mode::HeadingHold { .. } => format!(" LOOP {label} ").black().on_cyan().bold(),
        Mode::Route { .. } => {
            let set = g
                .set_heading_rad()
                .map(|h| format!(" to {} deg", crate::control::guidance::whole_degrees(h)))
                .unwrap_or_default();
            format!(" LOOP {label}{set} ").black().on_cyan().bold()
        }
        Mode::Arrived => format!(" LOOP {label} ").black().on_cyan(),
        Mode::GaveUp { .. } => format!(" LOOP {label} ").black().on_yellow(),
        Mode::Lost { .. } | Mode::Fenced => format!(" LOOP {label} ").white().on_red().bold(),
    };
    Some(Segment {
        priority: 1,
        // Shortened, it still says the loop steers.
        short: Some(vec![format!(" LOOP {label} ").black().on_cyan()]),
        full: vec![full],
        essential: true,
    })
}

/// The camera, after the link: its frame rate while the fish is found, a warning when the
/// frames come without the fish, and LOST (never dropped) when the source gives none.
fn camera_segment(c: &super::camera_state::CameraState) -> Segment {
    use super::camera_state::CameraStatus;
    let fps = c.frames_per_s;
    let (full, short, essential) = match &c.status {
        CameraStatus::Lost { .. } => (
            " camera LOST ".white().on_red().bold(),
            " cam LOST ".white().on_red().bold(),
            true,
        ),
        CameraStatus::Ended { .. } => (
            " camera ended ".black().on_yellow(),
            " cam end ".black().on_yellow(),
            true,
        ),
        CameraStatus::Opening => (" camera opening ".yellow(), " cam ... ".yellow(), false),
        CameraStatus::Following if c.found => (
            format!(" cam {fps:.0} fps ").green(),
            format!(" cam {fps:.0} ").green(),
            false,
        ),
        CameraStatus::Following => (
            format!(" cam {fps:.0} fps, fish not found ").yellow(),
            " cam no fish ".yellow(),
            false,
        ),
    };
    Segment {
        priority: 2,
        full: vec![full],
        short: Some(vec![short]),
        essential,
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Shown {
    Full,
    Short,
    Hidden,
}

/// The bar's spans for a terminal `width_cells` wide, separated by `|`: everything in full if it
/// fits; otherwise the lowest priorities are shortened, then dropped (never the essential ones),
/// and what then fits again is given back its full form, highest priority first.
pub fn status_spans(app: &App, width_cells: u16) -> Vec<Span<'static>> {
    let segs = segments(app);
    let mut shown = vec![Shown::Full; segs.len()];
    let total = |shown: &[Shown]| -> usize {
        let widths: Vec<usize> = segs
            .iter()
            .zip(shown)
            .filter_map(|(s, how)| match how {
                Shown::Full => Some(width(&s.full)),
                Shown::Short => Some(width(s.short.as_ref().unwrap_or(&s.full))),
                Shown::Hidden => None,
            })
            .collect();
        widths.iter().sum::<usize>() + widths.len().saturating_sub(1)
    };
    let limit = usize::from(width_cells);
    let mut lowest_first: Vec<usize> = (0..segs.len()).collect();
    lowest_first.sort_by_key(|&i| std::cmp::Reverse(segs[i].priority));
    for &i in &lowest_first {
        if total(&shown) <= limit {
            break;
        }
        if segs[i].short.is_some() {
            shown[i] = Shown::Short;
        }
    }
    for &i in &lowest_first {
        if total(&shown) <= limit {
            break;
        }
        if !segs[i].essential {
            shown[i] = Shown::Hidden;
        }
    }
    for &i in lowest_first.iter().rev() {
        if shown[i] == Shown::Full {
            continue;
        }
        let was = shown[i];
        shown[i] = if was == Shown::Hidden && segs[i].short.is_some() {
            Shown::Short
        } else {
            Shown::Full
        };
        if total(&shown) > limit {
            shown[i] = was;
        } else if shown[i] == Shown::Short {
            shown[i] = Shown::Full;
            if total(&shown) > limit {
                shown[i] = Shown::Short;
            }
        }
    }
    let mut spans = vec![];
    let mut first = true;
    for (s, how) in segs.into_iter().zip(shown) {
        let parts = match how {
            Shown::Full => s.full,
            Shown::Short => s.short.unwrap_or(s.full),
            Shown::Hidden => continue,
        };
        if !first {
            spans.push("|".dark_gray());
        }
        first = false;
        spans.extend(parts);
    }
    spans
}
