//! The `patches` object of a 3D scene file: Bézier patches (inline or from
//! a `.bpt` file), uniform B-spline nets and moving sections, checked and
//! tessellated into the object's mesh when the scene is loaded.
//!
//! Design note: kept apart from [`super::file3d`] so the patch keys, their
//! checks and their defaults live in one place; `file3d` only hands over
//! the raw table, the object's transform and the camera (a tolerance in
//! pixels is measured through them).

use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3};
use serde::Deserialize;

use super::mesh::Mesh;
use super::source::{show, SceneError};
use super::space::Viewport;
use crate::geom::camera::Camera;
use crate::patch::sections::{Section, MAX_SPANS};
use crate::patch::tessellate::{tessellate, Tessellation, Units, View, MAX_DEPTH};
use crate::patch::{bpt, bspline, Patch};

type V3 = [f64; 3];

/// Default tolerance: half a pixel of the projected image.
pub const DEFAULT_TOLERANCE_PIXELS: f64 = 0.5;
/// Smallest tolerance accepted, relative to the patches' extent in world
/// units (below it f64 rounding, not the surface, decides the splits).
const MIN_RELATIVE_TOLERANCE: f64 = 1e-9;
/// Smallest tolerance in pixels.
const MIN_PIXEL_TOLERANCE: f64 = 1e-3;
/// Largest B-spline grid side.
const MAX_GRID: i64 = 4096;

#[derive(Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "lowercase")]
pub enum PatchType {
    Bezier,
    Bspline,
    Section,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPatches {
    #[serde(rename = "type")]
    kind: Option<PatchType>,
    file: Option<String>,
    points: Option<Vec<V3>>,
    rows: Option<i64>,
    columns: Option<i64>,
    wrap_u: Option<bool>,
    wrap_v: Option<bool>,
    section: Option<Vec<V3>>,
    path: Option<Vec<V3>>,
    scale: Option<[f64; 2]>,
    twist: Option<[f64; 2]>,
    spans: Option<i64>,
    tolerance: Option<f64>,
    units: Option<Units>,
    level: Option<i64>,
}

/// Builds the patches an object's `patches` table describes and
/// tessellates them; `path` is the table's key path (`objects[2].patches`),
/// `dir` where a relative `.bpt` path starts.
#[allow(clippy::too_many_arguments)]
pub fn mesh(
    file: &str,
    dir: &Path,
    path: &str,
    raw: &RawPatches,
    transform: &DMat4,
    camera: &Camera,
    viewport: &Viewport,
) -> Result<Mesh, SceneError> {
    let patches = build(file, dir, path, raw)?;
    let how = tessellation(file, path, raw, &patches)?;
    let view = View {
        clip_from_object: camera.clip_from_world() * *transform,
        viewport: [viewport.width, viewport.height],
    };
    tessellate(&patches, &how, Some(&view))
        .map(|t| t.mesh)
        .map_err(|e| SceneError::invalid(file, path, e.to_string()))
}

fn points(file: &str, path: &str, pts: &[V3]) -> Result<Vec<DVec3>, SceneError> {
    pts.iter()
        .enumerate()
        .map(|(i, q)| {
            for (k, c) in q.iter().enumerate() {
                if !c.is_finite() || c.abs() > crate::scene::mesh::MAX_COORDINATE {
                    return Err(SceneError::invalid(
                        file,
                        format!("{path}[{i}][{k}]"),
                        format!("{} is not a finite number within 1e12", show(*c)),
                    ));
                }
            }
            Ok(DVec3::from_array(*q))
        })
        .collect()
}

/// The patches, before tessellation.
pub fn build(
    file: &str,
    dir: &Path,
    path: &str,
    raw: &RawPatches,
) -> Result<Vec<Patch>, SceneError> {
    let kind = raw.kind.unwrap_or(PatchType::Bezier);
    let invalid = |key: &str, m: String| {
        let p = if key.is_empty() {
            path.to_string()
        } else {
            format!("{path}.{key}")
        };
        SceneError::invalid(file, p, m)
    };
    let name = format!("{kind:?}").to_lowercase();
    let keys: [(bool, &str, &[PatchType]); 11] = [
        (raw.file.is_some(), "file", &[PatchType::Bezier]),
        (
            raw.points.is_some(),
            "points",
            &[PatchType::Bezier, PatchType::Bspline],
        ),
        (raw.rows.is_some(), "rows", &[PatchType::Bspline]),
        (raw.columns.is_some(), "columns", &[PatchType::Bspline]),
        (raw.wrap_u.is_some(), "wrap_u", &[PatchType::Bspline]),
        (raw.wrap_v.is_some(), "wrap_v", &[PatchType::Bspline]),
        (raw.section.is_some(), "section", &[PatchType::Section]),
        (raw.path.is_some(), "path", &[PatchType::Section]),
        (raw.scale.is_some(), "scale", &[PatchType::Section]),
        (raw.twist.is_some(), "twist", &[PatchType::Section]),
        (raw.spans.is_some(), "spans", &[PatchType::Section]),
    ];
    for (set, key, kinds) in keys {
        if set && !kinds.contains(&kind) {
            return Err(invalid(key, format!("does not apply to {name} patches")));
        }
    }
    let need = |v: bool, key: &str| {
        if v {
            Ok(())
        } else {
            Err(invalid("", format!("missing `{key}`")))
        }
    };
    match kind {
        PatchType::Bezier => match (&raw.file, &raw.points) {
            (Some(_), Some(_)) => Err(invalid(
                "points",
                "give `file` or `points`, not both".into(),
            )),
            (None, None) => Err(invalid("", "missing `file` or `points`".into())),
            (Some(f), None) => {
                let rel = PathBuf::from(f);
                let full = if rel.is_absolute() {
                    rel
                } else {
                    dir.join(rel)
                };
                bpt::read(&full, f).map_err(|e| invalid("file", e.to_string()))
            }
            (None, Some(pts)) => {
                let q = points(file, &format!("{path}.points"), pts)?;
                if pts.is_empty() || pts.len() % 16 != 0 {
                    return Err(invalid(
                        "points",
                        format!("expected 16 control points per patch, got {}", pts.len()),
                    ));
                }
                Ok(q.chunks(16).map(Patch::from_points).collect())
            }
        },
        PatchType::Bspline => {
            need(raw.points.is_some(), "points")?;
            need(raw.rows.is_some(), "rows")?;
            need(raw.columns.is_some(), "columns")?;
            let side = |key: &str, n: i64| {
                if (1..=MAX_GRID).contains(&n) {
                    Ok(n as usize)
                } else {
                    Err(invalid(
                        key,
                        format!("{n} is out of range (1..={MAX_GRID})"),
                    ))
                }
            };
            let rows = side("rows", raw.rows.unwrap_or_default())?;
            let columns = side("columns", raw.columns.unwrap_or_default())?;
            let pts = raw.points.as_deref().unwrap_or_default();
            let q = points(file, &format!("{path}.points"), pts)?;
            bspline::surface(
                &q,
                rows,
                columns,
                raw.wrap_u.unwrap_or(false),
                raw.wrap_v.unwrap_or(false),
            )
            .map_err(|e| invalid("points", e.to_string()))
        }
        PatchType::Section => {
            need(raw.section.is_some(), "section")?;
            need(raw.path.is_some(), "path")?;
            let four = |key: &str, v: &Option<Vec<V3>>| -> Result<[DVec3; 4], SceneError> {
                let v = v.as_deref().unwrap_or_default();
                if v.len() != 4 {
                    return Err(invalid(
                        key,
                        format!("expected the 4 control points of a cubic, got {}", v.len()),
                    ));
                }
                let q = points(file, &format!("{path}.{key}"), v)?;
                Ok([q[0], q[1], q[2], q[3]])
            };
            let pair = |key: &str, v: Option<[f64; 2]>, d: f64| -> Result<[f64; 2], SceneError> {
                let v = v.unwrap_or([d, d]);
                for (i, x) in v.iter().enumerate() {
                    if !x.is_finite() {
                        return Err(invalid(
                            &format!("{key}[{i}]"),
                            format!("{} is not a finite number", show(*x)),
                        ));
                    }
                }
                Ok(v)
            };
            let spans = raw.spans.unwrap_or(8);
            if !(1..=i64::from(MAX_SPANS)).contains(&spans) {
                return Err(invalid(
                    "spans",
                    format!("{spans} is out of range (1..={MAX_SPANS})"),
                ));
            }
            let scale = pair("scale", raw.scale, 1.0)?;
            if scale.iter().any(|s| *s <= 0.0) {
                return Err(invalid("scale", "both scales must be positive".into()));
            }
            Section {
                curve: four("section", &raw.section)?,
                path: four("path", &raw.path)?,
                scale,
                twist: pair("twist", raw.twist, 0.0)?,
                spans: spans as u32,
            }
            .patches()
            .map_err(|e| invalid("path", e.to_string()))
        }
    }
}

/// The tessellation the table asks for: `level` (uniform) or `tolerance`
/// with `units` (default half a pixel).
pub fn tessellation(
    file: &str,
    path: &str,
    raw: &RawPatches,
    patches: &[Patch],
) -> Result<Tessellation, SceneError> {
    let invalid = |key: &str, m: String| SceneError::invalid(file, format!("{path}.{key}"), m);
    if let Some(level) = raw.level {
        if raw.tolerance.is_some() || raw.units.is_some() {
            let key = if raw.tolerance.is_some() {
                "tolerance"
            } else {
                "units"
            };
            return Err(invalid(
                key,
                "does not apply with `level` (uniform tessellation)".into(),
            ));
        }
        if !(0..=i64::from(MAX_DEPTH)).contains(&level) {
            return Err(invalid(
                "level",
                format!("{level} is out of range (0..={MAX_DEPTH})"),
            ));
        }
        return Ok(Tessellation::Uniform {
            level: level as u32,
        });
    }
    let units = raw.units.unwrap_or(Units::Pixels);
    let tolerance = raw.tolerance.unwrap_or(DEFAULT_TOLERANCE_PIXELS);
    let extent = patches.iter().map(Patch::extent).fold(0.0, f64::max);
    let min = match units {
        Units::Pixels => MIN_PIXEL_TOLERANCE,
        Units::World => extent * MIN_RELATIVE_TOLERANCE,
    };
    if !tolerance.is_finite() || tolerance <= 0.0 || tolerance < min {
        return Err(invalid(
            "tolerance",
            format!(
                "{} must be finite and at least {} ({})",
                show(tolerance),
                show(min),
                match units {
                    Units::Pixels => "pixels",
                    Units::World => "1e-9 of the patches' extent",
                }
            ),
        ));
    }
    Ok(Tessellation::Adaptive { tolerance, units })
}
