//! Pixel comparison shared by `trazo compare` and the tests.

use std::path::Path;

use image::{Rgba, RgbaImage};

/// Coordinates of every pixel where `a` and `b` differ (sizes must match).
pub fn differing_pixels(a: &RgbaImage, b: &RgbaImage) -> Vec<(u32, u32)> {
    assert_eq!(
        a.dimensions(),
        b.dimensions(),
        "compared images differ in size"
    );
    a.enumerate_pixels()
        .filter(|(x, y, p)| b.get_pixel(*x, *y) != *p)
        .map(|(x, y, _)| (x, y))
        .collect()
}

/// Black where equal, red where different (green where only `b` is non-black
/// background-wise is not guessed at: a diff is a diff).
pub fn diff_image(a: &RgbaImage, b: &RgbaImage) -> RgbaImage {
    RgbaImage::from_fn(a.width(), a.height(), |x, y| {
        if a.get_pixel(x, y) == b.get_pixel(x, y) {
            let p = a.get_pixel(x, y);
            Rgba([p[0] / 4, p[1] / 4, p[2] / 4, 255])
        } else {
            Rgba([255, 0, 0, 255])
        }
    })
}

/// Writes `<stem>-<a_name>-actual.png`, `<stem>-<b_name>-actual.png` and
/// `<stem>-diff.png` into `dir`.
pub fn write_failure_images(
    dir: &Path,
    stem: &str,
    (a_name, a): (&str, &RgbaImage),
    (b_name, b): (&str, &RgbaImage),
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let save =
        |img: &RgbaImage, name: String| img.save(dir.join(name)).map_err(std::io::Error::other);
    save(a, format!("{stem}-{a_name}-actual.png"))?;
    save(b, format!("{stem}-{b_name}-actual.png"))?;
    save(&diff_image(a, b), format!("{stem}-diff.png"))
}
