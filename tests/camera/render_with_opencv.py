"""Renders a fish swimming under an overhead camera with OpenCV alone, as an independent check
of robofish's camera: OpenCV's own pinhole model and radial distortion (cv2.projectPoints), its
own tag36h11 images (cv2.aruco, which are the AprilTag project's turned by 180 degrees, so they
are turned back here: a tag's image is read with its +x toward the fish's nose) warped into the
frame (cv2.warpPerspective), the body drawn as polygons, blur and noise, written as PNG frames.

OpenCV puts a pixel's centre at integer coordinates; robofish at .5. The tank file written
beside the frames gives robofish the same lens with its principal point half a pixel on.

The truth: the head link's and the tail link's centres (where their tags' centres are, at the
markers' height) and the head's heading, each frame, in truth.csv.

Usage: render_with_opencv.py OUT_DIR
"""

import sys
from pathlib import Path

import cv2
import numpy as np

out = Path(sys.argv[1])
# `--fish-tags-as-opencv`: the fish's two tags printed from OpenCV's own images, unturned (a
# mistake an operator can make), for the test that the tracker refuses them and says why.
FISH_TAGS_AS_OPENCV = "--fish-tags-as-opencv" in sys.argv[2:]
frames = out / "frames"
frames.mkdir(parents=True, exist_ok=True)

W, H = 1920, 1080
F_PX, CX, CY, K1 = 1875.0, 960.0, 540.0, -0.05
K = np.array([[F_PX, 0, CX], [0, F_PX, CY], [0, 0, 1.0]])
DIST = np.array([K1, 0.0, 0.0, 0.0, 0.0])
CENTRE = np.array([0.77, 0.43, 1.5])
TILT = 0.02
MARKER_Z = 0.05
FISH_TAG_M = 0.04
FLOOR_TAGS = [(20, 0.10, 0.08), (21, 1.44, 0.08), (22, 1.44, 0.78), (23, 0.10, 0.78)]
FLOOR_TAG_M = 0.06
LINKS = [0.27, 0.22, 0.25]
WIDTHS = [0.09, 0.07, 0.05]
FPS, N = 30.0, 120

# World to camera: looking down (x_c = X, y_c = -Y, z_c = -Z), tilted about x_c.
down = np.diag([1.0, -1.0, -1.0])
ct, st = np.cos(TILT), np.sin(TILT)
R = np.array([[1, 0, 0], [0, ct, -st], [0, st, ct]]) @ down
RVEC, _ = cv2.Rodrigues(R)
TVEC = -R @ CENTRE

DICT = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
CELL_PX = 12


def project(points):
    p, _ = cv2.projectPoints(np.asarray(points, dtype=np.float64).reshape(-1, 1, 3), RVEC, TVEC, K, DIST)
    return p.reshape(-1, 2)


def tag_image(tag_id, as_opencv=False):
    """The AprilTag project's image of the tag (OpenCV's turned by 180 degrees; OpenCV's own
    where `as_opencv`), its white border added: 10 cells across, the black square 8 of them."""
    black = cv2.aruco.generateImageMarker(DICT, tag_id, 8 * CELL_PX)
    if not as_opencv:
        black = np.rot90(black, 2)
    return cv2.copyMakeBorder(black, CELL_PX, CELL_PX, CELL_PX, CELL_PX, cv2.BORDER_CONSTANT, value=255)


TAGS = {i: tag_image(i, as_opencv=FISH_TAGS_AS_OPENCV and i in (0, 1)) for i in [0, 1] + [t[0] for t in FLOOR_TAGS]}


def paint_tag(canvas, tag_id, centre, u, size_m, z):
    """The tag lying flat at height z, centred at `centre`, its image's +x along `u`."""
    u = np.asarray(u) / np.linalg.norm(u)
    n = np.array([-u[1], u[0]])  # to the left of u: the image's up
    half = 0.5 * size_m * 10.0 / 8.0
    corners = [centre + half * (-u + n), centre + half * (u + n), centre + half * (u - n), centre + half * (-u - n)]
    dst = project([[c[0], c[1], z] for c in corners]).astype(np.float32)
    img = TAGS[tag_id]
    s = img.shape[0]
    src = np.array([[-0.5, -0.5], [s - 0.5, -0.5], [s - 0.5, s - 0.5], [-0.5, s - 0.5]], dtype=np.float32)
    h = cv2.getPerspectiveTransform(src, dst)
    warped = cv2.warpPerspective(img.astype(np.float32), h, (W, H), flags=cv2.INTER_AREA)
    mask = cv2.warpPerspective(np.ones_like(img, dtype=np.float32), h, (W, H), flags=cv2.INTER_AREA)
    canvas[:] = canvas * (1.0 - mask) + warped


def paint_link(canvas, centre, u, length, width, z, grey):
    u = np.asarray(u) / np.linalg.norm(u)
    n = np.array([-u[1], u[0]])
    corners = [centre + 0.5 * (s * length * u + t * width * n) for s, t in [(1, 1), (1, -1), (-1, -1), (-1, 1)]]
    poly = project([[c[0], c[1], z] for c in corners])
    cv2.fillConvexPoly(canvas, np.round(poly * 16).astype(np.int32), grey, lineType=cv2.LINE_AA, shift=4)


def direction(a):
    return np.array([np.cos(a), np.sin(a)])


floor = np.full((H, W), 150.0, dtype=np.float32)
ys, xs = np.mgrid[0:H, 0:W]
floor += 20.0 * np.sin(xs / 173.0) * np.cos(ys / 131.0)  # an uneven floor's light
for tag_id, x, y in FLOOR_TAGS:
    paint_tag(floor, tag_id, np.array([x, y]), [1.0, 0.0], FLOOR_TAG_M, 0.0)

rng = np.random.default_rng(11)
rows = ["frame,time_s,head_x_m,head_y_m,heading_rad,tail_x_m,tail_y_m"]
for k in range(N):
    t = k / FPS
    heading = 0.15 * np.sin(2 * np.pi * 1.0 * t) + 0.1
    head = np.array([0.45 + 0.25 * t, 0.40 + 0.05 * np.sin(0.7 * t)])
    q1 = 0.25 * np.sin(2 * np.pi * t - 0.8)
    q2 = 0.35 * np.sin(2 * np.pi * t - 1.8)
    joint1 = head - 0.5 * LINKS[0] * direction(heading)
    body = joint1 - 0.5 * LINKS[1] * direction(heading - q1)
    joint2 = joint1 - LINKS[1] * direction(heading - q1)
    tail_heading = heading - q1 - q2
    tail = joint2 - 0.5 * LINKS[2] * direction(tail_heading)
    frame = floor.copy()
    for c, a, i in [(tail, tail_heading, 2), (body, heading - q1, 1), (head, heading, 0)]:
        paint_link(frame, c, direction(a), LINKS[i], WIDTHS[i], MARKER_Z, 60.0)
    paint_tag(frame, 0, head, direction(heading), FISH_TAG_M, MARKER_Z)
    paint_tag(frame, 1, tail, direction(tail_heading), FISH_TAG_M, MARKER_Z)
    frame = cv2.GaussianBlur(frame, (0, 0), 0.8)
    frame += rng.normal(0.0, 2.0, frame.shape)
    cv2.imwrite(str(frames / f"frame_{k:04d}.png"), np.clip(np.round(frame), 0, 255).astype(np.uint8))
    rows.append(f"{k},{t:.6f},{head[0]:.9f},{head[1]:.9f},{heading:.9f},{tail[0]:.9f},{tail[1]:.9f}")
(out / "truth.csv").write_text("\n".join(rows) + "\n")

tags = "".join(f"[[corner_tag]]\nid = {i}\nx_m = {x}\ny_m = {y}\nsize_m = {FLOOR_TAG_M}\n" for i, x, y in FLOOR_TAGS)
(out / "tank.toml").write_text(
    "name = \"tank rendered by OpenCV\"\n[floor]\nlength_m = 1.54\nwidth_m = 0.86\n"
    f"[markers]\nheight_m = {MARKER_Z}\n"
    f"[camera]\nfx_px = {F_PX}\nfy_px = {F_PX}\ncx_px = {CX + 0.5}\ncy_px = {CY + 0.5}\nk1 = {K1}\nk2 = 0.0\n"
    + tags
)
