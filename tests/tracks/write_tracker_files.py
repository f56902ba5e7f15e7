"""Writes the files of each tracker robofish imports, from one known swim, with the libraries
the trackers themselves write them with (pandas for DeepLabCut's CSV, NumPy for idtracker.ai's
and a lab's own marker CSV), following each format's documentation:

- DeepLabCut: a DataFrame whose columns are a MultiIndex (scorer, bodyparts, coords: x, y,
  likelihood), or (scorer, individuals, bodyparts, coords) for a multi-animal project, indexed
  by frame and written with DataFrame.to_csv;
- TRex: one CSV an individual, a leading `frame` column, positions in cm (cm_per_pixel), `time`,
  `missing`, and `inf` where a value is missing;
- idtracker.ai: `np.savetxt` of the trajectories (frames x animals x 2, pixels) flattened to
  x1, y1, x2, y2, ..., with a leading `seconds` column, `%.3f`, NaN where an animal is missing;
  and the same without times, with `attributes.json` giving `frames_per_second`;
- a marker CSV: a row a frame, x0, y0, x1, y1, ... in pixels, no header;
- TRex's NPZ: the same fields as its CSV, an array each, by `np.savez` (and
  `np.savez_compressed`);
- idtracker.ai's trajectories.h5: `trajectories` (frames x animals x 2) and the
  `frames_per_second` attribute, by h5py;
- SLEAP's analysis HDF5, as SLEAP's `write_tracking_h5` writes it with h5py: `tracks`
  (frames x nodes x 2 x tracks), `track_occupancy` (tracks x frames), `point_scores`, ... each
  transposed for MATLAB and gzip-compressed, `node_names` and `track_names` as byte strings;
  and as sleap-io's own writer (`sio.save_analysis_h5`) writes it, in both its presets.

The truth (metres on the tank's floor, y up; 1 px = 1 mm, the image's y down) and the gaps each
file should have go to truth.csv. Usage: write_tracker_files.py OUT_DIR
"""

import json
import sys
from pathlib import Path

import h5py
import numpy as np
import pandas as pd

out = Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)

FPS = 30.0
N = 90
FIRST_FRAME = 17  # TRex's frames need not start at 0
M_PER_PX = 0.001
CM_PER_PX = 0.1
BODYPARTS = ["snout", "body1", "body2", "peduncle", "tailtip"]
rng = np.random.default_rng(7)

# The swim: a 0.74 m fish at 0.2 m/s along x, a travelling wave along its body.
t = np.arange(N) / FPS
s = np.linspace(0.0, 0.74, len(BODYPARTS))  # from the snout back
head_x = 0.8 + 0.2 * t
amp = 0.02 + 0.1 * s**2
lateral = amp[None, :] * np.sin(2 * np.pi * (s[None, :] / 0.9 - 1.5 * t[:, None]))
x_m = head_x[:, None] - s[None, :]
y_m = -0.6 + lateral
px = np.stack([x_m / M_PER_PX, -y_m / M_PER_PX], axis=-1)  # frames x parts x 2

# Gaps: some points missing, some of low likelihood.
likelihood = rng.uniform(0.9, 1.0, size=(N, len(BODYPARTS)))
likelihood[10, 2] = 0.3
likelihood[40, 4] = 0.1
nan_at = [(5, 1), (6, 1), (60, 0)]
for f, p in nan_at:
    px[f, p] = np.nan
    likelihood[f, p] = np.nan

# DeepLabCut, one animal.
scorer = "DLC_resnet50_fishOct1shuffle1_100000"
cols = pd.MultiIndex.from_product(
    [[scorer], BODYPARTS, ["x", "y", "likelihood"]], names=["scorer", "bodyparts", "coords"]
)
data = np.concatenate([px, likelihood[..., None]], axis=-1).reshape(N, -1)
pd.DataFrame(data, columns=cols, index=np.arange(N)).to_csv(out / "dlc.csv")

# DeepLabCut, two animals (fish2 seen in half the frames).
cols = pd.MultiIndex.from_product(
    [[scorer], ["fish1", "fish2"], BODYPARTS, ["x", "y", "likelihood"]],
    names=["scorer", "individuals", "bodyparts", "coords"],
)
other = px + np.array([0.0, 300.0])
other[N // 2 :] = np.nan
other_l = likelihood.copy()
other_l[N // 2 :] = np.nan
both = np.concatenate(
    [
        np.concatenate([px, likelihood[..., None]], axis=-1).reshape(N, -1),
        np.concatenate([other, other_l[..., None]], axis=-1).reshape(N, -1),
    ],
    axis=1,
)
pd.DataFrame(both, columns=cols, index=np.arange(N)).to_csv(out / "dlc_multi.csv")

# TRex: the snout as the head position, cm; missing frames flagged and written as inf.
trex = pd.DataFrame(
    {
        "frame": np.arange(N) + FIRST_FRAME,
        "X": px[:, 0, 0] * CM_PER_PX,
        "Y": px[:, 0, 1] * CM_PER_PX,
        "ANGLE": np.zeros(N),
        "time": (np.arange(N) + FIRST_FRAME) / FPS,
        "missing": np.zeros(N, dtype=int),
        "X#wcentroid": px[:, 2, 0] * CM_PER_PX,
        "Y#wcentroid": px[:, 2, 1] * CM_PER_PX,
    }
)
gone = np.isnan(px[:, 0, 0])
trex.loc[gone, ["X", "Y", "ANGLE"]] = np.inf
trex.loc[gone, "missing"] = 1
trex.to_csv(out / "trex_id0.csv", index=False)

# idtracker.ai: the body's middle as each animal's centroid.
traj = np.stack([px[:, 2], other[:, 2]], axis=1)  # frames x animals x 2
flat = traj.reshape(N, -1)
header = ",".join(c + str(i) for i in range(1, 3) for c in ("x", "y"))
np.savetxt(
    out / "idtracker_trajectories.csv",
    np.column_stack((np.arange(N) / FPS, flat)),
    delimiter=",",
    header="seconds," + header,
    fmt=["%.3f"] * 5,
    comments="",
)
untimed = out / "idtracker_untimed"
untimed.mkdir(exist_ok=True)
np.savetxt(
    untimed / "trajectories.csv", flat, delimiter=",", header=header, fmt="%.3f", comments=""
)
(untimed / "attributes.json").write_text(json.dumps({"frames_per_second": FPS, "version": "5"}))

# TRex's NPZ: the same fields, plain and compressed.
arrays = {name: trex[name].to_numpy() for name in trex.columns}
arrays["missing"] = arrays["missing"].astype(bool)
np.savez(out / "trex_id0.npz", **arrays)
np.savez_compressed(out / "trex_id0_compressed.npz", **arrays)

# idtracker.ai's trajectories.h5.
with h5py.File(out / "idtracker_trajectories.h5", "w") as f:
    f.create_dataset("trajectories", data=traj)
    f.attrs["frames_per_second"] = FPS

# SLEAP's analysis HDF5: two tracks (the second in the first half only), every matrix
# transposed for MATLAB, gzip level 9, names as np.bytes_.
locations = np.stack([px, other], axis=-1)  # frames x nodes x 2 x tracks
occupancy = np.stack(
    [~np.all(np.isnan(locations[..., t]), axis=(1, 2)) for t in range(2)]
).astype(np.uint8)  # tracks x frames
point_scores = np.stack([likelihood, other_l], axis=-1)
for name, transpose in [("sleap.analysis.h5", True), ("sleap_untransposed.analysis.h5", False)]:
    with h5py.File(out / name, "w") as f:
        for key, val in {
            "tracks": locations,
            "track_occupancy": occupancy,
            "point_scores": point_scores,
            "instance_scores": np.nanmax(np.nan_to_num(point_scores), axis=1),
            "tracking_scores": np.zeros((N, 2)),
        }.items():
            data = np.transpose(val) if transpose else val
            f.create_dataset(key, data=data, compression="gzip", compression_opts=9)
        f.create_dataset("track_names", data=[np.bytes_("track_0"), np.bytes_("track_1")])
        f.create_dataset("node_names", data=[np.bytes_(b) for b in BODYPARTS])
        f.create_dataset(
            "edge_names", data=[(np.bytes_(a), np.bytes_(b)) for a, b in zip(BODYPARTS, BODYPARTS[1:])]
        )
        f.create_dataset("labels_path", data="fish.slp")
        f.create_dataset("video_path", data="fish.mp4")
        f.create_dataset("video_ind", data=0)
        f.create_dataset("provenance", data="{}")

# SLEAP's analysis HDF5 written by sleap-io itself (`save_analysis_h5`), from Labels holding
# the same two tracks, in its default `matlab` preset (SLEAP's layout) and its `standard` one
# ((frames, tracks, nodes, 2)), each naming its axes in a `dims` attribute.
import sleap_io as sio

skeleton = sio.Skeleton(list(BODYPARTS))  # a copy: sleap-io turns the names into Nodes
video = sio.Video(filename="fish.mp4", open_backend=False)
sleap_tracks = [sio.Track(name="track_0"), sio.Track(name="track_1")]
frames = []
for f in range(N):
    instances = []
    for t, points in enumerate([px, other]):
        if np.all(np.isnan(points[f])):
            continue
        instances.append(
            sio.PredictedInstance.from_numpy(
                points[f], skeleton, point_scores=np.ones(len(BODYPARTS)), score=1.0,
                track=sleap_tracks[t],
            )
        )
    frames.append(sio.LabeledFrame(video=video, frame_idx=f, instances=instances))
labels = sio.Labels(labeled_frames=frames, videos=[video], skeletons=[skeleton], tracks=sleap_tracks)
for preset in ["matlab", "standard"]:
    sio.save_analysis_h5(labels, str(out / f"sleap_io_{preset}.analysis.h5"), preset=preset)

# Broken ones: a SLEAP file without its `tracks`, an NPZ without `frame`.
with h5py.File(out / "sleap_no_tracks.h5", "w") as f:
    f.create_dataset("node_names", data=[np.bytes_(b) for b in BODYPARTS])
    f.create_dataset("track_occupancy", data=np.transpose(occupancy))
np.savez(out / "trex_no_frame.npz", X=arrays["X"], Y=arrays["Y"])

# A lab's own marker CSV.
np.savetxt(out / "markers.csv", px.reshape(N, -1), delimiter=",", fmt="%.4f")

# The truth: metres, and the gaps (DeepLabCut's low likelihoods are gaps at 0.6).
rows = []
for f in range(N):
    row = {"frame": f, "time_s": f / FPS}
    for p, name in enumerate(BODYPARTS):
        gap = np.isnan(px[f, p, 0]) or likelihood[f, p] < 0.6
        row[f"{name}_x_m"] = np.nan if gap else x_m[f, p]
        row[f"{name}_y_m"] = np.nan if gap else y_m[f, p]
        row[f"{name}_missing"] = int(np.isnan(px[f, p, 0]))
    rows.append(row)
pd.DataFrame(rows).to_csv(out / "truth.csv", index=False, na_rep="nan")
