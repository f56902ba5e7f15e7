//! Plane-to-plane homographies: fitted from point pairs by the normalised direct linear
//! transform (Hartley's), applied, inverted, and decomposed into the camera's position when the
//! image side is a calibrated camera's normalised coordinates.

use nalgebra::{DMatrix, Matrix3, Vector2, Vector3};

/// `p' ~ H p` in homogeneous coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homography(pub Matrix3<f64>);

/// Why point pairs give no homography.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum HomographyError {
    #[error("{0} point pairs: a homography needs at least 4")]
    TooFew(usize),
    #[error(
        "the points are (nearly) collinear or repeated: no three of at least four may lie on a \
         line; spread them over the plane (for the tank's corners, its four corners)"
    )]
    Degenerate,
}

/// Translation and scale taking `points` to mean 0 and mean distance `sqrt 2`.
fn normaliser(points: &[Vector2<f64>]) -> Matrix3<f64> {
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    let spread = points.iter().map(|p| (p - mean).norm()).sum::<f64>() / n;
    let s = if spread > 0.0 {
        std::f64::consts::SQRT_2 / spread
    } else {
        1.0
    };
    Matrix3::new(s, 0.0, -s * mean.x, 0.0, s, -s * mean.y, 0.0, 0.0, 1.0)
}

/// Whether any three of the points are collinear (to a relative `tolerance`), which leaves a
/// homography from four points undetermined.
fn three_collinear(points: &[Vector2<f64>], scale: f64) -> bool {
    let n = points.len();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let a = points[j] - points[i];
                let b = points[k] - points[i];
                let area = (a.x * b.y - a.y * b.x).abs();
                if area < 1e-6 * scale * scale {
                    return true;
                }
            }
        }
    }
    false
}

impl Homography {
    /// The homography taking each `from` to its `to` (least squares beyond four pairs).
    pub fn fit(pairs: &[(Vector2<f64>, Vector2<f64>)]) -> Result<Self, HomographyError> {
        if pairs.len() < 4 {
            return Err(HomographyError::TooFew(pairs.len()));
        }
        let from: Vec<Vector2<f64>> = pairs.iter().map(|p| p.0).collect();
        let to: Vec<Vector2<f64>> = pairs.iter().map(|p| p.1).collect();
        let extent = |ps: &[Vector2<f64>]| {
            let (lo, hi) = ps.iter().fold(
                (Vector2::repeat(f64::MAX), Vector2::repeat(f64::MIN)),
                |(lo, hi), p| (lo.inf(p), hi.sup(p)),
            );
            (hi - lo).norm()
        };
        // With four, any three on a line leave it undetermined; with more, only all on a line.
        if pairs.len() == 4
            && (three_collinear(&from, extent(&from)) || three_collinear(&to, extent(&to)))
        {
            return Err(HomographyError::Degenerate);
        }
        let (tf, tt) = (normaliser(&from), normaliser(&to));
        let mut a = DMatrix::<f64>::zeros(2 * pairs.len(), 9);
        for (i, (p, q)) in from.iter().zip(&to).enumerate() {
            let p = tf * Vector3::new(p.x, p.y, 1.0);
            let q = tt * Vector3::new(q.x, q.y, 1.0);
            let (x, y, w) = (p.x, p.y, p.z);
            let (u, v, z) = (q.x, q.y, q.z);
            let r = 2 * i;
            a.row_mut(r).copy_from_slice(&[
                0.0,
                0.0,
                0.0,
                -z * x,
                -z * y,
                -z * w,
                v * x,
                v * y,
                v * w,
            ]);
            a.row_mut(r + 1).copy_from_slice(&[
                z * x,
                z * y,
                z * w,
                0.0,
                0.0,
                0.0,
                -u * x,
                -u * y,
                -u * w,
            ]);
        }
        // The null vector of A: the right singular vector of the smallest singular value
        // (through AᵀA, 9 x 9, whose eigenvectors those are).
        let ata = a.transpose() * &a;
        let eig = nalgebra::SymmetricEigen::new(ata);
        let (min_i, _) = eig
            .eigenvalues
            .iter()
            .enumerate()
            .fold(
                (0, f64::MAX),
                |m, (i, v)| if *v < m.1 { (i, *v) } else { m },
            );
        let mut sorted: Vec<f64> = eig.eigenvalues.iter().copied().collect();
        sorted.sort_by(f64::total_cmp);
        // A second null direction: the points do not fix the homography.
        if sorted[1] <= 1e-12 * sorted[8].max(1e-300) {
            return Err(HomographyError::Degenerate);
        }
        let h = eig.eigenvectors.column(min_i);
        let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
        let tt_inv = tt.try_inverse().ok_or(HomographyError::Degenerate)?;
        let m = tt_inv * hn * tf;
        if m[(2, 2)].abs() < 1e-300 || !m.iter().all(|x| x.is_finite()) {
            return Err(HomographyError::Degenerate);
        }
        Ok(Self(m / m[(2, 2)]))
    }

    /// Where `p` goes.
    pub fn apply(&self, p: Vector2<f64>) -> Vector2<f64> {
        let q = self.0 * Vector3::new(p.x, p.y, 1.0);
        Vector2::new(q.x / q.z, q.y / q.z)
    }

    /// The other way.
    pub fn inverse(&self) -> Option<Self> {
        self.0.try_inverse().map(Self)
    }

    /// For a homography from the floor (metres) to a calibrated camera's normalised image
    /// coordinates, the camera's optical centre in the floor's frame (`Z` up, above the floor):
    /// `H ~ [r1 r2 t]` with the camera's rotation columns `r1, r2` and translation `t`.
    pub fn camera_centre_from_floor_to_normalised(&self) -> Option<Vector3<f64>> {
        let h = self.0;
        let (h1, h2, h3) = (h.column(0), h.column(1), h.column(2));
        let scale = 2.0 / (h1.norm() + h2.norm());
        // The floor is in front of the camera: its origin at positive depth.
        let sign = if h3[2] * scale > 0.0 { 1.0 } else { -1.0 };
        let r1: Vector3<f64> = h1 * scale * sign;
        let r2: Vector3<f64> = h2 * scale * sign;
        let t: Vector3<f64> = h3 * scale * sign;
        // The nearest rotation to [r1 r2 r1xr2].
        let m = Matrix3::from_columns(&[r1, r2, r1.cross(&r2)]);
        let svd = m.svd(true, true);
        let r = svd.u? * svd.v_t?;
        let centre = -(r.transpose() * t);
        // Above the floor (a right-handed floor frame seen from above): Z > 0.
        Some(if centre.z < 0.0 {
            Vector3::new(centre.x, centre.y, -centre.z)
        } else {
            centre
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::camera::{Camera, Intrinsics};

    #[test]
    fn four_points_fix_it_and_more_are_fitted() {
        let truth = Homography(Matrix3::new(
            1.2, 0.1, 3.0, -0.2, 0.9, -1.0, 1e-3, 2e-3, 1.0,
        ));
        let pts = [
            (0.0, 0.0),
            (100.0, 0.0),
            (100.0, 80.0),
            (0.0, 80.0),
            (50.0, 40.0),
        ];
        let pairs: Vec<_> = pts
            .iter()
            .map(|&(x, y)| {
                let p = Vector2::new(x, y);
                (p, truth.apply(p))
            })
            .collect();
        for n in [4, 5] {
            let h = Homography::fit(&pairs[..n]).unwrap();
            for (p, q) in &pairs {
                assert!((h.apply(*p) - q).norm() < 1e-9, "{n}: {:?}", h.apply(*p));
            }
            let back = h.inverse().unwrap();
            assert!((back.apply(pairs[2].1) - pairs[2].0).norm() < 1e-9);
        }
    }

    #[test]
    fn collinear_or_too_few_points_are_refused() {
        let on_a_line: Vec<_> = (0..4)
            .map(|i| {
                let p = Vector2::new(i as f64, 2.0 * i as f64);
                (p, p)
            })
            .collect();
        assert_eq!(
            Homography::fit(&on_a_line),
            Err(HomographyError::Degenerate)
        );
        let mut three = on_a_line.clone();
        three[3].0 = Vector2::new(5.0, -3.0);
        three[3].1 = three[3].0;
        assert_eq!(Homography::fit(&three), Err(HomographyError::Degenerate));
        assert_eq!(
            Homography::fit(&on_a_line[..3]),
            Err(HomographyError::TooFew(3))
        );
    }

    #[test]
    fn the_camera_is_found_above_the_floor() {
        let lens = Intrinsics {
            fx_px: 1800.0,
            fy_px: 1800.0,
            cx_px: 960.0,
            cy_px: 540.0,
            k1: 0.0,
            k2: 0.0,
        };
        let cam = Camera::overhead(lens, 0.4, -0.2, 1.6, 0.3, 0.05);
        let pairs: Vec<_> = [
            (-0.6, -0.4),
            (0.9, -0.5),
            (1.0, 0.3),
            (-0.5, 0.4),
            (0.2, 0.1),
        ]
        .iter()
        .map(|&(x, y)| {
            let px = cam.project(Vector3::new(x, y, 0.0)).unwrap();
            (Vector2::new(x, y), lens.normalised(px))
        })
        .collect();
        let h = Homography::fit(&pairs).unwrap();
        let c = h.camera_centre_from_floor_to_normalised().unwrap();
        assert!((c - Vector3::new(0.4, -0.2, 1.6)).norm() < 1e-6, "{c:?}");
    }
}
