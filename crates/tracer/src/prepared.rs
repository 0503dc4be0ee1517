//! A mesh prepared for one culling mode, brute-force kernel and full triangle test, and the one
//! place those three choices become code: [`PreparedMesh::with_accel`] matches the [`TriangleTest`],
//! the [`CullMode`] and the [`Kernel`] once and hands a concrete [`MeshAccel`], monomorphised for
//! the mode's predicate and the test, to an [`AccelVisitor`] (the renderer is one; tests are
//! others). Nothing is dispatched per ray or per triangle.
//!
//! Cold code otherwise: preparing a mesh allocates its per-triangle data once (the paper's
//! "pre-processing", timed on its own by the caller) and returns `Result` for choices this build or
//! CPU cannot run.

use crate::brute::{BruteForce, MeshAccel};
use crate::bvh::Bvh;
#[cfg(target_arch = "x86_64")]
use crate::bvh::wide_traverse::Avx2x8;
use crate::bvh::wide_traverse::{Scalar8, WideBvhWith, WideIsa};
use crate::cull::{
    AngleAcos, AngleCosine, AngleForm, CullMode, DistanceCull, DistanceEye, EyeTable, NoCull, SphereCull,
    bounding_spheres_soa, reach_sq,
};
use crate::mesh::Mesh;
use crate::simd::{SimdBrute, SimdIsa, SimdPredicate};
use crate::triangle::{Geometric, MollerTrumbore, TriTest, TriangleSoA, Watertight};
use glam::Vec3;

/// Which brute-force kernel runs: one triangle at a time (the paper's algorithm) or 16 (AVX-512)
/// or 8 (AVX2) per step ([`crate::simd`]; the instruction set is `PreparedMesh::simd_isa`). Those
/// two give the same closest hits, decisions and counters. `Fma` is the SIMD kernel in its
/// fastest form (fused multiply-adds, Möller–Trumbore without a division until a lane hits, and
/// the acos angle form computed as the cosine form): the same tests in exact arithmetic, rounded
/// differently, so its images can differ from the scalar kernel's in edge pixels (the runner's
/// diff reports them). `Eye` is the `fma` kernel with the distance comparison in a shared-point
/// form for rays from the camera's eye and to a light ([`crate::cull::EyeTable`]: one dot product
/// per triangle instead of a cross product; other rays and modes as `fma`), a different
/// computation from the anchors' C loop, which `fma` matches operation for operation. The BVH has
/// one kernel and ignores this.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Kernel {
    #[default]
    Scalar,
    Simd,
    Fma,
    Eye,
}

impl Kernel {
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Simd => "simd",
            Kernel::Fma => "fma",
            Kernel::Eye => "eye",
        }
    }

    /// Whether the kernel runs on SIMD lanes (and so has an instruction set).
    pub fn is_simd(self) -> bool {
        matches!(self, Kernel::Simd | Kernel::Fma | Kernel::Eye)
    }
}

/// A mesh with the per-triangle data its culling mode needs, computed once (the paper's
/// "pre-processing", timed on its own by the caller).
#[derive(Clone, Debug)]
pub struct PreparedMesh {
    pub mode: CullMode,
    pub kernel: Kernel,
    pub tris: TriangleSoA,
    /// Squared reach per triangle (mode `distance` only; empty otherwise).
    pub reach_sq: Vec<f32>,
    /// Bounding-sphere centres (one array per coordinate) and radii (mode `sphere` only).
    pub sphere_c: [Vec<f32>; 3],
    pub sphere_r: Vec<f32>,
    /// The hierarchy (mode `bvh` only).
    pub bvh: Option<Bvh>,
    /// The Embree scene (mode `embree` only).
    #[cfg(feature = "embree")]
    pub embree: Option<std::sync::Arc<crate::embree::EmbreeMesh>>,
    /// The full ray/triangle test of the brute-force kernels and the BVH (Embree has its own).
    pub test: TriangleTest,
    /// The instruction set of the SIMD kernel (kernel `simd` only): the widest this CPU has
    /// unless [`PreparedMesh::set_simd_isa`] chose another.
    pub simd_isa: Option<SimdIsa>,
}

/// Which full ray/triangle test a render uses (see [`crate::triangle`]); chosen once per render.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum TriangleTest {
    /// Möller–Trumbore, the paper's test (not watertight).
    #[default]
    MollerTrumbore,
    /// Woop, Benthin and Wald 2013.
    Watertight,
    /// The textbook plane-then-edges test of the paper's time.
    Geometric,
}

impl TriangleTest {
    pub fn name(self) -> &'static str {
        match self {
            TriangleTest::MollerTrumbore => MollerTrumbore::NAME,
            TriangleTest::Watertight => Watertight::NAME,
            TriangleTest::Geometric => Geometric::NAME,
        }
    }

    pub fn parse(s: &str) -> Option<TriangleTest> {
        match s {
            "mt" | "moller-trumbore" => Some(TriangleTest::MollerTrumbore),
            "watertight" => Some(TriangleTest::Watertight),
            "geometric" => Some(TriangleTest::Geometric),
            _ => None,
        }
    }
}

impl PreparedMesh {
    pub fn new(mesh: &Mesh, mode: CullMode) -> PreparedMesh {
        let tris = if mode.is_accelerator() {
            TriangleSoA::default()
        } else {
            TriangleSoA::new(&mesh.positions, &mesh.indices)
        };
        let reach_sq = match mode {
            CullMode::Distance => reach_sq(&mesh.positions, &mesh.indices),
            _ => Vec::new(),
        };
        let (sphere_c, sphere_r) = match mode {
            CullMode::Sphere => bounding_spheres_soa(&mesh.positions, &mesh.indices),
            _ => ([Vec::new(), Vec::new(), Vec::new()], Vec::new()),
        };
        let bvh = (mode == CullMode::Bvh).then(|| Bvh::build(&mesh.positions, &mesh.indices));
        PreparedMesh {
            mode,
            kernel: Kernel::Scalar,
            tris,
            reach_sq,
            sphere_c,
            sphere_r,
            bvh,
            #[cfg(feature = "embree")]
            embree: None,
            test: TriangleTest::MollerTrumbore,
            simd_isa: None,
        }
    }

    /// As [`PreparedMesh::new`] with a chosen kernel; the SIMD kernel needs AVX2.
    pub fn with_kernel(mesh: &Mesh, mode: CullMode, kernel: Kernel) -> Result<PreparedMesh, String> {
        Self::with_options(mesh, mode, kernel, TriangleTest::MollerTrumbore)
    }

    /// As [`PreparedMesh::with_kernel`] with a chosen full triangle test.
    pub fn with_options(
        mesh: &Mesh,
        mode: CullMode,
        kernel: Kernel,
        test: TriangleTest,
    ) -> Result<PreparedMesh, String> {
        if kernel.is_simd() && !crate::simd::simd_available() {
            return Err(format!("the {} kernel needs AVX2 and FMA, which this CPU does not have", kernel.name()));
        }
        if mode == CullMode::Embree && !cfg!(feature = "embree") {
            return Err("mode embree needs a build with the `embree` cargo feature (and libembree-dev)".into());
        }
        let mut p = PreparedMesh::new(mesh, mode);
        p.kernel = kernel;
        p.test = test;
        if kernel.is_simd() {
            p.simd_isa = crate::simd::best_isa();
        }
        #[cfg(feature = "embree")]
        if mode == CullMode::Embree {
            // The watertight test asks Embree for its robust mode.
            let robust = test == TriangleTest::Watertight;
            p.embree = Some(std::sync::Arc::new(crate::embree::EmbreeMesh::build_with(
                &mesh.positions,
                &mesh.indices,
                robust,
            )?));
        }
        Ok(p)
    }

    /// Runs the SIMD kernel with instruction set `isa` instead of the widest one; an error when
    /// this CPU lacks it or the kernel is not `simd`.
    pub fn set_simd_isa(&mut self, isa: SimdIsa) -> Result<(), String> {
        if !self.kernel.is_simd() {
            return Err(format!("a SIMD instruction set ({}) needs the simd, fma or eye kernel", isa.name()));
        }
        if !isa.available() {
            return Err(format!("this CPU does not have {}", isa.name()));
        }
        self.simd_isa = Some(isa);
        Ok(())
    }

    /// Calls `v.visit` with this mesh's kernel for its test, mode and kernel: the one place a
    /// `CullMode` becomes a concrete, monomorphised [`MeshAccel`] (once per render or query batch,
    /// never per ray). `mesh` must be the mesh this was prepared from.
    pub fn with_accel<V: AccelVisitor>(&self, mesh: &Mesh, v: V) -> V::Output {
        self.with_accel_at(mesh, &Viewpoints::default(), v)
    }

    /// As [`PreparedMesh::with_accel`] for rays of which many start at a camera's eye or end at
    /// a light (`at`): the `eye` kernel's distance comparison builds an [`EyeTable`] for each
    /// point here, once per call (O(triangles) each); every other kernel and mode ignores `at`.
    pub fn with_accel_at<V: AccelVisitor>(&self, mesh: &Mesh, at: &Viewpoints, v: V) -> V::Output {
        match self.test {
            TriangleTest::MollerTrumbore => self.with_accel_for::<MollerTrumbore, V>(mesh, at, v),
            TriangleTest::Watertight => self.with_accel_for::<Watertight, V>(mesh, at, v),
            TriangleTest::Geometric => self.with_accel_for::<Geometric, V>(mesh, at, v),
        }
    }

    /// The `eye` kernel's tables for `at`: the eye's first, then one per light.
    fn eye_tables(&self, at: &Viewpoints) -> Vec<EyeTable> {
        let t = &self.tris;
        let v0 = [&t.v0x[..], &t.v0y[..], &t.v0z[..]];
        let eye = at.eye.map(|e| EyeTable::new(v0, &self.reach_sq, e));
        eye.into_iter().chain(at.lights.iter().map(|&l| EyeTable::toward(v0, &self.reach_sq, l))).collect()
    }

    /// The mode's kernel with full test `T`: the accelerators have one kernel; a brute-force
    /// mode's predicate goes to [`PreparedMesh::brute_visit`], which picks the kernel.
    fn with_accel_for<T: TriTest, V: AccelVisitor>(&self, mesh: &Mesh, at: &Viewpoints, v: V) -> V::Output {
        let test = T::default();
        match self.mode {
            CullMode::None => self.brute_visit(NoCull, test, v),
            // The fma and eye kernels compute the acos form as the cosine form (see `Kernel`).
            CullMode::Angle { angle_deg, form: AngleForm::Acos }
                if matches!(self.kernel, Kernel::Fma | Kernel::Eye) =>
            {
                self.brute_visit(AngleCosine::new(angle_deg), test, v)
            }
            CullMode::Angle { angle_deg, form: AngleForm::Acos } => self.brute_visit(AngleAcos { angle_deg }, test, v),
            CullMode::Angle { angle_deg, form: AngleForm::Cosine } => {
                self.brute_visit(AngleCosine::new(angle_deg), test, v)
            }
            CullMode::Distance if self.kernel == Kernel::Eye => {
                let tables = self.eye_tables(at);
                self.brute_visit(DistanceEye { reach_sq: &self.reach_sq, tables: &tables }, test, v)
            }
            CullMode::Distance => self.brute_visit(DistanceCull { reach_sq: &self.reach_sq }, test, v),
            CullMode::Sphere => {
                let [cx, cy, cz] = &self.sphere_c;
                self.brute_visit(SphereCull { cx, cy, cz, r: &self.sphere_r }, test, v)
            }
            CullMode::Bvh => match &self.bvh {
                Some(bvh) => wide_visit(bvh, test, v),
                None => wide_visit(&Bvh::build(&mesh.positions, &mesh.indices), test, v),
            },
            #[cfg(feature = "embree")]
            CullMode::Embree => match &self.embree {
                Some(e) => v.visit(e.as_ref()),
                None => panic!("mode embree: prepare the mesh with PreparedMesh::with_kernel"),
            },
            #[cfg(not(feature = "embree"))]
            CullMode::Embree => {
                panic!("mode embree: this build has no `embree` feature (PreparedMesh::with_kernel reports it)")
            }
        }
    }

    /// A brute-force mode's kernel: the scalar one or the SIMD one on this mesh's instruction set.
    fn brute_visit<P: SimdPredicate, T: TriTest, V: AccelVisitor>(&self, pred: P, test: T, v: V) -> V::Output {
        let tris = &self.tris;
        match self.kernel {
            Kernel::Scalar => v.visit(&BruteForce { tris, pred, test }),
            Kernel::Simd | Kernel::Fma | Kernel::Eye => {
                let isa = self.simd_isa.expect("PreparedMesh::with_options sets the SIMD instruction set");
                simd_visit(tris, pred, test, isa, self.kernel != Kernel::Simd, v)
            }
        }
    }
}

/// The points many of a render's rays start from or go to, for [`PreparedMesh::with_accel_at`]:
/// the camera's eye (its primary rays start there) and the lights (shadow rays end there).
#[derive(Clone, Debug, Default)]
pub struct Viewpoints {
    pub eye: Option<Vec3>,
    pub lights: Vec<Vec3>,
}

/// The SIMD kernel for predicate `P` and test `T` on instruction set `isa` (its `fma` form when
/// `fma`), matched once.
fn simd_visit<P: SimdPredicate, T: TriTest, V: AccelVisitor>(
    tris: &TriangleSoA,
    pred: P,
    test: T,
    isa: SimdIsa,
    fma: bool,
    v: V,
) -> V::Output {
    assert!(isa.available(), "PreparedMesh checks the instruction set when it is chosen");
    #[cfg(target_arch = "x86_64")]
    {
        use crate::simd::{Avx2, Avx512, Fma};
        let none = "the instruction set was checked above";
        match (isa, fma) {
            (SimdIsa::Avx2, false) => v.visit(&SimdBrute::new(tris, pred, test, Avx2).expect(none)),
            (SimdIsa::Avx512, false) => v.visit(&SimdBrute::new(tris, pred, test, Avx512).expect(none)),
            (SimdIsa::Avx2, true) => v.visit(&SimdBrute::new(tris, pred, test, Fma(Avx2)).expect(none)),
            (SimdIsa::Avx512, true) => v.visit(&SimdBrute::new(tris, pred, test, Fma(Avx512)).expect(none)),
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    unreachable!("no SIMD instruction set on this architecture")
}

/// The wide BVH with test `T`, its boxes tested with AVX2 when this CPU has it (matched once).
fn wide_visit<T: TriTest, V: AccelVisitor>(bvh: &Bvh, test: T, v: V) -> V::Output {
    #[cfg(target_arch = "x86_64")]
    if Avx2x8::available() {
        return v.visit(&WideBvhWith::new(bvh, test, Avx2x8).expect("checked above"));
    }
    v.visit(&WideBvhWith::new(bvh, test, Scalar8).expect("any CPU"))
}

/// What [`PreparedMesh::with_accel`] calls with the concrete kernel (a generic closure, which
/// Rust closures cannot be).
pub trait AccelVisitor {
    type Output;
    fn visit<A: MeshAccel>(self, accel: &A) -> Self::Output;
}
