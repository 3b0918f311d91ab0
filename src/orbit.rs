//! A resident scene seen from a moving camera: the frame loop of an engine
//! built on trazo (`examples/engine.rs` runs it; the tests call it).
//!
//! Design note: an engine uploads its meshes once and then changes only
//! small per-frame data. With the GPU geometry stage
//! ([`GeometryStage::Gpu`]) the meshes stay on the device while they are
//! unchanged; a camera move rewrites only the camera parameters, the
//! objects' camera-relative matrices and the camera-relative lights, which
//! [`UploadStats::per_frame`] counts apart from the scene data. Each
//! frame's GPU time is the sum of its timestamped passes (geometry stage
//! included, readback excluded).

use glam::{DMat3, DMat4, DVec3};
use image::RgbaImage;

use crate::geom::camera::{Camera, CameraSpec, LookAt, Projection, Viewer, Window};
use crate::geom::GeomError;
use crate::gpu::GpuError;
use crate::raster::geometry::GeometryStage;
use crate::raster::PassTime;
use crate::render::{Renderer, UploadStats, Variant};
use crate::scene::space::{Animation, Scene3D};

/// A look-at camera circling its centre about its up axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// The camera at frame 0.
    pub start: LookAt,
    /// Turn per frame, degrees (positive: counter-clockwise seen from above
    /// the up axis).
    pub degrees_per_frame: f64,
}

impl Orbit {
    /// The camera of `frame`: the eye turned about the axis through the
    /// centre along `up`, by `frame` steps (frame 0 is `start` exactly).
    pub fn look_at(&self, frame: usize) -> LookAt {
        if frame == 0 {
            return self.start;
        }
        let angle = (self.degrees_per_frame * frame as f64).to_radians();
        let axis = self.start.up.normalize();
        let turn = DMat3::from_axis_angle(axis, angle);
        LookAt {
            eye: self.start.center + turn * (self.start.eye - self.start.center),
            ..self.start
        }
    }

    /// The default scene's camera (`assets/default.toml`), turning 360° in
    /// `frames` frames.
    pub fn around_default_scene(frames: usize) -> Orbit {
        Orbit {
            start: LookAt {
                eye: DVec3::new(0.0, 2.2, 6.5),
                center: DVec3::new(0.0, 0.4, 0.0),
                up: DVec3::Y,
                window: Window {
                    umin: -0.8,
                    vmin: -0.6,
                    umax: 0.8,
                    vmax: 0.6,
                },
                near: 2.0,
                far: 20.0,
                projection: Projection::Perspective,
            },
            degrees_per_frame: 360.0 / frames.max(1) as f64,
        }
    }
}

/// One frame of the loop.
#[derive(Clone, Debug)]
pub struct OrbitFrame {
    pub image: RgbaImage,
    /// Timestamped GPU passes (the geometry stage's first), readback
    /// excluded from `gpu_ms`.
    pub passes: Vec<PassTime>,
    pub gpu_ms: f64,
    /// What this frame copied to the device.
    pub uploads: UploadStats,
    /// Triangles the geometry stage output.
    pub triangles: usize,
    /// Where the geometry stage ran.
    pub geometry: GeometryStage,
}

#[derive(Debug, thiserror::Error)]
pub enum OrbitError {
    #[error("orbit camera: {0}")]
    Camera(#[from] GeomError),
    #[error("{0}")]
    Gpu(#[from] GpuError),
}

/// Renders `frames` frames of `scene` with `strategy`, the camera moving
/// along `orbit`, the geometry stage on the GPU where the device has it
/// (else on the host, which re-uploads the screen triangles every frame);
/// the renderer's stage is set back afterwards. `scene.camera` is left at
/// the last frame's.
pub fn run(
    renderer: &mut Renderer,
    strategy: &str,
    scene: &mut Scene3D,
    orbit: &Orbit,
    frames: usize,
) -> Result<Vec<OrbitFrame>, OrbitError> {
    let before = renderer.geometry();
    if let Err(e) = renderer.set_geometry(GeometryStage::Gpu) {
        log::warn!("the GPU geometry stage is not available ({e}); the host stage runs");
    }
    let result = (|| {
        let mut out = Vec::with_capacity(frames);
        for frame in 0..frames {
            scene.camera = CameraSpec::LookAt(orbit.look_at(frame)).build()?;
            let start = renderer.uploads();
            let m = renderer.render_mesh(strategy, scene, Variant::Specialised)?;
            out.push(OrbitFrame {
                uploads: renderer.uploads().since(&start),
                gpu_ms: m.frame.total_ms,
                passes: m.frame.passes,
                image: m.frame.image,
                triangles: m.stats.output,
                geometry: m.geometry,
            });
        }
        Ok(out)
    })();
    renderer.set_geometry(before)?;
    result
}

/// The camera of frame `frame` of a scene's `[animation] orbit`: `camera`
/// turned about the axis through `a.center` by `frame` times
/// `a.degrees_per_frame`, whatever kind of camera it is (the view is
/// composed with the inverse turn; the projection is unchanged). Frame 0
/// is `camera` exactly.
pub fn turned(camera: &Camera, a: &Animation, frame: usize) -> Camera {
    if frame == 0 {
        return *camera;
    }
    let angle = (a.degrees_per_frame * frame as f64).to_radians();
    let turn = DMat3::from_axis_angle(a.axis, angle);
    let turn4 = DMat4::from_mat3(turn);
    let origin = a.center + turn * (camera.origin - a.center);
    let rotation = camera.rotation * turn4.transpose();
    let viewer = |v: Viewer, relative: bool| match v {
        Viewer::Point(p) if relative => Viewer::Point(turn * p),
        Viewer::Point(p) => Viewer::Point(a.center + turn * (p - a.center)),
        Viewer::Direction(d) => Viewer::Direction(turn * d),
    };
    Camera {
        view: rotation * DMat4::from_translation(-origin),
        projection: camera.projection,
        viewer: viewer(camera.viewer, false),
        origin,
        rotation,
        relative_viewer: viewer(camera.relative_viewer, true),
    }
}
