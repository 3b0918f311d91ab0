//! Loading a scene file of either kind: a 3D scene has a `[camera]` table.

use std::path::Path;

use super::source::{read_text, Limits, SceneError};
use super::space::Scene3D;
use super::{file, file3d, Scene2D};

/// A scene file of either kind.
#[derive(Clone, Debug)]
pub enum AnyScene {
    Flat(Scene2D),
    Space(Box<Scene3D>),
}

/// Reads a scene file, 2D or 3D.
pub fn load_any(path: &Path, limits: &Limits) -> Result<AnyScene, SceneError> {
    let (name, text) = read_text(path)?;
    if file3d::is_3d(&text) {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(AnyScene::Space(Box::new(file3d::parse(
            &text, &name, &dir, limits,
        )?)))
    } else {
        Ok(AnyScene::Flat(file::parse(&text, &name, limits)?))
    }
}
