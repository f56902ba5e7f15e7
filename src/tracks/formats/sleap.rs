//! SLEAP's analysis HDF5 (`sleap-convert --format analysis`, or File > Export Analysis HDF5):
//! `tracks` (the points), `node_names` (the skeleton's nodes), `track_names` and
//! `track_occupancy`. SLEAP stores its matrices transposed for MATLAB (column-major): h5py
//! shows `tracks` as (tracks, 2, nodes, frames) and `track_occupancy` as (frames, tracks), the
//! transposes of SLEAP's own (frames, nodes, 2, tracks) and (tracks, frames). Both layouts are
//! read, told apart by where the 2 of x and y is. NaN is a missing point; positions are pixels.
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
    let s = &tracks.shape;
    // (tracks, 2, nodes, frames) as SLEAP writes it, or (frames, nodes, 2, tracks).
    let layout = if s.len() == 4 && s[1] == 2 && s[2] == n_nodes {
        Layout::Transposed {
            nodes: n_nodes,
            frames: s[3],
        }
    } else if s.len() == 4 && s[2] == 2 && s[1] == n_nodes {
        Layout::Sleaps {
            nodes: n_nodes,
            tracks: s[3],
        }
    } else {
        return Err(TrackError::dataset(
            path,
            "tracks",
            format!(
                "shape ({}): SLEAP's is (tracks, 2, nodes, frames) with {n_nodes} nodes \
                 (node_names)",
                super::h5::shape_text(s)
            ),
        ));
    };
    let (n_tracks, n_frames) = match layout {
        Layout::Transposed { frames, .. } => (s[0], frames),
        Layout::Sleaps { tracks, .. } => (tracks, s[0]),
    };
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
    let chosen = choose_individual(path, &counts, &options.individual)?;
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
        frames,
    })
}

/// How the points lie in `tracks`.
#[derive(Clone, Copy)]
enum Layout {
    /// (tracks, 2, nodes, frames): SLEAP's matrix transposed for MATLAB, as it writes it.
    Transposed { nodes: usize, frames: usize },
    /// (frames, nodes, 2, tracks): SLEAP's own, written without the transpose.
    Sleaps { nodes: usize, tracks: usize },
}

impl Layout {
    /// Where track `t`'s coordinate `c` (0: x, 1: y) of node `n` at frame `f` is.
    fn index(self, t: usize, c: usize, n: usize, f: usize) -> usize {
        match self {
            Layout::Transposed { nodes, frames } => ((t * 2 + c) * nodes + n) * frames + f,
            Layout::Sleaps { nodes, tracks } => ((f * nodes + n) * 2 + c) * tracks + t,
        }
    }
}
