//! The fixed test scenes of the accuracy report, generated in code.
//!
//! Each 2D scene stresses one way point sampling fails: slivers thinner
//! than a pixel (they break up), a zone plate of lines whose rings crowd
//! below the pixel spacing (moiré), a star of near-horizontal edges (long
//! stair steps), and triangles abutting along shared edges over a third
//! colour (the conflation seam of per-object area blending). A small
//! triangle moved by sub-pixel steps is the flicker case. The 3D scenes are
//! `assets/spheres-gouraud.toml` scaled down and a lit cube. Sizes are
//! parameters so `--quick` can shrink them.

use crate::gpu::{GpuError, GpuResult};
use crate::scene::file::Limits;
use crate::scene::space::{Scene3D, Viewport};
use crate::scene::{file3d, snap, FillRule, Line, LineAlgorithm, Polygon, Scene2D, Shape};

/// A named scene.
pub struct Named<S> {
    pub name: &'static str,
    pub scene: S,
}

const PALETTE: [[u8; 3]; 6] = [
    [255, 255, 255],
    [255, 160, 40],
    [60, 200, 255],
    [250, 70, 90],
    [120, 230, 90],
    [200, 120, 255],
];

fn polygon(points: &[[f64; 2]], color: [u8; 3]) -> Shape {
    Shape::Polygon(Polygon {
        points: points.iter().map(|p| [snap(p[0]), snap(p[1])]).collect(),
        rule: FillRule::NonZero,
        color,
    })
}

fn flat(size: u32, background: [u8; 3], shapes: Vec<Shape>) -> Scene2D {
    Scene2D {
        width: size,
        height: size,
        background,
        shapes,
        clip: None,
    }
}

/// Ten nearly vertical slivers whose bases widen from 0.1 to 1.9 px.
pub fn slivers(size: u32) -> Scene2D {
    let s = f64::from(size);
    let shapes = (0..10)
        .map(|i| {
            let x = s * (0.06 + 0.09 * i as f64);
            let w = 0.1 + 0.2 * i as f64;
            polygon(
                &[[x, 0.05 * s], [x + w, 0.05 * s], [x + 0.05 * s, 0.95 * s]],
                PALETTE[i % PALETTE.len()],
            )
        })
        .collect();
    flat(size, [16, 16, 24], shapes)
}

/// Concentric rings of lines at radii R sqrt(k / K): the rings crowd
/// towards the rim (about 1.5 px apart at 128 px), where point sampling
/// shows moiré. Each ring is a polygon of whole-pixel vertices, about 6 px
/// a side.
pub fn zone_plate(size: u32) -> Scene2D {
    let c = f64::from(size) / 2.0;
    let r_max = c - 3.0;
    let rings = (size / 6).max(4);
    let mut shapes = Vec::new();
    for k in 1..=rings {
        let r = r_max * (f64::from(k) / f64::from(rings)).sqrt();
        let n = ((std::f64::consts::TAU * r / 6.0).round() as usize).clamp(8, 64);
        let points: Vec<[i32; 2]> = (0..=n)
            .map(|j| {
                let t = std::f64::consts::TAU * j as f64 / n as f64;
                [
                    (c + r * t.cos()).round() as i32,
                    (c + r * t.sin()).round() as i32,
                ]
            })
            .collect();
        for pair in points.windows(2) {
            if pair[0] != pair[1] {
                shapes.push(Shape::Line(Line {
                    from: pair[0],
                    to: pair[1],
                    algorithm: LineAlgorithm::Bresenham,
                    color: [255, 255, 255],
                }));
            }
        }
    }
    flat(size, [0, 0, 0], shapes)
}

/// Twelve thin wedges fanning within 10 degrees of the horizontal from a
/// point near the left edge, alternating two colours.
pub fn star(size: u32) -> Scene2D {
    let s = f64::from(size);
    let apex = [0.03 * s, 0.5 * s];
    let len = 0.94 * s;
    let n = 12;
    let step = 20f64.to_radians() / f64::from(n);
    let shapes = (0..n)
        .map(|i| {
            let a = -10f64.to_radians() + f64::from(i) * step;
            let b = a + 0.5 * step;
            polygon(
                &[
                    apex,
                    [apex[0] + len * a.cos(), apex[1] + len * a.sin()],
                    [apex[0] + len * b.cos(), apex[1] + len * b.sin()],
                ],
                PALETTE[(i % 2) as usize],
            )
        })
        .collect();
    flat(size, [20, 30, 70], shapes)
}

/// Four squares, each cut along a diagonal into two triangles of different
/// colours, over a third colour: the triangles' shared edges are where
/// blending each object's coverage on its own lets the background through.
pub fn abutting(size: u32) -> Scene2D {
    let s = f64::from(size);
    let mut shapes = Vec::new();
    for i in 0..4 {
        let c = [
            s * (0.25 + 0.5 * f64::from(i % 2)),
            s * (0.25 + 0.5 * f64::from(i / 2)),
        ];
        let h = 0.2 * s;
        let turn = (10.0 + 20.0 * f64::from(i)).to_radians();
        let corner = |k: u32| {
            let t = turn + std::f64::consts::FRAC_PI_2 * f64::from(k);
            [
                c[0] + h * std::f64::consts::SQRT_2 * t.cos(),
                c[1] + h * std::f64::consts::SQRT_2 * t.sin(),
            ]
        };
        let q = [corner(0), corner(1), corner(2), corner(3)];
        shapes.push(polygon(&[q[0], q[1], q[2]], [230, 60, 40]));
        shapes.push(polygon(&[q[0], q[2], q[3]], [40, 200, 90]));
    }
    flat(size, [30, 40, 160], shapes)
}

/// The 2D scenes every anti-aliasing method is measured on.
pub fn flat_scenes(size: u32) -> Vec<Named<Scene2D>> {
    vec![
        Named {
            name: "slivers",
            scene: slivers(size),
        },
        Named {
            name: "zone plate",
            scene: zone_plate(size),
        },
        Named {
            name: "star",
            scene: star(size),
        },
        Named {
            name: "abutting",
            scene: abutting(size),
        },
    ]
}

/// The flicker case: a white triangle of 2.75 px² on black in a
/// 32x32 target, moved by (3/16, 1/16) px per frame. Returns the frames
/// and the triangle's exact area (px², from its snapped vertices; every
/// frame's is the same, since the moves are whole sub-pixel steps). At
/// least one frame.
pub fn flicker_frames(frames: u32) -> (Vec<Scene2D>, f64) {
    let base = [[10.0, 10.0], [12.5, 11.0], [10.75, 12.5]];
    let scenes: Vec<Scene2D> = (0..frames.max(1))
        .map(|k| {
            let (dx, dy) = (f64::from(k) * 3.0 / 16.0, f64::from(k) / 16.0);
            let pts: Vec<[f64; 2]> = base.iter().map(|p| [p[0] + dx, p[1] + dy]).collect();
            flat(32, [0, 0, 0], vec![polygon(&pts, [255, 255, 255])])
        })
        .collect();
    let area = match &scenes[0].shapes[0] {
        Shape::Polygon(p) => shoelace(&p.points),
        Shape::Line(_) | Shape::Circle(_) => 0.0,
    };
    (scenes, area)
}

/// The area (px²) of a fixed-point polygon.
pub fn shoelace(points: &[[i32; 2]]) -> f64 {
    let one = f64::from(crate::constants::FIXED_ONE);
    let mut twice = 0i64;
    for i in 0..points.len() {
        let (a, b) = (points[i], points[(i + 1) % points.len()]);
        twice += i64::from(a[0]) * i64::from(b[1]) - i64::from(b[0]) * i64::from(a[1]);
    }
    (twice as f64).abs() / 2.0 / (one * one)
}

/// Parses generated 3D scene text; `name` names it in errors.
pub fn parse_3d(text: &str, name: &str) -> GpuResult<Scene3D> {
    let limits = Limits {
        max_dimension: 16384,
    };
    file3d::parse(text, name, std::path::Path::new("."), &limits)
        .map_err(|e| GpuError::Limit(e.to_string()))
}

/// `scene` drawn into a `width` x `height` target, its viewport scaled by
/// the same factor.
pub fn scaled(mut scene: Scene3D, width: u32, height: u32) -> Scene3D {
    let (kx, ky) = (
        f64::from(width) / f64::from(scene.width),
        f64::from(height) / f64::from(scene.height),
    );
    let v = scene.viewport;
    scene.viewport = Viewport {
        x: v.x * kx,
        y: v.y * ky,
        width: v.width * kx,
        height: v.height * ky,
    };
    scene.width = width;
    scene.height = height;
    scene
}

/// `assets/spheres-gouraud.toml` at `width` x `height`.
pub fn spheres(width: u32, height: u32) -> GpuResult<Scene3D> {
    const TEXT: &str = include_str!("../../../assets/spheres-gouraud.toml");
    Ok(scaled(
        parse_3d(TEXT, "spheres-gouraud.toml")?,
        width,
        height,
    ))
}

/// A unit box turned to show three faces, lit by a directional light.
pub fn cube(width: u32, height: u32) -> GpuResult<Scene3D> {
    let text = format!(
        r#"
width = {width}
height = {height}
background = [12, 14, 20, 255]
shading = "gouraud"
ambient = [0.15, 0.15, 0.15]

[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.0, 4.0]
center = [0.0, 0.0, 0.0]
window = [-0.75, -0.5625, 0.75, 0.5625]
near = 2.0
far = 10.0

[[lights]]
type = "directional"
direction = [-0.4, -0.7, -0.6]
intensity = [0.9, 0.9, 0.9]

[materials.m]
kd = [0.8, 0.6, 0.3]

[[objects]]
material = "m"
mesh = {{ type = "box", size = [1.2, 1.2, 1.2] }}
transforms = [{{ rotate_y = 33 }}, {{ rotate_x = 24 }}]
"#
    );
    parse_3d(&text, "cube")
}

/// The 3D scenes every anti-aliasing method is measured on.
pub fn space_scenes(width: u32, height: u32) -> GpuResult<Vec<Named<Scene3D>>> {
    Ok(vec![
        Named {
            name: "spheres",
            scene: spheres(width, height)?,
        },
        Named {
            name: "cube",
            scene: cube(width, height)?,
        },
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_are_small_and_on_the_target() {
        for n in flat_scenes(64) {
            assert!(!n.scene.shapes.is_empty(), "{}", n.name);
            assert_eq!((n.scene.width, n.scene.height), (64, 64));
        }
        let (frames, area) = flicker_frames(4);
        assert_eq!(frames.len(), 4);
        assert!((area - 2.75).abs() < 1e-9, "{area}");
        for s in &frames[1..] {
            let Shape::Polygon(p) = &s.shapes[0] else {
                unreachable!()
            };
            assert_eq!(shoelace(&p.points), area);
        }
        let s = spheres(64, 48).unwrap();
        assert_eq!((s.width, s.height, s.viewport.width), (64, 48, 64.0));
        assert!(cube(32, 24).is_ok());
    }
}
