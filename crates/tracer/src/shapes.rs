//! Intersections with the primitive objects beside the mesh: spheres and planes.

use crate::ray::Ray;
use glam::Vec3;

/// The nearest `t` in `(t_min, t_max)` where the ray meets the sphere, if any. A ray starting
/// inside the sphere hits its far side.
#[inline]
pub fn intersect_sphere(ray: &Ray, center: Vec3, radius: f32, t_min: f32, t_max: f32) -> Option<f32> {
    let oc = ray.origin - center;
    let a = ray.dir.length_squared();
    let half_b = oc.dot(ray.dir);
    let c = oc.length_squared() - radius * radius;
    let disc = half_b * half_b - a * c;
    if !(disc >= 0.0) {
        return None;
    }
    let sq = disc.sqrt();
    let t0 = (-half_b - sq) / a;
    if t0 > t_min && t0 < t_max {
        return Some(t0);
    }
    let t1 = (-half_b + sq) / a;
    (t1 > t_min && t1 < t_max).then_some(t1)
}

/// Where the ray meets the plane through `point` with normal `normal` (two-sided); a ray parallel
/// to the plane misses.
#[inline]
pub fn intersect_plane(ray: &Ray, point: Vec3, normal: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
    let denom = normal.dot(ray.dir);
    if denom == 0.0 {
        return None;
    }
    let t = (point - ray.origin).dot(normal) / denom;
    (t > t_min && t < t_max).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_hit_miss_inside_behind_grazing() {
        let c = Vec3::new(0.0, 0.0, -5.0);
        let r = Ray::new(Vec3::ZERO, -Vec3::Z);
        assert!((intersect_sphere(&r, c, 1.0, 0.0, 100.0).unwrap() - 4.0).abs() < 1e-5);
        // Miss to the side.
        let m = Ray::new(Vec3::new(2.0, 0.0, 0.0), -Vec3::Z);
        assert!(intersect_sphere(&m, c, 1.0, 0.0, 100.0).is_none());
        // From inside: the far side.
        let inside = Ray::new(c, Vec3::X);
        assert!((intersect_sphere(&inside, c, 1.0, 0.0, 100.0).unwrap() - 1.0).abs() < 1e-5);
        // Behind the origin.
        let behind = Ray::new(Vec3::ZERO, Vec3::Z);
        assert!(intersect_sphere(&behind, c, 1.0, 0.0, 100.0).is_none());
        // Grazing: tangent at x = 1.
        let graze = Ray::new(Vec3::new(1.0, 0.0, 0.0), -Vec3::Z);
        let t = intersect_sphere(&graze, c, 1.0, 0.0, 100.0).expect("tangent ray touches");
        assert!((t - 5.0).abs() < 1e-3);
        // Out of range.
        assert!(intersect_sphere(&r, c, 1.0, 0.0, 3.0).is_none());
    }

    #[test]
    fn plane_hit_miss_parallel_behind() {
        let (p, n) = (Vec3::new(0.0, -1.0, 0.0), Vec3::Y);
        let down = Ray::new(Vec3::ZERO, -Vec3::Y);
        assert!((intersect_plane(&down, p, n, 0.0, 10.0).unwrap() - 1.0).abs() < 1e-6);
        // From below, two-sided.
        let up = Ray::new(Vec3::new(0.0, -3.0, 0.0), Vec3::Y);
        assert!((intersect_plane(&up, p, n, 0.0, 10.0).unwrap() - 2.0).abs() < 1e-6);
        // Parallel.
        assert!(intersect_plane(&Ray::new(Vec3::ZERO, Vec3::X), p, n, 0.0, 10.0).is_none());
        // Behind.
        assert!(intersect_plane(&Ray::new(Vec3::ZERO, Vec3::Y), p, n, 0.0, 10.0).is_none());
    }
}
