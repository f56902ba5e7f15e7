//! The synthetic camera: the simulated fish seen from above, rendered from the simulator's true
//! pose through a real camera model (a pinhole with radial distortion, at a height above the
//! tank), so that everything downstream (detection, the floor's calibration, the parallax of the
//! markers above it, the pose) meets what a real camera gives it, against a known truth.
//!
//! The scene: the tank's floor (with its calibration tags), the fish's three links as flat bars
//! on its back at the markers' height, and the fish's two AprilTags on them (drawn from the
//! reference library's own tag images). Then what a real camera adds: noise, blur, JPEG
//! compression, and on chosen frames glare or something in the way.

use super::camera::Camera;
use super::frame::Frame;
use super::tags::{BORDER_CELLS, TOTAL_CELLS, TagImage, tag36h11};
use crate::config::FishMarkers;
use crate::config::tank_file::CornerTag;
use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

/// Grey levels of the scene.
const FLOOR: f64 = 175.0;
const BODY: f64 = 70.0;
const TAG_WHITE: f64 = 240.0;
const TAG_BLACK: f64 = 22.0;

/// Sub-samples a side for a pixel where a tag may be (edges the detector measures to a fraction
/// of a pixel), and elsewhere.
const TAG_SUBSAMPLES: usize = 4;

/// The fish's links as the camera sees them: each link's centre on the floor plane and its
/// angle, counter-clockwise from `+X`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FishTruth {
    pub centres_m: [Vector2<f64>; 3],
    pub angles_rad: [f64; 3],
}

impl FishTruth {
    /// The links of a simulated chain, its frame moved by `origin_m` and turned by `yaw_rad`
    /// into the tank's.
    pub fn from_chain(
        chain: &crate::model::kinematics::Chain,
        origin_m: Vector2<f64>,
        yaw_rad: f64,
    ) -> Self {
        let (s, c) = yaw_rad.sin_cos();
        let turn = |v: Vector2<f64>| Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y);
        let centres_m = [0, 1, 2].map(|i| origin_m + turn(chain.head_m + chain.links[i].centre_m));
        let angles_rad = [0, 1, 2].map(|i| chain.links[i].angle_rad + yaw_rad);
        Self {
            centres_m,
            angles_rad,
        }
    }

    fn axes(&self, i: usize) -> (Vector2<f64>, Vector2<f64>) {
        let (s, c) = self.angles_rad[i].sin_cos();
        (Vector2::new(c, s), Vector2::new(-s, c))
    }

    /// Where a tag `offset_m` along link `i` from its centre is, and the link's axes.
    pub fn tag_on(&self, i: usize, offset_m: f64) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
        let (fwd, left) = self.axes(i);
        (self.centres_m[i] + fwd * offset_m, fwd, left)
    }
}

/// What spoils a frame, for a test of how the tracker copes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Disturbance {
    /// A bright reflection (saturating) around a point of the fish's back.
    Glare {
        centre_m: Vector2<f64>,
        radius_m: f64,
    },
    /// Something dark in the way (a hand, a net, a shadow) over a point of it.
    Occlusion {
        centre_m: Vector2<f64>,
        radius_m: f64,
    },
}

/// The camera's faults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effects {
    /// Gaussian noise, in grey levels.
    pub noise_sigma: f64,
    /// Gaussian blur, its sigma in pixels (0: none).
    pub blur_px: f64,
    /// JPEG compression at this quality (1 to 100), or none.
    pub jpeg_quality: Option<u8>,
    /// The noise's seed (each frame's noise from it and the frame's number).
    pub seed: u64,
}

impl Effects {
    /// None of them.
    pub fn none() -> Self {
        Self {
            noise_sigma: 0.0,
            blur_px: 0.0,
            jpeg_quality: None,
            seed: 0,
        }
    }
}

/// One of the fish's tags where it is: its image, its centre, its `u` and `v` axes.
type FishTag<'a> = (&'a TagImage, Vector2<f64>, Vector2<f64>, Vector2<f64>);

/// A rectangle of pixels: `x0, y0, x1, y1` (the ends excluded).
type PixelBox = (usize, usize, usize, usize);

/// A tag placed in the scene.
struct PlacedTag {
    image: TagImage,
    centre_m: Vector2<f64>,
    /// The tag's `u` (right) and `v` (up) axes on its plane.
    u: Vector2<f64>,
    v: Vector2<f64>,
    size_m: f64,
}

impl PlacedTag {
    fn grey_at(&self, p: Vector2<f64>) -> Option<f64> {
        let d = p - self.centre_m;
        let white = self
            .image
            .white_at(d.dot(&self.u) / self.size_m, d.dot(&self.v) / self.size_m)?;
        Some(if white { TAG_WHITE } else { TAG_BLACK })
    }
}

/// The fish's links in the image: each link's four corners, pixels, in order around it.
struct LinkOutlines {
    quads: [[Vector2<f64>; 4]; 3],
}

impl LinkOutlines {
    /// Whether the point `(x, y)` of the image is inside a link's outline (the straight lines
    /// between its projected corners: the lens bows a link's edge by under a tenth of a pixel).
    fn covers(&self, x: f64, y: f64) -> bool {
        self.quads.iter().any(|q| {
            let mut sign = 0.0f64;
            (0..4).all(|k| {
                let (a, b) = (q[k], q[(k + 1) % 4]);
                let cross = (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x);
                if cross == 0.0 {
                    return true;
                }
                if sign == 0.0 {
                    sign = cross.signum();
                }
                cross.signum() == sign
            })
        })
    }
}

/// One link seen from above: a bar on the fish's back.
struct LinkOnFloor {
    centre_m: Vector2<f64>,
    fwd: Vector2<f64>,
    left: Vector2<f64>,
    half_length_m: f64,
    half_width_m: f64,
}

/// The fish of one frame: what each point of its back's plane shows.
struct FishScene<'a> {
    tags: [FishTag<'a>; 2],
    tag_size_m: f64,
    /// The square of the farthest a printed tag reaches from its centre (its white ring's
    /// corner), m^2: a point farther is off the tag.
    tag_reach_m2: f64,
    links: [LinkOnFloor; 3],
}

impl FishScene<'_> {
    /// The grey of the fish at the point `p` of its back's plane, if the fish is there.
    fn grey_at(&self, p: Vector2<f64>) -> Option<f64> {
        for (image, c, u, v) in &self.tags {
            let d = p - c;
            if d.norm_squared() > self.tag_reach_m2 {
                continue;
            }
            if let Some(white) =
                image.white_at(d.dot(u) / self.tag_size_m, d.dot(v) / self.tag_size_m)
            {
                return Some(if white { TAG_WHITE } else { TAG_BLACK });
            }
        }
        self.links
            .iter()
            .any(|l| {
                let d = p - l.centre_m;
                d.dot(&l.fwd).abs() <= l.half_length_m && d.dot(&l.left).abs() <= l.half_width_m
            })
            .then_some(BODY)
    }
}

/// How the fish is drawn.
#[derive(Clone, Copy)]
enum Drawing<'a> {
    /// For a test of accuracy: every sub-pixel along its exact ray (the lens's distortion taken
    /// out by iteration), every pixel of a tag's box sampled 4 x 4.
    Exact,
    /// For a live frame, which cannot afford that at a camera's rate: the rays through a grid
    /// every few pixels, interpolated (within a thousandth of a pixel for any real lens), and a
    /// tag's pixel sampled 4 x 4 only where its corners and centre disagree (on an edge between
    /// cells, which are several pixels wide); elsewhere it is even.
    Live {
        rays: &'a PlaneGrid,
        /// The links' outlines, to fill the body's pixels (away from the tags) without a ray.
        outlines: Option<&'a LinkOutlines>,
    },
}

/// The points of a horizontal plane seen through the pixel corners `(i s, j s)`, for bilinear
/// interpolation between them.
struct PlaneGrid {
    step_px: usize,
    columns: usize,
    points: Vec<Vector2<f64>>,
}

/// The grid's spacing, pixels: the interpolation's error grows with its square (4 px: under
/// 1e-3 px at a 1080p frame's corners with `k1 = -0.08`).
const GRID_STEP_PX: usize = 4;

impl PlaneGrid {
    fn new(camera: &Camera, width: usize, height: usize, z_m: f64) -> Self {
        let step_px = GRID_STEP_PX;
        let columns = width / step_px + 2;
        let rows = height / step_px + 2;
        let nan = Vector2::repeat(f64::NAN);
        let points = (0..rows)
            .into_par_iter()
            .flat_map_iter(|j| {
                (0..columns).map(move |i| {
                    let px = Vector2::new((i * step_px) as f64, (j * step_px) as f64);
                    camera.on_plane(px, z_m).unwrap_or(nan)
                })
            })
            .collect();
        Self {
            step_px,
            columns,
            points,
        }
    }

    /// The plane's point seen through the sub-pixel `(x, y)`, `None` off the grid.
    fn at(&self, x: f64, y: f64) -> Option<Vector2<f64>> {
        let per_px = 1.0 / self.step_px as f64;
        let (gx, gy) = (x * per_px, y * per_px);
        if !(gx >= 0.0 && gy >= 0.0) {
            return None;
        }
        let (i, j) = (gx as usize, gy as usize);
        if i + 1 >= self.columns || (j + 1) * self.columns + i + 1 >= self.points.len() {
            return None;
        }
        let (fx, fy) = (gx - i as f64, gy - j as f64);
        let at = |i: usize, j: usize| self.points[j * self.columns + i];
        let top = at(i, j) * (1.0 - fx) + at(i + 1, j) * fx;
        let bottom = at(i, j + 1) * (1.0 - fx) + at(i + 1, j + 1) * fx;
        let p = top * (1.0 - fy) + bottom * fy;
        p.x.is_finite().then_some(p)
    }
}

/// Gaussian noise drawn once, read at a fresh place for each row of each frame: a live frame's
/// noise costs a table look-up a pixel instead of a logarithm and a cosine.
struct NoiseTable {
    values: Vec<f32>,
}

/// Values in the noise table: many more than a row, so that rows of a frame and frames of a run
/// do not repeat each other's noise.
const NOISE_TABLE_LEN: usize = 1 << 20;

impl NoiseTable {
    fn new(seed: u64) -> Self {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ 0x05EE_D0FA_015E);
        let values = (0..NOISE_TABLE_LEN)
            .map(|_| standard_normal(&mut rng) as f32)
            .collect();
        Self { values }
    }

    /// The unit noise of row `y` of frame `index`, from column `x0`, `len` long.
    fn row(
        &self,
        seed: u64,
        index: u64,
        y: usize,
        x0: usize,
        len: usize,
    ) -> impl Iterator<Item = f64> + '_ {
        let row_start = mix(seed ^ mix(index) ^ mix(y as u64 ^ 0xA5A5)) as usize;
        let start = row_start.wrapping_add(x0) % self.values.len();
        self.values[start..]
            .iter()
            .chain(self.values.iter())
            .take(len)
            .map(|&v| f64::from(v))
    }
}

/// A standard normal deviate (Box-Muller).
fn standard_normal(rng: &mut impl Rng) -> f64 {
    let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// SplitMix64's finaliser: a well-spread 64-bit hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The synthetic camera over a tank.
pub struct SyntheticCamera {
    pub camera: Camera,
    pub width: usize,
    pub height: usize,
    /// The fish's back (and its markers) above the floor, m.
    pub marker_height_m: f64,
    pub markers: FishMarkers,
    /// The links' lengths and widths seen from above, m.
    pub link_lengths_m: [f64; 3],
    pub link_widths_m: [f64; 3],
    pub effects: Effects,
    head_tag: TagImage,
    tail_tag: TagImage,
    /// The floor and its tags, rendered once.
    background: Vec<u8>,
    /// The same with the camera's blur and noise, for live frames.
    finished_background: std::sync::OnceLock<Vec<u8>>,
    /// The fish's back's plane through every few pixels, and the noise table, for live frames.
    live_rays: std::sync::OnceLock<PlaneGrid>,
    live_noise: std::sync::OnceLock<NoiseTable>,
}

impl SyntheticCamera {
    /// A camera of `width` x `height` pixels over a floor with `floor_tags`, looking at a fish
    /// of these links and markers.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        camera: Camera,
        width: usize,
        height: usize,
        floor_tags: &[CornerTag],
        marker_height_m: f64,
        markers: FishMarkers,
        link_lengths_m: [f64; 3],
        link_widths_m: [f64; 3],
        effects: Effects,
    ) -> Option<Self> {
        let tags: Vec<PlacedTag> = floor_tags
            .iter()
            .map(|t| {
                Some(PlacedTag {
                    image: tag36h11(t.id)?,
                    centre_m: Vector2::new(t.x_m, t.y_m),
                    u: Vector2::new(1.0, 0.0),
                    v: Vector2::new(0.0, 1.0),
                    size_m: t.size_m,
                })
            })
            .collect::<Option<_>>()?;
        let mut cam = Self {
            camera,
            width,
            height,
            marker_height_m,
            markers,
            link_lengths_m,
            link_widths_m,
            effects,
            head_tag: tag36h11(markers.head_tag)?,
            tail_tag: tag36h11(markers.tail_tag)?,
            background: vec![],
            finished_background: std::sync::OnceLock::new(),
            live_rays: std::sync::OnceLock::new(),
            live_noise: std::sync::OnceLock::new(),
        };
        cam.background = cam.render_background(&tags);
        Some(cam)
    }

    /// The point of the plane at `z_m` seen through the sub-pixel `(x, y)`.
    fn ray_to(&self, x: f64, y: f64, z_m: f64) -> Option<Vector2<f64>> {
        self.camera.on_plane(Vector2::new(x, y), z_m)
    }

    fn render_background(&self, tags: &[PlacedTag]) -> Vec<u8> {
        let (w, h) = (self.width, self.height);
        let n = 3usize;
        let mut out = vec![0u8; w * h];
        out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                // Tags on the floor need sub-pixel edges; the plain floor does not.
                let centre = self.ray_to(x as f64 + 0.5, y as f64 + 0.5, 0.0);
                let near_tag =
                    centre.is_some_and(|p| tags.iter().any(|t| (p - t.centre_m).norm() < t.size_m));
                let samples = if near_tag { n } else { 1 };
                let mut sum = 0.0;
                for sy in 0..samples {
                    for sx in 0..samples {
                        let fx = x as f64 + (sx as f64 + 0.5) / samples as f64;
                        let fy = y as f64 + (sy as f64 + 0.5) / samples as f64;
                        sum += match self.ray_to(fx, fy, 0.0) {
                            Some(p) => tags
                                .iter()
                                .find_map(|t| t.grey_at(p))
                                .unwrap_or_else(|| floor_grey(p)),
                            None => 0.0,
                        };
                    }
                }
                *px = (sum / (samples * samples) as f64).round().clamp(0.0, 255.0) as u8;
            }
        });
        out
    }

    /// The fish's two tags in the scene.
    fn fish_tags<'a>(&'a self, truth: &FishTruth) -> [FishTag<'a>; 2] {
        let (hc, hu, hv) = truth.tag_on(0, self.markers.head_tag_offset_m);
        let (tc, tu, tv) = truth.tag_on(2, self.markers.tail_tag_offset_m);
        [(&self.head_tag, hc, hu, hv), (&self.tail_tag, tc, tu, tv)]
    }

    /// The fish at `truth`, ready to be sampled: its tags' and links' frames worked out once a
    /// frame, not once a sample.
    fn scene<'a>(&'a self, truth: &FishTruth) -> FishScene<'a> {
        FishScene {
            tags: self.fish_tags(truth),
            tag_size_m: self.markers.tag_size_m,
            tag_reach_m2: 2.0
                * (self.markers.tag_size_m * TOTAL_CELLS as f64 / BORDER_CELLS as f64 / 2.0)
                    .powi(2),
            links: [0, 1, 2].map(|i| {
                let (fwd, left) = truth.axes(i);
                LinkOnFloor {
                    centre_m: truth.centres_m[i],
                    fwd,
                    left,
                    half_length_m: self.link_lengths_m[i] / 2.0,
                    half_width_m: self.link_widths_m[i] / 2.0,
                }
            }),
        }
    }

    /// The pixel box (`x0, y0, x1, y1`) where the fish may be, and the boxes of its tags.
    fn boxes(&self, truth: &FishTruth) -> (PixelBox, Vec<PixelBox>) {
        let h = self.marker_height_m;
        let to_px = |p: Vector2<f64>| self.camera.project(Vector3::new(p.x, p.y, h));
        let bbox = |points: &[Vector2<f64>]| {
            let (mut lo, mut hi) = (Vector2::repeat(f64::MAX), Vector2::repeat(f64::MIN));
            for p in points.iter().filter_map(|p| to_px(*p)) {
                lo = lo.inf(&p);
                hi = hi.sup(&p);
            }
            let clip = |v: f64, max: usize| (v.max(0.0) as usize).min(max);
            (
                clip(lo.x - 2.0, self.width),
                clip(lo.y - 2.0, self.height),
                clip(hi.x + 3.0, self.width),
                clip(hi.y + 3.0, self.height),
            )
        };
        let mut corners = vec![];
        for i in 0..3 {
            let (fwd, left) = truth.axes(i);
            for (a, b) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                corners.push(
                    truth.centres_m[i]
                        + fwd * (a * self.link_lengths_m[i] / 2.0)
                        + left * (b * self.link_widths_m[i] / 2.0),
                );
            }
        }
        let half = self.markers.tag_size_m * 0.5 * 10.0 / 8.0 * std::f64::consts::SQRT_2;
        let tags = self
            .fish_tags(truth)
            .iter()
            .map(|(_, c, _, _)| {
                bbox(&[
                    c + Vector2::new(half, half),
                    c + Vector2::new(-half, half),
                    c + Vector2::new(half, -half),
                    c + Vector2::new(-half, -half),
                ])
            })
            .collect();
        let all: Vec<Vector2<f64>> = corners.into_iter().collect();
        (bbox(&all), tags)
    }

    /// The frame of the fish at `truth`, at `time_s`, number `index`, with `disturbance`: the
    /// camera's faults over the whole frame, as a test of accuracy needs them.
    pub fn render(
        &self,
        truth: &FishTruth,
        disturbance: Option<Disturbance>,
        time_s: f64,
        index: u64,
    ) -> Frame {
        let (w, hgt) = (self.width, self.height);
        let mut grey: Vec<f64> = self.background.iter().map(|&v| f64::from(v)).collect();
        let (body, tags) = self.boxes(truth);
        let scene = self.scene(truth);
        let spans = self.spans(&self.outlines(truth), (0, 0, w, hgt), body, &tags);
        self.paint_fish(
            &mut grey,
            (0, 0, w, hgt),
            &spans,
            &tags,
            &scene,
            Drawing::Exact,
        );
        if let Some(d) = disturbance {
            self.disturb(&mut grey, d);
        }
        let mut pixels = self.finish(grey, (0, 0, w, hgt), index);
        if let Some(q) = self.effects.jpeg_quality {
            pixels = jpeg_round_trip(&pixels, w, hgt, q).unwrap_or(pixels);
        }
        Frame {
            width: w,
            height: hgt,
            pixels,
            time_s,
            index,
        }
    }

    /// The frame of the fish at `truth` for a live dry run, fast enough for a camera's rate:
    /// the floor finished once (its blur and noise drawn when the camera is made), and only the
    /// fish's box (widened by the blur) drawn, blurred and noised for each frame. No JPEG
    /// compression: it is a whole-frame cost, and the accuracy tests have it.
    pub fn render_live(&self, truth: &FishTruth, time_s: f64, index: u64) -> Frame {
        let (w, hgt) = (self.width, self.height);
        let mut pixels = self.finished_background().to_vec();
        let (body, tags) = self.boxes(truth);
        let pad = (3.0 * self.effects.blur_px).ceil() as usize + 1;
        let region = (
            body.0.saturating_sub(pad),
            body.1.saturating_sub(pad),
            (body.2 + pad).min(w),
            (body.3 + pad).min(hgt),
        );
        let (rx0, ry0, rx1, ry1) = region;
        if rx1 > rx0 && ry1 > ry0 {
            let mut grey: Vec<f64> = (ry0..ry1)
                .flat_map(|y| self.background[y * w + rx0..y * w + rx1].iter())
                .map(|&v| f64::from(v))
                .collect();
            let scene = self.scene(truth);
            let rays = self
                .live_rays
                .get_or_init(|| PlaneGrid::new(&self.camera, w, hgt, self.marker_height_m));
            let noise = self
                .live_noise
                .get_or_init(|| NoiseTable::new(self.effects.seed));
            let outlines = self.outlines(truth);
            let spans = self.spans(&outlines, region, body, &tags);
            self.paint_fish(
                &mut grey,
                region,
                &spans,
                &tags,
                &scene,
                Drawing::Live {
                    rays,
                    outlines: outlines.as_ref(),
                },
            );
            self.finish_near_fish(&grey, region, &spans, index, noise, &mut pixels);
        }
        Frame {
            width: w,
            height: hgt,
            pixels,
            time_s,
            index,
        }
    }

    /// A live frame's blur, noise and 8 bits, only where the fish changed the floor: within the
    /// blur's reach of each row's `spans` in `grey` (the frame's `region`), written into the
    /// frame's `pixels`. Farther away the frame keeps the finished floor, whose blur and noise
    /// are the same camera's.
    fn finish_near_fish(
        &self,
        grey: &[f64],
        region: PixelBox,
        spans: &[(usize, usize)],
        index: u64,
        noise: &NoiseTable,
        pixels: &mut [u8],
    ) {
        let (rx0, ry0, rx1, ry1) = region;
        let (rw, rh) = (rx1 - rx0, ry1 - ry0);
        let kernel = gaussian_kernel(self.effects.blur_px);
        let reach = kernel.len() / 2;
        // Each row's columns within `by` of a span of the rows within `by` of it, region-relative.
        let dilated = |by: usize| -> Vec<(usize, usize)> {
            (0..rh)
                .map(|r| {
                    let rows = r.saturating_sub(by)..(r + by + 1).min(rh);
                    let (lo, hi) = spans[rows]
                        .iter()
                        .filter(|(a, b)| b > a)
                        .fold((usize::MAX, 0), |(lo, hi), &(a, b)| (lo.min(a), hi.max(b)));
                    if lo >= hi {
                        (0, 0)
                    } else {
                        (
                            lo.saturating_sub(by).max(rx0) - rx0,
                            (hi + by).min(rx1) - rx0,
                        )
                    }
                })
                .collect()
        };
        let out = dilated(reach + 1);
        let across = dilated(2 * reach + 1);
        let taps = |line: &dyn Fn(isize) -> f64, at: usize, len: usize| -> f64 {
            kernel
                .iter()
                .enumerate()
                .map(|(k, c)| {
                    let i = (at as isize + k as isize - reach as isize).clamp(0, len as isize - 1);
                    c * line(i)
                })
                .sum()
        };
        let mut rows = grey.to_vec();
        rows.par_chunks_mut(rw)
            .zip(grey.par_chunks(rw))
            .zip(across.par_iter())
            .for_each(|((blurred, line), &(a, b))| {
                for x in a..b {
                    blurred[x] = taps(&|i| line[i as usize], x, rw);
                }
            });
        let sigma = self.effects.noise_sigma;
        let seed = self.effects.seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let w = self.width;
        pixels[ry0 * w..ry1 * w]
            .par_chunks_mut(w)
            .zip(out.par_iter())
            .enumerate()
            .for_each(|(r, (frame_row, &(a, b)))| {
                if b <= a {
                    return;
                }
                let unit = noise.row(seed, index, ry0 + r, rx0 + a, b - a);
                for (x, n) in (a..b).zip(unit) {
                    let g = taps(&|i| rows[i as usize * rw + x], r, rh);
                    let noisy = if sigma > 0.0 { g + sigma * n } else { g };
                    frame_row[rx0 + x] = noisy.round().clamp(0.0, 255.0) as u8;
                }
            });
    }

    /// The floor with the camera's blur and noise, once.
    fn finished_background(&self) -> &[u8] {
        self.finished_background.get_or_init(|| {
            let grey: Vec<f64> = self.background.iter().map(|&v| f64::from(v)).collect();
            self.finish(grey, (0, 0, self.width, self.height), u64::MAX)
        })
    }

    /// The fish's three links as the image shows them: each link's outline on the fish's back,
    /// its corners projected into the image (`None` if one is behind the camera).
    fn outlines(&self, truth: &FishTruth) -> Option<LinkOutlines> {
        let h = self.marker_height_m;
        let quads: Option<Vec<[Vector2<f64>; 4]>> = (0..3)
            .map(|i| {
                let (fwd, left) = truth.axes(i);
                let (l, w) = (self.link_lengths_m[i] / 2.0, self.link_widths_m[i] / 2.0);
                let c = truth.centres_m[i];
                let corner = |a: f64, b: f64| {
                    let p = c + fwd * (a * l) + left * (b * w);
                    self.camera.project(Vector3::new(p.x, p.y, h))
                };
                Some([
                    corner(1.0, 1.0)?,
                    corner(1.0, -1.0)?,
                    corner(-1.0, -1.0)?,
                    corner(-1.0, 1.0)?,
                ])
            })
            .collect();
        Some(LinkOutlines {
            quads: quads?.try_into().ok()?,
        })
    }

    /// The columns of each row of `region` (`x0, y0, x1, y1`) where the fish may be: each link's
    /// outline and each tag's box projected into the image, widened by two pixels (the lens bows
    /// a straight edge by far less), within the fish's `body` box. A fish at an angle covers a
    /// third of its box.
    fn spans(
        &self,
        outlines: &Option<LinkOutlines>,
        region: PixelBox,
        body: PixelBox,
        tags: &[PixelBox],
    ) -> Vec<(usize, usize)> {
        const WIDEN_PX: f64 = 2.0;
        let (rx0, ry0, rx1, ry1) = region;
        let (x0, x1) = (body.0.max(rx0), body.2.min(rx1));
        (ry0..ry1)
            .map(|y| {
                if y < body.1 || y >= body.3 || x1 <= x0 {
                    return (x0, x0);
                }
                let Some(outlines) = outlines else {
                    return (x0, x1);
                };
                let (top, bottom) = (y as f64 - WIDEN_PX, y as f64 + 1.0 + WIDEN_PX);
                let (mut lo, mut hi) = (f64::MAX, f64::MIN);
                for quad in &outlines.quads {
                    for k in 0..4 {
                        let (a, b) = (quad[k], quad[(k + 1) % 4]);
                        let (ylo, yhi) = (a.y.min(b.y), a.y.max(b.y));
                        if yhi < top || ylo > bottom {
                            continue;
                        }
                        // Where the edge is within the row's band: at its ends, or where it
                        // crosses the band's top and bottom.
                        for at in [top.clamp(ylo, yhi), bottom.clamp(ylo, yhi)] {
                            let x = if (b.y - a.y).abs() < 1e-12 {
                                a.x.min(b.x)..=a.x.max(b.x)
                            } else {
                                let x = a.x + (b.x - a.x) * (at - a.y) / (b.y - a.y);
                                x..=x
                            };
                            lo = lo.min(*x.start());
                            hi = hi.max(*x.end());
                        }
                    }
                }
                for &(tx0, ty0, tx1, ty1) in tags {
                    if y >= ty0 && y < ty1 {
                        lo = lo.min(tx0 as f64);
                        hi = hi.max(tx1 as f64);
                    }
                }
                if lo > hi {
                    return (x0, x0);
                }
                let clip = |v: f64| (v.max(0.0) as usize).clamp(x0, x1);
                (clip(lo - WIDEN_PX), clip(hi + WIDEN_PX + 1.0))
            })
            .collect()
    }

    /// Draws the fish into `grey`, the frame's `region` (`x0, y0, x1, y1`): in each row, the
    /// columns of its span, sub-sampled finer in the `tags`' boxes (all in frame pixels).
    fn paint_fish(
        &self,
        grey: &mut [f64],
        region: PixelBox,
        spans: &[(usize, usize)],
        tags: &[PixelBox],
        scene: &FishScene,
        drawing: Drawing,
    ) {
        let h = self.marker_height_m;
        let fish_grey = |x: f64, y: f64| {
            let p = match drawing {
                Drawing::Exact => self.ray_to(x, y, h),
                Drawing::Live { rays, .. } => rays.at(x, y),
            }?;
            scene.grey_at(p)
        };
        let sub_sampled = |x: usize, y: usize, n: usize| {
            let mut sum = 0.0;
            let mut seen = 0usize;
            for sy in 0..n {
                for sx in 0..n {
                    let fx = x as f64 + (sx as f64 + 0.5) / n as f64;
                    let fy = y as f64 + (sy as f64 + 0.5) / n as f64;
                    if let Some(g) = fish_grey(fx, fy) {
                        sum += g;
                        seen += 1;
                    }
                }
            }
            (seen as f64 / (n * n) as f64, sum / (n * n) as f64)
        };
        let (rx0, ry0, rx1, _) = region;
        let rw = rx1 - rx0;
        grey.par_chunks_mut(rw)
            .zip(spans.par_iter())
            .enumerate()
            .for_each(|(row, (line, &(x0, x1)))| {
                let y = ry0 + row;
                let in_tag = |x: usize| {
                    tags.iter()
                        .any(|&(tx0, ty0, tx1, ty1)| x >= tx0 && x < tx1 && y >= ty0 && y < ty1)
                };
                // A live frame's tag pixels: the greys at the pixels' corners, along the row's
                // top and bottom edges, each shared by two pixels (worked out where needed).
                let width = x1.saturating_sub(x0) + 1;
                let mut top: Vec<Option<Option<f64>>> = vec![None; width];
                let mut bottom: Vec<Option<Option<f64>>> = vec![None; width];
                let corner = |edge: &mut Vec<Option<Option<f64>>>, x: usize, yc: f64| {
                    *edge[x - x0].get_or_insert_with(|| fish_grey(x as f64, yc))
                };
                for x in x0..x1 {
                    let (covered, grey_sum) = if !in_tag(x) {
                        match drawing {
                            Drawing::Live {
                                outlines: Some(o), ..
                            } => {
                                if o.covers(x as f64 + 0.5, y as f64 + 0.5) {
                                    (1.0, BODY)
                                } else {
                                    (0.0, 0.0)
                                }
                            }
                            _ => sub_sampled(x, y, 1),
                        }
                    } else if let Drawing::Live { .. } = drawing {
                        let centre = fish_grey(x as f64 + 0.5, y as f64 + 0.5);
                        let (yt, yb) = (y as f64, y as f64 + 1.0);
                        let even = corner(&mut top, x, yt) == centre
                            && corner(&mut top, x + 1, yt) == centre
                            && corner(&mut bottom, x, yb) == centre
                            && corner(&mut bottom, x + 1, yb) == centre;
                        match (even, centre) {
                            (true, Some(g)) => (1.0, g),
                            (true, None) => (0.0, 0.0),
                            (false, _) => sub_sampled(x, y, TAG_SUBSAMPLES),
                        }
                    } else {
                        sub_sampled(x, y, TAG_SUBSAMPLES)
                    };
                    if covered > 0.0 {
                        let px = &mut line[x - rx0];
                        *px = *px * (1.0 - covered) + grey_sum;
                    }
                }
            });
    }

    fn disturb(&self, grey: &mut [f64], d: Disturbance) {
        let (centre, radius, add, level) = match d {
            Disturbance::Glare { centre_m, radius_m } => (centre_m, radius_m, true, 255.0),
            Disturbance::Occlusion { centre_m, radius_m } => (centre_m, radius_m, false, 45.0),
        };
        let h = self.marker_height_m;
        let Some(c) = self.camera.project(Vector3::new(centre.x, centre.y, h)) else {
            return;
        };
        let Some(edge) = self
            .camera
            .project(Vector3::new(centre.x + radius, centre.y, h))
        else {
            return;
        };
        let r = (edge - c).norm();
        let (x0, x1) = (
            (c.x - 2.0 * r).max(0.0) as usize,
            ((c.x + 2.0 * r) as usize).min(self.width),
        );
        let (y0, y1) = (
            (c.y - 2.0 * r).max(0.0) as usize,
            ((c.y + 2.0 * r) as usize).min(self.height),
        );
        for y in y0..y1 {
            for x in x0..x1 {
                let d2 = (x as f64 + 0.5 - c.x).powi(2) + (y as f64 + 0.5 - c.y).powi(2);
                let g = &mut grey[y * self.width + x];
                if add {
                    // A specular highlight: near white in its middle, fading out.
                    let k = (-d2 / (r * r)).exp();
                    *g = *g + (level - *g) * k.min(1.0) * 1.3;
                } else if d2 <= r * r {
                    *g = level;
                }
            }
        }
    }

    /// Blur, noise (drawn afresh for every pixel), and the 8 bits of the sensor, over the
    /// frame's `region` (`x0, y0, x1, y1`) that `grey` holds.
    fn finish(&self, mut grey: Vec<f64>, region: PixelBox, index: u64) -> Vec<u8> {
        let (x0, y0, x1, y1) = region;
        let (w, h) = (x1 - x0, y1 - y0);
        if self.effects.blur_px > 0.0 {
            grey = gaussian_blur(&grey, w, h, self.effects.blur_px);
        }
        let sigma = self.effects.noise_sigma;
        let seed = self.effects.seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let to_u8 = |g: f64| g.round().clamp(0.0, 255.0) as u8;
        grey.par_chunks(w)
            .enumerate()
            .flat_map_iter(|(row, line)| {
                let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ ((y0 + row) as u64) << 20);
                line.iter()
                    .map(move |&g| {
                        let n = if sigma > 0.0 {
                            sigma * standard_normal(&mut rng)
                        } else {
                            0.0
                        };
                        to_u8(g + n)
                    })
                    .collect::<Vec<u8>>()
            })
            .collect()
    }
}

/// The floor's grey at a point: even, with a faint wide pattern (a floor is never flat grey).
fn floor_grey(p: Vector2<f64>) -> f64 {
    FLOOR + 6.0 * (p.x * 7.0).sin() * (p.y * 5.0).cos()
}

/// The taps of a Gaussian of `sigma_px`, out to three sigmas, summing to one (one tap of one
/// for no blur).
fn gaussian_kernel(sigma_px: f64) -> Vec<f64> {
    if sigma_px <= 0.0 {
        return vec![1.0];
    }
    let radius = (3.0 * sigma_px).ceil() as isize;
    let kernel: Vec<f64> = (-radius..=radius)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma_px * sigma_px)).exp())
        .collect();
    let total: f64 = kernel.iter().sum();
    kernel.iter().map(|k| k / total).collect()
}

/// A separable Gaussian blur of `sigma_px`.
pub fn gaussian_blur(grey: &[f64], w: usize, h: usize, sigma_px: f64) -> Vec<f64> {
    let kernel = gaussian_kernel(sigma_px);
    let radius = (kernel.len() / 2) as isize;
    let mut rows = vec![0.0; w * h];
    rows.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
        let line = &grey[y * w..(y + 1) * w];
        for (x, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (k, c) in kernel.iter().enumerate() {
                let xi = (x as isize + k as isize - radius).clamp(0, w as isize - 1) as usize;
                acc += c * line[xi];
            }
            *o = acc;
        }
    });
    let mut out = vec![0.0; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, line)| {
        for (x, o) in line.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (k, c) in kernel.iter().enumerate() {
                let yi = (y as isize + k as isize - radius).clamp(0, h as isize - 1) as usize;
                acc += c * rows[yi * w + x];
            }
            *o = acc;
        }
    });
    out
}

/// The frame as a JPEG of `quality` would give it back.
pub fn jpeg_round_trip(pixels: &[u8], w: usize, h: usize, quality: u8) -> Option<Vec<u8>> {
    let mut encoded = vec![];
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut encoded, quality.clamp(1, 100))
        .encode(pixels, w as u32, h as u32, image::ExtendedColorType::L8)
        .ok()?;
    let decoded = image::load_from_memory_with_format(&encoded, image::ImageFormat::Jpeg).ok()?;
    Some(decoded.to_luma8().into_raw())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::FishFile;
    use crate::vision::dry_run::{DryRunFloor, DryRunTank};

    /// The dry run's camera with these effects, and a fish turning in the middle of its view.
    fn camera_and_fish(effects: Effects) -> (SyntheticCamera, FishTruth) {
        let file = FishFile::prototype();
        let tank = DryRunTank::on(&file, DryRunFloor::WRAPPED).unwrap();
        let corners: Vec<CornerTag> = tank.tank.corner_tags.clone();
        let c = tank.camera;
        let camera = SyntheticCamera::new(
            c.camera,
            c.width,
            c.height,
            &corners,
            c.marker_height_m,
            c.markers,
            c.link_lengths_m,
            c.link_widths_m,
            effects,
        )
        .unwrap();
        let truth = FishTruth {
            centres_m: [
                Vector2::new(1.40, 0.75),
                Vector2::new(1.19, 0.68),
                Vector2::new(1.00, 0.66),
            ],
            angles_rad: [0.35, 0.25, 0.05],
        };
        (camera, truth)
    }

    /// The dry run's blur, without noise.
    const QUIET: Effects = Effects {
        noise_sigma: 0.0,
        blur_px: 1.0,
        jpeg_quality: None,
        seed: 3,
    };

    #[test]
    fn a_live_frame_shows_the_fish_as_the_exact_frame_does() {
        let (camera, truth) = camera_and_fish(QUIET);
        let exact = camera.render(&truth, None, 0.0, 1);
        let live = camera.render_live(&truth, 0.0, 1);
        let (body, _) = camera.boxes(&truth);
        let (mut total, mut far_off, mut n) = (0.0, 0usize, 0usize);
        for y in 0..camera.height {
            for x in 0..camera.width {
                let i = y * camera.width + x;
                let d = (f64::from(exact.pixels[i]) - f64::from(live.pixels[i])).abs();
                let inside = x >= body.0 && x < body.2 && y >= body.1 && y < body.3;
                if !inside {
                    assert!(d <= 1.0, "({x}, {y}) away from the fish: {d} grey levels");
                    continue;
                }
                total += d;
                n += 1;
                far_off += usize::from(d > 16.0);
            }
        }
        let mean = total / n as f64;
        assert!(
            mean < 0.05,
            "mean difference {mean} grey levels over {n} pixels"
        );
        assert!(
            far_off * 1000 < n,
            "{far_off} of {n} pixels differ by over 16 grey levels"
        );
    }

    #[test]
    fn a_live_frames_noise_is_the_cameras_and_new_each_frame() {
        let (camera, truth) = camera_and_fish(QUIET);
        let (noisy, _) = camera_and_fish(Effects {
            noise_sigma: 3.0,
            ..QUIET
        });
        let clean = camera.render_live(&truth, 0.0, 5);
        // Where the fish is (the floor away from it keeps the noise it was finished with).
        let floor = camera.finished_background();
        let on_fish: Vec<usize> = (0..clean.pixels.len())
            .filter(|&i| (i32::from(clean.pixels[i]) - i32::from(floor[i])).abs() > 40)
            .collect();
        assert!(on_fish.len() > 20_000, "{} pixels of fish", on_fish.len());
        let noise_of = |frame: &Frame| -> Vec<f64> {
            on_fish
                .iter()
                .map(|&i| f64::from(frame.pixels[i]) - f64::from(clean.pixels[i]))
                .collect()
        };
        let a = noise_of(&noisy.render_live(&truth, 0.0, 5));
        let b = noise_of(&noisy.render_live(&truth, 0.0, 6));
        let sd = |v: &[f64]| (v.iter().map(|d| d * d).sum::<f64>() / v.len() as f64).sqrt();
        // Rounding to whole grey levels adds 1/12 of a level squared.
        let expected = (9.0f64 + 1.0 / 12.0).sqrt();
        assert!((sd(&a) - expected).abs() < 0.1, "noise sd {}", sd(&a));
        let same = a.iter().zip(&b).filter(|(x, y)| x == y).count();
        let correlation: f64 =
            a.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>() / (a.len() as f64 * sd(&a) * sd(&b));
        assert!(
            correlation.abs() < 0.02,
            "frames 5 and 6 share their noise: correlation {correlation}, {same} equal"
        );
    }
}
