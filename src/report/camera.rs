//! The orbit camera shared by the PNG preview and (ported line by line to `viewer.js`) the
//! HTML viewer, so both open on the same picture: a perspective camera looking at the
//! bounding-box centre from the [`ViewHints`] direction, at the smallest distance at which
//! every given point (the model's vertices) fits inside [`MARGIN`] of the frame.
//!
//! Cost: O(n) to fit n points, O(1) per projected point. Floating point only: the
//! camera decides what is drawn where, never a geometric predicate.

use super::scene::{UpAxis, ViewHints};
use crate::math::{cross, dot, normalize_or, Aabb, Point};

/// Vertical field of view, degrees.
pub const FOV_Y_DEG: f64 = 30.0;
/// Fraction of the half-frame the fitted box may fill.
pub const MARGIN: f64 = 0.88;

/// A fitted perspective camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Point,
    pub target: Point,
    /// Orthonormal camera frame: right, up (on screen), forward (into the screen).
    pub right: Point,
    pub up: Point,
    pub forward: Point,
    /// tan(fov/2) horizontally and vertically.
    pub tan_x: f64,
    pub tan_y: f64,
}

/// Unit vector from the target towards the eye, and the model's up vector.
pub fn eye_direction(view: &ViewHints) -> (Point, Point) {
    let az = view.azimuth_deg.to_radians();
    let el = view.elevation_deg.clamp(-89.0, 89.0).to_radians();
    let (h, v, f) = (el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
    match view.up {
        UpAxis::Y => ([h, v, f], [0.0, 1.0, 0.0]),
        UpAxis::Z => ([h, -f, v], [0.0, 0.0, 1.0]),
    }
}

impl Camera {
    /// Fit to the corners of `bbox` for a frame of width/height `aspect`.
    pub fn fit(view: &ViewHints, bbox: &Aabb, aspect: f64) -> Camera {
        let corners: Vec<Point> = (0..8)
            .map(|k| {
                [
                    if k & 1 == 0 { bbox.min[0] } else { bbox.max[0] },
                    if k & 2 == 0 { bbox.min[1] } else { bbox.max[1] },
                    if k & 4 == 0 { bbox.min[2] } else { bbox.max[2] },
                ]
            })
            .collect();
        Camera::fit_points(view, &corners, aspect)
    }

    /// Look at the bounding-box centre of `points` from the `view` direction, at the smallest
    /// distance at which every point is inside [`MARGIN`] of a frame of width/height `aspect`.
    pub fn fit_points(view: &ViewHints, points: &[Point], aspect: f64) -> Camera {
        let bbox = Aabb::of_points(points);
        let (d, up_model) = eye_direction(view);
        let forward = [-d[0], -d[1], -d[2]];
        let right = cross(&forward, &up_model);
        let right = normalize_or(&right, right);
        let up = cross(&right, &forward);
        let tan_y = (FOV_Y_DEG.to_radians() * 0.5).tan();
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let tan_x = tan_y * aspect;
        let (target, r) = if bbox.min[0] <= bbox.max[0] {
            (bbox.center(), 0.5 * bbox.diagonal())
        } else {
            ([0.0; 3], 0.0)
        };
        let r = if r > 0.0 && r.is_finite() { r } else { 1.0 };
        let mut dist: f64 = 0.0;
        for c in points {
            let q = [c[0] - target[0], c[1] - target[1], c[2] - target[2]];
            if !q.iter().all(|x| x.is_finite()) {
                continue;
            }
            let qf = dot(&q, &forward);
            dist = dist
                .max(dot(&q, &right).abs() / (MARGIN * tan_x) - qf)
                .max(dot(&q, &up).abs() / (MARGIN * tan_y) - qf)
                .max(0.05 * r - qf);
        }
        if dist <= 0.0 || !dist.is_finite() {
            dist = r / tan_y.min(tan_x);
        }
        Camera {
            eye: [
                target[0] + dist * d[0],
                target[1] + dist * d[1],
                target[2] + dist * d[2],
            ],
            target,
            right,
            up,
            forward,
            tan_x,
            tan_y,
        }
    }

    /// Camera-space coordinates (x right, y up, z forward depth).
    #[inline]
    pub fn to_camera(&self, p: &Point) -> Point {
        let q = [p[0] - self.eye[0], p[1] - self.eye[1], p[2] - self.eye[2]];
        [
            dot(&q, &self.right),
            dot(&q, &self.up),
            dot(&q, &self.forward),
        ]
    }

    /// A direction in camera space (x right, y up, z towards the viewer).
    #[inline]
    pub fn dir_to_view(&self, n: &Point) -> Point {
        [
            dot(n, &self.right),
            dot(n, &self.up),
            -dot(n, &self.forward),
        ]
    }

    /// Pixel coordinates (origin top-left, y down) and depth of `p` in a `w`×`h` frame;
    /// `None` when `p` is not in front of the camera.
    #[inline]
    pub fn to_pixel(&self, p: &Point, w: f64, h: f64) -> Option<(f64, f64, f64)> {
        let c = self.to_camera(p);
        if c[2] <= 0.0 {
            return None;
        }
        let xn = c[0] / (c[2] * self.tan_x);
        let yn = c[1] / (c[2] * self.tan_y);
        Some(((xn + 1.0) * 0.5 * w, (1.0 - yn) * 0.5 * h, c[2]))
    }

    /// Pixels per model unit at depth `z` for a frame `h` pixels high.
    #[inline]
    pub fn pixels_per_unit(&self, z: f64, h: f64) -> f64 {
        0.5 * h / (z * self.tan_y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitted_box_fills_frame_within_margin() {
        let bbox = Aabb {
            min: [-1.0, -2.0, 0.5],
            max: [3.0, 1.0, 2.0],
        };
        for view in [
            ViewHints::default(),
            ViewHints {
                up: UpAxis::Z,
                azimuth_deg: -120.0,
                elevation_deg: 60.0,
            },
        ] {
            let cam = Camera::fit(&view, &bbox, 4.0 / 3.0);
            let (w, h) = (400.0, 300.0);
            let mut touches = false;
            for k in 0..8 {
                let c = [
                    if k & 1 == 0 { bbox.min[0] } else { bbox.max[0] },
                    if k & 2 == 0 { bbox.min[1] } else { bbox.max[1] },
                    if k & 4 == 0 { bbox.min[2] } else { bbox.max[2] },
                ];
                let (x, y, _) = cam.to_pixel(&c, w, h).expect("corner in front");
                let (xn, yn) = ((2.0 * x / w - 1.0).abs(), (2.0 * y / h - 1.0).abs());
                assert!(xn <= MARGIN + 1e-9 && yn <= MARGIN + 1e-9, "{xn} {yn}");
                touches |= (xn - MARGIN).abs() < 1e-9 || (yn - MARGIN).abs() < 1e-9;
            }
            assert!(touches, "the fit is tight on at least one corner");
            // The up vector of the model points up on screen.
            let (_, up_model) = eye_direction(&view);
            let (_, y0, _) = cam.to_pixel(&cam.target, w, h).unwrap();
            let above = [
                cam.target[0] + 0.1 * up_model[0],
                cam.target[1] + 0.1 * up_model[1],
                cam.target[2] + 0.1 * up_model[2],
            ];
            let (_, y1, _) = cam.to_pixel(&above, w, h).unwrap();
            assert!(y1 < y0);
        }
    }
}
