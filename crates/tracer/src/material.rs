//! Materials (the paper's ambient, diffuse and specular terms, mirror and transparency) and lamps.

use glam::Vec3;

/// A Whitted material. Colour terms are linear RGB in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    /// Phong exponent of the specular highlight.
    pub shininess: f32,
    /// Mirror weight in [0, 1]: the share of the colour that comes from the reflected ray.
    pub reflectivity: f32,
    /// Transparency weight in [0, 1]: the share that comes from the refracted ray.
    pub transparency: f32,
    /// Index of refraction for transparent materials (1.5 is glass).
    pub ior: f32,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ambient: Vec3::splat(0.1),
            diffuse: Vec3::splat(0.7),
            specular: Vec3::splat(0.3),
            shininess: 32.0,
            reflectivity: 0.0,
            transparency: 0.0,
            ior: 1.5,
        }
    }
}

/// A point lamp. Its contribution is `color * intensity`, without distance fall-off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub position: Vec3,
    pub color: Vec3,
    pub intensity: f32,
}
