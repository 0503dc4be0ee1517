//! The scene: camera, primitive objects, materials, lamps and global settings. The mesh itself is
//! passed to the renderer beside the scene, prepared for the chosen culling mode.

use crate::camera::Camera;
use crate::material::{Light, Material};
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    /// Index into [`Scene::materials`].
    pub material: u32,
}

/// An infinite plane, optionally checkered with a second material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub point: Vec3,
    /// Unit normal.
    pub normal: Vec3,
    pub material: u32,
    /// `(square size in scene units, second material)`.
    pub checker: Option<(f32, u32)>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    pub spheres: Vec<Sphere>,
    pub planes: Vec<Plane>,
    pub materials: Vec<Material>,
    /// Material of the mesh (index into `materials`).
    pub mesh_material: u32,
    pub lights: Vec<Light>,
    /// Ambient light colour; a surface's ambient term is `ambient_light * material.ambient`.
    pub ambient_light: Vec3,
    pub background: Vec3,
    /// Reflection and refraction recursion limit (primary rays are depth 0).
    pub max_depth: u32,
    /// Offset of secondary-ray origins along the geometric normal, in scene units. The default
    /// scene sets it to 1e-4 of the mesh's bounding radius, so it scales with the mesh.
    pub epsilon: f32,
}

/// The mesh's frame: bounding-box centre, bounding radius (half the box diagonal) and floor height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshFrame {
    pub center: Vec3,
    pub radius: f32,
    pub floor_y: f32,
}

impl MeshFrame {
    pub fn from_bounds(min: Vec3, max: Vec3) -> MeshFrame {
        let radius = (0.5 * (max - min).length()).max(f32::MIN_POSITIVE);
        MeshFrame { center: 0.5 * (min + max), radius, floor_y: min.y - 1e-3 * radius }
    }

    /// A point given in mesh units: `center + radius * p` (the y of `p` is measured from the
    /// centre too).
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.center + self.radius * p
    }
}

/// The deepest reflection and refraction recursion a scene may ask for. Each level is a few
/// stack frames of the shading path (trace, shade, the mesh query): measured from the addresses
/// of a local at depths 1 and 33 inside a mirror sphere, 640 bytes per level with brute force and
/// 944 with the BVH (release; debug alike), so 64 levels take about 60 KiB of a worker thread's
/// 2 MiB stack (`max_depth = 10000` overflowed it). The per-primary ray budget of the renderer
/// ([`crate::render::MAX_SECONDARY_RAYS`]) bounds the work of a branching tree that deep. The
/// default is 5; the committed experiments use 0 and 5.
pub const MAX_DEPTH: u32 = 64;

/// The largest index of refraction a material may have.
pub const MAX_IOR: f32 = 100.0;

/// The largest secondary-ray offset of a scene file, in frame units (the default is 1e-4: a
/// larger one skips surfaces; one of 3e38 overflowed when scaled to the mesh).
pub const MAX_EPSILON: f32 = 0.1;

/// The camera's up vector must make at least this sine with the view direction (about 0.06°):
/// closer to parallel, the image's right vector (their cross product, normalised) is mostly
/// rounding error, and exactly parallel it is NaN and every pixel gets one colour.
pub const MIN_CAMERA_UP_SINE: f32 = 1e-3;

/// Vertical field of view of the default scene.
pub const DEFAULT_VFOV_DEG: f32 = 40.0;

impl Scene {
    /// The default scene around a mesh with bounds `(min, max)`: the mesh, auto-framed, above a
    /// reflective checkered floor, a mirror sphere and a glass sphere beside it and two lamps, so
    /// that every ray kind occurs and reflected and refracted rays from the other objects reach the
    /// mesh. Every distance is a multiple of the mesh's bounding radius.
    pub fn default_for_mesh(min: Vec3, max: Vec3, width: u32, height: u32) -> Scene {
        let f = MeshFrame::from_bounds(min, max);
        let r = f.radius;
        let materials = vec![
            // 0: the mesh, warm and slightly glossy, a little mirror so that it reflects itself.
            Material {
                ambient: Vec3::new(0.20, 0.14, 0.08),
                diffuse: Vec3::new(0.80, 0.55, 0.30),
                specular: Vec3::splat(0.5),
                shininess: 40.0,
                reflectivity: 0.15,
                transparency: 0.0,
                ior: 1.5,
            },
            // 1, 2: floor checker squares, reflective.
            Material {
                ambient: Vec3::splat(0.15),
                diffuse: Vec3::splat(0.75),
                specular: Vec3::splat(0.2),
                shininess: 20.0,
                reflectivity: 0.25,
                ..Material::default()
            },
            Material {
                ambient: Vec3::new(0.04, 0.05, 0.08),
                diffuse: Vec3::new(0.15, 0.18, 0.28),
                specular: Vec3::splat(0.2),
                shininess: 20.0,
                reflectivity: 0.25,
                ..Material::default()
            },
            // 3: mirror.
            Material {
                ambient: Vec3::splat(0.02),
                diffuse: Vec3::splat(0.05),
                specular: Vec3::splat(0.8),
                shininess: 200.0,
                reflectivity: 0.9,
                ..Material::default()
            },
            // 4: glass.
            Material {
                ambient: Vec3::ZERO,
                diffuse: Vec3::splat(0.05),
                specular: Vec3::splat(0.8),
                shininess: 200.0,
                reflectivity: 0.05,
                transparency: 0.9,
                ior: 1.5,
            },
        ];
        let mirror_r = 0.45 * r;
        let glass_r = 0.35 * r;
        let spheres = vec![
            Sphere {
                center: Vec3::new(f.center.x + 1.45 * r, f.floor_y + mirror_r, f.center.z - 0.7 * r),
                radius: mirror_r,
                material: 3,
            },
            Sphere {
                center: Vec3::new(f.center.x - 1.05 * r, f.floor_y + glass_r, f.center.z + 0.9 * r),
                radius: glass_r,
                material: 4,
            },
        ];
        let planes = vec![Plane {
            point: Vec3::new(f.center.x, f.floor_y, f.center.z),
            normal: Vec3::Y,
            material: 1,
            checker: Some((0.5 * r, 2)),
        }];
        let lights = vec![
            Light { position: f.point(Vec3::new(-3.0, 4.0, 3.0)), color: Vec3::ONE, intensity: 0.75 },
            Light { position: f.point(Vec3::new(3.5, 3.0, 1.5)), color: Vec3::new(1.0, 0.9, 0.75), intensity: 0.45 },
        ];
        let look_at = f.point(Vec3::new(0.0, -0.15, 0.0));
        let camera = Camera::framing(look_at, 1.5 * r, Vec3::new(0.3, 0.45, 1.0), 1.0, DEFAULT_VFOV_DEG, width, height);
        Scene {
            camera,
            spheres,
            planes,
            materials,
            mesh_material: 0,
            lights,
            ambient_light: Vec3::ONE,
            background: Vec3::new(0.55, 0.68, 0.85),
            max_depth: 5,
            epsilon: 1e-4 * r,
        }
    }

    /// Checks indices and values; returns a message naming the first problem.
    pub fn validate(&self) -> Result<(), String> {
        let nm = self.materials.len() as u32;
        if self.camera.width == 0 || self.camera.height == 0 {
            return Err(format!("image size {}x{} must be at least 1x1", self.camera.width, self.camera.height));
        }
        if !(self.camera.vfov_deg > 0.0 && self.camera.vfov_deg < 180.0) {
            return Err(format!("vfov_deg {} must be in (0, 180)", self.camera.vfov_deg));
        }
        if (self.camera.look_at - self.camera.look_from).length_squared() == 0.0 {
            return Err("camera look_from equals look_at".into());
        }
        // Finite points can still be so far apart that the view direction overflows f32 when it
        // is normalised (every ray would be NaN: a one-colour image).
        if !(self.camera.look_at - self.camera.look_from).length_squared().is_finite() {
            return Err("camera look_from and look_at are too far apart for single precision".into());
        }
        if self.max_depth > MAX_DEPTH {
            return Err(format!("max_depth {} is over the limit of {MAX_DEPTH}", self.max_depth));
        }
        if self.mesh_material >= nm {
            return Err(format!("mesh material {} does not exist ({} materials)", self.mesh_material, nm));
        }
        for (i, s) in self.spheres.iter().enumerate() {
            if s.material >= nm {
                return Err(format!("sphere {i}: material {} does not exist ({nm} materials)", s.material));
            }
            if !(s.radius > 0.0) {
                return Err(format!("sphere {i}: radius {} must be positive", s.radius));
            }
        }
        for (i, p) in self.planes.iter().enumerate() {
            if p.material >= nm || p.checker.is_some_and(|(_, m)| m >= nm) {
                return Err(format!("plane {i}: material does not exist ({nm} materials)"));
            }
            if p.normal.length_squared() == 0.0 {
                return Err(format!("plane {i}: normal is zero"));
            }
        }
        if !(self.epsilon >= 0.0 && self.epsilon.is_finite()) {
            return Err(format!("epsilon {} must be finite and >= 0", self.epsilon));
        }
        let colour_ok = |c: Vec3| c.is_finite() && c.min_element() >= 0.0;
        for (i, m) in self.materials.iter().enumerate() {
            if !(colour_ok(m.ambient) && colour_ok(m.diffuse) && colour_ok(m.specular)) {
                return Err(format!("material {i}: ambient, diffuse and specular must be finite and >= 0"));
            }
            if !(m.shininess >= 0.0 && m.shininess.is_finite()) {
                return Err(format!("material {i}: shininess {} must be finite and >= 0", m.shininess));
            }
            if !((0.0..=1.0).contains(&m.reflectivity) && (0.0..=1.0).contains(&m.transparency)) {
                return Err(format!("material {i}: reflectivity and transparency must be in [0, 1]"));
            }
            // Past 100 no material refracts (diamond: 2.4); 1e20 made every refracted ray NaN.
            if !(m.ior > 0.0 && m.ior <= MAX_IOR) {
                return Err(format!("material {i}: ior {} must be in (0, {MAX_IOR}]", m.ior));
            }
        }
        for (i, l) in self.lights.iter().enumerate() {
            if !l.position.is_finite() {
                return Err(format!("light {i}: position {} is not finite", l.position));
            }
            if !(colour_ok(l.color) && l.intensity >= 0.0 && l.intensity.is_finite()) {
                return Err(format!("light {i}: color and intensity ({}) must be finite and >= 0", l.intensity));
            }
        }
        if !(colour_ok(self.background) && colour_ok(self.ambient_light)) {
            return Err("background and ambient_light must be finite and >= 0".into());
        }
        let cam = &self.camera;
        if !(cam.look_from.is_finite() && cam.look_at.is_finite() && cam.up.is_finite()) {
            return Err("camera look_from, look_at and up must be finite".into());
        }
        if cam.up == Vec3::ZERO {
            return Err("camera up must not be zero".into());
        }
        // Divided by the largest component first, so that no length under- or overflows.
        let unit = |v: Vec3| (v / v.abs().max_element()).normalize_or_zero();
        if !(unit(cam.look_at - cam.look_from).cross(unit(cam.up)).length() >= MIN_CAMERA_UP_SINE) {
            return Err("camera up is parallel to the view direction; give an up vector across it".into());
        }
        if self.spheres.iter().any(|s| !s.center.is_finite() || !s.radius.is_finite())
            || self.planes.iter().any(|p| !p.point.is_finite() || !p.normal.is_finite())
        {
            return Err("sphere and plane coordinates must be finite".into());
        }
        Ok(())
    }
}
