//! Scene files (TOML): an optional description that replaces parts of the default scene.
//!
//! Keys (every key is optional; a section that is absent keeps the default scene's value, a list
//! that is present replaces the default list, `spheres = []` removes them):
//!
//! ```toml
//! frame = "mesh"               # "mesh" (default): points and lengths are in units of the mesh's
//!                              # bounding radius, relative to its bounding-box centre, so one file
//!                              # suits meshes of any scale; "world": the mesh file's own units
//! background = [0.55, 0.68, 0.85]
//! ambient_light = [1.0, 1.0, 1.0]
//! max_depth = 5                # reflection/refraction recursion limit
//! epsilon = 1e-4               # secondary-ray origin offset (in frame units)
//! mesh_material = "mesh"       # a material name
//!
//! [camera]                     # absent: automatic framing
//! look_from = [0.9, 1.4, 3.1]
//! look_at = [0.0, -0.15, 0.0]
//! up = [0.0, 1.0, 0.0]
//! vfov_deg = 40.0
//!
//! [[materials]]                # added to (or, same name, replacing) the default materials
//! name = "gold"                # default names: mesh, floor_light, floor_dark, mirror, glass
//! ambient = [0.2, 0.15, 0.05]
//! diffuse = [0.8, 0.6, 0.2]
//! specular = [0.5, 0.5, 0.5]
//! shininess = 40.0
//! reflectivity = 0.1
//! transparency = 0.0
//! ior = 1.5
//!
//! [[spheres]]
//! center = [1.45, -0.5, -0.7]
//! radius = 0.45
//! material = "mirror"
//!
//! [[planes]]
//! point = [0.0, -1.0, 0.0]     # absent: the mesh's floor (just below its lowest point)
//! normal = [0.0, 1.0, 0.0]
//! material = "floor_light"
//! checker_size = 0.5           # optional, with checker_material
//! checker_material = "floor_dark"
//!
//! [[lights]]
//! position = [-3.0, 4.0, 3.0]
//! color = [1.0, 1.0, 1.0]
//! intensity = 0.75
//! ```

use crate::results::input::{MAX_CONFIG_BYTES, read_text};
use anyhow::{Context, Result, bail};
use glam::Vec3;
use serde::Deserialize;
use std::path::Path;
use tracer::scene::MeshFrame;
use tracer::{Camera, Light, Material, Plane, Scene, Sphere};

/// Names of the default scene's materials, in index order.
pub const DEFAULT_MATERIAL_NAMES: [&str; 5] = ["mesh", "floor_light", "floor_dark", "mirror", "glass"];

#[derive(Debug, Deserialize, Default, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    #[default]
    Mesh,
    World,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    #[serde(default)]
    pub frame: Frame,
    pub background: Option<[f32; 3]>,
    pub ambient_light: Option<[f32; 3]>,
    pub max_depth: Option<u32>,
    pub epsilon: Option<f32>,
    pub mesh_material: Option<String>,
    pub camera: Option<CameraDesc>,
    pub materials: Option<Vec<MaterialDesc>>,
    pub spheres: Option<Vec<SphereDesc>>,
    pub planes: Option<Vec<PlaneDesc>>,
    pub lights: Option<Vec<LightDesc>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub look_from: [f32; 3],
    pub look_at: [f32; 3],
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    #[serde(default = "default_vfov")]
    pub vfov_deg: f32,
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_vfov() -> f32 {
    tracer::scene::DEFAULT_VFOV_DEG
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    pub name: String,
    #[serde(default = "d_ambient")]
    pub ambient: [f32; 3],
    #[serde(default = "d_diffuse")]
    pub diffuse: [f32; 3],
    #[serde(default = "d_specular")]
    pub specular: [f32; 3],
    #[serde(default = "d_shininess")]
    pub shininess: f32,
    #[serde(default)]
    pub reflectivity: f32,
    #[serde(default)]
    pub transparency: f32,
    #[serde(default = "d_ior")]
    pub ior: f32,
}
fn d_ambient() -> [f32; 3] {
    Material::default().ambient.to_array()
}
fn d_diffuse() -> [f32; 3] {
    Material::default().diffuse.to_array()
}
fn d_specular() -> [f32; 3] {
    Material::default().specular.to_array()
}
fn d_shininess() -> f32 {
    Material::default().shininess
}
fn d_ior() -> f32 {
    Material::default().ior
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereDesc {
    pub center: [f32; 3],
    pub radius: f32,
    pub material: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneDesc {
    pub point: Option<[f32; 3]>,
    #[serde(default = "default_up")]
    pub normal: [f32; 3],
    pub material: String,
    pub checker_size: Option<f32>,
    pub checker_material: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDesc {
    pub position: [f32; 3],
    #[serde(default = "one3")]
    pub color: [f32; 3],
    #[serde(default = "one")]
    pub intensity: f32,
}
fn one3() -> [f32; 3] {
    [1.0; 3]
}
fn one() -> f32 {
    1.0
}

/// Reads and parses a scene file; errors name the file (and, for syntax and type errors, the line
/// and column that TOML reports).
pub fn read(path: &Path) -> Result<SceneFile> {
    parse(path, &read_text(path, "scene file", MAX_CONFIG_BYTES)?)
}

/// Parses scene-file text; `path` names it in messages (the fuzz target's entry point).
pub fn parse(path: &Path, text: &str) -> Result<SceneFile> {
    let f: SceneFile =
        toml::from_str(text).map_err(|e| anyhow::anyhow!("{}: invalid scene file: {e}", path.display()))?;
    // TOML has `nan` and `inf` literals; no scene number may be either. The file is parsed a
    // second time, untyped, to find them by key path (a scene file is a few hundred bytes, and
    // parsing from the text is what gives the typed pass its line-and-column messages).
    let value: toml::Value = toml::from_str(text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    if let Some(key) = non_finite(&value, String::new()) {
        bail!("{}: key `{key}`: the value is not a finite number", path.display());
    }
    Ok(f)
}

/// The key path of the first NaN or infinite float in a TOML value.
fn non_finite(v: &toml::Value, at: String) -> Option<String> {
    match v {
        toml::Value::Float(x) if !x.is_finite() => Some(at),
        toml::Value::Array(a) => a.iter().enumerate().find_map(|(i, x)| non_finite(x, format!("{at}[{i}]"))),
        toml::Value::Table(t) => {
            t.iter().find_map(|(k, x)| non_finite(x, if at.is_empty() { k.clone() } else { format!("{at}.{k}") }))
        }
        _ => None,
    }
}

/// Builds the scene for a mesh with bounds `(min, max)`: the default scene with the file's
/// sections applied.
pub fn build(file: Option<&SceneFile>, origin: &str, min: Vec3, max: Vec3, width: u32, height: u32) -> Result<Scene> {
    let mut scene = Scene::default_for_mesh(min, max, width, height);
    let Some(f) = file else {
        return Ok(scene);
    };
    let mf = MeshFrame::from_bounds(min, max);
    let (pt, len) = match f.frame {
        Frame::Mesh => {
            (Box::new(move |p: [f32; 3]| mf.point(Vec3::from(p))) as Box<dyn Fn([f32; 3]) -> Vec3>, mf.radius)
        }
        Frame::World => (Box::new(|p: [f32; 3]| Vec3::from(p)) as Box<dyn Fn([f32; 3]) -> Vec3>, 1.0),
    };
    let names = apply_materials(f, origin, &mut scene)?;
    let lookup = |what: &str, name: &str| -> Result<u32> {
        names
            .iter()
            .position(|n| n == name)
            .map(|i| i as u32)
            .with_context(|| format!("{origin}: {what}: unknown material {name:?} (known: {})", names.join(", ")))
    };
    if let Some(c) = f.background {
        scene.background = c.into();
    }
    if let Some(c) = f.ambient_light {
        scene.ambient_light = c.into();
    }
    if let Some(d) = f.max_depth {
        scene.max_depth = d;
    }
    if let Some(e) = f.epsilon {
        // Checked as written, before it is scaled to the mesh's frame.
        if !(e > 0.0 && e <= tracer::scene::MAX_EPSILON) {
            bail!("{origin}: key `epsilon`: {e} must be in (0, {}] (frame units)", tracer::scene::MAX_EPSILON);
        }
        scene.epsilon = e * len;
    }
    if let Some(m) = &f.mesh_material {
        scene.mesh_material = lookup("mesh_material", m)?;
    }
    if let Some(c) = &f.camera {
        scene.camera = Camera {
            look_from: pt(c.look_from),
            look_at: pt(c.look_at),
            up: Vec3::from(c.up).normalize_or_zero(),
            vfov_deg: c.vfov_deg,
            width,
            height,
        };
        if scene.camera.up == Vec3::ZERO {
            bail!("{origin}: camera.up must not be zero");
        }
    }
    if let Some(ss) = &f.spheres {
        scene.spheres = ss
            .iter()
            .enumerate()
            .map(|(i, s)| {
                Ok(Sphere {
                    center: pt(s.center),
                    radius: s.radius * len,
                    material: lookup(&format!("spheres[{i}]"), &s.material)?,
                })
            })
            .collect::<Result<_>>()?;
    }
    if let Some(ps) = &f.planes {
        let floor = Vec3::new(mf.center.x, mf.floor_y, mf.center.z);
        scene.planes = ps
            .iter()
            .enumerate()
            .map(|(i, p)| plane(p, &format!("planes[{i}]"), origin, floor, len, &pt, &lookup))
            .collect::<Result<_>>()?;
    }
    if let Some(ls) = &f.lights {
        scene.lights = ls
            .iter()
            .map(|l| Light { position: pt(l.position), color: l.color.into(), intensity: l.intensity })
            .collect();
    }
    scene.validate().map_err(|e| anyhow::anyhow!("{origin}: {e}"))?;
    Ok(scene)
}

/// The file's materials added to (or, same name, replacing) the scene's; returns every material
/// name in index order.
fn apply_materials(f: &SceneFile, origin: &str, scene: &mut Scene) -> Result<Vec<String>> {
    let mut names: Vec<String> = DEFAULT_MATERIAL_NAMES.iter().map(|s| s.to_string()).collect();
    if let Some(ms) = &f.materials {
        for m in ms {
            let mat = Material {
                ambient: m.ambient.into(),
                diffuse: m.diffuse.into(),
                specular: m.specular.into(),
                shininess: m.shininess,
                reflectivity: m.reflectivity,
                transparency: m.transparency,
                ior: m.ior,
            };
            if !(0.0..=1.0).contains(&m.reflectivity) || !(0.0..=1.0).contains(&m.transparency) {
                bail!("{origin}: material {:?}: reflectivity and transparency must be in [0, 1]", m.name);
            }
            if !(m.ior > 0.0 && m.ior <= tracer::scene::MAX_IOR) {
                bail!("{origin}: material {:?}: ior {} must be in (0, {}]", m.name, m.ior, tracer::scene::MAX_IOR);
            }
            match names.iter().position(|n| *n == m.name) {
                Some(i) => scene.materials[i] = mat,
                None => {
                    names.push(m.name.clone());
                    scene.materials.push(mat);
                }
            }
        }
    }
    Ok(names)
}

/// One `[[planes]]` entry, in the scene's units.
fn plane(
    p: &PlaneDesc,
    what: &str,
    origin: &str,
    floor: Vec3,
    len: f32,
    pt: &dyn Fn([f32; 3]) -> Vec3,
    lookup: &dyn Fn(&str, &str) -> Result<u32>,
) -> Result<Plane> {
    let checker = match (p.checker_size, &p.checker_material) {
        (Some(s), Some(m)) => Some((s * len, lookup(what, m)?)),
        (None, None) => None,
        _ => bail!("{origin}: {what}: checker_size and checker_material go together"),
    };
    if let Some((s, _)) = checker
        && !(s > 0.0)
    {
        bail!("{origin}: {what}: checker_size must be positive");
    }
    Ok(Plane {
        point: p.point.map(pt).unwrap_or(floor),
        normal: Vec3::from(p.normal).normalize_or_zero(),
        material: lookup(what, &p.material)?,
        checker,
    })
}
