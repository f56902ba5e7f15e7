//! SLEAP's analysis HDF5 (`sleap-convert --format analysis`, or File > Export Analysis HDF5):
//! `tracks` (the points), `node_names` (the skeleton's nodes), `track_names` and
//! `track_occupancy`. SLEAP stores its matrices transposed for MATLAB (column-major): h5py
//! shows `tracks` as (tracks, 2, nodes, frames) and `track_occupancy` as (frames, tracks), the
//! transposes of SLEAP's own (frames, nodes, 2, tracks) and (tracks, frames). Both layouts are
//! read, and sleap-io's (0.9) presets, whose `dims` attribute names the axes: its `matlab`
//! preset (the default) is SLEAP's transposed layout, its `standard` is (frames, tracks, nodes,
//! 2). Without `dims` the layout is told by where the 2 of x and y and the nodes are, and a
//! shape that fits two layouts is refused. NaN is a missing point; positions are pixels.
//! The file holds no frame rate and no frame numbers: frames count from 0 (SLEAP's export of all
//! frames), at --fps.

use super::h5::H5;
use super::{ReadOptions, choose_individual, point_order};
use crate::tracks::error::TrackError;
use crate::tracks::track::{RawFrame, RawTrack, SourceUnits};
use std::path::Path;

/// Whether an HDF5 file is SLEAP's analysis export.
pub fn looks_like(h5: &H5) -> bool {
    h5.has("tracks") && h5.has("node_names")
}

pub fn read(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<RawTrack, TrackError> {
    let h5 = H5::open(path, bytes)?;
    let nodes = h5.strings("node_names", "the skeleton's node names")?;
    let tracks = h5.numbers("tracks", "the points of every track, frame and node")?;
    let n_nodes = nodes.len();
    let dims = h5.text_attribute(Some("tracks"), "dims")?;
    // SLEAP's own `transpose` flag (false: not transposed for MATLAB), as sleap-io reads it.
    let transposed = h5
        .number_attribute(None, "transpose")
        .ok()
        .flatten()
        .is_none_or(|t| t != 0.0);
    let layout = Layout::of(path, &tracks.shape, n_nodes, dims.as_deref(), transposed)?;
    let (n_tracks, n_frames) = (layout.size(Axis::Track), layout.size(Axis::Frame));
    let index = |t, c, n, f| layout.index(t, c, n, f);
    let mut names = h5
        .strings("track_names", "the tracks' names")
        .unwrap_or_default();
    if names.len() != n_tracks {
        names = (0..n_tracks).map(|t| format!("track_{t}")).collect();
    }
    let occupied = |ti: usize, fi: usize| -> bool {
        (0..n_nodes).any(|n| tracks.values[index(ti, 0, n, fi)].is_finite())
    };
    let counts: Vec<(String, usize)> = (0..n_tracks)
        .map(|ti| {
            (
                names[ti].clone(),
                (0..n_frames).filter(|&fi| occupied(ti, fi)).count(),
            )
        })
        .collect();
    let (chosen, chosen_because) = choose_individual(path, &counts, &options.individual)?;
    let ti = names.iter().position(|n| *n == chosen).unwrap_or(0);
    let order = point_order(path, &nodes, &options.points)?;
    let mut frames = Vec::with_capacity(n_frames);
    for fi in 0..n_frames {
        let points = order
            .iter()
            .map(|&n| {
                let (x, y) = (
                    tracks.values[index(ti, 0, n, fi)],
                    tracks.values[index(ti, 1, n, fi)],
                );
                (x.is_finite() && y.is_finite()).then_some([x, y])
            })
            .collect();
        frames.push(RawFrame {
            frame: fi as i64,
            time_s: None,
            points,
        });
    }
    Ok(RawTrack {
        point_names: order.iter().map(|&n| nodes[n].clone()).collect(),
        units: SourceUnits::Pixels,
        fps_hz: None,
        others: names.iter().filter(|n| **n != chosen).cloned().collect(),
        individual: (n_tracks > 1).then_some(chosen),
        chosen_because: (n_tracks > 1).then_some(chosen_because),
        frames,
    })
}

/// The four axes of `tracks`, as sleap-io's `dims` names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Axis {
    Track,
    Xy,
    Node,
    Frame,
}

impl Axis {
    const ALL: [Axis; 4] = [Axis::Track, Axis::Xy, Axis::Node, Axis::Frame];

    fn name(self) -> &'static str {
        match self {
            Axis::Track => "track",
            Axis::Xy => "xy",
            Axis::Node => "node",
            Axis::Frame => "frame",
        }
    }
}

/// The layouts a file without `dims` may have, by the order of its axes: SLEAP's matrix
/// transposed for MATLAB as SLEAP (and sleap-io's default `matlab` preset) write it, SLEAP's
/// own written without the transpose, and sleap-io's `standard` preset.
const KNOWN_ORDERS: [(&str, [Axis; 4]); 3] = [
    (
        "(tracks, 2, nodes, frames), as SLEAP exports it",
        [Axis::Track, Axis::Xy, Axis::Node, Axis::Frame],
    ),
    (
        "(frames, nodes, 2, tracks), SLEAP's own without the transpose",
        [Axis::Frame, Axis::Node, Axis::Xy, Axis::Track],
    ),
    (
        "(frames, tracks, nodes, 2), sleap-io's standard preset",
        [Axis::Frame, Axis::Track, Axis::Node, Axis::Xy],
    ),
];

/// How the points lie in `tracks`: each axis's size and stride in the row-major values.
#[derive(Clone, Copy, Debug)]
struct Layout {
    /// Per [`Axis::ALL`]: (size, stride).
    axes: [(usize, usize); 4],
}

impl Layout {
    /// The layout of an array of `shape` whose axes are `order`.
    fn from_order(shape: &[usize], order: [Axis; 4]) -> Self {
        let mut axes = [(0, 0); 4];
        let mut stride = 1;
        for position in (0..4).rev() {
            let axis = order[position] as usize;
            axes[axis] = (shape[position], stride);
            stride *= shape[position];
        }
        Self { axes }
    }

    /// Whether `shape` fits `order` with `nodes` nodes.
    fn fits(shape: &[usize], order: [Axis; 4], nodes: usize) -> bool {
        shape.len() == 4
            && order.iter().zip(shape).all(|(axis, &size)| match axis {
                Axis::Xy => size == 2,
                Axis::Node => size == nodes,
                Axis::Track | Axis::Frame => true,
            })
    }

    /// The layout of `tracks`: from its `dims` attribute where the file has one (sleap-io
    /// names the axes, in any of its presets). Without it, as sleap-io reads such a file: the
    /// transposed layout unless the file's `transpose` flag says otherwise (`transposed`),
    /// when the shape fits it; else the one other known layout the shape fits, refused when it
    /// fits several (it would be read silently wrong).
    fn of(
        path: &Path,
        shape: &[usize],
        nodes: usize,
        dims: Option<&str>,
        transposed: bool,
    ) -> Result<Self, TrackError> {
        let shown = super::h5::shape_text(shape);
        let blame = |why: String| TrackError::dataset(path, "tracks", why);
        if let Some(dims) = dims {
            let names: Vec<String> = serde_json::from_str(dims).map_err(|_| {
                blame(format!(
                    "its dims attribute `{dims}` is not a list of axis names (sleap-io writes \
                     [\"frame\", \"track\", \"node\", \"xy\"] in some order)"
                ))
            })?;
            let order: Option<Vec<Axis>> = names
                .iter()
                .map(|n| Axis::ALL.into_iter().find(|a| a.name() == n))
                .collect();
            let order = match order {
                Some(o) if o.len() == 4 && Axis::ALL.iter().all(|a| o.contains(a)) => {
                    [o[0], o[1], o[2], o[3]]
                }
                _ => {
                    return Err(blame(format!(
                        "its dims attribute `{dims}` does not name the four axes frame, track, \
                         node and xy once each"
                    )));
                }
            };
            if !Self::fits(shape, order, nodes) {
                return Err(blame(format!(
                    "shape ({shown}) does not fit its dims `{dims}` with {nodes} nodes \
                     (node_names) and 2 coordinates"
                )));
            }
            return Ok(Self::from_order(shape, order));
        }
        let preferred = KNOWN_ORDERS[if transposed { 0 } else { 1 }].1;
        if Self::fits(shape, preferred, nodes) {
            return Ok(Self::from_order(shape, preferred));
        }
        let fitting: Vec<&(&str, [Axis; 4])> = KNOWN_ORDERS
            .iter()
            .filter(|(_, order)| Self::fits(shape, *order, nodes))
            .collect();
        match fitting.as_slice() {
            [(_, order)] => Ok(Self::from_order(shape, *order)),
            [] => Err(blame(format!(
                "shape ({shown}) with {nodes} nodes (node_names) fits none of the layouts \
                 robofish reads: {}",
                KNOWN_ORDERS.map(|(n, _)| n).join("; ")
            ))),
            several => Err(blame(format!(
                "shape ({shown}) with {nodes} nodes fits {} layouts ({}) and the file has no \
                 dims attribute to tell them apart; export it again with sleap-io \
                 (`sio.save_analysis_h5`), which names its axes",
                several.len(),
                several
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join("; ")
            ))),
        }
    }

    fn size(&self, axis: Axis) -> usize {
        self.axes[axis as usize].0
    }

    /// Where track `t`'s coordinate `c` (0: x, 1: y) of node `n` at frame `f` is.
    fn index(&self, t: usize, c: usize, n: usize, f: usize) -> usize {
        let stride = |a: Axis| self.axes[a as usize].1;
        t * stride(Axis::Track)
            + c * stride(Axis::Xy)
            + n * stride(Axis::Node)
            + f * stride(Axis::Frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dims_name_the_axes_and_without_them_the_shape_and_flag_decide_as_in_sleap_io() {
        let path = Path::new("x.h5");
        // 360 frames of 2 tracks of 4 nodes in sleap-io's standard preset: without dims it
        // reads as 360 tracks of 2 frames in SLEAP's transposed layout, as sleap-io would.
        let shape = [360, 2, 4, 2];
        let l = Layout::of(path, &shape, 4, None, true).unwrap();
        assert_eq!((l.size(Axis::Track), l.size(Axis::Frame)), (360, 2));
        let standard = Some(r#"["frame", "track", "node", "xy"]"#);
        let l = Layout::of(path, &shape, 4, standard, true).unwrap();
        assert_eq!((l.size(Axis::Track), l.size(Axis::Frame)), (2, 360));
        // Track 1, y, node 3, frame 5: ((5 * 2 + 1) * 4 + 3) * 2 + 1.
        assert_eq!(l.index(1, 1, 3, 5), ((5 * 2 + 1) * 4 + 3) * 2 + 1);
        let l = Layout::of(path, &[1, 2, 4, 300], 4, None, true).unwrap();
        assert_eq!((l.size(Axis::Track), l.size(Axis::Frame)), (1, 300));
        // SLEAP's own layout, by its flag or by its shape alone.
        let l = Layout::of(path, &[300, 2, 2, 1], 2, None, false).unwrap();
        assert_eq!((l.size(Axis::Track), l.size(Axis::Frame)), (1, 300));
        let l = Layout::of(path, &[300, 4, 2, 1], 4, None, true).unwrap();
        assert_eq!((l.size(Axis::Track), l.size(Axis::Frame)), (1, 300));
        // Not the layout its flag says, and two others fit: refused, pointing at sleap-io.
        let e = Layout::of(path, &shape, 4, None, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("2 layouts") && e.contains("sleap-io"), "{e}");
        let e = Layout::of(path, &[7, 3, 5, 2], 3, None, true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("fits none"), "{e}");
        for bad in [
            r#"["frame", "track", "node"]"#,
            "frame",
            r#"["frame", "frame", "node", "xy"]"#,
            r#"["xy", "track", "node", "frame"]"#,
        ] {
            assert!(
                Layout::of(path, &shape, 4, Some(bad), true).is_err(),
                "{bad}"
            );
        }
    }
}
