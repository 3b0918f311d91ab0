//! Wavefront OBJ files and their MTL material libraries.
//!
//! Design note: the OBJ text is read here, line by line and in `f64`; only
//! the MTL libraries go through `tobj` (after a check of their own, since
//! `tobj` 4.0.5 panics on the legal `Kd 0.5`). A face needs its whole outline
//! (to be cut by ear clipping, not fanned), its line (for messages) and its
//! smoothing group (for normals), none of which `tobj`'s triangulated,
//! per-material, `f32` output keeps; `tobj` also skips unknown statements
//! silently and panics on some out-of-range negative indices. Positions
//! with equal coordinates are shared, so an OBJ that repeats vertices (as
//! exporters do per material or group) stays closed.

use std::collections::HashMap;
use std::path::Path;

use glam::{DVec2, DVec3};

use super::mesh::{Mesh, MeshError, MeshMaterial, MeshTriangle, MAX_COORDINATE};
use super::normals::{corner_normals, Faces, Smoothing};
use super::polygon::triangulate;

/// Loads an OBJ (and its MTL libraries, relative to the OBJ's folder):
/// triangulated, all groups and objects merged into one [`Mesh`].
///
/// - `positions[k - 1]` is the file's vertex `k` (unused vertices are
///   kept); faces use the first vertex with the same coordinates, which
///   re-joins pieces an exporter split apart, so a closed OBJ stays closed.
/// - Normals: a face whose every corner names a `vn` uses those (normalised;
///   zero-length ones stay zero, meaning "use the face normal"). Other faces
///   get computed normals: by smoothing group if the file has any `s`
///   statement (faces in the same non-zero group share averaged normals;
///   `s off`, `s 0` and faces before the first `s` are flat), otherwise by
///   the crease rule with `crease_degrees` (see [`super::normals`]).
/// - Faces of more than three corners are cut by ear clipping in their
///   plane ([`triangulate`]); a face not planar within 1% of its size, or
///   self-intersecting, is an error naming its line and number.
/// - `triangle.material` indexes the returned materials; faces without
///   `usemtl` use one extra material with an empty name and no values,
///   appended last only when needed.
/// - Texture coordinates (`vt` u v) go to [`Mesh::uvs`], per corner (0, 0
///   where a face names none); MTL `map_Kd` names a material's texture.
/// - Points, lines (`p`, `l`, faces with 1–2 vertices), groups and display
///   statements are ignored; zero-area faces are kept.
/// - Errors: an unreadable OBJ or MTL file (with the OS error), an
///   unrecognised or free-form statement, a malformed number or `s` group,
///   a coordinate that is not finite or beyond 1e12, an index of 0 or out
///   of range, a `usemtl` naming no material loaded before it, malformed
///   `Ka`/`Kd`/`Ks`/`Ns`, a face that cannot be triangulated. Other MTL
///   statements are ignored. A file without faces gives a mesh without
///   triangles.
pub fn load_obj(path: &Path, crease_degrees: f64) -> Result<(Mesh, Vec<MeshMaterial>), MeshError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| MeshError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let dir = path.parent().unwrap_or(Path::new(""));
    parse_obj_with(
        &String::from_utf8_lossy(&bytes),
        &file,
        &|name| {
            let mtl_path = dir.join(name);
            let shown = mtl_path.display().to_string();
            match std::fs::read(&mtl_path) {
                Ok(bytes) => Ok((shown, String::from_utf8_lossy(&bytes).into_owned())),
                Err(e) => Err(format!("cannot read MTL library {shown:?}: {e}")),
            }
        },
        crease_degrees,
    )
}

/// The same as [`load_obj`] from OBJ text in memory; `mtl` returns an MTL
/// library's text by the name written after `mtllib` (None: not found), and
/// `file` is the name used in errors.
pub fn parse_obj(
    obj: &str,
    file: &str,
    mtl: &dyn Fn(&str) -> Option<String>,
    crease_degrees: f64,
) -> Result<(Mesh, Vec<MeshMaterial>), MeshError> {
    parse_obj_with(
        obj,
        file,
        &|name| {
            mtl(name)
                .map(|text| (name.to_owned(), text))
                .ok_or_else(|| format!("MTL library {name:?} not found"))
        },
        crease_degrees,
    )
}

/// An MTL source: by `mtllib` name, `(name for messages, text)` or why not.
type MtlSource<'a> = dyn Fn(&str) -> Result<(String, String), String> + 'a;

/// At most 40 characters of user text, quoted and escaped (keeps messages on one line).
fn quote(text: &str) -> String {
    match text.char_indices().nth(40) {
        Some((cut, _)) => format!("{:?}…", &text[..cut]),
        None => format!("{text:?}"),
    }
}

/// The first word of a line and the trimmed rest.
fn split_keyword(line: &str) -> (&str, &str) {
    let line = line.trim();
    match line.find(char::is_whitespace) {
        Some(i) => (&line[..i], line[i..].trim()),
        None => (line, ""),
    }
}

/// OBJ statements that describe nothing this loader uses.
const OBJ_IGNORED: &[&str] = &[
    "vp",
    "o",
    "g",
    "mg",
    "l",
    "p",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "shadow_obj",
    "trace_obj",
    "maplib",
    "usemap",
];
/// OBJ statements for free-form geometry and external commands.
const OBJ_UNSUPPORTED: &[&str] = &[
    "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp",
    "end", "con", "ctech", "stech", "call", "csh",
];

/// A face of three or more corners, as the file wrote it.
struct Face {
    /// 1-based line and face number (counting every `f`).
    line: usize,
    number: usize,
    /// Its corners in [`ObjScan::corner_positions`] and `corner_normals`.
    corners: std::ops::Range<usize>,
    /// Smoothing group (0: flat).
    group: u32,
    /// Index into [`ObjScan::usemtls`] of the `usemtl` in force.
    usemtl: Option<usize>,
}

/// What the line-by-line reading learns from an OBJ file.
struct ObjScan {
    /// `v` records after dividing by w.
    positions: Vec<DVec3>,
    /// For each position, the first position with the same coordinates.
    canonical: Vec<u32>,
    /// `vn` records as written.
    normals: Vec<DVec3>,
    /// `vt` records (u, v; a third coordinate is ignored).
    texcoords: Vec<DVec2>,
    faces: Vec<Face>,
    /// 0-based position index per face corner.
    corner_positions: Vec<u32>,
    /// 0-based normal index per face corner; `NO_NORMAL` where none is named.
    corner_normals: Vec<u32>,
    /// 0-based texture coordinate index per face corner; `NO_NORMAL` where
    /// none is named.
    corner_texcoords: Vec<u32>,
    /// The file has an `s` statement.
    smoothing: bool,
    /// `(line, name)` of each `mtllib` and `usemtl`.
    mtllibs: Vec<(usize, String)>,
    usemtls: Vec<(usize, String)>,
}

const NO_NORMAL: u32 = u32::MAX;

/// Parses `tokens` as `f64` numbers.
fn numbers<const N: usize>(tokens: &[&str], what: &str) -> Result<[f64; N], String> {
    let mut out = [0.0; N];
    for (token, w) in tokens.iter().zip(&mut out) {
        *w = token
            .parse::<f64>()
            .map_err(|_| format!("cannot parse {what} {}", quote(token)))?;
    }
    Ok(out)
}

/// Checks a finished coordinate triple.
fn check_coordinates(values: [f64; 3], what: &str) -> Result<(), String> {
    for w in values {
        if !w.is_finite() {
            return Err(format!("{what} is not finite ({w})"));
        }
        if w.abs() > MAX_COORDINATE {
            return Err(format!(
                "{what} {w:e} is too large (limit {MAX_COORDINATE:e})"
            ));
        }
    }
    Ok(())
}

/// A `v` record: `x y z`, `x y z w` or `x y z r g b`.
fn parse_vertex(rest: &str) -> Result<DVec3, String> {
    let tokens: Vec<&str> = rest.split_whitespace().collect();
    if !matches!(tokens.len(), 3 | 4 | 6) {
        return Err(format!(
            "expected x y z, x y z w or x y z r g b, got {} numbers",
            tokens.len()
        ));
    }
    let mut xyz = numbers::<3>(&tokens[..3], "coordinate")?;
    if tokens.len() == 4 {
        let [w] = numbers::<1>(&tokens[3..], "w")?;
        if !w.is_finite() || w == 0.0 {
            return Err(format!("w must be finite and non-zero (got {w})"));
        }
        xyz = xyz.map(|c| c / w);
    } else if tokens.len() == 6 {
        numbers::<3>(&tokens[3..], "colour component")?;
    }
    check_coordinates(xyz, "coordinate")?;
    Ok(DVec3::from_array(xyz))
}

/// A `vn` record.
fn parse_normal(rest: &str) -> Result<DVec3, String> {
    let tokens: Vec<&str> = rest.split_whitespace().collect();
    if tokens.len() != 3 {
        return Err(format!("expected 3 components, got {}", tokens.len()));
    }
    let xyz = numbers::<3>(&tokens, "component")?;
    check_coordinates(xyz, "component")?;
    Ok(DVec3::from_array(xyz))
}

/// One face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`, checked against the
/// counts so far: its 0-based position, texture coordinate and normal
/// indices.
fn parse_corner(token: &str, counts: [usize; 3]) -> Result<[u32; 3], String> {
    const KINDS: [(&str, &str); 3] = [
        ("vertex", "vertices"),
        ("texture coordinate", "texture coordinates"),
        ("normal", "normals"),
    ];
    let parts: Vec<&str> = token.split('/').collect();
    if parts.len() > 3 || parts[0].is_empty() {
        return Err(format!("malformed vertex reference {}", quote(token)));
    }
    let mut resolved = [NO_NORMAL; 3];
    for (((part, count), (kind, plural)), out) in
        parts.iter().zip(counts).zip(KINDS).zip(&mut resolved)
    {
        if part.is_empty() {
            continue;
        }
        let index: i64 = part
            .parse()
            .map_err(|_| format!("malformed vertex reference {}", quote(token)))?;
        let count = count as i64;
        if index == 0 {
            return Err(format!(
                "{kind} index 0 is invalid (OBJ indices start at 1)"
            ));
        }
        if index > count || index < -count {
            return Err(format!(
                "{kind} index {index} is out of range ({count} {plural} defined before this face)"
            ));
        }
        // Negative indices count back from the last one defined (-1).
        *out = if index > 0 { index - 1 } else { count + index } as u32;
    }
    Ok(resolved)
}

/// A `vt` record: `u`, `u v` or `u v w` (w is ignored; v defaults to 0).
fn parse_texcoord(rest: &str) -> Result<DVec2, String> {
    let tokens: Vec<&str> = rest.split_whitespace().collect();
    if !(1..=3).contains(&tokens.len()) {
        return Err(format!(
            "expected u, u v or u v w, got {} numbers",
            tokens.len()
        ));
    }
    let mut uv = [0.0; 3];
    for (token, out) in tokens.iter().zip(&mut uv) {
        [*out] = numbers::<1>(&[token], "texture coordinate")?;
    }
    check_coordinates(uv, "texture coordinate")?;
    Ok(DVec2::new(uv[0], uv[1]))
}

/// Coordinates as a hash key, with -0.0 and 0.0 equal.
fn key(p: DVec3) -> [u64; 3] {
    (p + DVec3::ZERO).to_array().map(f64::to_bits)
}

fn scan_obj(obj: &str, file: &str) -> Result<ObjScan, MeshError> {
    let fail = |message: String| MeshError::Obj {
        file: file.to_owned(),
        message,
    };
    let mut scan = ObjScan {
        positions: Vec::new(),
        canonical: Vec::new(),
        normals: Vec::new(),
        texcoords: Vec::new(),
        faces: Vec::new(),
        corner_positions: Vec::new(),
        corner_normals: Vec::new(),
        corner_texcoords: Vec::new(),
        smoothing: false,
        mtllibs: Vec::new(),
        usemtls: Vec::new(),
    };
    let mut first_at: HashMap<[u64; 3], u32> = HashMap::new();
    let (mut faces, mut group) = (0usize, 0u32);
    for (index, raw) in obj.lines().enumerate() {
        let line = index + 1;
        let (keyword, rest) = split_keyword(raw);
        match keyword {
            "v" => {
                let vertex = scan.positions.len() + 1;
                let value =
                    parse_vertex(rest).map_err(|m| fail(format!("vertex {vertex}: {m}")))?;
                if scan.positions.len() >= u32::MAX as usize {
                    return Err(fail(format!("vertex {vertex}: too many vertices")));
                }
                let own = scan.positions.len() as u32;
                scan.canonical
                    .push(*first_at.entry(key(value)).or_insert(own));
                scan.positions.push(value);
            }
            "vn" => {
                let normal = scan.normals.len() + 1;
                let value =
                    parse_normal(rest).map_err(|m| fail(format!("normal {normal}: {m}")))?;
                if scan.normals.len() >= u32::MAX as usize - 1 {
                    return Err(fail(format!("normal {normal}: too many normals")));
                }
                scan.normals.push(value);
            }
            "vt" => {
                let number = scan.texcoords.len() + 1;
                let value = parse_texcoord(rest)
                    .map_err(|m| fail(format!("texture coordinate {number}: {m}")))?;
                scan.texcoords.push(value);
            }
            "f" => {
                faces += 1;
                let corners: Vec<&str> = rest.split_whitespace().collect();
                if corners.is_empty() {
                    return Err(fail(format!("face {faces}: no vertices")));
                }
                let counts = [
                    scan.positions.len(),
                    scan.texcoords.len(),
                    scan.normals.len(),
                ];
                let start = scan.corner_positions.len();
                for corner in &corners {
                    let [p, t, n] = parse_corner(corner, counts)
                        .map_err(|m| fail(format!("face {faces}: {m}")))?;
                    scan.corner_positions.push(p);
                    scan.corner_texcoords.push(t);
                    scan.corner_normals.push(n);
                }
                if corners.len() >= 3 {
                    scan.faces.push(Face {
                        line,
                        number: faces,
                        corners: start..scan.corner_positions.len(),
                        group,
                        usemtl: scan.usemtls.len().checked_sub(1),
                    });
                } else {
                    // Points and lines are not drawn.
                    scan.corner_positions.truncate(start);
                    scan.corner_normals.truncate(start);
                    scan.corner_texcoords.truncate(start);
                }
            }
            "s" => {
                scan.smoothing = true;
                group = match rest {
                    "off" => 0,
                    _ => rest.parse().map_err(|_| {
                        fail(format!(
                            "line {line}: s: expected a smoothing group number or `off`, got {}",
                            quote(rest)
                        ))
                    })?,
                };
            }
            "mtllib" | "usemtl" => {
                if rest.is_empty() {
                    return Err(fail(format!("line {line}: {keyword} needs a name")));
                }
                let list = if keyword == "mtllib" {
                    &mut scan.mtllibs
                } else {
                    &mut scan.usemtls
                };
                list.push((line, rest.to_owned()));
            }
            _ if keyword.is_empty()
                || keyword.starts_with('#')
                || OBJ_IGNORED.contains(&keyword) => {}
            _ if OBJ_UNSUPPORTED.contains(&keyword) => {
                return Err(fail(format!(
                    "line {line}: unsupported statement {} (free-form geometry, call and csh are not handled)",
                    quote(keyword)
                )));
            }
            _ => {
                return Err(fail(format!(
                    "line {line}: unrecognised statement {}",
                    quote(keyword)
                )));
            }
        }
    }
    Ok(scan)
}

/// Checks the MTL statements the loader uses and returns a copy holding only
/// them (`Kd r` expanded to `Kd r r r`); everything else is ignored.
fn clean_mtl(file: &str, text: &str) -> Result<String, MeshError> {
    let mut clean = String::with_capacity(text.len());
    for (index, raw) in text.lines().enumerate() {
        let fail = |message: String| MeshError::Mtl {
            file: file.to_owned(),
            message: format!("line {}: {message}", index + 1),
        };
        let (keyword, rest) = split_keyword(raw);
        let tokens: Vec<&str> = rest.split_whitespace().collect();
        let canonical = match keyword.to_ascii_lowercase().as_str() {
            "newmtl" => "newmtl",
            "ka" => "Ka",
            "kd" => "Kd",
            "ks" => "Ks",
            "ns" => "Ns",
            "map_kd" => "map_Kd",
            _ => "",
        };
        match canonical {
            "newmtl" if rest.is_empty() => return Err(fail("newmtl needs a name".into())),
            "newmtl" => {
                clean.push_str("newmtl ");
                clean.push_str(rest);
            }
            // A `map_Kd` naming no file names no texture.
            "map_Kd" if rest.is_empty() => {}
            "map_Kd" if rest.starts_with('-') => {
                return Err(fail(format!(
                    "map_Kd: options such as {} are not supported",
                    quote(tokens[0])
                )))
            }
            "map_Kd" => {
                clean.push_str("map_Kd ");
                clean.push_str(rest);
            }
            "Ka" | "Kd" | "Ks" | "Ns" => {
                let wanted: &[usize] = if canonical == "Ns" { &[1] } else { &[1, 3] };
                if !wanted.contains(&tokens.len()) {
                    let numbers = if canonical == "Ns" {
                        "1 number"
                    } else {
                        "1 or 3 numbers"
                    };
                    return Err(fail(format!(
                        "{canonical}: expected {numbers}, got {}",
                        tokens.len()
                    )));
                }
                for token in &tokens {
                    let value: f64 = token.parse().map_err(|_| {
                        fail(format!("{canonical}: cannot parse number {}", quote(token)))
                    })?;
                    if !(value.is_finite() && (0.0..=MAX_COORDINATE).contains(&value)) {
                        return Err(fail(format!(
                            "{canonical}: {value} is not in [0, {MAX_COORDINATE:e}]"
                        )));
                    }
                }
                let pass = if tokens.len() == 1 && canonical != "Ns" {
                    [tokens[0]; 3].join(" ")
                } else {
                    tokens.join(" ")
                };
                clean.push_str(canonical);
                clean.push(' ');
                clean.push_str(&pass);
            }
            _ => {}
        }
        clean.push('\n');
    }
    Ok(clean)
}

/// The shortest decimal that reads back as `value` in `f32`, in `f64`
/// (so an MTL's `0.8` becomes 0.8 rather than 0.800000011920929).
fn decimal(value: f32) -> f64 {
    value.to_string().parse().unwrap_or(value as f64)
}

/// One loaded MTL library: where its materials start in the merged list,
/// and each name's material within it (the last definition wins, as in tobj).
struct Library {
    line: usize,
    first: usize,
    names: HashMap<String, usize>,
}

/// Loads every `mtllib` in order into one material list.
fn load_libraries(
    scan: &ObjScan,
    file: &str,
    mtl: &MtlSource,
) -> Result<(Vec<MeshMaterial>, Vec<Library>), MeshError> {
    let mut materials = Vec::new();
    let mut libraries = Vec::new();
    for (line, name) in &scan.mtllibs {
        let (shown, text) = mtl(name).map_err(|reason| MeshError::Obj {
            file: file.to_owned(),
            message: format!("line {line}: {reason}"),
        })?;
        let clean = clean_mtl(&shown, &text)?;
        let (loaded, names) =
            tobj::load_mtl_buf(&mut clean.as_bytes()).map_err(|e| MeshError::Mtl {
                file: shown.clone(),
                message: format!("MTL reader: {e}"),
            })?;
        libraries.push(Library {
            line: *line,
            first: materials.len(),
            names: names.into_iter().collect(),
        });
        let colour = |c: [f32; 3]| DVec3::from_array(c.map(decimal));
        // Texture files are relative to the MTL file's folder.
        let folder = Path::new(&shown).parent().unwrap_or(Path::new(""));
        materials.extend(loaded.iter().map(|m| {
            MeshMaterial {
                name: m.name.clone(),
                ka: m.ambient.map(colour),
                kd: m.diffuse.map(colour),
                ks: m.specular.map(colour),
                ns: m.shininess.map(decimal),
                texture: m
                    .diffuse_texture
                    .as_ref()
                    .map(|t| folder.join(t).display().to_string()),
            }
        }));
    }
    Ok((materials, libraries))
}

fn parse_obj_with(
    obj: &str,
    file: &str,
    mtl: &MtlSource,
    crease_degrees: f64,
) -> Result<(Mesh, Vec<MeshMaterial>), MeshError> {
    let scan = scan_obj(obj, file)?;
    let fail = |message: String| MeshError::Obj {
        file: file.to_owned(),
        message,
    };
    let (mut materials, libraries) = load_libraries(&scan, file, mtl)?;
    // The material each `usemtl` names: the latest library before its line
    // that defines it.
    let mut chosen = Vec::with_capacity(scan.usemtls.len());
    for (line, name) in &scan.usemtls {
        let found = libraries
            .iter()
            .rev()
            .filter(|lib| lib.line < *line)
            .find_map(|lib| lib.names.get(name).map(|i| (lib.first + i) as u32));
        chosen.push(found.ok_or_else(|| {
            fail(format!(
                "line {line}: usemtl {}: no such material in the MTL libraries loaded before this line",
                quote(name)
            ))
        })?);
    }
    let default_material = materials.len() as u32;

    // Faces with a normal at every corner use the file's; the others are
    // computed below, over canonical positions (so adjacency is by value).
    let has_normals = |f: &Face| {
        scan.corner_normals[f.corners.clone()]
            .iter()
            .all(|&n| n != NO_NORMAL)
    };
    let mut computed_corners = Vec::new();
    let mut starts = vec![0];
    let mut groups = Vec::new();
    for f in scan.faces.iter().filter(|f| !has_normals(f)) {
        computed_corners.extend(
            scan.corner_positions[f.corners.clone()]
                .iter()
                .map(|&p| scan.canonical[p as usize]),
        );
        starts.push(computed_corners.len());
        groups.push(f.group);
    }
    let rule = if scan.smoothing {
        Smoothing::Groups(&groups)
    } else {
        Smoothing::Crease(crease_degrees)
    };
    let (computed, computed_of) = corner_normals(
        &scan.positions,
        Faces {
            corners: &computed_corners,
            starts: &starts,
        },
        rule,
    );
    let file_normals = scan.normals.len() as u32;
    let mut normals: Vec<DVec3> = scan
        .normals
        .iter()
        .map(|n| n.try_normalize().unwrap_or(DVec3::ZERO))
        .collect();
    normals.extend(computed);

    let mut triangles = Vec::new();
    let mut uvs = Vec::new();
    let mut need_default = false;
    let mut next_computed = 0;
    for face in &scan.faces {
        let corners = face.corners.clone();
        let points: Vec<DVec3> = scan.corner_positions[corners.clone()]
            .iter()
            .map(|&p| scan.positions[p as usize])
            .collect();
        let cut = triangulate(&points)
            .map_err(|e| fail(format!("line {}: face {}: {e}", face.line, face.number)))?;
        let normal_of: Vec<u32> = if has_normals(face) {
            scan.corner_normals[corners.clone()].to_vec()
        } else {
            let n = corners.len();
            next_computed += n;
            computed_of[next_computed - n..next_computed]
                .iter()
                .map(|&i| file_normals + i)
                .collect()
        };
        let material = match face.usemtl {
            Some(u) => chosen[u],
            None => {
                need_default = true;
                default_material
            }
        };
        let texcoord = |k: usize| match scan.corner_texcoords[corners.start + k] {
            NO_NORMAL => DVec2::ZERO,
            t => scan.texcoords[t as usize],
        };
        for t in cut {
            uvs.push(t.map(texcoord));
            triangles.push(MeshTriangle {
                positions: t
                    .map(|k| scan.canonical[scan.corner_positions[corners.start + k] as usize]),
                normals: t.map(|k| normal_of[k]),
                material,
            });
        }
    }
    if need_default {
        materials.push(MeshMaterial {
            name: String::new(),
            ka: None,
            kd: None,
            ks: None,
            ns: None,
            texture: None,
        });
    }
    Ok((
        Mesh {
            positions: scan.positions,
            normals,
            triangles,
            // No `vt` on any face: no texture coordinates at all.
            uvs: if scan.corner_texcoords.iter().all(|&t| t == NO_NORMAL) {
                Vec::new()
            } else {
                uvs
            },
        },
        materials,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::normals::DEFAULT_CREASE_DEGREES;
    use rand::{Rng, SeedableRng};

    const CREASE: f64 = DEFAULT_CREASE_DEGREES;

    fn corners(m: &Mesh, t: &MeshTriangle) -> [DVec3; 3] {
        t.positions.map(|i| m.positions[i as usize])
    }

    /// Unnormalised face normal (twice the area).
    fn face_normal(m: &Mesh, t: &MeshTriangle) -> DVec3 {
        let [a, b, c] = corners(m, t);
        (b - a).cross(c - a)
    }

    fn centroid(m: &Mesh, t: &MeshTriangle) -> DVec3 {
        let [a, b, c] = corners(m, t);
        (a + b + c) / 3.0
    }

    /// Outward orientation for a convex mesh around `centre`.
    fn check_convex_outward(m: &Mesh, centre: DVec3, what: &str) {
        for t in &m.triangles {
            let d = face_normal(m, t).dot(centroid(m, t) - centre);
            assert!(d > 0.0, "{what}: triangle {t:?} faces inward");
        }
    }

    /// Every corner's normal is its triangle's unit face normal.
    fn check_flat(m: &Mesh, what: &str) {
        for t in &m.triangles {
            let f = face_normal(m, t).normalize();
            for &n in &t.normals {
                let n = m.normals[n as usize];
                assert!(
                    (n - f).length() < 1e-12,
                    "{what}: {n} is not the face normal {f}"
                );
            }
        }
    }

    fn parse(obj: &str, file: &str) -> (Mesh, Vec<MeshMaterial>) {
        parse_obj(obj, file, &no_mtl, CREASE).unwrap_or_else(|e| panic!("{e}"))
    }

    fn no_mtl(_: &str) -> Option<String> {
        None
    }

    const TETRA_MTL: &str = "\
# two materials
newmtl red
Ka 0.1 0.0 0.0
Kd 0.8 0.1 0.1
Ks 0.5 0.5 0.5
Ns 64
newmtl grey
Kd 0.5
";

    fn tetra_mtl(name: &str) -> Option<String> {
        (name == "tetra.mtl").then(|| TETRA_MTL.to_owned())
    }

    #[test]
    fn texture_coordinates_and_map_kd() {
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 2 0\nvt 2 3 0\n\
                   usemtl t\nf 1/1 2/2 3/3 4\n";
        let mtl = |_: &str| Some("newmtl t\nKd 1 1 1\nmap_Kd tex/wood.png\n".to_owned());
        let (m, mats) = parse_obj(obj, "q.obj", &mtl, CREASE).unwrap();
        assert_eq!(m.uvs.len(), m.triangles.len());
        // Each corner keeps its own vt; the corner without one reads (0, 0).
        let mut seen: Vec<(u32, DVec2)> = Vec::new();
        for (t, uv) in m.triangles.iter().zip(&m.uvs) {
            seen.extend(t.positions.iter().copied().zip(uv.iter().copied()));
        }
        let uv_of = |p: u32| seen.iter().find(|s| s.0 == p).unwrap().1;
        assert_eq!(uv_of(1), DVec2::new(2.0, 0.0));
        assert_eq!(uv_of(2), DVec2::new(2.0, 3.0));
        assert_eq!(uv_of(3), DVec2::ZERO);
        assert_eq!(mats[0].texture.as_deref(), Some("tex/wood.png"));
        // No vt at all: no texture coordinates.
        let (plain, _) = parse_obj(
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            "p.obj",
            &no_mtl,
            CREASE,
        )
        .unwrap();
        assert!(plain.uvs.is_empty());
        // Malformed vt and map_Kd options are errors naming the record.
        let e = parse_obj("vt 0 x\n", "p.obj", &no_mtl, CREASE)
            .unwrap_err()
            .to_string();
        assert!(e.contains("texture coordinate 1"), "{e}");
        let opts = |_: &str| Some("newmtl t\nmap_Kd -s 2 2 wood.png\n".to_owned());
        let e = parse_obj("mtllib m.mtl\n", "p.obj", &opts, CREASE)
            .unwrap_err()
            .to_string();
        assert!(e.contains("map_Kd: options"), "{e}");
    }

    #[test]
    fn obj_tetrahedron_with_materials_and_normals() {
        let obj = "\
mtllib tetra.mtl
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
vn -1 -1 -1
vn 1 1 1
vn 0 0 -2
vn 0 0 0
usemtl red
f 1//3 3//3 2//3
f 1//1 2//1 4//1
usemtl grey
f 1/1/1 4//1 3//1
f -3//2 -2//2 -1//4
";
        let err = parse_obj(obj, "tetra.obj", &tetra_mtl, CREASE).unwrap_err();
        assert!(
            err.to_string()
                .contains("texture coordinate index 1 is out of range"),
            "{err}"
        );
        let obj = obj.replace("1/1/1", "1//1");
        let (m, mats) = parse_obj(&obj, "tetra.obj", &tetra_mtl, CREASE).unwrap();
        assert_eq!(
            (m.positions.len(), m.normals.len(), m.triangles.len()),
            (4, 4, 4)
        );
        assert!(m.is_closed());
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-12);
        assert_eq!(m.positions[3], DVec3::Z);
        assert_eq!(m.triangles[0].positions, [0, 2, 1]);
        assert_eq!(m.triangles[0].normals, [2, 2, 2]);
        assert_eq!(m.triangles[3].positions, [1, 2, 3]);
        assert_eq!(m.triangles[3].normals, [1, 1, 3]);
        assert_eq!(m.normals[2], DVec3::NEG_Z, "normals are normalised");
        assert_eq!(m.normals[3], DVec3::ZERO, "zero-length normal kept as zero");
        assert_eq!(
            m.triangles.iter().map(|t| t.material).collect::<Vec<_>>(),
            [0, 0, 1, 1]
        );
        assert_eq!(mats.len(), 2);
        assert_eq!(mats[0].name, "red");
        assert_eq!(mats[0].ka, Some(DVec3::new(0.1, 0.0, 0.0)));
        assert_eq!(mats[0].kd, Some(DVec3::new(0.8, 0.1, 0.1)));
        assert_eq!(mats[0].ks, Some(DVec3::splat(0.5)));
        assert_eq!(mats[0].ns, Some(64.0));
        // `Kd 0.5` (which would make tobj panic) means grey.
        assert_eq!(mats[1].kd, Some(DVec3::splat(0.5)));
        assert_eq!((mats[1].ka, mats[1].ks, mats[1].ns), (None, None, None));
    }

    #[test]
    fn obj_missing_normals_are_computed() {
        // A tetrahedron: its faces turn by 109.5° at every edge.
        let obj =
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 5 5 5\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
        let (m, mats) = parse(obj, "t.obj");
        assert!(m.is_closed() && m.signed_volume() > 0.0);
        check_flat(&m, "tetrahedron");
        assert_eq!(m.normals.len(), 4, "one normal per face");
        assert!(m.triangles.iter().all(|t| t.material == 0));
        // Faces without usemtl get the extra default material.
        assert_eq!(mats.len(), 1);
        assert_eq!(mats[0].name, "");
        // Back-to-back faces keep their own normals.
        let flat = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 2\n";
        let (m, _) = parse(flat, "flat.obj");
        check_flat(&m, "back to back");
        // A zero-area face gets zero normals (the renderer drops it).
        let (m, _) = parse("v 0 0 0\nv 1 0 0\nf 1 2 1\n", "zero.obj");
        assert_eq!(m.normals, [DVec3::ZERO]);
        // One corner without a normal: that face's normals are computed,
        // after the file's own; a face with all of them keeps the file's.
        let mixed = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 -1\nf 1//1 2//1 3\nf 1//1 2//1 3//1\n";
        let (m, _) = parse(mixed, "mixed.obj");
        assert_eq!(m.normals, [DVec3::NEG_Z, DVec3::Z]);
        assert_eq!(m.triangles[0].normals, [1, 1, 1]);
        assert_eq!(m.triangles[1].normals, [0, 0, 0]);
    }

    /// A cube as 8 shared vertices and 6 quads, counter-clockwise from
    /// outside, with `head` before the faces and `s` lines from `groups`
    /// (one per face, None for no statement).
    fn cube_obj(groups: [Option<&str>; 6]) -> String {
        let mut obj = String::new();
        for i in 0..8 {
            obj += &format!("v {} {} {}\n", i & 1, i >> 1 & 1, i >> 2 & 1);
        }
        let quads = [
            "1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6",
        ];
        for (q, g) in quads.iter().zip(groups) {
            if let Some(g) = g {
                obj += &format!("s {g}\n");
            }
            obj += &format!("f {q}\n");
        }
        obj
    }

    #[test]
    fn a_cube_without_normals_has_flat_faces() {
        let (m, _) = parse(&cube_obj([None; 6]), "cube.obj");
        assert!(m.is_closed() && m.signed_volume() == 1.0);
        check_flat(&m, "cube");
        assert_eq!(m.normals.len(), 6);
        // Each face's two triangles share its one normal, an axis.
        for pair in m.triangles.chunks(2) {
            let n = m.normals[pair[0].normals[0] as usize];
            assert_eq!(n.abs().max_element(), 1.0);
            assert!(pair.iter().all(|t| t.normals == [pair[0].normals[0]; 3]));
        }
        // Above 90° every corner is shared by its three faces.
        let (m, _) = parse_obj(&cube_obj([None; 6]), "cube.obj", &no_mtl, 91.0).unwrap();
        assert_eq!(m.normals.len(), 8);
        for t in &m.triangles {
            for (p, n) in t.positions.iter().zip(t.normals) {
                let want = (m.positions[*p as usize] - DVec3::splat(0.5)).normalize();
                assert!((m.normals[n as usize] - want).length() < 1e-15);
            }
        }
    }

    /// A closed cylinder about y (radius 1, height 2, `n` sides): side
    /// quads, then the two caps as n-gons, with `side` and `cap` written
    /// before them (e.g. `s 1`).
    fn cylinder_obj(n: usize, side: &str, cap: &str) -> String {
        let mut obj = String::new();
        for y in [-1.0, 1.0] {
            for j in 0..n {
                let a = std::f64::consts::TAU * j as f64 / n as f64;
                obj += &format!("v {} {y} {}\n", a.cos(), -a.sin());
            }
        }
        // Bottom ring 1..=n, top ring n+1..=2n, counter-clockwise about +y.
        obj += side;
        for j in 0..n {
            let k = (j + 1) % n;
            obj += &format!("f {} {} {} {}\n", j + 1, k + 1, n + k + 1, n + j + 1);
        }
        obj += cap;
        let bottom: Vec<String> = (0..n).rev().map(|j| (j + 1).to_string()).collect();
        let top: Vec<String> = (0..n).map(|j| (n + j + 1).to_string()).collect();
        obj += &format!("f {}\nf {}\n", bottom.join(" "), top.join(" "));
        obj
    }

    /// The cylinder's sides are smooth (radial normals) and its caps flat.
    fn check_cylinder(m: &Mesh, sides: usize, what: &str) {
        assert!(m.is_closed() && m.signed_volume() > 0.0, "{what}");
        let (side, caps) = m.triangles.split_at(2 * sides);
        for t in side {
            for (&p, &n) in t.positions.iter().zip(&t.normals) {
                let p = m.positions[p as usize];
                let radial = DVec3::new(p.x, 0.0, p.z).normalize();
                let n = m.normals[n as usize];
                assert!(
                    (n - radial).length() < 1e-12,
                    "{what}: side normal {n} at {p}"
                );
            }
        }
        for t in caps {
            let y = m.positions[t.positions[0] as usize].y;
            for &n in &t.normals {
                let n = m.normals[n as usize];
                assert!(
                    (n - DVec3::new(0.0, y, 0.0)).length() < 1e-12,
                    "{what}: cap {n}"
                );
            }
        }
        assert_eq!(caps.len(), 2 * (sides - 2), "{what}");
    }

    #[test]
    fn a_cylinder_is_smooth_on_its_side_and_flat_on_its_caps() {
        // 16 sides turn by 22.5° (below 40°); the rims by 90°.
        let (m, _) = parse(&cylinder_obj(16, "", ""), "cylinder.obj");
        check_cylinder(&m, 16, "crease");
        // The same by smoothing groups, whatever the crease angle.
        let grouped = cylinder_obj(16, "s 1\n", "s off\n");
        let (m, _) = parse_obj(&grouped, "cylinder.obj", &no_mtl, 0.0).unwrap();
        check_cylinder(&m, 16, "groups");
        // Below 22.5° the side is faceted too.
        let (m, _) = parse_obj(&cylinder_obj(16, "", ""), "c.obj", &no_mtl, 20.0).unwrap();
        check_flat(&m, "crease 20");
    }

    #[test]
    fn smoothing_groups_are_shared_within_a_group_only() {
        // Bottom and front in group 1, top in group 2 on its own, back in
        // group 1 again but touching the front only along no edge... it
        // shares the positions 3, 4 with the bottom; the sides are flat.
        let obj = cube_obj([
            Some("1"),
            Some("2"),
            Some("1"),
            Some("3"),
            Some("off"),
            Some("0"),
        ]);
        let (m, _) = parse(&obj, "groups.obj");
        let corner_normal = |face: usize, position: usize| {
            // Faces are 2 triangles each; find the corner with `position`.
            m.triangles[2 * face..2 * face + 2]
                .iter()
                .flat_map(|t| t.positions.iter().zip(t.normals))
                .find(|(&p, _)| p as usize == position)
                .map(|(_, n)| m.normals[n as usize])
                .unwrap()
        };
        // Positions 0 and 1 (x = 0, 1 at y = z = 0) join bottom and front.
        let blend = DVec3::new(0.0, -1.0, -1.0).normalize();
        for p in [0, 1] {
            assert!((corner_normal(0, p) - blend).length() < 1e-15);
            assert!((corner_normal(2, p) - blend).length() < 1e-15);
        }
        // The bottom's other corners touch no other group-1 face.
        assert_eq!(corner_normal(0, 2), DVec3::NEG_Z);
        assert_eq!(corner_normal(0, 3), DVec3::NEG_Z);
        // Top (group 2) and back (group 3) share an edge but no group.
        assert_eq!(corner_normal(1, 6), DVec3::Z);
        assert_eq!(corner_normal(3, 6), DVec3::Y);
        // `s off` and `s 0` faces are flat next to smooth ones.
        assert_eq!(corner_normal(4, 0), DVec3::NEG_X);
        assert_eq!(corner_normal(5, 1), DVec3::X);
        // One group over the whole cube smooths across its 90° edges.
        let (m, _) = parse(
            &cube_obj([Some("1"), None, None, None, None, None]),
            "g.obj",
        );
        assert_eq!(m.normals.len(), 8);
    }

    #[test]
    fn obj_polygons_groups_and_ignored_statements() {
        let obj = "\
# a unit square pyramid split into groups, with noise that is ignored
o pyramid
s 1
v 0 0 0
v 1 0 0
v 1 0 1
v 0 0 1
v 0.5 1 0.5 1.0
vt 0 0
vt 1 0 0
g base
f 1/1 2/2 3/1 4/2
g sides
f 1 5 2
f 2 5 3
l 1 2 3
p 5
f 1 2
g other
f 3 5 4
f 4 5 1
";
        let (m, mats) = parse_obj(obj, "pyr.obj", &no_mtl, CREASE).unwrap();
        assert_eq!(m.triangles.len(), 6);
        assert!(m.is_closed(), "groups are joined back together");
        assert!((m.signed_volume() - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(mats.len(), 1);
        // w divides, CRLF is fine, empty file is an empty mesh.
        let (m, _) = parse_obj("v 2 4 6 2\r\nf 1 1 1\r\n", "w.obj", &no_mtl, CREASE).unwrap();
        assert_eq!(m.positions[0], DVec3::new(1.0, 2.0, 3.0));
        let (m, mats) = parse_obj("# nothing\n\nv 1 2 3\n", "empty.obj", &no_mtl, CREASE).unwrap();
        assert!(m.triangles.is_empty() && mats.is_empty());
        assert_eq!(m.positions.len(), 1);
    }

    fn obj_error(obj: &str) -> String {
        parse_obj(obj, "box.obj", &tetra_mtl, CREASE)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn obj_errors_name_file_and_element() {
        let cases = [
            ("v 0 0 0\nv 1 0 0\nv nan 1 0\n", "box.obj: vertex 3: coordinate is not finite (NaN)"),
            ("v 0 0 inf\n", "box.obj: vertex 1: coordinate is not finite (inf)"),
            ("v 0 0 2e12\n", "box.obj: vertex 1: coordinate 2e12 is too large (limit 1e12)"),
            ("v 0 0\n", "box.obj: vertex 1: expected x y z, x y z w or x y z r g b, got 2 numbers"),
            ("v 0 0 x\n", "box.obj: vertex 1: cannot parse coordinate \"x\""),
            ("v 0 0 1 0\n", "box.obj: vertex 1: w must be finite and non-zero (got 0)"),
            ("vn 0 nan 1\n", "box.obj: normal 1: component is not finite (NaN)"),
            ("v 0 0 0\nv 1 0 0\nf 1 2 3\n", "box.obj: face 1: vertex index 3 is out of range (2 vertices defined before this face)"),
            ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 -4\n", "box.obj: face 1: vertex index -4 is out of range (3 vertices defined before this face)"),
            ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n", "box.obj: face 1: vertex index 0 is invalid (OBJ indices start at 1)"),
            ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1//9 2 3\n", "box.obj: face 1: normal index 9 is out of range (0 normals defined before this face)"),
            ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1/-99 2 3\n", "box.obj: face 1: texture coordinate index -99 is out of range (0 texture coordinates defined before this face)"),
            ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1/2/3/4 2 3\n", "box.obj: face 1: malformed vertex reference \"1/2/3/4\""),
            ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 three\n", "box.obj: face 1: malformed vertex reference \"three\""),
            ("f\n", "box.obj: face 1: no vertices"),
            ("v 0 0 0\nhello world\n", "box.obj: line 2: unrecognised statement \"hello\""),
            ("surf 0 1 0 1 1 2 3\n", "box.obj: line 1: unsupported statement \"surf\" (free-form geometry, call and csh are not handled)"),
            ("mtllib missing.mtl\n", "box.obj: line 1: MTL library \"missing.mtl\" not found"),
            ("mtllib tetra.mtl\nusemtl blue\n", "box.obj: line 2: usemtl \"blue\": no such material in the MTL libraries loaded before this line"),
            ("usemtl red\nmtllib tetra.mtl\n", "box.obj: line 1: usemtl \"red\": no such material in the MTL libraries loaded before this line"),
            ("usemtl\n", "box.obj: line 1: usemtl needs a name"),
            ("s smooth\n", "box.obj: line 1: s: expected a smoothing group number or `off`, got \"smooth\""),
            ("s -1\n", "box.obj: line 1: s: expected a smoothing group number or `off`, got \"-1\""),
            (
                "v 0 0 0\nv 1 0 0\nv 1 1 0.5\nv 0 1 0\n\nf 1 2 3\nf 1 2 3 4\n",
                "box.obj: line 7: face 2: not planar: corner 1 lies 1.179e-1 from the face's plane, more than 1% of the face's size (1.500e0)",
            ),
            (
                "v 0 0 0\nv 1 1 0\nv 1 0 0\nv 0 2 0\nf 1 2 3 4\n",
                "box.obj: line 5: face 1: self-intersecting: edge 1 meets edge 3",
            ),
            (
                "v 0 0 0\nv 1 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 4\n",
                "box.obj: line 5: face 1: self-intersecting: its signed area is zero",
            ),
        ];
        for (obj, expected) in cases {
            assert_eq!(obj_error(obj), expected);
        }
        // Read in f64: w brings a coordinate beyond f32's range back in.
        let (m, _) = parse("v 0 0 1e39 1e30\n", "w.obj");
        assert_eq!(m.positions[0].z, 1e39 / 1e30);
        let long = format!("{}\n", "x".repeat(500));
        let text = obj_error(&long);
        assert!(text.len() < 120 && text.contains("line 1"), "{text}");
    }

    #[test]
    fn mtl_errors_name_the_mtl_file() {
        let cases = [
            (
                "newmtl a\nKd 0.5 0.5\n",
                "bad.mtl: line 2: Kd: expected 1 or 3 numbers, got 2",
            ),
            (
                "newmtl a\nKs 0.5 nan 0.5\n",
                "bad.mtl: line 2: Ks: NaN is not in [0, 1e12]",
            ),
            (
                "newmtl a\nKa spectral file.rfl\n",
                "bad.mtl: line 2: Ka: expected 1 or 3 numbers, got 2",
            ),
            (
                "newmtl a\nNs\n",
                "bad.mtl: line 2: Ns: expected 1 number, got 0",
            ),
            (
                "newmtl a\nNs high\n",
                "bad.mtl: line 2: Ns: cannot parse number \"high\"",
            ),
            ("newmtl\n", "bad.mtl: line 1: newmtl needs a name"),
        ];
        for (mtl, expected) in cases {
            let text = mtl.to_owned();
            let source = move |name: &str| (name == "bad.mtl").then(|| text.clone());
            let err = parse_obj("mtllib bad.mtl\n", "box.obj", &source, CREASE).unwrap_err();
            assert_eq!(err.to_string(), expected);
        }
        // Other statements (an empty map_Kd, PBR extensions, garbage) are ignored.
        let lenient =
            |_: &str| Some("newmtl a\nmap_Kd\nPr 0.5\nillum x\nwhatever\nkd 1 0 0\n".to_owned());
        let (_, mats) = parse_obj("mtllib x.mtl\n", "box.obj", &lenient, CREASE).unwrap();
        assert_eq!(mats[0].kd, Some(DVec3::X));
    }

    #[test]
    fn load_obj_reports_unreadable_files() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        let err = load_obj(&dir.join("no-such.obj"), CREASE).unwrap_err();
        let text = err.to_string();
        assert!(matches!(err, MeshError::Io { .. }));
        assert!(
            text.contains("no-such.obj: cannot read file:") && !text.contains('\n'),
            "{text}"
        );
        // An OBJ whose MTL library is missing names the MTL file.
        let tmp = std::env::temp_dir().join(format!("trazo-mesh-test-{}", std::process::id()));
        std::fs::create_dir_all(&tmp).unwrap();
        let obj = tmp.join("lonely.obj");
        std::fs::write(&obj, "mtllib gone.mtl\nv 0 0 0\n").unwrap();
        let text = load_obj(&obj, CREASE).unwrap_err().to_string();
        std::fs::remove_dir_all(&tmp).unwrap();
        assert!(
            text.contains("lonely.obj: line 1: cannot read MTL library")
                && text.contains("gone.mtl"),
            "{text}"
        );
    }

    #[test]
    fn assets_load_closed_and_outward() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        let (gem, mats) = load_obj(&dir.join("gem.obj"), CREASE).unwrap();
        assert_eq!((gem.positions.len(), gem.normals.len()), (17, 25));
        assert_eq!(gem.triangles.len(), 6 + 16 + 8);
        assert!(gem.is_closed() && gem.signed_volume() > 0.0);
        assert_eq!(
            mats.iter().map(|m| m.name.as_str()).collect::<Vec<_>>(),
            ["crown", "pavilion"]
        );
        assert_eq!(mats[0].ns, Some(200.0));
        check_convex_outward(&gem, DVec3::ZERO, "gem");
        for t in &gem.triangles {
            let f = face_normal(&gem, t).normalize();
            for &ni in &t.normals {
                assert!(
                    gem.normals[ni as usize].dot(f) > 0.999999,
                    "gem normals are flat"
                );
            }
        }

        let (house, mats) = load_obj(&dir.join("house.obj"), CREASE).unwrap();
        assert_eq!(house.positions.len(), 10);
        assert_eq!(house.triangles.len(), 2 + 3 + 3 + 2 + 2 + 2 + 2);
        assert!(house.is_closed() && house.signed_volume() > 0.0);
        // Body 2 × 1.2 × 3 plus a prism roof ½ · 2 · 0.8 · 3.
        assert!((house.signed_volume() - (7.2 + 2.4)).abs() < 1e-9);
        check_convex_outward(&house, DVec3::new(0.0, 1.0, 0.0), "house");
        assert_eq!(mats.len(), 3, "plaster, tiles, stone; every face has one");
        assert!(house
            .normals
            .iter()
            .all(|n| (n.length() - 1.0).abs() < 1e-12));
        // Every edge of the house turns by more than 40°: flat faces.
        check_flat(&house, "house");
    }

    #[test]
    fn random_obj_text_never_panics() {
        let words = [
            "v",
            "vn",
            "vt",
            "f",
            "l",
            "p",
            "g",
            "o",
            "s",
            "usemtl",
            "mtllib",
            "#",
            "1",
            "-1",
            "2",
            "0",
            "3/1",
            "1//1",
            "-2/-1/-1",
            "1/1/1",
            "0.5",
            "nan",
            "1e40",
            "x",
            "tetra.mtl",
            "red",
            "//",
            "/",
            "99",
            "-99",
            "\t",
            "4",
        ];
        let mut rng = rand_pcg::Pcg64::seed_from_u64(42);
        for _ in 0..3000 {
            let mut text = String::new();
            for _ in 0..rng.random_range(0..12) {
                for _ in 0..rng.random_range(0..6) {
                    text.push_str(words[rng.random_range(0..words.len())]);
                    text.push(' ');
                }
                text.push('\n');
            }
            match parse_obj(&text, "fuzz.obj", &tetra_mtl, CREASE) {
                Ok((m, mats)) => {
                    for t in &m.triangles {
                        assert!(t
                            .positions
                            .iter()
                            .all(|&i| (i as usize) < m.positions.len()));
                        assert!(t.normals.iter().all(|&i| (i as usize) < m.normals.len()));
                        assert!((t.material as usize) < mats.len());
                    }
                }
                Err(e) => assert!(!e.to_string().contains('\n')),
            }
        }
    }
}
