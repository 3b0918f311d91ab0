//! CPU reference rasterizer: the oracle both GPU paths are tested against.
//!
//! Plain Rust, integer arithmetic except where an algorithm is defined in
//! f32, and then written one IEEE operation at a time so the compute shaders
//! can repeat it bit for bit. Each algorithm emits pixels (lines and circles,
//! unclipped) or spans (polygons, clipped); [`render`] composites them in scene order.

pub mod circle;
pub mod explain;
pub mod line;
pub mod mesh;
pub mod polygon;

pub use line::line_pixels;
pub use polygon::polygon_spans;

use std::time::Instant;

use crate::gpu::{Gpu, GpuResult};
use crate::raster::strategy::{
    Context, Drawn, Draws, Job, RasterStrategy, Registration, Runs, StrategyInfo,
};
use crate::scene::{Scene2D, Shape};
use image::{Rgba, RgbaImage};

/// The oracle, in the registry like every other strategy; it needs no
/// device and ignores the context.
pub const REGISTRATION: Registration = Registration {
    info: StrategyInfo {
        name: "cpu",
        about: "the CPU oracle: plain single-threaded Rust, f64 lighting; what every device strategy is checked against",
        draws: Draws::EVERYTHING,
        runs: Runs::Oracle,
    },
    make: |_| Ok(Box::new(Oracle)),
};

struct Oracle;

impl RasterStrategy for Oracle {
    fn draw(&mut self, _cx: &mut Context<'_>, job: &Job<'_>) -> GpuResult<Drawn> {
        let start = Instant::now();
        let (image, visible) = match job {
            Job::Flat { scene, lines_as } => (render(&scene.with_lines_as(*lines_as)), None),
            Job::Mesh(m) => {
                let (image, visible) = mesh::render(m.scene, m.triangles);
                (image, Some(visible))
            }
        };
        Ok(Drawn::Host {
            image,
            ms: start.elapsed().as_secs_f64() * 1e3,
            visible,
        })
    }

    fn destroy(self: Box<Self>, _gpu: &Gpu) {}
}

/// Calls `out(x, y, index)` for every pixel of the target shape `index`
/// covers, shapes in scene order, clipped to the scene's clip rectangle.
pub fn for_each_pixel(scene: &Scene2D, mut out: impl FnMut(u32, u32, usize)) {
    let (w, h) = (scene.width, scene.height);
    let [cx0, cy0, cx1, cy1] = scene.clip_rect().map(i64::from);
    let inside = |x: i64, y: i64| (cx0..cx1).contains(&x) && (cy0..cy1).contains(&y);
    for (index, shape) in scene.shapes.iter().enumerate() {
        match shape {
            Shape::Line(line) => line_pixels(line, &mut |x, y| {
                if inside(i64::from(x), i64::from(y)) {
                    out(x as u32, y as u32, index);
                }
            }),
            Shape::Polygon(poly) => polygon_spans(poly, w, h, &mut |y, x0, x1| {
                if !(cy0..cy1).contains(&i64::from(y)) {
                    return;
                }
                for x in i64::from(x0).max(cx0)..i64::from(x1).min(cx1) {
                    out(x as u32, y as u32, index);
                }
            }),
            Shape::Circle(c) => circle::circle_pixels(c, &mut |x, y| {
                if inside(i64::from(x), i64::from(y)) {
                    out(x as u32, y as u32, index);
                }
            }),
        }
    }
}

/// Background, then every shape over the earlier ones. Alpha is 255.
pub fn render(scene: &Scene2D) -> RgbaImage {
    let rgba = |c: [u8; 3]| Rgba([c[0], c[1], c[2], 255]);
    let mut image = RgbaImage::from_pixel(scene.width, scene.height, rgba(scene.background));
    for_each_pixel(scene, |x, y, i| {
        let color = scene.shapes[i].color();
        image.put_pixel(x, y, rgba(color));
    });
    image
}

/// How many shapes cover each pixel (row-major), for exactness tests.
pub fn coverage_counts(scene: &Scene2D) -> Vec<u32> {
    let mut counts = vec![0; scene.width as usize * scene.height as usize];
    for_each_pixel(scene, |x, y, _| counts[(y * scene.width + x) as usize] += 1);
    counts
}

/// The 1-based id of the topmost shape at each pixel (0 = background),
/// row-major: what the compute path's id buffer holds before resolve.
pub fn id_buffer(scene: &Scene2D) -> Vec<u32> {
    let mut ids = vec![0; scene.width as usize * scene.height as usize];
    for_each_pixel(scene, |x, y, i| {
        ids[(y * scene.width + x) as usize] = i as u32 + 1
    });
    ids
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{FillRule, Line, LineAlgorithm, Polygon};

    #[test]
    fn later_shapes_win_and_lines_clip() {
        let scene = Scene2D {
            width: 8,
            height: 6,
            background: [9, 9, 9],
            shapes: vec![
                Shape::Polygon(Polygon {
                    points: vec![[0, 0], [8 * 256, 0], [8 * 256, 6 * 256], [0, 6 * 256]],
                    rule: FillRule::EvenOdd,
                    color: [200, 0, 0],
                }),
                Shape::Line(Line {
                    from: [-5, 2],
                    to: [20, 2],
                    algorithm: LineAlgorithm::Bresenham,
                    color: [0, 200, 0],
                }),
            ],
            clip: None,
        };
        let img = render(&scene);
        assert_eq!(img.get_pixel(0, 2).0, [0, 200, 0, 255]);
        assert_eq!(img.get_pixel(7, 2).0, [0, 200, 0, 255]);
        assert_eq!(img.get_pixel(3, 3).0, [200, 0, 0, 255]);
        let ids = id_buffer(&scene);
        assert_eq!(ids[2 * 8 + 4], 2);
        assert_eq!(ids[0], 1);
        let counts = coverage_counts(&scene);
        assert_eq!(counts.iter().sum::<u32>(), 48 + 8);
    }
}
