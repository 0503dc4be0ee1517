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
}
