//! Image error against a ground truth: RMSE and maximum absolute error per
//! channel, over the whole image and over edge pixels only.
//!
//! Values are f64 on the 0..=255 scale of 8-bit channels, so an error of 1
//! is one quantisation step. Edge pixels are where aliasing lives, so the
//! error there is reported apart from the whole image's, which flat areas
//! dilute. Who decides what an edge pixel is depends on the truth: for
//! flat-coloured 2D truths [`edges_by_neighbours`], for 3D truths the
//! sampler that made them (see `antialias::truth_3d`).

use image::RgbaImage;

/// RGBA per pixel, row-major, 0..=255.
pub type Values = Vec<[f64; 4]>;

/// An 8-bit image as values.
pub fn values_of(image: &RgbaImage) -> Values {
    image
        .pixels()
        .map(|p| p.0.map(f64::from))
        .collect::<Vec<_>>()
}

/// Error of one image against its truth.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImageError {
    /// Pixels compared.
    pub pixels: usize,
    pub rmse: [f64; 4],
    pub max: [f64; 4],
    /// Edge pixels among those compared.
    pub edge_pixels: usize,
    pub edge_rmse: [f64; 4],
    pub edge_max: [f64; 4],
}

impl ImageError {
    /// The one number plots use: the RMSE averaged over R, G and B (alpha
    /// only says coverage, which the colour channels already show).
    pub fn headline(&self) -> f64 {
        (self.rmse[0] + self.rmse[1] + self.rmse[2]) / 3.0
    }

    /// Over edge pixels, as [`ImageError::headline`]; None without any.
    pub fn edge_headline(&self) -> Option<f64> {
        (self.edge_pixels > 0)
            .then(|| (self.edge_rmse[0] + self.edge_rmse[1] + self.edge_rmse[2]) / 3.0)
    }

    /// The figures as named metrics (edge figures only where there are
    /// edge pixels).
    pub fn metrics(&self) -> Vec<(&'static str, f64)> {
        const RMSE: [&str; 4] = ["rmse_r", "rmse_g", "rmse_b", "rmse_a"];
        const MAX: [&str; 4] = ["max_r", "max_g", "max_b", "max_a"];
        const EDGE_RMSE: [&str; 4] = ["edge_rmse_r", "edge_rmse_g", "edge_rmse_b", "edge_rmse_a"];
        const EDGE_MAX: [&str; 4] = ["edge_max_r", "edge_max_g", "edge_max_b", "edge_max_a"];
        let mut m = vec![
            ("pixels", self.pixels as f64),
            ("edge_pixels", self.edge_pixels as f64),
        ];
        for c in 0..4 {
            m.push((RMSE[c], self.rmse[c]));
            m.push((MAX[c], self.max[c]));
        }
        if self.edge_pixels > 0 {
            for c in 0..4 {
                m.push((EDGE_RMSE[c], self.edge_rmse[c]));
                m.push((EDGE_MAX[c], self.edge_max[c]));
            }
            m.push(("edge_rmse", self.edge_headline().unwrap_or(0.0)));
        }
        m
    }
}

/// The error of `values` against `truth` over the pixels `mask` keeps (all
/// when None), and over those of them that `edges` marks.
pub fn image_error(
    values: &[[f64; 4]],
    truth: &[[f64; 4]],
    edges: &[bool],
    mask: Option<&[bool]>,
) -> ImageError {
    assert_eq!(values.len(), truth.len(), "image and truth sizes differ");
    assert_eq!(edges.len(), truth.len(), "edge mask and truth sizes differ");
    let mut sum = [0.0; 4];
    let mut edge_sum = [0.0; 4];
    let mut e = ImageError::default();
    for i in 0..truth.len() {
        if mask.is_some_and(|m| !m[i]) {
            continue;
        }
        e.pixels += 1;
        if edges[i] {
            e.edge_pixels += 1;
        }
        for c in 0..4 {
            let d = (values[i][c] - truth[i][c]).abs();
            sum[c] += d * d;
            e.max[c] = e.max[c].max(d);
            if edges[i] {
                edge_sum[c] += d * d;
                e.edge_max[c] = e.edge_max[c].max(d);
            }
        }
    }
    for c in 0..4 {
        if e.pixels > 0 {
            e.rmse[c] = (sum[c] / e.pixels as f64).sqrt();
        }
        if e.edge_pixels > 0 {
            e.edge_rmse[c] = (edge_sum[c] / e.edge_pixels as f64).sqrt();
        }
    }
    e
}

/// Edge pixels of a flat-coloured truth: those whose value differs from at
/// least one of their 8 neighbours (inside the image). Every pixel an edge
/// passes through, and the ring of pixels touching it, count; pixels inside
/// one colour do not.
pub fn edges_by_neighbours(truth: &[[f64; 4]], width: u32, height: u32) -> Vec<bool> {
    let (w, h) = (width as i64, height as i64);
    assert_eq!(truth.len() as i64, w * h);
    let at = |x: i64, y: i64| truth[(y * w + x) as usize];
    let mut out = vec![false; truth.len()];
    for y in 0..h {
        for x in 0..w {
            let v = at(x, y);
            out[(y * w + x) as usize] = (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    (0..w).contains(&nx) && (0..h).contains(&ny) && at(nx, ny) != v
                })
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_image_against_itself_has_no_error() {
        let v: Vec<[f64; 4]> = (0..16)
            .map(|i| [i as f64, 2.0 * i as f64, 255.0, 255.0])
            .collect();
        let edges = edges_by_neighbours(&v, 4, 4);
        let e = image_error(&v, &v, &edges, None);
        assert_eq!(e.rmse, [0.0; 4]);
        assert_eq!(e.max, [0.0; 4]);
        assert_eq!(e.edge_rmse, [0.0; 4]);
        assert_eq!(e.pixels, 16);
        assert_eq!(e.headline(), 0.0);
    }

    #[test]
    fn a_known_small_example() {
        // Two pixels: red off by 3 and 4, green by 0 and 2; the second is
        // the only edge pixel.
        let truth = vec![[10.0, 10.0, 0.0, 255.0], [20.0, 20.0, 0.0, 255.0]];
        let values = vec![[13.0, 10.0, 0.0, 255.0], [16.0, 22.0, 0.0, 255.0]];
        let e = image_error(&values, &truth, &[false, true], None);
        assert_eq!(e.rmse[0], (12.5f64).sqrt());
        assert_eq!(e.rmse[1], (2.0f64).sqrt());
        assert_eq!(e.rmse[2], 0.0);
        assert_eq!(e.max, [4.0, 2.0, 0.0, 0.0]);
        assert_eq!(e.edge_pixels, 1);
        assert_eq!(e.edge_rmse, [4.0, 2.0, 0.0, 0.0]);
        assert_eq!(e.edge_max, [4.0, 2.0, 0.0, 0.0]);
        // A mask keeps only the first pixel.
        let m = image_error(&values, &truth, &[false, true], Some(&[true, false]));
        assert_eq!((m.pixels, m.edge_pixels, m.rmse[0]), (1, 0, 3.0));
        assert_eq!(m.edge_headline(), None);
    }

    #[test]
    fn edges_are_the_pixels_beside_a_change() {
        // A 5x3 image, left two columns dark, the rest light: columns 1
        // and 2 are edges, 0, 3 and 4 are not.
        let v: Vec<[f64; 4]> = (0..15)
            .map(|i| {
                let x = i % 5;
                [if x < 2 { 0.0 } else { 255.0 }, 0.0, 0.0, 255.0]
            })
            .collect();
        let e = edges_by_neighbours(&v, 5, 3);
        for (i, &edge) in e.iter().enumerate() {
            assert_eq!(edge, matches!(i % 5, 1 | 2), "pixel {i}");
        }
    }
}
