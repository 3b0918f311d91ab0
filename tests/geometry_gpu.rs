//! The GPU geometry stage against the CPU stage, bit for bit: the vertex
//! soup, the depth planes and their terms, the stats and the order, on
//! every example 3D scene and on random meshes that clip against all six
//! planes, cross the eye plane, cull either way, mirror, degenerate and
//! shade flat, Gouraud and Phong. Also the f32 knob's report.

mod common;

use std::path::Path;

use common::{assert_same, gpu};
use glam::{DMat4, DVec3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::geom::camera::{CameraSpec, LookAt, Projection, Window};
use trazo::geom::clip::plane_distances;
use trazo::geom::stage;
use trazo::gpu::commands::{Submitter, Timer};
use trazo::gpu::shader::ShaderCompiler;
use trazo::gpu::Gpu;
use trazo::raster::geometry::{
    run_and_read, snap_moves, GeometryStage, GpuGeometry, GpuGeometryOutput, Precision,
};
use trazo::raster::mesh::{vertices, GpuVertex};
use trazo::render::Variant;
use trazo::scene::file::Limits;
use trazo::scene::file3d;
use trazo::scene::mesh::{Mesh, MeshTriangle};
use trazo::scene::space::{
    Culling, Material, Object, Scene3D, ShadingModel, SpecularForm, Viewport,
};

const LIMITS: Limits = Limits {
    max_dimension: 4096,
};

/// The pipelines and submission state of one test.
struct Stage<'a> {
    gpu: &'a Gpu,
    submitter: Submitter,
    timer: Timer,
    geometry: GpuGeometry,
}

impl<'a> Stage<'a> {
    fn new(gpu: &'a Gpu, precision: Precision) -> Stage<'a> {
        let mut compiler = ShaderCompiler::new().unwrap();
        Stage {
            gpu,
            submitter: Submitter::new(gpu).unwrap(),
            timer: Timer::new(gpu, 8).unwrap(),
            geometry: GpuGeometry::new(gpu, &mut compiler, precision).unwrap(),
        }
    }

    fn run(&mut self, scene: &Scene3D) -> GpuGeometryOutput {
        run_and_read(
            self.gpu,
            &self.geometry,
            &mut self.submitter,
            &mut self.timer,
            scene,
        )
        .unwrap_or_else(|e| panic!("GPU geometry stage: {e}"))
        .0
    }

    fn destroy(self) {
        self.geometry.destroy(self.gpu);
        self.timer.destroy(self.gpu);
        self.submitter.destroy(self.gpu);
    }
}

fn bits(v: &GpuVertex) -> [u32; 16] {
    bytemuck::cast(*v)
}

/// Asserts the GPU output is the CPU stage's, bit for bit, in order.
fn assert_same_as_cpu(name: &str, scene: &Scene3D, out: &GpuGeometryOutput) -> stage::Geometry {
    let cpu = stage::run(scene);
    assert_eq!(out.stats(), cpu.stats, "{name}: stats");
    assert_eq!(
        out.header.total as usize,
        cpu.triangles.len(),
        "{name}: total"
    );
    assert_eq!(
        out.header.draw,
        [3 * out.header.total, 1, 0, 0],
        "{name}: draw"
    );
    assert_eq!(out.header.stats[7], 0, "{name}: error bits");
    let soup = vertices(&cpu.triangles);
    assert_eq!(out.vertices.len(), soup.len(), "{name}: vertex count");
    for (t, tri) in cpu.triangles.iter().enumerate() {
        for k in 0..3 {
            let (g, c) = (&out.vertices[3 * t + k], &soup[3 * t + k]);
            assert!(
                bits(g) == bits(c),
                "{name}: triangle {t} vertex {k}:\n  gpu {g:?}\n  cpu {c:?}"
            );
        }
        let p = tri.plane;
        let plane = [p.dzdx, p.dzdy, p.a0, 0.0].map(f32::to_bits);
        let terms = [p.dzdx_terms, p.dzdy_terms].map(f32::to_bits);
        assert_eq!(
            out.planes[t].map(f32::to_bits),
            plane,
            "{name}: triangle {t} plane"
        );
        assert_eq!(
            out.plane_terms[t].map(f32::to_bits),
            terms,
            "{name}: triangle {t} plane terms"
        );
    }
    cpu
}

fn assets() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// Every 3D example in assets/.
fn examples() -> Vec<(String, Scene3D)> {
    let mut names: Vec<_> = std::fs::read_dir(assets())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    let mut out = Vec::new();
    for path in names {
        let text = std::fs::read_to_string(&path).unwrap();
        if file3d::is_3d(&text) {
            let mut scene = file3d::load(&path, &LIMITS).unwrap_or_else(|e| panic!("{e}"));
            // The GPU stage carries no texture coordinates (a textured scene
            // is refused there): its geometry is compared untextured.
            for m in &mut scene.materials {
                m.texture = None;
            }
            // Mirrors and refraction: every rasterizer refuses them
            // (tests/trace.rs).
            if trazo::ray::trace::raster_refusal(&scene).is_some() {
                continue;
            }
            out.push((
                path.file_stem().unwrap().to_string_lossy().into_owned(),
                scene,
            ));
        }
    }
    assert!(
        out.len() >= 6,
        "expected the 3D examples, found {}",
        out.len()
    );
    out
}

#[test]
fn examples_match_the_cpu_stage_bit_for_bit() {
    let mut g = gpu();
    let mut stage = Stage::new(g.inner().gpu(), Precision::F64);
    for (name, scene) in examples() {
        for culling in [Culling::None, Culling::Camera, Culling::Screen] {
            for shading in [
                ShadingModel::Flat,
                ShadingModel::Gouraud,
                ShadingModel::Phong,
            ] {
                let scene = Scene3D {
                    culling,
                    shading,
                    ..scene.clone()
                };
                let out = stage.run(&scene);
                let label = format!("{name} {culling:?} {shading:?}");
                let cpu = assert_same_as_cpu(&label, &scene, &out);
                assert!(cpu.stats.output > 0, "{label}: draws nothing");
            }
        }
    }
    stage.destroy();
}

fn r3(rng: &mut Pcg64, s: f64) -> DVec3 {
    DVec3::new(
        rng.random_range(-s..s),
        rng.random_range(-s..s),
        rng.random_range(-s..s),
    )
}

/// A random mesh around the origin: big triangles that cross the view
/// volume's planes (and the eye's plane), small ones that may vanish on
/// the pixel grid, degenerate ones, and normals that are random, zero or
/// missing (an index past the normals).
fn random_mesh(rng: &mut Pcg64, triangles: usize) -> Mesh {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut tris = Vec::new();
    for _ in 0..triangles {
        let base = positions.len() as u32;
        let kind = rng.random_range(0..10);
        let centre = r3(rng, 6.0);
        let size = match kind {
            0..=3 => 12.0, // crosses planes, often the eye's
            4..=7 => 1.0,
            _ => 0.004, // may vanish
        };
        let a = centre + r3(rng, size);
        let b = centre + r3(rng, size);
        let c = match kind {
            9 => a + (b - a) * 0.25, // collinear: degenerate
            _ => centre + r3(rng, size),
        };
        positions.extend([a, b, c]);
        let p = if kind == 8 {
            [base, base, base + 1] // duplicate vertex: degenerate
        } else {
            [base, base + 1, base + 2]
        };
        let nbase = normals.len() as u32;
        for _ in 0..3 {
            normals.push(if rng.random_bool(0.1) {
                DVec3::ZERO
            } else {
                r3(rng, 1.0)
            });
        }
        let mut n = [nbase, nbase + 1, nbase + 2];
        if rng.random_bool(0.05) {
            n[1] = u32::MAX; // missing: the face normal
        }
        tris.push(MeshTriangle {
            positions: p,
            normals: n,
            material: rng.random_range(0..3),
        });
    }
    Mesh {
        positions,
        normals,
        triangles: tris,
        uvs: Vec::new(),
    }
}

fn random_scene(rng: &mut Pcg64, culling: Culling, shading: ShadingModel) -> Scene3D {
    let projection = if rng.random_bool(0.7) {
        Projection::Perspective
    } else {
        Projection::Parallel
    };
    let half = if projection == Projection::Perspective {
        rng.random_range(0.3..1.0)
    } else {
        rng.random_range(3.0..8.0)
    };
    let camera = CameraSpec::LookAt(LookAt {
        eye: DVec3::new(0.0, 0.0, 9.0) + r3(rng, 2.0),
        center: r3(rng, 1.0),
        up: DVec3::Y + r3(rng, 0.3),
        window: Window {
            umin: -half,
            vmin: -half * 0.75,
            umax: half * rng.random_range(0.8..1.2),
            vmax: half * 0.75,
        },
        near: rng.random_range(0.5..2.0),
        far: rng.random_range(10.0..20.0),
        projection,
    })
    .build()
    .unwrap();
    let (width, height) = (160, 120);
    let mut objects = Vec::new();
    for k in 0..3 {
        // A mirrored object, a scaled and rotated one, and one far from the
        // world origin (the camera-relative matrices keep it small).
        let transform = match k {
            0 => DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0)),
            1 => {
                DMat4::from_axis_angle(r3(rng, 1.0).normalize(), rng.random_range(0.0..6.0))
                    * DMat4::from_scale(DVec3::new(1.5, 0.7, 1.1))
            }
            _ => DMat4::from_translation(DVec3::new(0.3, -0.2, 0.1)),
        };
        objects.push(Object {
            name: format!("random {k}"),
            mesh: random_mesh(rng, 300),
            transform,
            materials: vec![1, 2],
            material: 0,
            exact: None,
        });
    }
    let material = Material {
        ka: DVec3::splat(0.1),
        kd: DVec3::splat(0.7),
        ks: DVec3::splat(0.2),
        ns: 10.0,
        transmission: None,
        texture: None,
        kr: 0.0,
        refraction: None,
    };
    Scene3D {
        width,
        height,
        background: [0, 0, 0, 255],
        camera,
        viewport: Viewport {
            x: rng.random_range(-10.0..10.0),
            y: rng.random_range(-10.0..10.0),
            width: f64::from(width) + rng.random_range(-20.0..20.0),
            height: f64::from(height) + rng.random_range(-20.0..20.0),
        },
        shading,
        specular: SpecularForm::Blinn,
        culling,
        wireframe: None,
        ambient: DVec3::splat(0.2),
        lights: Vec::new(),
        materials: vec![material.clone(), material.clone(), material],
        objects,
        transparency_layers: 8,
        textures: Vec::new(),
        animation: None,
        ray_depth: 0,
    }
}

/// Per clip plane (w+x, w-x, w+y, w-y, z, w-z, then w itself): how many
/// mesh triangles have vertices on both sides of it.
fn crossings(scene: &Scene3D) -> [usize; 7] {
    let clip = scene.camera.clip_from_relative();
    let mut out = [0; 7];
    for object in &scene.objects {
        let m = scene.camera.relative_from(&object.transform);
        for t in &object.mesh.triangles {
            let d = t.positions.map(|i| {
                let c = clip
                    * m.transform_point3(object.mesh.positions[i as usize])
                        .extend(1.0);
                let mut d = plane_distances(c);
                d[6] = c.w;
                d
            });
            for (k, n) in out.iter_mut().enumerate() {
                let below = d.iter().any(|d| d[k] < 0.0);
                let above = d.iter().any(|d| d[k] > 0.0);
                *n += usize::from(below && above);
            }
        }
    }
    out
}

#[test]
fn random_meshes_match_the_cpu_stage_bit_for_bit() {
    let mut g = gpu();
    let mut stage = Stage::new(g.inner().gpu(), Precision::F64);
    let mut rng = Pcg64::seed_from_u64(0x6765_6f6d);
    let mut total = stage::GeometryStats::default();
    let mut planes_crossed = [0usize; 7];
    for round in 0..12 {
        let culling = [Culling::None, Culling::Camera, Culling::Screen][round % 3];
        let shading = [
            ShadingModel::Flat,
            ShadingModel::Gouraud,
            ShadingModel::Phong,
        ][round / 3 % 3];
        let scene = random_scene(&mut rng, culling, shading);
        let out = stage.run(&scene);
        let cpu = assert_same_as_cpu(&format!("random {round}"), &scene, &out);
        let s = cpu.stats;
        total.degenerate += s.degenerate;
        total.culled += s.culled;
        total.outside += s.outside;
        total.clipped += s.clipped;
        total.vanished += s.vanished;
        total.output += s.output;
        for (k, n) in crossings(&scene).iter().enumerate() {
            planes_crossed[k] += n;
        }
    }
    stage.destroy();
    // The random scenes exercise every branch of the stage.
    assert!(total.degenerate > 0, "{total:?}");
    assert!(total.culled > 0, "{total:?}");
    assert!(total.outside > 0, "{total:?}");
    assert!(total.clipped > 100, "{total:?}");
    assert!(total.vanished > 0, "{total:?}");
    assert!(total.output > 1000, "{total:?}");
    // Every view-volume plane is crossed, w = 0 (the eye's plane) too.
    assert!(
        planes_crossed[..6].iter().all(|&n| n > 10),
        "{planes_crossed:?}"
    );
    assert!(planes_crossed[6] > 10, "{planes_crossed:?}");
    eprintln!("random meshes: {total:?}; triangles crossing each clip plane {planes_crossed:?}");
}

#[test]
fn the_f32_knob_reports_how_far_snapped_vertices_move() {
    let mut g = gpu();
    let device = g.inner().gpu();
    let mut exact = Stage::new(device, Precision::F64);
    let mut knob = Stage::new(device, Precision::F32);
    let mut rng = Pcg64::seed_from_u64(32);
    let mut scenes = examples();
    for k in 0..3 {
        let culling = [Culling::None, Culling::Camera, Culling::Screen][k];
        scenes.push((
            format!("random {k}"),
            random_scene(&mut rng, culling, ShadingModel::Phong),
        ));
    }
    let mut moved = 0;
    for (name, scene) in &scenes {
        let reference = exact.run(scene);
        let other = knob.run(scene);
        // Against itself nothing moves.
        let same = snap_moves(&reference, &reference);
        assert_eq!(
            (same.moved, same.max_move, same.changed_triangles),
            (0, 0, 0)
        );
        assert_eq!(same.vertices, reference.vertices.len());
        let r = snap_moves(&reference, &other);
        // The report accounts for every input triangle, and for every vertex
        // of the triangles whose counts agree.
        let input = reference.counts.len();
        assert_eq!(r.compared_triangles + r.changed_triangles, input, "{name}");
        let agreeing: usize = reference
            .counts
            .iter()
            .zip(&other.counts)
            .filter(|(a, b)| a == b)
            .map(|(&a, _)| 3 * a as usize)
            .sum();
        assert_eq!(r.vertices, agreeing, "{name}");
        assert!(
            r.moved <= r.vertices && (r.moved == 0) == (r.max_move == 0),
            "{name}: {r:?}"
        );
        eprintln!(
            "f32 knob, {name}: {} of {} snapped vertices moved, at most {} / 256 px; {} of {input} triangles changed their output count",
            r.moved, r.vertices, r.max_move, r.changed_triangles
        );
        moved += r.moved;
    }
    // f32 is not f64: some vertex somewhere lands on another grid point.
    assert!(moved > 0);
    exact.destroy();
    knob.destroy();
}

#[test]
fn the_pipeline_draws_the_gpu_stage_output_as_the_cpu_stage_render() {
    let mut g = gpu();
    let mut scenes = examples();
    let mut rng = Pcg64::seed_from_u64(8);
    scenes.push((
        "random".into(),
        random_scene(&mut rng, Culling::None, ShadingModel::Gouraud),
    ));
    for (name, scene) in scenes {
        if scene.wireframe.is_some() {
            continue;
        }
        g.inner().set_geometry(GeometryStage::Cpu).unwrap();
        let cpu = g.render_mesh("graphics", &scene, Variant::Specialised);
        g.inner().set_geometry(GeometryStage::Gpu).unwrap();
        let on_device = g.render_mesh("graphics", &scene, Variant::Specialised);
        g.inner().set_geometry(GeometryStage::Cpu).unwrap();
        assert_eq!(cpu.geometry, GeometryStage::Cpu);
        if on_device.effects.transparency() {
            // The GPU stage does not partition transparent triangles, so
            // such a scene takes the host stage (docs/transparency.md).
            assert_eq!(on_device.geometry, GeometryStage::Cpu, "{name}");
            assert_same(
                &format!("geometry-gpu-{name}"),
                ("cpu-stage", &cpu.frame.image),
                ("gpu-stage setting", &on_device.frame.image),
            );
            continue;
        }
        assert_eq!(on_device.geometry, GeometryStage::Gpu, "{name}");
        assert!(
            on_device
                .frame
                .passes
                .iter()
                .any(|p| p.pass == "geometry emit"),
            "{name}: {:?}",
            on_device.frame.passes
        );
        assert_eq!(on_device.stats, cpu.stats, "{name}: stats");
        assert_same(
            &format!("geometry-gpu-{name}"),
            ("cpu-stage", &cpu.frame.image),
            ("gpu-stage", &on_device.frame.image),
        );
        // The same triangle is visible at every pixel: the soup's order is
        // the CPU stage's.
        assert!(cpu.visible.is_some());
        assert!(
            on_device.visible == cpu.visible,
            "{name}: visible triangles differ"
        );
    }
}

#[test]
fn output_past_the_first_capacity_grows_the_buffers() {
    // One input triangle far larger than the view volume: clipped to a
    // polygon of many vertices, it leaves as several fan triangles, more
    // than the first capacity (one per input triangle) holds.
    let mut g = gpu();
    let mut stage = Stage::new(g.inner().gpu(), Precision::F64);
    let mut rng = Pcg64::seed_from_u64(5);
    let mut scene = random_scene(&mut rng, Culling::None, ShadingModel::Phong);
    let mesh = Mesh {
        positions: vec![
            DVec3::new(-300.0, -200.0, 3.0),
            DVec3::new(400.0, -150.0, -2.0),
            DVec3::new(-50.0, 350.0, 1.0),
        ],
        normals: Vec::new(),
        triangles: vec![MeshTriangle {
            positions: [0, 1, 2],
            normals: [0, 1, 2],
            material: 0,
        }],
        uvs: Vec::new(),
    };
    scene.objects.truncate(1);
    scene.objects[0].mesh = mesh;
    scene.objects[0].transform = DMat4::IDENTITY;
    let out = stage.run(&scene);
    assert!(out.header.total > 1, "{:?}", out.header);
    assert_same_as_cpu("one big triangle", &scene, &out);
    stage.destroy();
}
