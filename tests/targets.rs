//! Target sizes: odd and tiny sizes (the readback row pitch is padded), and a
//! target larger than one storage-buffer binding, which the compute path
//! draws in id-buffer slices.

mod common;

use common::assert_all_paths_agree;
use trazo::scene::{snap, FillRule, Line, LineAlgorithm, Polygon, Scene2D, Shape};

fn shapes(w: i32, h: i32) -> Vec<Shape> {
    let p = |x: f64, y: f64| [snap(x), snap(y)];
    let (wf, hf) = (f64::from(w), f64::from(h));
    vec![
        Shape::Polygon(Polygon {
            points: vec![p(-3.0, -2.0), p(wf * 0.8, hf * 0.1), p(wf * 0.3, hf + 4.0)],
            rule: FillRule::EvenOdd,
            color: [200, 30, 30],
        }),
        Shape::Polygon(Polygon {
            points: vec![
                p(wf * 0.5, 0.25),
                p(wf + 1.0, hf * 0.5),
                p(wf * 0.5, hf - 0.25),
                p(wf * 0.75, hf * 0.5),
            ],
            rule: FillRule::NonZero,
            color: [30, 200, 30],
        }),
        Shape::Line(Line {
            from: [0, 0],
            to: [w - 1, h - 1],
            algorithm: LineAlgorithm::Bresenham,
            color: [250, 250, 0],
        }),
        Shape::Line(Line {
            from: [w - 1, 0],
            to: [0, h - 1],
            algorithm: LineAlgorithm::Bresenham,
            color: [0, 250, 250],
        }),
        Shape::Line(Line {
            from: [w / 2, -5],
            to: [w / 2 + 1, h + 5],
            algorithm: LineAlgorithm::Dda,
            color: [90, 90, 250],
        }),
    ]
}

#[test]
fn tiny_and_odd_sizes() {
    for (w, h) in [(1, 1), (1, 9), (9, 1), (7, 5), (333, 17), (65, 66)] {
        let scene = Scene2D {
            width: w,
            height: h,
            background: [5, 6, 7],
            shapes: shapes(w as i32, h as i32),
            clip: None,
        };
        assert_all_paths_agree(&format!("size-{w}x{h}"), &scene);
    }
}

/// 6000 x 6000 x 4 bytes exceeds lavapipe's 128 MiB maxStorageBufferRange,
/// so the compute path's id buffer holds the target in two slices; shapes
/// cross the slice boundary.
#[test]
fn target_larger_than_one_storage_buffer() {
    let (w, h) = (6000u32, 6000u32);
    let scene = Scene2D {
        width: w,
        height: h,
        background: [0, 0, 0],
        shapes: shapes(w as i32, h as i32),
        clip: None,
    };
    assert_all_paths_agree("large-target", &scene);
}

/// lavapipe ends an invocation's loops after 65535 iterations in total; the
/// compute path sizes its work so that wide spans, many-edged polygons and
/// the longest lines still finish.
#[test]
fn work_that_would_pass_lavapipes_loop_limit() {
    let p = |x: f64, y: f64| [snap(x), snap(y)];
    // 16 rows x 8192 columns in one band would be 131 072 fill iterations
    let wide = Shape::Polygon(Polygon {
        points: vec![
            p(-1.0, -1.0),
            p(8193.0, 0.5),
            p(8193.0, 40.0),
            p(-1.0, 40.5),
        ],
        rule: FillRule::EvenOdd,
        color: [1, 2, 3],
    });
    // 256 points: up to 256 crossings a scanline to sort
    let star = Shape::Polygon(Polygon {
        points: (0..256)
            .map(|i| {
                let a = f64::from(i) * std::f64::consts::PI * 2.0 * 127.0 / 256.0;
                p(4096.0 + 4000.0 * a.cos(), 32.0 + 30.0 * a.sin())
            })
            .collect(),
        rule: FillRule::NonZero,
        color: [200, 100, 0],
    });
    let long = Shape::Line(Line {
        from: [-4000, 20],
        to: [12000, 50],
        algorithm: LineAlgorithm::Dda,
        color: [0, 255, 0],
    });
    for shapes in [
        vec![wide.clone()],
        vec![star.clone()],
        vec![wide, star, long],
    ] {
        assert_all_paths_agree(
            "loop-limit",
            &Scene2D {
                width: 8192,
                height: 64,
                background: [0, 0, 0],
                shapes,
                clip: None,
            },
        );
    }
}

/// The largest target the device allows (16384 x 16384 on lavapipe): every
/// path draws it, the compute path in id-buffer slices.
#[test]
fn target_at_the_device_limit() {
    let max = common::gpu().max_dimension();
    let m = f64::from(max);
    let p = |x: f64, y: f64| [snap(x), snap(y)];
    let shapes = vec![
        Shape::Polygon(Polygon {
            points: vec![p(0.5, 0.5), p(m - 1.0, m * 0.01), p(m * 0.5, m - 0.5)],
            rule: FillRule::EvenOdd,
            color: [200, 30, 30],
        }),
        Shape::Line(Line {
            from: [0, 0],
            to: [max as i32 - 1, max as i32 - 1],
            algorithm: LineAlgorithm::Bresenham,
            color: [250, 250, 0],
        }),
    ];
    let scene = Scene2D {
        width: max,
        height: max,
        background: [0, 0, 0],
        shapes,
        clip: None,
    };
    assert_all_paths_agree("device-limit", &scene);
}

#[test]
fn buffers_larger_than_one_binding_are_an_error_not_a_wrong_image() {
    // 4.5 million lines: 32 bytes each on the compute path is more than
    // lavapipe's 128 MiB maxStorageBufferRange, which the 2D path does not
    // split (the 3D path batches its triangles instead).
    let mut g = common::gpu();
    let range = u64::from(g.inner().gpu().info.max_storage_buffer_range);
    let n = (range / 32 + 1000) as usize;
    let line = Shape::Line(Line {
        from: [0, 0],
        to: [3, 1],
        algorithm: LineAlgorithm::Dda,
        color: [1, 2, 3],
    });
    let scene = common::scene(8, 8, vec![line; n]);
    let err = match g.inner().render("compute", &scene, None) {
        Ok(_) => panic!("{n} lines rendered though their buffer exceeds one binding"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("compute lines") && err.contains("maxStorageBufferRange"),
        "{err}"
    );
}
