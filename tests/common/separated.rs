//! A depth-precision scene shared by `tests/hard3d.rs` and
//! `examples/depth_precision.rs`.

/// Two squares facing the camera, `gap` apart at distance `distance`, with
/// near = 1e-4 and far = 1e6: the nearer (red) must win every pixel.
pub fn separated(distance: f64, gap: f64) -> String {
    format!(
        r#"
width = 48
height = 36
background = [0, 0, 0, 255]
shading = "flat"
ambient = [1.0, 1.0, 1.0]

[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.0, {distance:?}]
center = [0.0, 0.0, 0.0]
window = [-0.00004, -0.00003, 0.00004, 0.00003]
near = 0.0001
far = 1000000.0

[materials.red]
ka = [1.0, 0.0, 0.0]
[materials.blue]
ka = [0.0, 0.0, 1.0]

[[objects]]
material = "blue"
mesh = {{ type = "box", size = [{size:?}, {size:?}, {thin:?}] }}
transforms = [{{ rotate_z = 7 }}, {{ translate = [0.0, 0.0, {back:?}] }}]

[[objects]]
material = "red"
mesh = {{ type = "box", size = [{size:?}, {size:?}, {thin:?}] }}
transforms = [{{ rotate_z = 11 }}]
"#,
        size = distance * 2.0,
        thin = gap / 100.0,
        back = -gap,
    )
}
