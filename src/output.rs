//! Image files out: the format from the extension, and a target that is
//! replaced only by a complete image.
//!
//! Design note: everything that can be checked before rendering is, so a
//! render is not wasted on a name that cannot be written: [`Output::create`]
//! reads the format from the extension and makes the temporary file in the
//! target's own directory at once (which proves the directory exists and
//! is writable). The image goes into that file, which is then renamed over
//! the target: a rename within one directory is atomic on POSIX file
//! systems, so the target is either the old file, untouched, or the whole
//! new image. An `Output` dropped without writing (a failed render) removes
//! its temporary file and leaves the target as it was.
//!
//! EXR holds floats: [`Output::write`] takes the linear values before the
//! 8-bit conversion where the renderer has them (the CPU oracle's
//! lighting), else the 8-bit values as floats, v / 255 (see the README on
//! what is linear).

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use image::codecs::jpeg::JpegEncoder;
use image::{DynamicImage, ImageFormat, Rgba32FImage, RgbaImage};
use tempfile::NamedTempFile;

/// JPEG quality (1-100) of `-o *.jpg`.
pub const JPEG_QUALITY: u8 = 95;

/// The file formats `-o` writes, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `.png`: 8-bit RGBA.
    Png,
    /// `.jpg`, `.jpeg`: 8-bit RGB (JPEG has no alpha; it is dropped).
    Jpeg,
    /// `.exr`: 32-bit float RGBA, linear.
    Exr,
}

/// The extensions each format is chosen by, for help texts and errors.
pub const EXTENSIONS: &str = ".png, .jpg/.jpeg or .exr";

impl Format {
    /// The format `path`'s extension names (case-insensitive).
    pub fn of(path: &Path) -> Result<Format, OutputError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("jpg" | "jpeg") => Ok(Format::Jpeg),
            Some("exr") => Ok(Format::Exr),
            _ => Err(OutputError::UnknownFormat {
                path: path.to_path_buf(),
                extension: ext.map(|e| format!(".{e}")),
            }),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Format::Png => "PNG",
            Format::Jpeg => "JPEG",
            Format::Exr => "EXR",
        }
    }
}

/// Why an output file cannot be written; every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{}: unknown image format {} (the extension picks it: {EXTENSIONS})", path.display(), extension.as_deref().map_or("(no extension)".to_string(), |e| format!("'{e}'")))]
    UnknownFormat {
        path: PathBuf,
        extension: Option<String>,
    },
    #[error("{}: the directory {} does not exist", path.display(), dir.display())]
    NoDirectory { path: PathBuf, dir: PathBuf },
    #[error("{}: {} is not a directory", path.display(), dir.display())]
    NotADirectory { path: PathBuf, dir: PathBuf },
    #[error("{}: is a directory", path.display())]
    IsDirectory { path: PathBuf },
    #[error("{}: cannot create a file in {}: {source}", path.display(), dir.display())]
    NotWritable {
        path: PathBuf,
        dir: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: cannot write {format}: {message}", path.display(), format = format.name())]
    Write {
        path: PathBuf,
        format: Format,
        message: String,
    },
}

/// An image file being made: the target's path and format, and the
/// temporary file beside it that becomes the target once complete.
#[derive(Debug)]
pub struct Output {
    path: PathBuf,
    format: Format,
    temp: NamedTempFile,
}

impl Output {
    /// Checks `path` can be written as an image, before anything is
    /// rendered: a known extension, an existing directory, and a temporary
    /// file made in it. Leaves `path` itself untouched.
    pub fn create(path: &Path) -> Result<Output, OutputError> {
        let format = Format::of(path)?;
        if path.is_dir() {
            return Err(OutputError::IsDirectory { path: path.into() });
        }
        // A link is followed, so the file it points at is replaced, not the
        // link.
        let target = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            let path = path.into();
            return Err(if dir.exists() {
                OutputError::NotADirectory { path, dir }
            } else {
                OutputError::NoDirectory { path, dir }
            });
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let prefix = format!(".{name}.");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".trazo-partial");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // What a newly created file gets: 0666 less the umask.
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let temp = builder
            .tempfile_in(&dir)
            .map_err(|source| OutputError::NotWritable {
                path: path.into(),
                dir: dir.clone(),
                source,
            })?;
        // Replacing a file keeps its permissions, as overwriting it would.
        if let Ok(meta) = std::fs::metadata(&target) {
            let _ = temp.as_file().set_permissions(meta.permissions());
        }
        Ok(Output {
            path: target,
            format,
            temp,
        })
    }

    pub fn format(&self) -> Format {
        self.format
    }

    /// The file it replaces (a link resolved).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The temporary file's path (removed again unless written).
    pub fn partial_path(&self) -> &Path {
        self.temp.path()
    }

    /// Encodes the image into the temporary file and renames it over the
    /// target. EXR takes `linear` where given (the values before the 8-bit
    /// conversion, same size as `image`), else `image`'s values / 255;
    /// PNG and JPEG take `image`.
    pub fn write(
        self,
        image: &RgbaImage,
        linear: Option<&Rgba32FImage>,
    ) -> Result<(), OutputError> {
        let Output {
            path,
            format,
            mut temp,
        } = self;
        let failed = |message: String| OutputError::Write {
            path: path.clone(),
            format,
            message,
        };
        let written = (|| -> Result<(), String> {
            let mut w = BufWriter::new(temp.as_file_mut());
            match format {
                Format::Png => image
                    .write_to(&mut w, ImageFormat::Png)
                    .map_err(|e| e.to_string())?,
                Format::Jpeg => {
                    let rgb = DynamicImage::ImageRgba8(image.clone()).to_rgb8();
                    JpegEncoder::new_with_quality(&mut w, JPEG_QUALITY)
                        .encode_image(&rgb)
                        .map_err(|e| e.to_string())?
                }
                Format::Exr => {
                    let owned;
                    let floats = match linear {
                        Some(l) => {
                            if l.dimensions() != image.dimensions() {
                                return Err(format!(
                                    "linear image is {:?}, the image {:?}",
                                    l.dimensions(),
                                    image.dimensions()
                                ));
                            }
                            l
                        }
                        None => {
                            owned = unit_floats(image);
                            &owned
                        }
                    };
                    floats
                        .write_to(&mut w, ImageFormat::OpenExr)
                        .map_err(|e| e.to_string())?
                }
            }
            w.flush().map_err(|e| e.to_string())?;
            drop(w);
            temp.as_file().sync_all().map_err(|e| e.to_string())
        })();
        written.map_err(failed)?;
        temp.persist(&path).map_err(|e| {
            failed(format!(
                "cannot rename the finished file over it: {}",
                e.error
            ))
        })?;
        Ok(())
    }
}

/// The 8-bit values as floats, v / 255 (exact for 8-bit scene colours).
pub fn unit_floats(image: &RgbaImage) -> Rgba32FImage {
    let (w, h) = image.dimensions();
    Rgba32FImage::from_fn(w, h, |x, y| {
        image::Rgba(image.get_pixel(x, y).0.map(|c| f32::from(c) / 255.0))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("trazo-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn files(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn the_extension_picks_the_format() {
        for (name, f) in [
            ("a.png", Format::Png),
            ("a.PNG", Format::Png),
            ("b.jpg", Format::Jpeg),
            ("b.JPEG", Format::Jpeg),
            ("c.exr", Format::Exr),
        ] {
            assert_eq!(Format::of(Path::new(name)).unwrap(), f, "{name}");
        }
        for name in ["a.xyz", "a", "a.png.bak", ".png"] {
            let e = Format::of(Path::new(name)).unwrap_err().to_string();
            assert!(e.starts_with(name) && e.contains(EXTENSIONS), "{e}");
        }
    }

    #[test]
    fn an_output_not_written_leaves_the_target_and_no_partial_file() {
        let d = dir("dropped");
        let target = d.join("keep.png");
        std::fs::write(&target, b"old bytes").unwrap();
        let out = Output::create(&target).unwrap();
        assert!(out.partial_path().exists());
        assert_eq!(out.partial_path().parent(), Some(d.as_path()));
        drop(out);
        assert_eq!(std::fs::read(&target).unwrap(), b"old bytes");
        assert_eq!(files(&d), ["keep.png"]);
    }

    #[test]
    fn a_written_output_replaces_the_target_whole() {
        let d = dir("written");
        let image = RgbaImage::from_fn(5, 3, |x, y| {
            image::Rgba([x as u8 * 50, y as u8 * 80, 7, 255])
        });
        for name in ["a.png", "a.jpg", "a.exr"] {
            let target = d.join(name);
            std::fs::write(&target, b"old").unwrap();
            Output::create(&target)
                .unwrap()
                .write(&image, None)
                .unwrap();
            let back = image::open(&target).unwrap();
            assert_eq!(back.width(), 5, "{name}");
            if name != "a.jpg" {
                assert_eq!(back.to_rgba8(), image, "{name}");
            }
        }
        assert_eq!(files(&d), ["a.exr", "a.jpg", "a.png"]);
    }

    #[test]
    fn exr_holds_the_linear_values_as_given() {
        let d = dir("exr");
        let image = RgbaImage::from_pixel(3, 2, image::Rgba([255, 0, 0, 255]));
        let values = [0.0f32, 1e-7, 0.3, 1.0, 1.5, 123.456];
        let linear = Rgba32FImage::from_fn(3, 2, |x, y| {
            let v = values[(y * 3 + x) as usize];
            image::Rgba([v, v * 0.5, -0.0, 0.25])
        });
        let target = d.join("hdr.exr");
        Output::create(&target)
            .unwrap()
            .write(&image, Some(&linear))
            .unwrap();
        let back = image::open(&target).unwrap().to_rgba32f();
        assert_eq!(back, linear);
    }

    #[test]
    fn missing_directories_and_directories_are_errors_naming_the_file() {
        let d = dir("missing");
        let e = Output::create(&d.join("no/such/x.png")).unwrap_err();
        assert!(matches!(e, OutputError::NoDirectory { .. }), "{e}");
        assert!(e.to_string().contains("x.png"), "{e}");
        let sub = d.join("sub.png");
        std::fs::create_dir(&sub).unwrap();
        let e = Output::create(&sub).unwrap_err();
        assert!(matches!(e, OutputError::IsDirectory { .. }), "{e}");
    }
}
