//! The pinhole camera, and automatic framing of a bounding sphere.

use crate::ray::Ray;
use glam::Vec3;

/// A pinhole camera: position, target, up vector, vertical field of view, image size in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub look_from: Vec3,
    pub look_at: Vec3,
    pub up: Vec3,
    pub vfov_deg: f32,
    pub width: u32,
    pub height: u32,
}

/// The camera's basis, computed once per render.
#[derive(Clone, Copy, Debug)]
pub struct CameraBasis {
    origin: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    half_w: f32,
    half_h: f32,
    width: f32,
    height: f32,
}

impl Camera {
    /// Places the camera so that a sphere (`center`, `radius`) seen from direction `view_dir`
    /// (pointing from the target towards the camera) fills `fill` of the image's shorter side.
    /// Meshes of any scale are framed the same way.
    pub fn framing(
        center: Vec3,
        radius: f32,
        view_dir: Vec3,
        fill: f32,
        vfov_deg: f32,
        width: u32,
        height: u32,
    ) -> Camera {
        let aspect = width as f32 / height.max(1) as f32;
        let tan_h = (0.5 * vfov_deg).to_radians().tan() * aspect.min(1.0);
        let half_angle = (fill * tan_h).atan();
        let dist = radius.max(f32::MIN_POSITIVE) / half_angle.sin();
        Camera {
            look_from: center + view_dir.normalize() * dist,
            look_at: center,
            up: Vec3::Y,
            vfov_deg,
            width,
            height,
        }
    }

    pub fn basis(&self) -> CameraBasis {
        let forward = (self.look_at - self.look_from).normalize();
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        let half_h = (0.5 * self.vfov_deg).to_radians().tan();
        let half_w = half_h * self.width as f32 / self.height as f32;
        CameraBasis {
            origin: self.look_from,
            forward,
            right,
            up,
            half_w,
            half_h,
            width: self.width as f32,
            height: self.height as f32,
        }
    }
}

impl CameraBasis {
    /// The primary ray through the centre of pixel `(x, y)`, `y = 0` at the top.
    #[inline]
    pub fn ray(&self, x: u32, y: u32) -> Ray {
        let sx = (2.0 * (x as f32 + 0.5) / self.width - 1.0) * self.half_w;
        let sy = (1.0 - 2.0 * (y as f32 + 0.5) / self.height) * self.half_h;
        Ray::new(self.origin, (self.forward + sx * self.right + sy * self.up).normalize())
    }

    /// Appends the primary rays of row `y` to `out`, pixel `x = 0` first: the rays
    /// [`CameraBasis::ray`] gives, bit for bit, computed 8 pixels at a time (the same operations
    /// in the same order, one coordinate array at a time, so that the divisions and square roots
    /// run in vector registers; IEEE division and square root round the same in every lane).
    /// Scalar, one division, a square root and a reciprocal per ray, the camera rays were a
    /// measurable part of an Embree-mode render's row loop.
    pub fn row_rays(&self, y: u32, width: u32, out: &mut Vec<Ray>) {
        const B: usize = 8;
        let sy = (1.0 - 2.0 * (y as f32 + 0.5) / self.height) * self.half_h;
        let (f, r, u) = (self.forward, self.right, self.up);
        let (ux, uy, uz) = (sy * u.x, sy * u.y, sy * u.z);
        let mut x0 = 0u32;
        while x0 < width {
            let n = (width - x0).min(B as u32) as usize;
            let (mut dx, mut dy, mut dz) = ([0f32; B], [0f32; B], [0f32; B]);
            for k in 0..B {
                // `x as f32` is exact below 2^24; `as i32` first lets the conversion vectorise.
                let x = (x0 + k as u32) as i32 as f32;
                let sx = (2.0 * (x + 0.5) / self.width - 1.0) * self.half_w;
                // `forward + sx * right + sy * up`, coordinate by coordinate.
                dx[k] = (f.x + sx * r.x) + ux;
                dy[k] = (f.y + sx * r.y) + uy;
                dz[k] = (f.z + sx * r.z) + uz;
            }
            for k in 0..B {
                // `normalize`: times `1 / sqrt(x * x + y * y + z * z)`.
                let l = 1.0 / ((dx[k] * dx[k] + dy[k] * dy[k]) + dz[k] * dz[k]).sqrt();
                (dx[k], dy[k], dz[k]) = (dx[k] * l, dy[k] * l, dz[k] * l);
            }
            // `extend` over zipped slices knows its length: no capacity check per ray.
            let dirs = dx[..n].iter().zip(&dy[..n]).zip(&dz[..n]);
            out.extend(dirs.map(|((&x, &y), &z)| Ray::new(self.origin, Vec3::new(x, y, z))));
            x0 += n as u32;
        }
    }
}
