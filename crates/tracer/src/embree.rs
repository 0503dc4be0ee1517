//! Embree 3 as a mesh accelerator (cargo feature `embree`): the BVH that production renderers
//! use, behind the same `intersect` / `occluded` queries as the brute-force kernels.
//!
//! Embree has its own (watertight) triangle test, so its hit distances and barycentrics differ
//! from Möller–Trumbore's in the last bits: renders are compared with the reference like every
//! other mode, and the differing pixels are reported, not hidden (the mode does not claim
//! bit-identity; see `CullMode::is_conservative`). One query per ray (`rtcIntersect1`,
//! `rtcOccluded1`), incoherent context, the scene built once (MEDIUM quality, Embree's default).

use crate::brute::{MeshAccel, TriHit};
use crate::counters::Stats;
use crate::ray::Ray;
use embree3::{BufferUsage, Device, Format, GeometryKind, IntersectContext, RayHit, Scene};
use glam::Vec3;

/// A committed Embree scene holding the mesh as one triangle geometry.
pub struct EmbreeMesh {
    scene: Scene<'static>,
    _device: Device,
}

impl std::fmt::Debug for EmbreeMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("EmbreeMesh")
    }
}

impl EmbreeMesh {
    /// Cold: builds the Embree scene (its build time is the mode's pre-processing time).
    pub fn build(positions: &[Vec3], indices: &[[u32; 3]]) -> Result<EmbreeMesh, String> {
        Self::build_with(positions, indices, false)
    }

    /// As [`EmbreeMesh::build`]; `robust` sets `RTC_SCENE_FLAG_ROBUST` (robust traversal, no
    /// accuracy-reducing optimisations: Embree's answer to rays slipping through shared edges).
    pub fn build_with(positions: &[Vec3], indices: &[[u32; 3]], robust: bool) -> Result<EmbreeMesh, String> {
        let device = Device::new().map_err(|e| format!("cannot start Embree: {e:?}"))?;
        let mut geom = device.create_geometry(GeometryKind::TRIANGLE).map_err(|e| format!("Embree geometry: {e:?}"))?;
        geom.set_new_buffer::<[f32; 3]>(BufferUsage::VERTEX, 0, Format::FLOAT3, 12, positions.len())
            .map_err(|e| format!("Embree vertex buffer: {e:?}"))?
            .copy_from_slice(&positions.iter().map(|p| p.to_array()).collect::<Vec<_>>());
        geom.set_new_buffer::<[u32; 3]>(BufferUsage::INDEX, 0, Format::UINT3, 12, indices.len())
            .map_err(|e| format!("Embree index buffer: {e:?}"))?
            .copy_from_slice(indices);
        let geom = geom.commit();
        let mut scene = device.create_scene().map_err(|e| format!("Embree scene: {e:?}"))?;
        if robust {
            let flags = scene.get_flags();
            scene.set_flags(flags | embree3::SceneFlags::ROBUST);
        }
        scene.attach_geometry(&geom);
        scene.commit();
        Ok(EmbreeMesh { scene, _device: device })
    }
}

impl EmbreeMesh {
    /// One `rtcIntersect1` in context `ctx`.
    #[inline(always)]
    fn intersect_in(&self, ctx: &mut IntersectContext, ray: &Ray, t_min: f32, t_max: f32) -> Option<TriHit> {
        let r = embree3::Ray::segment(ray.origin.to_array(), ray.dir.to_array(), t_min, t_max);
        let mut rh = RayHit::from(r);
        self.scene.intersect(ctx, &mut rh);
        // Embree's interval is closed; ours is open at both ends.
        (rh.hit.is_valid() && rh.ray.tfar > t_min && rh.ray.tfar < t_max).then_some((
            rh.ray.tfar,
            rh.hit.u,
            rh.hit.v,
            rh.hit.primID,
        ))
    }

    /// One `rtcOccluded1` in context `ctx`.
    #[inline(always)]
    fn occluded_in(&self, ctx: &mut IntersectContext, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let mut r =
            embree3::Ray::segment(ray.origin.to_array(), ray.dir.to_array(), t_min.next_up(), t_max.next_down());
        self.scene.occluded(ctx, &mut r)
    }
}

impl MeshAccel for EmbreeMesh {
    #[inline]
    fn intersect<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, _stats: &mut S) -> Option<TriHit> {
        self.intersect_in(&mut IntersectContext::incoherent(), ray, t_min, t_max)
    }

    #[inline]
    fn occluded<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, _stats: &mut S) -> bool {
        self.occluded_in(&mut IntersectContext::incoherent(), ray, t_min, t_max)
    }

    /// The same `rtcIntersect1` per ray as [`EmbreeMesh::intersect`], in one context per block.
    fn intersect_many(&self, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [Option<TriHit>]) {
        let mut ctx = IntersectContext::incoherent();
        for ((ray, &tm), o) in rays.iter().zip(t_max).zip(out.iter_mut()) {
            *o = self.intersect_in(&mut ctx, ray, t_min, tm);
        }
    }

    /// The same `rtcOccluded1` per ray as [`EmbreeMesh::occluded`], in one context per block.
    fn occluded_many(&self, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [bool]) {
        let mut ctx = IntersectContext::incoherent();
        for ((ray, &tm), o) in rays.iter().zip(t_max).zip(out.iter_mut()) {
            *o = self.occluded_in(&mut ctx, ray, t_min, tm);
        }
    }
}
