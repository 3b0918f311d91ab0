//! The example scenes: which are built into the binary, which ship in
//! `assets/`, and what each shows (`trazo render --list-examples`).
//!
//! Design note: the texts are embedded, so the list and each scene's
//! one-line summary (the first sentence of its leading comment) come from
//! the files themselves and cannot drift from them; a unit test checks the
//! list against `assets/*.toml`. Scenes that load OBJ or glTF files need
//! those files beside them, so only the default scenes render without
//! `assets/`.

use std::path::{Path, PathBuf};

/// An example scene file.
#[derive(Clone, Copy, Debug)]
pub struct Example {
    /// The file name in `assets/`.
    pub file: &'static str,
    pub text: &'static str,
    /// How it is reached without the file: `Some` for the two built in.
    pub built_in: Option<&'static str>,
}

/// Every `assets/*.toml`, in name order.
pub const EXAMPLES: &[Example] = &[
    shipped("clipping.toml", include_str!("../../assets/clipping.toml")),
    shipped("csg-mesh.toml", include_str!("../../assets/csg-mesh.toml")),
    shipped("csg-part.toml", include_str!("../../assets/csg-part.toml")),
    Example {
        file: "default.toml",
        text: super::file3d::DEFAULT_SCENE,
        built_in: Some("`trazo render` with no scene"),
    },
    shipped(
        "fill-rule.toml",
        include_str!("../../assets/fill-rule.toml"),
    ),
    shipped(
        "glass-sphere.toml",
        include_str!("../../assets/glass-sphere.toml"),
    ),
    shipped(
        "gltf-cubes-obj.toml",
        include_str!("../../assets/gltf-cubes-obj.toml"),
    ),
    shipped(
        "gltf-cubes.toml",
        include_str!("../../assets/gltf-cubes.toml"),
    ),
    shipped(
        "large-mesh.toml",
        include_str!("../../assets/large-mesh.toml"),
    ),
    shipped("lines.toml", include_str!("../../assets/lines.toml")),
    shipped(
        "many-lights.toml",
        include_str!("../../assets/many-lights.toml"),
    ),
    shipped("mirror.toml", include_str!("../../assets/mirror.toml")),
    shipped(
        "obj-models.toml",
        include_str!("../../assets/obj-models.toml"),
    ),
    shipped("oblique.toml", include_str!("../../assets/oblique.toml")),
    shipped("polygons.toml", include_str!("../../assets/polygons.toml")),
    shipped(
        "revolution.toml",
        include_str!("../../assets/revolution.toml"),
    ),
    shipped("shadows.toml", include_str!("../../assets/shadows.toml")),
    Example {
        file: "shapes.toml",
        text: super::file::SHAPES_SCENE,
        built_in: Some("the library's `trazo::scene::file::shapes_scene`"),
    },
    shipped(
        "spheres-gouraud.toml",
        include_str!("../../assets/spheres-gouraud.toml"),
    ),
    shipped(
        "swept-patches.toml",
        include_str!("../../assets/swept-patches.toml"),
    ),
    shipped("teapot.toml", include_str!("../../assets/teapot.toml")),
    shipped("textured.toml", include_str!("../../assets/textured.toml")),
    shipped("toolbox.toml", include_str!("../../assets/toolbox.toml")),
    shipped(
        "transparency.toml",
        include_str!("../../assets/transparency.toml"),
    ),
    shipped(
        "wireframe.toml",
        include_str!("../../assets/wireframe.toml"),
    ),
];

const fn shipped(file: &'static str, text: &'static str) -> Example {
    Example {
        file,
        text,
        built_in: None,
    }
}

impl Example {
    /// "3D" for a scene with a `[camera]` table (as the loader decides),
    /// else "2D".
    pub fn dimension(&self) -> &'static str {
        let camera = self.text.lines().any(|l| l.trim() == "[camera]");
        if camera {
            "3D"
        } else {
            "2D"
        }
    }

    /// The first sentence of the file's leading comment, at most about
    /// `width` characters (cut at a word, with "...").
    pub fn summary(&self, width: usize) -> String {
        let comment: Vec<&str> = self
            .text
            .lines()
            .map_while(|l| l.strip_prefix('#'))
            .map(str::trim)
            .collect();
        let joined = comment.join(" ");
        let sentence = match joined.find(". ") {
            Some(i) => &joined[..i],
            None => joined.trim_end_matches('.'),
        };
        if sentence.chars().count() <= width {
            return sentence.to_string();
        }
        let mut cut = String::new();
        for word in sentence.split(' ') {
            if cut.chars().count() + word.chars().count() + 1 > width.saturating_sub(3) {
                break;
            }
            if !cut.is_empty() {
                cut.push(' ');
            }
            cut.push_str(word);
        }
        cut.trim_end_matches([',', ':', ';']).to_string() + "..."
    }
}

/// Where the shipped files are on disk: `./assets` when it holds them (a
/// checkout), else the source tree this binary was built from, else none.
pub fn shipped_dir() -> Option<PathBuf> {
    let holds = |d: &Path| EXAMPLES.iter().all(|e| d.join(e.file).is_file());
    [
        PathBuf::from("assets"),
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"),
    ]
    .into_iter()
    .find(|d| holds(d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_list_is_every_toml_in_assets() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".toml"))
            .collect();
        on_disk.sort();
        let listed: Vec<String> = EXAMPLES.iter().map(|e| e.file.to_string()).collect();
        assert_eq!(listed, on_disk);
        for e in EXAMPLES {
            assert_eq!(
                e.text,
                std::fs::read_to_string(dir.join(e.file)).unwrap(),
                "{}",
                e.file
            );
        }
    }

    #[test]
    fn summaries_are_first_sentences_within_the_width() {
        let e = EXAMPLES.iter().find(|e| e.file == "default.toml").unwrap();
        assert_eq!(e.dimension(), "3D");
        assert_eq!(
            e.summary(200),
            "The default 3D scene (what a bare `trazo render` draws): generated meshes only, lit by a directional, a point and a spot light, Phong shading"
        );
        let short = e.summary(40);
        assert!(
            short.ends_with("...") && short.chars().count() <= 40,
            "{short}"
        );
        let lines = EXAMPLES.iter().find(|e| e.file == "lines.toml").unwrap();
        assert_eq!(lines.dimension(), "2D");
        for e in EXAMPLES {
            let s = e.summary(72);
            assert!(!s.is_empty() && s.chars().count() <= 72, "{}: {s}", e.file);
        }
    }
}
