//! Generated workloads for the strategy sweep: `count` triangles of one
//! screen area each, in 2D (random equilateral triangles) and in 3D (flat
//! grids facing a parallel camera, one world unit per pixel, stacked in
//! layers when one layer cannot hold them all), so time per triangle can
//! be read against triangle area.

use glam::{DMat4, DVec3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use crate::scene::mesh::{Mesh, MeshTriangle};
use crate::scene::source::{Limits, SceneError};
use crate::scene::space::Scene3D;
use crate::scene::{file3d, snap, FillRule, Polygon, Scene2D, Shape};

/// A colour per index, never the black background.
fn color(i: usize) -> [u8; 3] {
    let c = (i as u32).wrapping_mul(2_654_435_761);
    [(c >> 24) as u8 | 0x20, (c >> 16) as u8, (c >> 8) as u8]
}

/// `count` equilateral triangles of `area` px² each, centred uniformly on a
/// `width` x `height` target with random rotations, snapped to the grid.
pub fn flat_triangles(count: usize, area: f64, width: u32, height: u32, seed: u64) -> Scene2D {
    let mut rng = Pcg64::seed_from_u64(seed);
    // area = sqrt(3)/4 side^2; the circumradius is side / sqrt(3).
    let radius = (4.0 * area / 3f64.sqrt()).sqrt() / 3f64.sqrt();
    let shapes = (0..count)
        .map(|i| {
            let cx = rng.random_range(0.0..f64::from(width));
            let cy = rng.random_range(0.0..f64::from(height));
            let turn = rng.random_range(0.0..std::f64::consts::TAU);
            let points = (0..3)
                .map(|k| {
                    let a = turn + f64::from(k) * std::f64::consts::TAU / 3.0;
                    [snap(cx + radius * a.cos()), snap(cy + radius * a.sin())]
                })
                .collect();
            Shape::Polygon(Polygon {
                points,
                rule: FillRule::NonZero,
                color: color(i),
            })
        })
        .collect();
    Scene2D {
        width,
        height,
        background: [0, 0, 0],
        shapes,
        clip: None,
    }
}

/// `count` triangles of `area` px² each: square cells split in two, laid
/// out in grids facing a parallel camera (one world unit per pixel), as
/// many layers deep as needed, lit by one directional light with Gouraud
/// shading and no culling.
pub fn grid_mesh(count: usize, area: f64, width: u32, height: u32) -> Result<Scene3D, SceneError> {
    let (w, h) = (f64::from(width), f64::from(height));
    let text = format!(
        "width = {width}\nheight = {height}\nshading = \"gouraud\"\nculling = \"none\"\n\
         [camera]\ntype = \"look-at\"\nprojection = \"parallel\"\neye = [0.0, 0.0, 10.0]\n\
         center = [0.0, 0.0, 0.0]\nwindow = [{}, {}, {}, {}]\nnear = 1.0\nfar = 1000.0\n\
         [[lights]]\ntype = \"directional\"\ndirection = [0.2, -0.3, -1.0]\nintensity = [1.0, 1.0, 1.0]\n\
         [[objects]]\nmesh = {{ type = \"box\" }}\n",
        -w / 2.0,
        -h / 2.0,
        w / 2.0,
        h / 2.0
    );
    let limits = Limits {
        max_dimension: width.max(height),
    };
    let mut scene = file3d::parse(&text, "sweep grid", std::path::Path::new("."), &limits)?;
    let cell = (2.0 * area).sqrt();
    let across = ((w / cell).floor() as usize).max(1);
    let down = ((h / cell).floor() as usize).max(1);
    let cells = count.div_ceil(2);
    let layers = cells.div_ceil(across * down);
    let per_layer = cells.div_ceil(layers);
    let across = across.min(per_layer);
    let down = per_layer.div_ceil(across);
    let mut mesh = Mesh {
        positions: Vec::new(),
        normals: vec![DVec3::Z],
        triangles: Vec::with_capacity(count),
        uvs: Vec::new(),
    };
    'layers: for layer in 0..layers {
        // Farther layers first; each is nudged so edges do not line up.
        let z = -((layers - layer) as f64) * 0.25;
        let nudge = layer as f64 * 0.37 % cell.max(1.0);
        let x0 = -(across as f64 * cell) / 2.0 + nudge;
        let y0 = -(down as f64 * cell) / 2.0 + nudge;
        for j in 0..down {
            for i in 0..across {
                if mesh.triangles.len() >= count {
                    break 'layers;
                }
                let base = mesh.positions.len() as u32;
                let (x, y) = (x0 + i as f64 * cell, y0 + j as f64 * cell);
                for (dx, dy) in [(0.0, 0.0), (cell, 0.0), (cell, cell), (0.0, cell)] {
                    mesh.positions.push(DVec3::new(x + dx, y + dy, z));
                }
                for tri in [[0, 1, 2], [0, 2, 3]] {
                    if mesh.triangles.len() < count {
                        mesh.triangles.push(MeshTriangle {
                            positions: tri.map(|k| base + k),
                            normals: [0; 3],
                            material: 0,
                        });
                    }
                }
            }
        }
    }
    let object = &mut scene.objects[0];
    object.mesh = mesh;
    object.transform = DMat4::IDENTITY;
    Ok(scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_triangles_have_the_asked_area() {
        let s = flat_triangles(50, 128.0, 256, 256, 1);
        assert_eq!(s.shapes.len(), 50);
        for shape in &s.shapes {
            let Shape::Polygon(p) = shape else {
                panic!("triangles only")
            };
            let [a, b, c] = [p.points[0], p.points[1], p.points[2]].map(|q| {
                [
                    f64::from(q[0]) / f64::from(crate::constants::FIXED_ONE),
                    f64::from(q[1]) / f64::from(crate::constants::FIXED_ONE),
                ]
            });
            let area = ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs() / 2.0;
            assert!((area - 128.0).abs() < 0.5, "{area}");
        }
    }

    #[test]
    fn grids_hold_exactly_count_triangles_of_the_asked_area_on_screen() {
        for (count, area) in [
            (1, 0.5),
            (7, 8.0),
            (20_000, 2.0),
            (300, 4096.0),
            (3, 262_144.0),
        ] {
            let s = grid_mesh(count, area, 512, 512).unwrap();
            let g = crate::geom::stage::run(&s);
            assert_eq!(s.objects[0].mesh.triangles.len(), count);
            if area <= 4096.0 {
                // All on screen: nothing clipped or lost.
                assert_eq!(g.stats.output, count, "{count} x {area}: {:?}", g.stats);
                let t = &g.triangles[0];
                let f = f64::from(crate::constants::FIXED_ONE);
                let p =
                    t.v.map(|v| [f64::from(v.fixed[0]) / f, f64::from(v.fixed[1]) / f]);
                let a = ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1])
                    - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]))
                    .abs()
                    / 2.0;
                assert!((a - area).abs() / area < 0.02, "{a} vs {area}");
            }
        }
    }
}
