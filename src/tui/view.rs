//! Drawing the state: pure function of [`App`] onto a ratatui frame.

use super::app::{App, CHART_SECONDS, Mode};
use super::camera_state::CameraState;
use super::keys::{self, Scope};
use crate::control::{Param, Safety};
use crate::model::Vec2;
use crate::model::wave::{BodyWave, WaveFrame};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style, Stylize};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Line as CanvasLine, Points};
use ratatui::widgets::{Axis, Block, Chart, Clear, Dataset, GraphType, Paragraph, Wrap};

/// The smallest terminal the layout is drawn in.
pub const MIN_WIDTH: u16 = 80;
pub const MIN_HEIGHT: u16 = 24;

pub fn draw(frame: &mut Frame, app: &App) {
    let area = frame.area();
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        // The status bar first, at any size: its safety state and link are never dropped.
        let [status, rest] =
            Layout::vertical([Constraint::Length(1), Constraint::Min(0)]).areas(area);
        draw_status(frame, app, status);
        let msg = format!(
            "The terminal is {}x{}: robofish needs at least {MIN_WIDTH}x{MIN_HEIGHT}.\n\
             Enlarge it, or press Space for E-STOP / q to quit.",
            area.width, area.height
        );
        frame.render_widget(Paragraph::new(msg).wrap(Wrap { trim: true }), rest);
        return;
    }
    let [status, body, charts, events, footer] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(10),
        Constraint::Length(if area.height >= 36 { 10 } else { 6 }),
        Constraint::Length(if area.height >= 36 { 7 } else { 4 }),
        Constraint::Length(1),
    ])
    .areas(area);
    draw_status(frame, app, status);
    let [left, view, map] = Layout::horizontal([
        Constraint::Length(40),
        Constraint::Min(24),
        Constraint::Percentage(28),
    ])
    .areas(body);
    let [params, metrics] =
        Layout::vertical([Constraint::Length(9), Constraint::Min(4)]).areas(left);
    draw_params(frame, app, params);
    draw_metrics(frame, app, metrics);
    draw_top_view(frame, app, view);
    draw_path(frame, app, map);
    draw_charts(frame, app, charts);
    draw_events(frame, app, events);
    frame.render_widget(Paragraph::new(Line::from(footer_spans())), footer);
    match &app.mode {
        Mode::Help => draw_help(frame, area),
        Mode::ConfirmArm => draw_confirm(
            frame,
            area,
            "Arm the fish? The joints will start to move.  y / n",
        ),
        Mode::ConfirmQuit => {
            draw_confirm(frame, area, "The fish is armed. E-stop and quit?  y / n")
        }
        Mode::Calibrate(c) => draw_calibration(frame, c, area),
        Mode::TypeHeading(typed) => draw_heading_prompt(frame, area, typed),
        Mode::Normal => {}
    }
}

fn draw_status(frame: &mut Frame, app: &App, area: Rect) {
    let spans = super::status_bar::status_spans(app, area.width);
    frame.render_widget(Paragraph::new(Line::from(spans)), area);
}

fn draw_params(frame: &mut Frame, app: &App, area: Rect) {
    let limits = &app.fish.limits;
    let mut lines = vec![];
    if let Some(s) = &app.latest {
        for p in Param::ALL {
            let (target, applied) = (p.get(&s.target), p.get(&s.applied));
            let (lo, hi) = p.range(limits);
            let ramp = if (target - applied).abs() > 1e-9 && s.safety == Safety::Armed {
                format!(" (now {applied:.3})")
            } else {
                String::new()
            };
            // Only the loop's fence turns past the operator's limit: say so beside it.
            let beyond = if target < lo - 1e-9 || target > hi + 1e-9 {
                " the fence's turn"
            } else {
                ""
            };
            lines.push(Line::from(vec![
                format!("{:<15}", p.name()).into(),
                format!("{target:>7.3} {:<3}", p.unit()).bold(),
                format!(" [{lo}, {hi}]").dark_gray(),
                ramp.yellow(),
                beyond.yellow(),
            ]));
        }
        lines.push(Line::from(vec![
            format!("{:<15}", "gait").into(),
            s.target.gait.name().bold(),
            if s.target.gait != s.applied.gait {
                " (switching)".yellow()
            } else {
                "".into()
            },
        ]));
        lines.push(Line::from(vec![
            format!("{:<15}", "hydro model").into(),
            s.hydro.name().bold(),
        ]));
    } else {
        lines.push("waiting for the control loop...".into());
    }
    frame.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" Parameters ")),
        area,
    );
}

/// What the top view, the path and the live figures show is the predicted fish (at the tank).
fn predicted(app: &App) -> bool {
    app.latest.as_ref().is_some_and(|s| s.telemetry.predicted)
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("n/a".into(), |x| format!("{x:.digits$}"))
}

fn draw_metrics(frame: &mut Frame, app: &App, area: Rect) {
    let mut lines = vec![];
    match &app.latest.as_ref().and_then(|s| s.live) {
        Some(m) => {
            lines.push(Line::from(vec![
                "speed      ".into(),
                format!("{:.3} m/s  {:.2} BL/s", m.speed_m_s, m.speed_bl_s).bold(),
            ]));
            lines.push(format!("Strouhal   {}", fmt_opt(m.strouhal, 3)).into());
            lines.push(format!("yaw ampl.  {:.2} deg", m.yaw_amplitude_deg).into());
            lines.push(
                format!(
                    "eff. LH {}  Froude {}",
                    fmt_opt(m.lighthill_efficiency, 3),
                    fmt_opt(m.froude_efficiency, 3)
                )
                .into(),
            );
            lines.push(
                format!(
                    "power {:.3} W  CoT {} J/m",
                    m.mean_power_w,
                    fmt_opt(m.cost_of_transport_j_m, 2)
                )
                .into(),
            );
        }
        None => lines.push("metrics after one full tail beat".dark_gray().into()),
    }
    if let Some(c) = &app.camera {
        lines.extend(camera_lines(app, c));
    }
    let warnings = app.warnings();
    if warnings.is_empty() {
        lines.push("no feasibility warnings".green().into());
    }
    for w in warnings {
        lines.push(Line::from(format!("! {w}")).style(Style::new().fg(Color::Yellow)));
    }
    frame.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: true })
            .block(Block::bordered().title(if predicted(app) {
                " Live, PREDICTED (last tail beat) "
            } else {
                " Live (last tail beat) "
            })),
        area,
    );
}

/// The measured speed and heading beside the model's, when there is a camera.
fn camera_lines(app: &App, c: &CameraState) -> Vec<Line<'static>> {
    let model = if predicted(app) {
        "predicted"
    } else {
        "simulated"
    };
    let measured = match (c.is_lost(), c.current_pose()) {
        (true, _) => Line::from(vec!["measured   ".into(), "camera LOST".white().on_red()]),
        (false, None) => Line::from(vec!["measured   ".into(), "fish not found".yellow()]),
        (false, Some(p)) => Line::from(vec![
            "measured   ".into(),
            format!(
                "{} m/s  heading {:.1} deg",
                fmt_opt(c.speed_m_s, 3),
                p.heading_rad.to_degrees()
            )
            .green()
            .bold(),
        ]),
    };
    let physics = app.latest.as_ref().and_then(|s| s.telemetry.physics);
    let speed = app
        .latest
        .as_ref()
        .and_then(|s| s.live)
        .map(|m| m.speed_m_s);
    let heading = match (c.anchor, physics) {
        (Some(a), Some(p)) => format!(
            "heading {:.1} deg",
            a.heading_on_floor(p.chain.links[0].angle_rad).to_degrees()
        ),
        _ => "heading n/a (not placed yet)".into(),
    };
    vec![
        measured,
        Line::from(format!("{model:<10} {} m/s  {heading}", fmt_opt(speed, 3)).dark_gray()),
    ]
}

/// The fish, its target wave and the tail-tip trail, centred on the head; with a camera, on
/// the tank's floor beside the measured fish.
fn draw_top_view(frame: &mut Frame, app: &App, area: Rect) {
    if let Some(c) = &app.camera
        && (c.anchor.is_some() || c.current_pose().is_some())
    {
        draw_floor_view(frame, app, c, area);
        return;
    }
    let fish = &app.fish.fish;
    let bl = fish.body_length_m();
    let latest = app.latest.as_ref();
    let physics = latest.and_then(|s| s.telemetry.physics);
    let centre = physics.map_or(Vec2::zeros(), |p| p.chain.head_m + p.chain.joints_m[0]);
    // Keep the aspect ratio: a terminal cell is about twice as tall as wide.
    let half_w = 0.75 * bl;
    let half_h = half_w * f64::from(area.height.saturating_sub(2)) * 2.0
        / f64::from(area.width.saturating_sub(2).max(1));
    let outline: Option<[Vec2; 4]> = physics.map(|p| p.chain.outline_world_m());
    let wave: Vec<(f64, f64)> = match (physics, latest) {
        (Some(p), Some(s)) => {
            let [l1, l2] = fish.fitted_link_lengths_m();
            let frame = WaveFrame {
                joint1_m: p.chain.head_m + p.chain.joints_m[0],
                forward: p.chain.links[0].forward,
                left: p.chain.links[0].left,
                theta_rad: p.phase_rad,
            };
            BodyWave::of_settings(bl, l1 + l2, &s.applied)
                .world_line(l1 + l2, &frame, 40)
                .into_iter()
                .map(|v| (v.x, v.y))
                .collect()
        }
        _ => vec![],
    };
    let trail: Vec<(f64, f64)> = app
        .history
        .trail_m
        .iter()
        .map(|(_, v)| (v.x, v.y))
        .collect();
    let title = match (&app.camera, predicted(app)) {
        (Some(_), true) => " PREDICTED top view (MEASURED: the camera has not found the fish) ",
        (Some(_), false) => " Top view (MEASURED: the camera has not found the fish) ",
        (None, true) => {
            " PREDICTED top view: a model on the acknowledged commands, not a measurement "
        }
        (None, false) => " Top view: links, target wave (blue), tail trail ",
    };
    let canvas = Canvas::default()
        .block(Block::bordered().title(title))
        .marker(Marker::Braille)
        .x_bounds([centre.x - half_w, centre.x + half_w])
        .y_bounds([centre.y - half_h, centre.y + half_h])
        .paint(move |ctx| {
            ctx.draw(&Points {
                coords: &trail,
                color: Color::DarkGray,
            });
            for w in wave.windows(2) {
                ctx.draw(&CanvasLine::new(
                    w[0].0,
                    w[0].1,
                    w[1].0,
                    w[1].1,
                    Color::Blue,
                ));
            }
            if let Some(o) = outline {
                let colours = [Color::White, Color::Cyan, Color::Green];
                for (i, seg) in o.windows(2).enumerate() {
                    ctx.draw(&CanvasLine::new(
                        seg[0].x, seg[0].y, seg[1].x, seg[1].y, colours[i],
                    ));
                }
            }
        });
    frame.render_widget(canvas, area);
}

/// The tank's floor around the fish: the measured fish solid green (its head link, head to
/// tail, its path), the model's dim where the anchor puts it.
fn draw_floor_view(frame: &mut Frame, app: &App, c: &CameraState, area: Rect) {
    let fish = &app.fish.fish;
    let bl = fish.body_length_m();
    let physics = app.latest.as_ref().and_then(|s| s.telemetry.physics);
    let model: Option<[Vec2; 4]> = match (c.anchor, physics) {
        (Some(a), Some(p)) => Some(p.chain.outline_world_m().map(|v| a.to_floor(v))),
        _ => None,
    };
    let pose = c.current_pose().copied();
    let centre = pose
        .map(|p| Vec2::new(p.head_m[0], p.head_m[1]))
        .or_else(|| model.map(|o| o[1]))
        .unwrap_or_else(Vec2::zeros);
    let half_w = 0.75 * bl;
    let half_h = half_w * f64::from(area.height.saturating_sub(2)) * 2.0
        / f64::from(area.width.saturating_sub(2).max(1));
    let head_link_m = fish.links[0].length_m;
    let measured: Vec<[(f64, f64); 2]> = pose
        .map(|p| {
            let head = Vec2::new(p.head_m[0], p.head_m[1]);
            let fwd = Vec2::new(p.heading_rad.cos(), p.heading_rad.sin()) * (head_link_m / 2.0);
            let xy = |v: Vec2| (v.x, v.y);
            let mut segs = vec![[xy(head + fwd), xy(head - fwd)]];
            if let Some(t) = p.tail_m {
                segs.push([xy(head - fwd), (t[0], t[1])]);
            }
            segs
        })
        .unwrap_or_default();
    let path: Vec<(f64, f64)> = c.path_m.iter().map(|v| (v.x, v.y)).collect();
    let model_name = if predicted(app) {
        "PREDICTED"
    } else {
        "SIMULATED"
    };
    let found = if pose.is_some() {
        "MEASURED (green)"
    } else if c.is_lost() {
        "MEASURED: camera LOST"
    } else {
        "MEASURED: fish not found"
    };
    let canvas = Canvas::default()
        .block(Block::bordered().title(format!(" Tank floor: {found} beside {model_name} (grey) ")))
        .marker(Marker::Braille)
        .x_bounds([centre.x - half_w, centre.x + half_w])
        .y_bounds([centre.y - half_h, centre.y + half_h])
        .paint(move |ctx| {
            ctx.draw(&Points {
                coords: &path,
                color: Color::Green,
            });
            if let Some(o) = model {
                for seg in o.windows(2) {
                    ctx.draw(&CanvasLine::new(
                        seg[0].x,
                        seg[0].y,
                        seg[1].x,
                        seg[1].y,
                        Color::DarkGray,
                    ));
                }
            }
            for [a, b] in &measured {
                ctx.draw(&CanvasLine::new(a.0, a.1, b.0, b.1, Color::LightGreen));
            }
        });
    frame.render_widget(canvas, area);
}

/// Points along a rectangle's sides, for a canvas of points.
fn rectangle_points(x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<(f64, f64)> {
    let n = 200;
    (0..=n)
        .flat_map(|k| {
            let t = k as f64 / n as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            [(x, y0), (x, y1), (x0, y), (x1, y)]
        })
        .collect()
}

/// Points round a circle: a goal's arrival radius.
fn circle_points(x: f64, y: f64, r: f64) -> Vec<(f64, f64)> {
    (0..48)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 48.0;
            (x + r * a.cos(), y + r * a.sin())
        })
        .collect()
}

fn draw_path(frame: &mut Frame, app: &App, area: Rect) {
    if let Some(c) = &app.camera
        && let Some(a) = c.anchor
    {
        let measured: Vec<(f64, f64)> = c.path_m.iter().map(|v| (v.x, v.y)).collect();
        let model: Vec<(f64, f64)> = app
            .history
            .path_m
            .iter()
            .map(|v| a.to_floor(*v))
            .map(|v| (v.x, v.y))
            .collect();
        let mut layers = vec![(model, Color::DarkGray), (measured, Color::Green)];
        let mut title = " Paths on the floor: measured, model".to_string();
        if let Some(g) = &app.guidance {
            if let Some(f) = g.fence() {
                let [x0, x1, y0, y1] = f.inner_m();
                layers.push((rectangle_points(x0, x1, y0, y1), Color::Red));
                title.push_str(", fence (red)");
            }
            if !g.route.is_empty() {
                let r = 0.5 * app.fish.fish.body_length_m();
                let marks = g
                    .route
                    .iter()
                    .flat_map(|w| circle_points(w[0], w[1], r))
                    .collect();
                layers.push((marks, Color::Yellow));
                title.push_str(if g.route.len() > 1 {
                    ", route (yellow)"
                } else {
                    ", goal (yellow)"
                });
            }
        }
        return draw_paths(frame, area, &title, layers, false);
    }
    let path: Vec<(f64, f64)> = app.history.path_m.iter().map(|v| (v.x, v.y)).collect();
    let name = if predicted(app) {
        " PREDICTED path"
    } else {
        " Path"
    };
    draw_paths(frame, area, name, vec![(path, Color::Cyan)], true);
}

/// Paths (each its points and colour, the last drawn on top) fitted in the panel (with the
/// origin, `around_origin`), the last point of the last path marked.
fn draw_paths(
    frame: &mut Frame,
    area: Rect,
    name: &str,
    paths: Vec<(Vec<(f64, f64)>, Color)>,
    around_origin: bool,
) {
    // The model's world always shows its origin, a metre around; the floor only the paths.
    let (mut x0, mut x1, mut y0, mut y1) = if around_origin {
        (-1.0f64, 1.0f64, -1.0f64, 1.0f64)
    } else {
        (f64::MAX, f64::MIN, f64::MAX, f64::MIN)
    };
    for &(x, y) in paths.iter().flat_map(|(p, _)| p) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
    }
    let span = (x1 - x0).max(y1 - y0) * 0.55 + 0.5;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let aspect = f64::from(area.height.saturating_sub(2)) * 2.0
        / f64::from(area.width.saturating_sub(2).max(1));
    let here = paths.last().and_then(|(p, _)| p.last().copied());
    let canvas = Canvas::default()
        .block(Block::bordered().title(format!("{name} (+-{span:.0} m) ")))
        .marker(Marker::Braille)
        .x_bounds([cx - span, cx + span])
        .y_bounds([cy - span * aspect, cy + span * aspect])
        .paint(move |ctx| {
            for (path, color) in &paths {
                ctx.draw(&Points {
                    coords: path,
                    color: *color,
                });
            }
            if let Some(h) = here {
                ctx.draw(&Points {
                    coords: &[h],
                    color: Color::White,
                });
            }
        });
    frame.render_widget(canvas, area);
}

/// A chart line: its name, colour and `(time, value)` points.
type Series<'a> = (&'a str, Color, &'a [(f64, f64)]);

fn series(q: &std::collections::VecDeque<(f64, f64)>) -> Vec<(f64, f64)> {
    q.iter().copied().collect()
}

fn chart<'a>(title: &'a str, data: Vec<Series<'a>>, t: f64, unit: &'a str) -> Chart<'a> {
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for (_, _, d) in &data {
        for &(_, y) in d.iter() {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if lo > hi {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.1).max(1e-3);
    let datasets = data
        .into_iter()
        .map(|(name, color, d)| {
            Dataset::default()
                .name(name)
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(Style::new().fg(color))
                .data(d)
        })
        .collect();
    Chart::new(datasets)
        .block(Block::bordered().title(title))
        .x_axis(Axis::default().bounds([t - CHART_SECONDS, t]))
        .y_axis(
            Axis::default()
                .bounds([lo - pad, hi + pad])
                .labels([format!("{:.2}", lo - pad), format!("{:.2}{unit}", hi + pad)]),
        )
        .legend_position(None)
}

fn draw_charts(frame: &mut Frame, app: &App, area: Rect) {
    let t = app.latest.as_ref().map_or(0.0, |s| s.time_s);
    let [a, b, c] = Layout::horizontal([
        Constraint::Percentage(30),
        Constraint::Percentage(30),
        Constraint::Percentage(40),
    ])
    .areas(area);
    let h = &app.history;
    let speed = series(&h.speed_m_s);
    let yaw = series(&h.yaw_deg);
    let c1 = series(&h.command_deg[0]);
    let a1 = series(&h.actual_deg[0]);
    let c2 = series(&h.command_deg[1]);
    let a2 = series(&h.actual_deg[1]);
    frame.render_widget(
        chart(
            " Head speed m/s ",
            vec![("speed", Color::Cyan, &speed)],
            t,
            "",
        ),
        a,
    );
    frame.render_widget(
        chart(" Heading deg ", vec![("yaw", Color::Magenta, &yaw)], t, ""),
        b,
    );
    frame.render_widget(
        chart(
            " Joints deg: command (dim) vs actual ",
            vec![
                ("q1 cmd", Color::DarkGray, &c1),
                ("q2 cmd", Color::Gray, &c2),
                ("q1", Color::Cyan, &a1),
                ("q2", Color::Green, &a2),
            ],
            t,
            "",
        ),
        c,
    );
}

fn draw_events(frame: &mut Frame, app: &App, area: Rect) {
    let rows = area.height.saturating_sub(2) as usize;
    let lines: Vec<Line> = app
        .events
        .iter()
        .rev()
        .take(rows)
        .rev()
        .map(|e| {
            let text = format!("{:8.2} s  {}", e.time_s, e.text);
            if e.warning {
                Line::from(text).yellow()
            } else {
                Line::from(text)
            }
        })
        .collect();
    frame.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" Events ")),
        area,
    );
}

fn centred(area: Rect, width: u16, height: u16) -> Rect {
    let w = width.min(area.width);
    let h = height.min(area.height);
    Rect::new(
        area.x + (area.width - w) / 2,
        area.y + (area.height - h) / 2,
        w,
        h,
    )
}

/// The footer, from the key map's hints: the E-STOP key in red, the others in grey.
fn footer_spans() -> Vec<Span<'static>> {
    let hints = keys::hints(&[Scope::Always, Scope::Normal]);
    let last = hints.len().saturating_sub(1);
    hints
        .into_iter()
        .enumerate()
        .flat_map(|(i, (k, word))| {
            let key = format!(" {k} ");
            let key = if k == "Space" {
                key.black().on_red().bold()
            } else {
                key.black().on_gray()
            };
            let gap = if i == last { "" } else { "  " };
            [key, format!(" {word}{gap}").into()]
        })
        .collect()
}

fn draw_help(frame: &mut Frame, area: Rect) {
    let rows = keys::help_rows();
    let popup = centred(area, 86, rows.len() as u16 + 2);
    let lines: Vec<Line> = rows
        .into_iter()
        .map(|(k, v)| Line::from(vec![format!(" {k:<18}").bold().cyan(), v.into()]))
        .collect();
    frame.render_widget(Clear, popup);
    frame.render_widget(
        Paragraph::new(lines).block(
            Block::bordered()
                .title(" Keys (? or Esc to close) ")
                .style(Style::new().add_modifier(Modifier::empty())),
        ),
        popup,
    );
}

fn draw_confirm(frame: &mut Frame, area: Rect, text: &str) {
    let popup = centred(area, text.len() as u16 + 6, 3);
    frame.render_widget(Clear, popup);
    frame.render_widget(
        Paragraph::new(text.bold()).block(Block::bordered().title(" Confirm ")),
        popup,
    );
}

/// `T`: the heading being typed, with what the keys do.
fn draw_heading_prompt(frame: &mut Frame, area: Rect, typed: &str) {
    let text = format!("Heading to hold, deg: {typed:<8}  Enter holds, Esc cancels");
    let popup = centred(area, text.len() as u16 + 6, 3);
    frame.render_widget(Clear, popup);
    frame.render_widget(
        Paragraph::new(text.bold()).block(Block::bordered().title(" Heading hold ")),
        popup,
    );
}

fn draw_calibration(frame: &mut Frame, c: &super::app::CalibrationSession, area: Rect) {
    let popup = centred(area, 76, 9);
    let mut lines = vec![];
    for j in 0..2 {
        let v = c.values[j];
        let marker = if j == c.joint { "> " } else { "  " };
        let line = format!(
            "{marker}joint {} ({}): pulse {:6.0} us   centre {:.0}  min {:.0}  max {:.0}",
            j + 1,
            if j == 0 { "head-body" } else { "body-tail" },
            c.pulses_us[j],
            v.center_us,
            v.min_us,
            v.max_us
        );
        lines.push(if j == c.joint {
            Line::from(line).bold()
        } else {
            Line::from(line)
        });
    }
    lines.push("".into());
    // The calibration keys from the key map, four to a line, then the E-STOP.
    let mut hints = keys::hints(&[Scope::Calibrate]);
    hints.extend(keys::hints(&[Scope::Always]));
    for chunk in hints.chunks(4) {
        let text: Vec<String> = chunk.iter().map(|(k, w)| format!("{k} {w}")).collect();
        lines.push(format!(" {}", text.join("   ")).into());
    }
    frame.render_widget(Clear, popup);
    frame.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" Servo calibration ")),
        popup,
    );
}
