//! Rays and the small hit record.

use glam::Vec3;

/// A ray `origin + t * dir`. `dir` is unit length for every ray the renderer makes; the kernels do
/// not rely on it except where a comment says so.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
}

impl Ray {
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Ray { origin, dir }
    }

    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}

/// What a ray hit. Kept small: normals and materials are computed once, for the closest hit only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    /// Barycentric coordinates of the hit on a triangle (0 for other objects).
    pub u: f32,
    pub v: f32,
    pub object: ObjectId,
}

/// Which object a hit belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectId {
    /// A triangle of the mesh, by its index in the mesh's (file) order.
    Triangle(u32),
    Sphere(u32),
    Plane(u32),
}

impl ObjectId {
    /// A compact id for ID buffers: triangle index, or `0xF000_0000 | i` for spheres and
    /// `0xF800_0000 | i` for planes. [`NO_HIT_ID`] is the background.
    #[inline]
    pub fn to_id(self) -> u32 {
        // A prefix per variant or'ed onto the index: LLVM makes the match a table lookup, not
        // a jump per pixel (a timed render writes one ID per pixel).
        let (prefix, i) = match self {
            ObjectId::Triangle(i) => (0, i),
            ObjectId::Sphere(i) => (0xF000_0000, i),
            ObjectId::Plane(i) => (0xF800_0000, i),
        };
        prefix | i
    }
}

/// The ID-buffer value of a primary ray's closest hit: [`ObjectId::to_id`], or [`NO_HIT_ID`].
#[inline]
pub fn hit_id(hit: &Option<Hit>) -> u32 {
    match hit {
        Some(h) => h.object.to_id(),
        None => NO_HIT_ID,
    }
}

/// ID-buffer value of a primary ray that hit nothing.
pub const NO_HIT_ID: u32 = u32::MAX;

/// The kinds of rays the Whitted renderer traces; every kind goes through the same mesh kernel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RayKind {
    #[default]
    Primary,
    Shadow,
    Reflection,
    Refraction,
}
