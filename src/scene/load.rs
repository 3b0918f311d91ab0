//! Loading a scene file of either kind: a 3D scene has a `[camera]` table.

use std::path::Path;

use super::settings::{self, Settings};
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
    Ok(load(path, limits)?.0)
}

/// Reads a scene file and the render settings it carries.
pub fn load(path: &Path, limits: &Limits) -> Result<(AnyScene, Settings), SceneError> {
    let (name, text) = read_text(path)?;
    let scene = parse_any(&text, &name, path, limits)?;
    Ok((scene, settings::parse(&text, &name)?))
}

fn parse_any(text: &str, name: &str, path: &Path, limits: &Limits) -> Result<AnyScene, SceneError> {
    if file3d::is_3d(text) {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(AnyScene::Space(Box::new(file3d::parse(
            text, name, &dir, limits,
        )?)))
    } else {
        Ok(AnyScene::Flat(file::parse(text, name, limits)?))
    }
}
