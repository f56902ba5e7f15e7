"""Reads the trackers' real files in tests/tracks/real/ the way each tracker's own tools read
them, and writes what they hold as plain CSVs for tests/tracks_import.rs to hold robofish's
reading against: a row a frame, `frame` then each point's x and y in the file's own units,
`nan` where the file has no point.

- TRex's CSV with pandas (its columns named with units, `X (cm)`; the first `frame` column),
  its NPZ with NumPy: the position `X`, `Y`, a gap where `missing` is 1 or the value is inf;
- SLEAP's analysis HDF5 with sleap-io's own reader (`sio.load_analysis_h5`, then
  `Labels.numpy()`), and the file from SLEAP's documentation as that documentation reads it
  (h5py, `f["tracks"][:].T`), since it lacks the scores sleap-io's reader requires.

Usage: read_real_files.py OUT_DIR
"""

import sys
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import sleap_io as sio

real = Path(__file__).parent / "real"
out = Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)


def write(name, frames, points):
    """points: frames x points x 2, NaN for a gap."""
    flat = points.reshape(len(frames), -1)
    table = np.column_stack([np.asarray(frames, dtype=float), flat])
    np.savetxt(out / name, table, delimiter=",", fmt="%.17g")


# TRex's CSV: pandas names the second `frame` column `frame.1`.
d = pd.read_csv(real / "trex_test_fish0.csv")
gone = (d["missing"] == 1) | ~np.isfinite(d["X (cm)"]) | ~np.isfinite(d["Y (cm)"])
xy = np.stack([d["X (cm)"], d["Y (cm)"]], axis=-1).astype(float)
xy[gone.to_numpy()] = np.nan
write("trex_test_fish0.csv", d["frame"].to_numpy(), xy[:, None, :])

z = np.load(real / "trex_test_fish0.npz")
xy = np.stack([z["X"], z["Y"]], axis=-1).astype(float)
gone = (z["missing"] == 1) | ~np.all(np.isfinite(xy), axis=-1)
xy[gone] = np.nan
write("trex_test_fish0.npz", z["frame"], xy[:, None, :])

# SLEAP through sleap-io: (frames, tracks, nodes, 2); every track, in the file's order.
labels = sio.load_analysis_h5(str(real / "sleap_small_robot_3_frame.analysis.h5"))
a = labels.numpy()
for t in range(a.shape[1]):
    write(f"sleap_small_robot_3_frame.track{t}.csv", np.arange(a.shape[0]), a[:, t])

# SLEAP's documentation's file, read as the documentation reads it: (frames, nodes, 2, tracks).
with h5py.File(real / "sleap_predictions.analysis.h5", "r") as f:
    locations = f["tracks"][:].T
for t in range(locations.shape[3]):
    write(f"sleap_predictions.track{t}.csv", np.arange(locations.shape[0]), locations[..., t])
