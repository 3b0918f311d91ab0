//! What each shadowing light sees: one camera per map face, in f64.
//!
//! A directional light gets an orthographic view fitted to the box of
//! every object (casters and receivers alike; fitting to the whole scene
//! rather than to what the camera sees keeps the map independent of the
//! camera, so it stays cached while the camera moves). A spot light whose
//! cone fits in 60° gets one perspective view covering the cone; a wider
//! spot and a point light get a cube of six 90° views (+X, -X, +Y, -Y, +Z,
//! -Z), picked per point by the major axis of its offset from the light,
//! as `shadow.glsl` does. Every view renders square maps with square
//! texels, so a texel's footprint at distance d along the view axis is
//! `texel0 + texel1 * d`.

use glam::{DMat4, DVec3, DVec4};

use crate::geom::camera::{Camera, CameraSpec, LookAt, Projection, Window};
use crate::scene::space::{Culling, Light, LightKind, Scene3D, ShadingModel, Shadow, Viewport};

/// Widest spot cutoff one perspective map covers; wider spots use a cube.
pub const MAX_SPOT_DEGREES: f64 = 60.0;

/// One map of one light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    pub camera: Camera,
    /// Texels per side.
    pub size: u32,
    /// Unit view axis (from the eye toward what it sees).
    pub axis: DVec3,
    pub eye: DVec3,
    /// A texel's footprint at distance d along `axis`: texel0 + texel1 d.
    pub texel0: f64,
    pub texel1: f64,
}

/// World-space box of points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub lo: DVec3,
    pub hi: DVec3,
}

impl Bounds {
    pub fn empty() -> Bounds {
        Bounds {
            lo: DVec3::splat(f64::INFINITY),
            hi: DVec3::splat(f64::NEG_INFINITY),
        }
    }

    pub fn add(&mut self, p: DVec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    pub fn union(&self, o: &Bounds) -> Bounds {
        Bounds {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.lo.cmpgt(self.hi).any()
    }

    pub fn corners(&self) -> [DVec3; 8] {
        let (a, b) = (self.lo, self.hi);
        [
            DVec3::new(a.x, a.y, a.z),
            DVec3::new(b.x, a.y, a.z),
            DVec3::new(a.x, b.y, a.z),
            DVec3::new(b.x, b.y, a.z),
            DVec3::new(a.x, a.y, b.z),
            DVec3::new(b.x, a.y, b.z),
            DVec3::new(a.x, b.y, b.z),
            DVec3::new(b.x, b.y, b.z),
        ]
    }
}

/// The world box of each object.
pub fn object_bounds(scene: &Scene3D) -> Vec<Bounds> {
    scene
        .objects
        .iter()
        .map(|o| {
            let mut b = Bounds::empty();
            for p in &o.mesh.positions {
                b.add(o.transform.transform_point3(*p));
            }
            b
        })
        .collect()
}

/// An up vector not parallel to `axis`.
fn up_for(axis: DVec3) -> DVec3 {
    if axis.y.abs() > 0.9 {
        DVec3::Z
    } else {
        DVec3::Y
    }
}

/// The faces of `light`'s maps for a scene whose objects span `all` (none
/// when the light casts no shadows, or nothing is there to see).
pub fn faces(light: &Light, all: &Bounds) -> Vec<Face> {
    let Some(shadow) = light.shadow else {
        return Vec::new();
    };
    if all.is_empty() {
        return Vec::new();
    }
    let n = shadow.map;
    let centre = (all.lo + all.hi) * 0.5;
    let radius = ((all.hi - all.lo).length() * 0.5).max(1e-6);
    match light.kind {
        LightKind::Directional { direction } => directional(direction, centre, radius, all, n)
            .into_iter()
            .collect(),
        LightKind::Spot {
            position,
            direction,
            cutoff_degrees,
            ..
        } if cutoff_degrees <= MAX_SPOT_DEGREES => {
            let far = reach(position, all);
            perspective(position, direction, cutoff_degrees * 1.02, far, n)
                .into_iter()
                .collect()
        }
        LightKind::Point { position } | LightKind::Spot { position, .. } => {
            let far = reach(position, all);
            [
                DVec3::X,
                -DVec3::X,
                DVec3::Y,
                -DVec3::Y,
                DVec3::Z,
                -DVec3::Z,
            ]
            .iter()
            .filter_map(|&axis| perspective(position, axis, 45.0, far, n))
            .collect()
        }
    }
}

/// How far from `eye` the scene reaches, a little grown.
fn reach(eye: DVec3, all: &Bounds) -> f64 {
    let d = all
        .corners()
        .iter()
        .map(|c| (*c - eye).length())
        .fold(0.0, f64::max);
    d * 1.01 + 1e-6
}

fn directional(direction: DVec3, centre: DVec3, radius: f64, all: &Bounds, n: u32) -> Option<Face> {
    let eye = centre - direction * (2.0 * radius + 1.0);
    let up = up_for(direction);
    // Fit the window and depth range to the box's corners in the view's
    // own axes.
    let probe = LookAt {
        eye,
        center: centre,
        up,
        window: Window {
            umin: -1.0,
            vmin: -1.0,
            umax: 1.0,
            vmax: 1.0,
        },
        near: 0.0,
        far: 1.0,
        projection: Projection::Parallel,
    };
    let view = CameraSpec::LookAt(probe).build().ok()?.view;
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for c in all.corners() {
        let p = view.transform_point3(c);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let half = (0.5 * (hi.x - lo.x)).max(0.5 * (hi.y - lo.y)) * 1.02 + 1e-6;
    let (cu, cv) = (0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y));
    let pad = (hi.z - lo.z) * 0.01 + 1e-6;
    let spec = LookAt {
        window: Window {
            umin: cu - half,
            vmin: cv - half,
            umax: cu + half,
            vmax: cv + half,
        },
        // The view looks down -n: distances are -n.
        near: -hi.z - pad,
        far: -lo.z + pad,
        ..probe
    };
    let camera = CameraSpec::LookAt(spec).build().ok()?;
    Some(Face {
        camera,
        size: n,
        axis: direction,
        eye,
        texel0: 2.0 * half / f64::from(n),
        texel1: 0.0,
    })
}

fn perspective(eye: DVec3, axis: DVec3, half_degrees: f64, far: f64, n: u32) -> Option<Face> {
    let near = far * 1e-3;
    let half = near * half_degrees.to_radians().tan();
    let spec = LookAt {
        eye,
        center: eye + axis,
        up: up_for(axis),
        window: Window {
            umin: -half,
            vmin: -half,
            umax: half,
            vmax: half,
        },
        near,
        far,
        projection: Projection::Perspective,
    };
    let camera = CameraSpec::LookAt(spec).build().ok()?;
    Some(Face {
        camera,
        size: n,
        axis,
        eye,
        texel0: 0.0,
        texel1: 2.0 * half / near / f64::from(n),
    })
}

impl Face {
    /// World -> homogeneous map position: (x w, y w, z, w) with x, y in
    /// texels (y down, as the framebuffer) and z the reversed-Z depth.
    pub fn map_from_world(&self) -> DMat4 {
        let h = f64::from(self.size) * 0.5;
        let s = DMat4::from_cols(
            DVec4::new(h, 0.0, 0.0, 0.0),
            DVec4::new(0.0, -h, 0.0, 0.0),
            DVec4::new(0.0, 0.0, 1.0, 0.0),
            DVec4::new(h, h, 0.0, 1.0),
        );
        s * self.camera.clip_from_world()
    }

    /// The map position (texels) and distance of world point `p`, or
    /// None behind the eye.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64, f64)> {
        let q = self.map_from_world() * p.extend(1.0);
        (q.w > 0.0).then(|| (q.x / q.w, q.y / q.w, self.distance(p)))
    }

    /// The world point at map position (x, y) (texels) and reversed-Z
    /// depth z.
    pub fn unproject(&self, x: f64, y: f64, z: f64) -> DVec3 {
        let h = f64::from(self.size) * 0.5;
        let ndc = DVec4::new(x / h - 1.0, 1.0 - y / h, z, 1.0);
        let p = self.camera.clip_from_world().inverse() * ndc;
        p.truncate() / p.w
    }

    /// The texel footprint at distance `d` (see [`Face::distance`]).
    pub fn footprint(&self, d: f64) -> f64 {
        self.texel0 + self.texel1 * d
    }

    /// Whether the view is a perspective one (spot and point lights).
    pub fn perspective(&self) -> bool {
        self.texel1 > 0.0
    }

    /// The distance a map holds for world point `p`: from the light along
    /// the ray for perspective views (so a plane's distance changes across
    /// a texel by at most the footprint times tan of the angle between its
    /// normal and the ray, at any angle to the view's axis), along the
    /// axis for parallel ones (where the ray is the axis).
    pub fn distance(&self, p: DVec3) -> f64 {
        if self.perspective() {
            (p - self.eye).length()
        } else {
            self.axis.dot(p - self.eye)
        }
    }

    /// Whether box `b` may show in this view (conservative: it is outside
    /// only when all its corners are outside one clip plane).
    pub fn sees(&self, b: &Bounds) -> bool {
        if b.is_empty() {
            return false;
        }
        let m = self.camera.clip_from_world();
        let q: Vec<DVec4> = b.corners().iter().map(|c| m * c.extend(1.0)).collect();
        let planes: [fn(&DVec4) -> f64; 6] = [
            |p| p.w - p.x,
            |p| p.w + p.x,
            |p| p.w - p.y,
            |p| p.w + p.y,
            |p| p.z,
            |p| p.w - p.z,
        ];
        planes.iter().all(|f| q.iter().any(|p| f(p) >= 0.0))
    }

    /// The scene the light sees through this face: the same objects, seen
    /// by the face's camera into a `size` x `size` map, unlit (only the
    /// visible triangle of every texel is wanted), both sides drawn.
    pub fn scene(&self, scene: &Scene3D) -> Scene3D {
        let n = self.size;
        Scene3D {
            width: n,
            height: n,
            background: [0, 0, 0, 0],
            camera: self.camera,
            viewport: Viewport {
                x: 0.0,
                y: 0.0,
                width: f64::from(n),
                height: f64::from(n),
            },
            shading: ShadingModel::Phong,
            culling: Culling::None,
            wireframe: None,
            ambient: DVec3::ZERO,
            lights: Vec::new(),
            animation: None,
            ..scene.clone()
        }
    }
}

/// Every face of every light, by light (empty for lights without shadows).
pub fn all_faces(scene: &Scene3D) -> Vec<Vec<Face>> {
    let bounds = object_bounds(scene);
    let all = bounds.iter().fold(Bounds::empty(), |a, b| a.union(b));
    scene.lights.iter().map(|l| faces(l, &all)).collect()
}

/// The shadow settings of light `i` (None without shadows).
pub fn shadow_of(scene: &Scene3D, i: usize) -> Option<Shadow> {
    scene.lights.get(i).and_then(|l| l.shadow)
}
