//! The layout the viewer opens a recording on, written to the recording's blueprint store.
//!
//! Rerun 0.36's Rust blueprint builder has no way to set a view's or an entity's visible time
//! range, which is how the top view draws the tail's trail (the last two seconds of one point a
//! tick) and the swimming path (every point so far) without re-logging either. So the layout is
//! described here as plain data and logged with Rerun's own blueprint archetypes, the way the
//! Python SDK logs it: containers and views under `container/<id>` and `view/<id>`, a view's
//! query under `view/<id>/ViewContents`, and an entity's time range under
//! `view/<id>/ViewContents/overrides/<entity>/visualizers`.

use rerun::RecordingStream;
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, PanelBlueprint, TimePanelBlueprint, ViewBlueprint, ViewContents,
    ViewportBlueprint, VisibleTimeRanges, VisualBounds2D,
};
use rerun::external::re_sdk_types::blueprint::components::{
    ContainerKind, IncludedContent, PanelState, PlayState, QueryExpression, RootContainer,
    TimelineName, ViewClass,
};
use rerun::external::re_sdk_types::datatypes::{
    TimeInt, TimeRange, TimeRangeBoundary, VisibleTimeRange,
};

/// A view's class, as the viewer names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewKind {
    Spatial2D,
    TimeSeries,
    TextLog,
    TextDocument,
}

impl ViewKind {
    pub fn class(self) -> &'static str {
        match self {
            ViewKind::Spatial2D => "2D",
            ViewKind::TimeSeries => "TimeSeries",
            ViewKind::TextLog => "TextLog",
            ViewKind::TextDocument => "TextDocument",
        }
    }
}

/// How far back from the time cursor an entity is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum History {
    /// The last so many seconds (and the same span in ticks at the tick rate).
    Seconds(f64),
    /// Everything up to the cursor.
    All,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ViewSpec {
    pub kind: ViewKind,
    pub name: String,
    pub origin: String,
    /// Entity queries (`+ /path`, `+ /path/**`); `$origin` stands for the origin.
    pub contents: Vec<String>,
    /// Entities drawn over a time range instead of at the cursor only.
    pub history: Vec<(String, History)>,
    /// The 2D area shown at first: `[x_min, x_max, y_min, y_max]` in the origin's frame.
    pub bounds: Option<[f64; 4]>,
}

impl ViewSpec {
    pub fn new(kind: ViewKind, name: &str, origin: &str, contents: &[&str]) -> Self {
        Self {
            kind,
            name: name.into(),
            origin: origin.into(),
            contents: contents.iter().map(|c| c.to_string()).collect(),
            history: vec![],
            bounds: None,
        }
    }

    pub fn with_history(mut self, entity: &str, history: History) -> Self {
        self.history.push((entity.into(), history));
        self
    }

    pub fn with_bounds(mut self, bounds: [f64; 4]) -> Self {
        self.bounds = Some(bounds);
        self
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Layout {
    Vertical(Vec<Layout>, Vec<f32>),
    Horizontal(Vec<Layout>, Vec<f32>),
    Tabs(Vec<Layout>),
    /// A container with a name (a tab's title).
    Named(&'static str, Box<Layout>),
    View(ViewSpec),
}

impl Layout {
    /// Every view in the layout, depth first.
    pub fn views(&self) -> Vec<&ViewSpec> {
        match self {
            Layout::View(v) => vec![v],
            Layout::Named(_, l) => l.views(),
            Layout::Vertical(c, _) | Layout::Horizontal(c, _) | Layout::Tabs(c) => {
                c.iter().flat_map(|l| l.views()).collect()
            }
        }
    }
}

/// Blueprint ids: UUID-shaped, numbered within one blueprint.
struct Ids(u64);

impl Ids {
    fn next(&mut self) -> String {
        self.0 += 1;
        format!("5eed0000-0000-4000-8000-{:012x}", self.0)
    }
}

type Result<T = ()> = std::result::Result<T, rerun::RecordingStreamError>;

/// Logs `layout` (and what it needs) to the blueprint stream `bp`; returns its path.
fn log_layout(
    bp: &RecordingStream,
    layout: &Layout,
    ids: &mut Ids,
    tick_rate_hz: f64,
) -> Result<String> {
    log_container(bp, layout, None, ids, tick_rate_hz)
}

fn log_container(
    bp: &RecordingStream,
    layout: &Layout,
    name: Option<&str>,
    ids: &mut Ids,
    tick_rate_hz: f64,
) -> Result<String> {
    let id = ids.next();
    let (kind, children, shares) = match layout {
        Layout::Named(name, inner) => {
            return log_container(bp, inner, Some(name), ids, tick_rate_hz);
        }
        Layout::View(v) => {
            let path = format!("view/{id}");
            log_view(bp, &path, v, tick_rate_hz)?;
            return Ok(path);
        }
        Layout::Vertical(c, s) => (ContainerKind::Vertical, c, s.clone()),
        Layout::Horizontal(c, s) => (ContainerKind::Horizontal, c, s.clone()),
        Layout::Tabs(c) => (ContainerKind::Tabs, c, vec![]),
    };
    let mut paths = vec![];
    for child in children {
        paths.push(log_layout(bp, child, ids, tick_rate_hz)?);
    }
    let path = format!("container/{id}");
    let mut arch = ContainerBlueprint::new(kind)
        .with_contents(paths.iter().map(|p| IncludedContent(p.clone().into())));
    if let Some(name) = name {
        arch = arch.with_display_name(name);
    }
    if !shares.is_empty() {
        match kind {
            ContainerKind::Vertical => arch = arch.with_row_shares(shares),
            _ => arch = arch.with_col_shares(shares),
        }
    }
    bp.log(path.as_str(), &arch)?;
    Ok(path)
}

fn log_view(bp: &RecordingStream, path: &str, v: &ViewSpec, tick_rate_hz: f64) -> Result {
    bp.log(
        format!("{path}/ViewContents"),
        &ViewContents::new(v.contents.iter().map(|q| QueryExpression(q.clone().into()))),
    )?;
    bp.log(
        path,
        &ViewBlueprint::new(ViewClass(v.kind.class().into()))
            .with_display_name(v.name.as_str())
            .with_space_origin(v.origin.as_str()),
    )?;
    if let Some([x0, x1, y0, y1]) = v.bounds {
        use rerun::external::re_sdk_types::blueprint::components::VisualBounds2D as Bounds;
        use rerun::external::re_sdk_types::datatypes::Range2D;
        let range = Range2D {
            x_range: [x0, x1].into(),
            y_range: [y0, y1].into(),
        };
        bp.log(
            format!("{path}/VisualBounds2D"),
            &VisualBounds2D::new(Bounds(range)),
        )?;
    }
    for (entity, history) in &v.history {
        let entity = entity.trim_start_matches('/');
        let ranges = time_ranges(*history, tick_rate_hz);
        bp.log(
            format!("{path}/ViewContents/overrides/{entity}/visualizers"),
            &VisibleTimeRanges::new(ranges),
        )?;
    }
    Ok(())
}

/// The same history on every timeline the recording has: `time` and `wall_time` in nanoseconds,
/// `tick` in ticks.
fn time_ranges(history: History, tick_rate_hz: f64) -> Vec<VisibleTimeRange> {
    let start = |per_second: f64| match history {
        History::Seconds(s) => TimeRangeBoundary::CursorRelative(TimeInt(-(s * per_second) as i64)),
        History::All => TimeRangeBoundary::Infinite,
    };
    [
        (super::schema::TIMELINE_TIME, 1e9),
        (super::schema::TIMELINE_WALL, 1e9),
        (super::schema::TIMELINE_TICK, tick_rate_hz),
    ]
    .into_iter()
    .map(|(timeline, per_second)| VisibleTimeRange {
        timeline: timeline.into(),
        range: TimeRange {
            start: start(per_second),
            end: TimeRangeBoundary::AT_CURSOR,
        },
    })
    .collect()
}

/// Sends `layout` as the recording's blueprint, made active and the default.
pub fn send(rec: &RecordingStream, layout: &Layout, tick_rate_hz: f64) -> Result {
    let app = rec
        .store_info()
        .map(|info| info.application_id().clone())
        .unwrap_or_else(|| "robofish".into());
    let (bp, storage) = rerun::RecordingStreamBuilder::new(app)
        .recording_id(rerun::external::re_log_types::RecordingId::random())
        .blueprint()
        .memory()?;
    bp.set_time_sequence("blueprint", 0);
    let mut ids = Ids(0);
    let root = log_layout(&bp, layout, &mut ids, tick_rate_hz)?;
    let root_id = root
        .rsplit('/')
        .next()
        .and_then(|s| {
            s.parse::<rerun::external::re_sdk_types::external::uuid::Uuid>()
                .ok()
        })
        .expect("the root is a container with a UUID-shaped id");
    bp.log(
        "viewport",
        &ViewportBlueprint::new()
            .with_root_container(RootContainer(root_id.into()))
            .with_auto_layout(false)
            .with_auto_views(false),
    )?;
    // The plots get the room: the side panels and the time panel's stream list start collapsed
    // (a click opens them), and the time cursor follows the newest data, so a file opens on
    // the whole run.
    for panel in ["blueprint_panel", "selection_panel"] {
        bp.log(
            panel,
            &PanelBlueprint::new().with_state(PanelState::Collapsed),
        )?;
    }
    bp.log(
        "time_panel",
        &TimePanelBlueprint::new()
            .with_state(PanelState::Collapsed)
            .with_timeline(TimelineName(super::schema::TIMELINE_TIME.into()))
            .with_play_state(PlayState::Following),
    )?;
    // A memory sink: nothing to wait for but the batcher.
    let _ = bp.flush_blocking();
    let msgs: Vec<LogMsg> = storage.take();
    let Some(blueprint_id) = msgs.iter().find_map(|m| match m {
        LogMsg::SetStoreInfo(info) => Some(info.info.store_id.clone()),
        _ => None,
    }) else {
        return Ok(());
    };
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}
