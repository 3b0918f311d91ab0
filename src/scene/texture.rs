//! Textures: images a material's Ka and Kd are multiplied by, and how they
//! are sampled.
//!
//! A texture is read once with the `image` crate (PNG, JPEG) into RGBA8
//! texels, and its mip chain is built here on the host, also in RGBA8, so
//! every path (the compute and graphics shaders and the CPU oracle) reads
//! the very same texel bytes; only the arithmetic that picks and weighs
//! them runs on each path (`shaders/include/texture.glsl`, and its f64
//! twin `shade::texture`). Texel values are used as they are (n / 255, no
//! sRGB decoding), like the numbers of Kd.

use std::path::Path;

/// Largest width or height of a texture, in texels.
pub const MAX_TEXTURE_SIZE: u32 = 4096;

/// One level of a mip chain: row-major RGBA8, row 0 at v = 0, which is the
/// image's bottom row (the OBJ and OpenGL convention).
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<[u8; 4]>,
}

/// An image and its mip chain (level 0 is the image; each next level halves
/// both sizes, rounding down, to 1 x 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Where it was read from, for messages.
    pub file: String,
    pub levels: Vec<Level>,
}

/// How texels are picked within one level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Filter {
    /// The texel whose square holds the point.
    Nearest,
    /// The four texels around it, weighted by distance (texel centres at
    /// half-integers).
    Bilinear,
}

/// A material's texture and how it is sampled. Wrap mode: repeat (u and v
/// are taken modulo 1) in both directions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialTexture {
    /// Index into `Scene3D::textures`.
    pub texture: u32,
    pub filter: Filter,
    /// Sample the two mip levels around the pixel's footprint and blend
    /// them (trilinear with `Bilinear`); off: level 0 only.
    pub mipmaps: bool,
}

impl Texture {
    /// A texture from RGBA8 texels (row-major from v = 0, `width * height`
    /// of them), with its mip chain. Sizes must be in 1..=MAX_TEXTURE_SIZE.
    pub fn from_rgba(file: &str, width: u32, height: u32, texels: Vec<[u8; 4]>) -> Texture {
        assert_eq!(texels.len(), width as usize * height as usize);
        let mut levels = vec![Level {
            width,
            height,
            texels,
        }];
        while let Some(next) = levels.last().and_then(half) {
            levels.push(next);
        }
        Texture {
            file: file.to_owned(),
            levels,
        }
    }

    /// Reads an image file (PNG or JPEG, as the `image` crate guesses from
    /// its contents); the error is why, without the file name.
    pub fn load(path: &Path) -> Result<Texture, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read texture: {e}"))?;
        let image = image::load_from_memory(&bytes)
            .map_err(|e| format!("cannot decode texture: {e}"))?
            .to_rgba8();
        let (w, h) = image.dimensions();
        if w == 0 || h == 0 || w > MAX_TEXTURE_SIZE || h > MAX_TEXTURE_SIZE {
            return Err(format!(
                "texture is {w} x {h}; each side must be in 1..={MAX_TEXTURE_SIZE}"
            ));
        }
        // Bottom row first: v = 0 at the image's bottom.
        let texels = image.rows().rev().flat_map(|r| r.map(|p| p.0)).collect();
        Ok(Texture::from_rgba(
            &path.display().to_string(),
            w,
            h,
            texels,
        ))
    }

    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    pub fn height(&self) -> u32 {
        self.levels[0].height
    }
}

/// The next mip level: each texel the mean of a 2 x 2 block (an odd last
/// row or column is folded into the block before it by clamping), rounded
/// to 8 bits; None for a 1 x 1 level.
fn half(l: &Level) -> Option<Level> {
    if l.width == 1 && l.height == 1 {
        return None;
    }
    let (w, h) = ((l.width / 2).max(1), (l.height / 2).max(1));
    let at =
        |x: u32, y: u32| l.texels[(y.min(l.height - 1) * l.width + x.min(l.width - 1)) as usize];
    let mut texels = Vec::with_capacity(w as usize * h as usize);
    for y in 0..h {
        for x in 0..w {
            let block = [
                at(2 * x, 2 * y),
                at(2 * x + 1, 2 * y),
                at(2 * x, 2 * y + 1),
                at(2 * x + 1, 2 * y + 1),
            ];
            texels.push(std::array::from_fn(|c| {
                let sum: u32 = block.iter().map(|t| u32::from(t[c])).sum();
                ((sum + 2) / 4) as u8
            }));
        }
    }
    Some(Level {
        width: w,
        height: h,
        texels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mip_chain_halves_to_one_texel() {
        let t = Texture::from_rgba("t", 5, 2, vec![[100, 0, 255, 255]; 10]);
        let sizes: Vec<(u32, u32)> = t.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(5, 2), (2, 1), (1, 1)]);
        // A constant image stays constant.
        assert!(t
            .levels
            .iter()
            .all(|l| l.texels.iter().all(|&c| c == [100, 0, 255, 255])));
    }

    #[test]
    fn a_level_averages_its_blocks() {
        let texels = vec![[0, 0, 0, 0], [255, 0, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0]];
        let t = Texture::from_rgba("t", 2, 2, texels);
        // (0 + 255 + 0 + 1) / 4 = 64.
        assert_eq!(t.levels[1].texels, vec![[64, 0, 0, 0]]);
    }
}
