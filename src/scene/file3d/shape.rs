//! `shape = { ... }` objects: exact primitives and CSG trees.
//!
//! A shape is kept twice: exactly, as a [`Csg`] tree the ray casters
//! intersect, and as the triangles the rasterizers draw. A single primitive
//! is tessellated by its mesh generator at `segments`; a tree is voxelised
//! at `voxels` along its longest side and drawn as the voxels' boundary,
//! because no mesh generator can cut one solid by another exactly. Either
//! number is the accuracy knob between the exact and the rasterized image.

use glam::{DMat3, DMat4, DVec2, DVec3};
use serde::Deserialize;

use super::{Checker, RawTransform, V3};
use crate::geom::transform::compose;
use crate::ray::csg::{Csg, Op};
use crate::ray::mesh_leaf::MeshLeaf;
use crate::ray::shape::Primitive;
use crate::ray::voxel::Voxels;
use crate::scene::mesh::{self, Mesh};
use crate::scene::source::SceneError;
use crate::scene::space::{Exact, Tessellation};

/// Most leaves a tree may have (the GPU ray caster keeps per-leaf spans
/// on a fixed stack).
pub const MAX_LEAVES: usize = 64;
/// Deepest nesting of operations.
pub const MAX_DEPTH: usize = 16;
/// Most voxels along a tree's longest side.
pub const MAX_VOXELS: i64 = 256;
/// Most triangles in one mesh leaf (every ray tests them all).
pub const MAX_MESH_LEAF_TRIANGLES: usize = 100_000;
/// Most triangle tests voxelising a tree with mesh leaves may take at load
/// (voxels^3 sample points times the mesh leaves' triangles).
pub const MAX_VOXEL_MESH_TESTS: f64 = 1e9;

#[derive(Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "lowercase")]
enum ShapeType {
    Sphere,
    Ellipsoid,
    Box,
    Cylinder,
    Cone,
    Plane,
    Torus,
    Union,
    Intersection,
    Difference,
    /// A closed mesh as a leaf (`mesh = { ... }`, as an object's).
    Mesh,
}

impl ShapeType {
    fn op(self) -> Option<Op> {
        match self {
            ShapeType::Union => Some(Op::Union),
            ShapeType::Intersection => Some(Op::Intersection),
            ShapeType::Difference => Some(Op::Difference),
            _ => None,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawShape {
    #[serde(rename = "type")]
    kind: ShapeType,
    radius: Option<f64>,
    radii: Option<V3>,
    size: Option<V3>,
    height: Option<f64>,
    major: Option<f64>,
    minor: Option<f64>,
    extent: Option<f64>,
    left: Option<Box<RawShape>>,
    /// A mesh leaf's mesh, parsed as an object's `mesh` table.
    mesh: Option<Box<super::RawMesh>>,
    right: Option<Box<RawShape>>,
    #[serde(default)]
    transforms: Vec<RawTransform>,
    segments: Option<i64>,
    voxels: Option<i64>,
}

/// A primitive leaf: its canonical solid and the matrix from canonical
/// space to its parent's space (parameters, then its transforms).
struct Leaf {
    primitive: Primitive,
    matrix: DMat4,
    extent: f64,
}

impl Checker<'_> {
    /// The exact solid of `s` and the mesh the rasterizers draw for it.
    pub(super) fn shape(&self, path: &str, s: &RawShape) -> Result<(Mesh, Exact), SceneError> {
        let mut leaves = 0;
        if s.kind == ShapeType::Mesh {
            return Err(self.invalid(
                format!("{path}.type"),
                "a mesh leaf belongs inside a CSG tree (union, intersection or difference); draw a lone mesh with the object's `mesh`",
            ));
        }
        let solid = self.node(path, s, 0, &mut leaves)?;
        if s.kind.op().is_some() {
            let n = self.count(&format!("{path}.voxels"), s.voxels, 64, 4, MAX_VOXELS)?;
            let tests = f64::from(n + 2).powi(3) * mesh_triangles(&solid) as f64;
            if tests > MAX_VOXEL_MESH_TESTS {
                return Err(self.invalid(
                    format!("{path}.voxels"),
                    format!(
                        "voxelising this tree's mesh leaves at {n} voxels takes about {tests:.1e} triangle tests (at most {MAX_VOXEL_MESH_TESTS:.0e}): lower `voxels` or use smaller meshes"
                    ),
                ));
            }
            // On a tree, `segments` is its leaves' tessellation for the
            // z-buffer CSG path (`raster::zcsg`).
            let leaf_segments = self.count(&format!("{path}.segments"), s.segments, 48, 3, 4096)?;
            let mesh = self.voxelise(path, &solid, n)?;
            return Ok((
                mesh,
                Exact {
                    solid,
                    tessellation: Tessellation::Voxels(n),
                    leaf_segments,
                },
            ));
        }
        self.reject(
            path,
            &[(s.voxels.is_some(), "voxels")],
            "a single primitive",
        )?;
        let n = self.count(&format!("{path}.segments"), s.segments, 48, 3, 4096)?;
        let leaf = self.leaf(path, s)?;
        let mesh = self.tessellate(path, &leaf, n)?;
        Ok((
            mesh,
            Exact {
                solid,
                tessellation: Tessellation::Segments(n),
                leaf_segments: n,
            },
        ))
    }

    fn matrix(&self, path: &str, list: &[RawTransform]) -> Result<DMat4, SceneError> {
        let mut ts = Vec::new();
        for (i, t) in list.iter().enumerate() {
            ts.push(self.transform(&format!("{path}.transforms[{i}]"), t)?);
        }
        let m =
            compose(&ts).map_err(|e| self.invalid(format!("{path}.transforms"), e.to_string()))?;
        if !m.is_finite() || m.determinant() == 0.0 || !m.inverse().is_finite() {
            return Err(self.invalid(
                format!("{path}.transforms"),
                "the composed transform is singular (a zero scale?)",
            ));
        }
        Ok(m)
    }

    fn node(
        &self,
        path: &str,
        s: &RawShape,
        depth: usize,
        leaves: &mut u32,
    ) -> Result<Csg, SceneError> {
        if depth > MAX_DEPTH {
            return Err(self.invalid(path, format!("CSG trees nest at most {MAX_DEPTH} deep")));
        }
        if depth > 0 {
            self.reject(
                path,
                &[
                    (s.segments.is_some(), "segments"),
                    (s.voxels.is_some(), "voxels"),
                ],
                "an inner shape (the top-level shape sets the tessellation)",
            )?;
        }
        let placed = |c: Csg, m: DMat4| {
            if m == DMat4::IDENTITY {
                c
            } else {
                Csg::transformed(m, c)
            }
        };
        if let Some(op) = s.kind.op() {
            self.only(path, s, &[])?;
            let missing =
                |key: &str| self.invalid(format!("{path}.{key}"), format!("missing `{key}`"));
            let left = s.left.as_deref().ok_or_else(|| missing("left"))?;
            let right = s.right.as_deref().ok_or_else(|| missing("right"))?;
            let l = self.node(&format!("{path}.left"), left, depth + 1, leaves)?;
            let r = self.node(&format!("{path}.right"), right, depth + 1, leaves)?;
            let m = self.matrix(path, &s.transforms)?;
            return Ok(placed(Csg::op(op, l, r), m));
        }
        self.reject(
            path,
            &[(s.left.is_some(), "left"), (s.right.is_some(), "right")],
            "a primitive",
        )?;
        if s.kind == ShapeType::Mesh {
            let leaf = self.mesh_leaf(path, s)?;
            let id = self.next_leaf(path, leaves)?;
            let m = self.matrix(path, &s.transforms)?;
            return Ok(placed(
                Csg::Mesh {
                    mesh: std::sync::Arc::new(leaf),
                    id,
                },
                m,
            ));
        }
        self.reject(path, &[(s.mesh.is_some(), "mesh")], "a primitive")?;
        let leaf = self.leaf(path, s)?;
        let id = *leaves;
        *leaves += 1;
        if *leaves as usize > MAX_LEAVES {
            return Err(self.invalid(
                path,
                format!("a CSG tree has at most {MAX_LEAVES} primitives"),
            ));
        }
        Ok(placed(Csg::leaf(leaf.primitive, id), leaf.matrix))
    }

    /// The next leaf id, refusing a tree with too many leaves.
    fn next_leaf(&self, path: &str, leaves: &mut u32) -> Result<u32, SceneError> {
        let id = *leaves;
        *leaves += 1;
        if *leaves as usize > MAX_LEAVES {
            return Err(self.invalid(path, format!("a CSG tree has at most {MAX_LEAVES} leaves")));
        }
        Ok(id)
    }

    /// A mesh leaf: the object mesh parser's mesh, checked closed.
    fn mesh_leaf(&self, path: &str, s: &RawShape) -> Result<MeshLeaf, SceneError> {
        self.only(path, s, &[])?;
        let field = format!("{path}.mesh");
        let raw = s
            .mesh
            .as_deref()
            .ok_or_else(|| self.invalid(&field, "missing `mesh` (a mesh leaf's triangles)"))?;
        let (mesh, _materials) = self.mesh(&field, raw)?;
        // Name the mesh's own file where it has one.
        let source = match &raw.path {
            Some(toml::Value::String(f)) => format!("{f}: "),
            _ => String::new(),
        };
        if mesh.triangles.len() > MAX_MESH_LEAF_TRIANGLES {
            return Err(self.invalid(
                &field,
                format!(
                    "{source}{} triangles; a mesh leaf has at most {MAX_MESH_LEAF_TRIANGLES}",
                    mesh.triangles.len()
                ),
            ));
        }
        MeshLeaf::new(mesh).map_err(|e| self.invalid(&field, format!("{source}{e}")))
    }

    /// Refuses the parameter keys `s`'s type does not take.
    fn only(&self, path: &str, s: &RawShape, allowed: &[&str]) -> Result<(), SceneError> {
        let keys = [
            (s.radius.is_some(), "radius"),
            (s.radii.is_some(), "radii"),
            (s.size.is_some(), "size"),
            (s.height.is_some(), "height"),
            (s.major.is_some(), "major"),
            (s.minor.is_some(), "minor"),
            (s.extent.is_some(), "extent"),
        ];
        let name = format!("{:?}", s.kind).to_lowercase();
        for (set, key) in keys {
            if set && !allowed.contains(&key) {
                return Err(self.invalid(
                    format!("{path}.{key}"),
                    format!("does not apply to a {name}"),
                ));
            }
        }
        Ok(())
    }

    /// A primitive's canonical solid and its matrix (parameters first, then
    /// its transforms).
    fn leaf(&self, path: &str, s: &RawShape) -> Result<Leaf, SceneError> {
        use ShapeType::*;
        let p = |key: &str| format!("{path}.{key}");
        let scale = DMat4::from_scale;
        let mut extent = 10.0;
        let (primitive, params) = match s.kind {
            Sphere => {
                self.only(path, s, &["radius"])?;
                let r = self.positive(&p("radius"), s.radius, Some(1.0))?;
                (Primitive::Sphere, scale(DVec3::splat(r)))
            }
            Ellipsoid => {
                self.only(path, s, &["radii"])?;
                let r = self.vec3(&p("radii"), self.need(path, s.radii, "radii")?)?;
                if r.min_element() <= 0.0 {
                    return Err(self.invalid(p("radii"), "every radius must be positive"));
                }
                (Primitive::Sphere, scale(r))
            }
            Box => {
                self.only(path, s, &["size"])?;
                let size = self.vec3(&p("size"), s.size.unwrap_or([1.0; 3]))?;
                if size.min_element() <= 0.0 {
                    return Err(self.invalid(p("size"), "every side must be positive"));
                }
                (Primitive::Box, scale(size * 0.5))
            }
            Cylinder | Cone => {
                self.only(path, s, &["radius", "height"])?;
                let r = self.positive(&p("radius"), s.radius, Some(1.0))?;
                let h = self.positive(&p("height"), s.height, Some(2.0))?;
                let primitive = if s.kind == Cylinder {
                    Primitive::Cylinder
                } else {
                    Primitive::Cone
                };
                (primitive, scale(DVec3::new(r, h * 0.5, r)))
            }
            Plane => {
                self.only(path, s, &["extent"])?;
                extent = self.positive(&p("extent"), s.extent, Some(10.0))?;
                (Primitive::HalfSpace, DMat4::IDENTITY)
            }
            Torus => {
                self.only(path, s, &["major", "minor"])?;
                let major = self.positive(&p("major"), s.major, None)?;
                let minor = self.positive(&p("minor"), s.minor, None)?;
                if minor >= major {
                    return Err(self.invalid(
                        p("minor"),
                        format!("must be smaller than `major` (got {minor} >= {major})"),
                    ));
                }
                (Primitive::Torus { major, minor }, DMat4::IDENTITY)
            }
            Union | Intersection | Difference | Mesh => {
                return Err(self.invalid(path, "not a primitive"))
            }
        };
        for (i, v) in params.to_cols_array().iter().enumerate() {
            if !v.is_finite() {
                return Err(self.invalid(path, format!("parameter matrix entry {i} overflows")));
            }
        }
        let m = self.matrix(path, &s.transforms)?;
        Ok(Leaf {
            primitive,
            matrix: m * params,
            extent,
        })
    }

    /// A single primitive's mesh, placed by its matrix.
    fn tessellate(&self, path: &str, leaf: &Leaf, n: u32) -> Result<Mesh, SceneError> {
        let err = |e: mesh::MeshError| self.invalid(path, e.to_string());
        let canonical = match leaf.primitive {
            Primitive::HalfSpace => Ok(plane(leaf.extent)),
            p => canonical_mesh(p, n),
        }
        .map_err(err)?;
        Ok(place(canonical, &leaf.matrix))
    }

    fn voxelise(&self, path: &str, solid: &Csg, n: u32) -> Result<Mesh, SceneError> {
        let (lo, hi) = solid.bounds();
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(self.invalid(
                path,
                "the solid is unbounded (a plane not cut by a bounded shape), so it cannot be voxelised",
            ));
        }
        if lo.cmpgt(hi).any() {
            return Err(self.invalid(
                path,
                "the solid is empty (its operands' boxes do not overlap)",
            ));
        }
        let side = (hi - lo).max_element();
        if !(side > 0.0 && side.is_finite()) {
            return Err(self.invalid(path, "the solid's bounding box has no extent"));
        }
        // One empty voxel of margin on every side, so the boundary is closed.
        let cell = side / f64::from(n);
        let grid = Voxels::build(solid, lo - cell, hi + cell, n as usize + 2);
        Ok(grid.surface())
    }
}

/// The triangles of `solid`'s mesh leaves.
fn mesh_triangles(solid: &Csg) -> usize {
    match solid {
        Csg::Leaf { .. } => 0,
        Csg::Mesh { mesh, .. } => mesh.triangles.len(),
        Csg::Transform(t) => mesh_triangles(&t.child),
        Csg::Node { left, right, .. } => mesh_triangles(left) + mesh_triangles(right),
    }
}

/// A bounded primitive's mesh in its canonical space at `n` segments
/// around: what a single `shape` is drawn as, and each leaf of a tree on
/// the z-buffer CSG path (the half-space: a square of side 20, open).
pub fn canonical_mesh(primitive: Primitive, n: u32) -> Result<Mesh, mesh::MeshError> {
    let around = |profile: &[[f64; 2]]| {
        let p: Vec<DVec2> = profile.iter().map(|&[r, y]| DVec2::new(r, y)).collect();
        mesh::revolution(&p, n)
    };
    match primitive {
        Primitive::Sphere => mesh::sphere(1.0, n, (n / 2).max(2)),
        Primitive::Box => mesh::cuboid(DVec3::splat(2.0)),
        Primitive::Cylinder => around(&[[0.0, -1.0], [1.0, -1.0], [1.0, 1.0], [0.0, 1.0]]),
        Primitive::Cone => around(&[[0.0, -1.0], [1.0, -1.0], [0.0, 1.0]]),
        Primitive::Torus { major, minor } => mesh::torus(major, minor, n, (n / 2).max(3)),
        Primitive::HalfSpace => Ok(plane(10.0)),
    }
}

/// The canonical half-space's surface y = 0, facing +y, as a square.
fn plane(extent: f64) -> Mesh {
    let e = extent;
    let mut m = Mesh {
        positions: vec![
            DVec3::new(-e, 0.0, -e),
            DVec3::new(-e, 0.0, e),
            DVec3::new(e, 0.0, e),
            DVec3::new(e, 0.0, -e),
        ],
        normals: vec![DVec3::Y],
        ..Mesh::default()
    };
    for t in [[0, 1, 2], [0, 2, 3]] {
        m.triangles.push(mesh::MeshTriangle {
            positions: t,
            normals: [0; 3],
            material: 0,
        });
    }
    m
}

/// `m` moved by `matrix`: positions by it, normals by its inverse
/// transpose, and the winding turned where it mirrors.
pub fn place(mut m: Mesh, matrix: &DMat4) -> Mesh {
    let normal = DMat3::from_mat4(matrix.inverse()).transpose();
    for p in &mut m.positions {
        *p = matrix.transform_point3(*p);
    }
    for n in &mut m.normals {
        *n = (normal * *n).normalize_or_zero();
    }
    if matrix.determinant() < 0.0 {
        for t in &mut m.triangles {
            t.positions.swap(1, 2);
            t.normals.swap(1, 2);
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::super::parse;
    use crate::scene::source::Limits;
    use crate::scene::space::Tessellation;

    fn load(shape: &str) -> Result<crate::scene::space::Scene3D, String> {
        load_in(".", shape)
    }

    fn load_in(dir: &str, shape: &str) -> Result<crate::scene::space::Scene3D, String> {
        let text = format!(
            "width = 8\nheight = 8\n[camera]\ntype = \"look-at\"\nprojection = \"perspective\"\neye = [0, 0, 5]\n\
             center = [0, 0, 0]\nwindow = [-1, -1, 1, 1]\nnear = 1\nfar = 10\n\
             [[objects]]\nshape = {shape}\n"
        );
        let limits = Limits { max_dimension: 64 };
        parse(&text, "t.toml", std::path::Path::new(dir), &limits).map_err(|e| e.to_string())
    }

    #[test]
    fn primitives_are_tessellated_closed_and_outward() {
        for shape in [
            "{ type = \"sphere\", radius = 2 }",
            "{ type = \"ellipsoid\", radii = [1, 2, 3] }",
            "{ type = \"box\", size = [1, 2, 3] }",
            "{ type = \"cylinder\", radius = 0.5, height = 3 }",
            "{ type = \"cone\", radius = 1, height = 1 }",
            "{ type = \"torus\", major = 2, minor = 0.5 }",
            "{ type = \"sphere\", transforms = [{ reflect = [1, 0, 0] }] }",
        ] {
            let s = load(shape).unwrap();
            let mesh = &s.objects[0].mesh;
            assert!(mesh.is_closed(), "{shape}");
            assert!(mesh.signed_volume() > 0.0, "{shape}");
            assert!(matches!(
                s.objects[0].exact.as_ref().unwrap().tessellation,
                Tessellation::Segments(48)
            ));
        }
        // The cylinder's tessellated volume approaches pi r^2 h.
        let s = load("{ type = \"cylinder\", radius = 0.5, height = 3, segments = 512 }").unwrap();
        let v = s.objects[0].mesh.signed_volume();
        let exact = std::f64::consts::PI * 0.25 * 3.0;
        assert!((v - exact).abs() < 1e-3 * exact, "{v} vs {exact}");
    }

    #[test]
    fn bad_shapes_name_the_field() {
        for (shape, message) in [
            ("{ type = \"union\", left = { type = \"sphere\" } }", "objects[0].shape.right: missing `right`"),
            ("{ type = \"sphere\", radius = -1 }", "objects[0].shape.radius: -1 must be positive"),
            ("{ type = \"sphere\", size = [1, 1, 1] }", "objects[0].shape.size: does not apply to a sphere"),
            ("{ type = \"torus\", major = 1, minor = 2 }", "objects[0].shape.minor: must be smaller than `major`"),
            ("{ type = \"torus\", major = 1 }", "objects[0].shape.minor: missing `minor`"),
            ("{ type = \"box\", voxels = 8 }", "objects[0].shape.voxels: does not apply to a single primitive"),
            (
                "{ type = \"union\", segments = 2, left = { type = \"box\" }, right = { type = \"box\" } }",
                "objects[0].shape.segments: 2 is out of range (3..=4096)",
            ),
            (
                "{ type = \"union\", left = { type = \"box\", segments = 9 }, right = { type = \"box\" } }",
                "objects[0].shape.left.segments: does not apply to an inner shape",
            ),
            (
                "{ type = \"union\", left = { type = \"plane\" }, right = { type = \"box\" } }",
                "objects[0].shape: the solid is unbounded",
            ),
            (
                "{ type = \"union\", voxels = 1000, left = { type = \"box\" }, right = { type = \"box\" } }",
                "objects[0].shape.voxels: 1000 is out of range (4..=256)",
            ),
            (
                "{ type = \"box\", transforms = [{ scale = [1, 0, 1] }] }",
                "objects[0].shape.transforms: the composed transform is singular",
            ),
            ("{ type = \"ellipsoid\", radii = [1, nan, 1] }", "objects[0].shape.radii[1]"),
            ("{ type = \"cube\" }", "unknown variant `cube`"),
        ] {
            let e = load(shape).unwrap_err();
            assert!(e.contains(message), "{shape}: {e}");
            assert!(e.starts_with("t.toml"), "{e}");
            assert!(!e.contains('\n'), "{e}");
        }
        let deep = (0..20).fold("{ type = \"box\" }".to_string(), |inner, _| {
            format!("{{ type = \"union\", left = {inner}, right = {{ type = \"box\" }} }}")
        });
        let e = load(&deep).unwrap_err();
        assert!(e.contains("nest at most 16 deep"), "{e}");
        let e = load("{ type = \"box\" }\nmesh = { type = \"sphere\" }").unwrap_err();
        assert!(e.contains("not both"), "{e}");
    }

    #[test]
    fn closed_meshes_are_leaves() {
        let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");
        let s = load_in(
            assets,
            "{ type = \"difference\", voxels = 8, left = { type = \"mesh\", mesh = { type = \"obj\", path = \"cube.obj\" }, transforms = [{ scale = [2, 2, 2] }] }, \
             right = { type = \"mesh\", mesh = { type = \"sphere\", radius = 0.7, segments = 12, rings = 6 } } }",
        )
        .unwrap();
        let solid = &s.objects[0].exact.as_ref().unwrap().solid;
        assert!(solid.has_mesh());
        assert!(solid.contains(glam::DVec3::new(0.9, 0.9, 0.9)));
        assert!(!solid.contains(glam::DVec3::ZERO));
        assert!(s.objects[0].mesh.signed_volume() > 0.0);
        for (shape, message) in [
            (
                "{ type = \"union\", left = { type = \"mesh\", mesh = { type = \"obj\", path = \"hard-quad-down.obj\" } }, right = { type = \"box\" } }",
                "t.toml: objects[0].shape.left.mesh: hard-quad-down.obj: the mesh is open: the edge",
            ),
            (
                "{ type = \"union\", left = { type = \"box\" }, right = { type = \"mesh\", mesh = { type = \"obj\", path = \"no-such.obj\" } } }",
                "t.toml: objects[0].shape.right.mesh: ",
            ),
            (
                "{ type = \"union\", left = { type = \"box\" }, right = { type = \"mesh\" } }",
                "objects[0].shape.right.mesh: missing `mesh`",
            ),
            (
                "{ type = \"union\", left = { type = \"box\" }, right = { type = \"mesh\", radius = 1, mesh = { type = \"box\" } } }",
                "objects[0].shape.right.radius: does not apply to a mesh",
            ),
            (
                "{ type = \"union\", left = { type = \"box\", mesh = { type = \"box\" } }, right = { type = \"box\" } }",
                "objects[0].shape.left.mesh: does not apply to a primitive",
            ),
            (
                "{ type = \"mesh\", mesh = { type = \"box\" } }",
                "objects[0].shape.type: a mesh leaf belongs inside a CSG tree",
            ),
            (
                "{ type = \"union\", voxels = 256, left = { type = \"box\" }, right = { type = \"mesh\", mesh = { type = \"sphere\", segments = 100, rings = 50 } } }",
                "objects[0].shape.voxels: voxelising this tree's mesh leaves at 256 voxels",
            ),
            (
                "{ type = \"union\", left = { type = \"box\" }, right = { type = \"mesh\", mesh = { type = \"sphere\", segments = 400, rings = 200 } } }",
                "objects[0].shape.right.mesh: 159200 triangles; a mesh leaf has at most 100000",
            ),
        ] {
            let e = load_in(assets, shape).unwrap_err();
            assert!(e.contains(message), "{shape}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
        let e = load_in(assets, "{ type = \"union\", left = { type = \"box\" }, right = { type = \"mesh\", mesh = { type = \"obj\", path = \"no-such.obj\" } } }").unwrap_err();
        assert!(e.contains("no-such.obj"), "{e}");
    }

    #[test]
    fn a_plane_cut_by_a_bounded_solid_voxelises() {
        let s = load(
            "{ type = \"intersection\", voxels = 8, left = { type = \"plane\" }, right = { type = \"sphere\" } }",
        )
        .unwrap();
        let m = &s.objects[0].mesh;
        assert!(!m.triangles.is_empty());
        assert!(m.signed_volume() > 0.0);
    }
}
