//! glTF 2.0 files: `.gltf` with external or embedded (`data:`) buffers, and
//! binary `.glb`.
//!
//! Design note: the `gltf` crate parses and validates the JSON (indices in
//! range, enum values, required extensions), with its `import` feature off,
//! since that decodes textures trazo does not draw. Buffers and accessors are
//! read here instead of through the crate's readers, which index slices
//! without checking strides and counts against the data: every range is
//! checked, and each error names the file and the element
//! (`meshes[2].primitives[0]: ...`). The default scene's node hierarchy is
//! flattened into one [`Mesh`], each mesh instance baked into scene space in
//! f64 (positions by the node's world matrix, normals by its inverse
//! transpose, winding turned for mirroring matrices), so a glTF file is one
//! trazo object, like an OBJ file, and the scene's own transforms act on top.

use std::collections::hash_map::Entry;
use std::collections::HashMap;
use std::path::Path;

use base64::Engine;
use glam::{DMat3, DMat4, DQuat, DVec3, DVec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;

use super::mesh::{Mesh, MeshError, MeshMaterial, MeshTriangle, MAX_COORDINATE, MAX_VERTICES};
use super::normals::{corner_normals, Faces, Smoothing};
use crate::geom::transform::normal_matrix;

/// Specular colour of a dielectric (metallic = 0) at normal incidence.
pub const DIELECTRIC_SPECULAR: f64 = 0.04;
/// Largest specular exponent a roughness maps to (roughness 0).
pub const MAX_ROUGHNESS_NS: f64 = 10_000.0;

/// Loads a glTF or GLB file (told apart by content, not name); buffers
/// are read relative to the file's folder. See [`parse_gltf`].
pub fn load_gltf(path: &Path, crease_degrees: f64) -> Result<(Mesh, Vec<MeshMaterial>), MeshError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| MeshError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let dir = path.parent().unwrap_or(Path::new(""));
    parse_gltf(
        &bytes,
        &file,
        &|name| {
            let full = dir.join(name);
            std::fs::read(&full).map_err(|e| format!("cannot read {:?}: {e}", full.display()))
        },
        crease_degrees,
    )
}

/// Reads glTF or GLB bytes; `buffer` returns an external buffer's bytes
/// by its (percent-decoded) URI, and `file` names the file in errors.
///
/// - The default scene is drawn (else the first; with no scenes, every
///   node that is no other node's child), nodes composed parent × child.
/// - Primitives of mode triangles, triangle strip and triangle fan are
///   drawn; other modes are errors, and so is a primitive without
///   `POSITION` (the crate's validation requires it). Skins, morph targets, cameras,
///   lights, animations, texture coordinates and vertex colours are ignored.
/// - Normals: the `NORMAL` attribute where present; otherwise computed per
///   primitive by the crease rule with `crease_degrees` (the specification
///   asks for flat normals: `crease = 0` gives those).
/// - Materials: base colour, metallic and roughness factors mapped to the
///   Phong model (`docs/scene-format.md`); a primitive without a material
///   gets the scene's default material. Textures, emission, alpha and the
///   `KHR_materials_*` extensions are ignored.
pub fn parse_gltf(
    bytes: &[u8],
    file: &str,
    buffer: &dyn Fn(&str) -> Result<Vec<u8>, String>,
    crease_degrees: f64,
) -> Result<(Mesh, Vec<MeshMaterial>), MeshError> {
    Loader::new(bytes, buffer)
        .and_then(|loader| loader.flatten(crease_degrees))
        .map_err(|message| MeshError::Gltf {
            file: file.to_owned(),
            message,
        })
}

fn describe(e: &gltf::json::validation::Error) -> &'static str {
    use gltf::json::validation::Error;
    match e {
        Error::IndexOutOfBounds => "index out of range",
        Error::Invalid => "invalid value",
        Error::Missing => "missing",
        Error::Oversize => "too large",
        Error::Unsupported => "unsupported extension",
    }
}

fn parse_error(e: gltf::Error) -> String {
    match e {
        gltf::Error::Deserialize(e) => format!("invalid JSON: {e}"),
        gltf::Error::Binary(e) => format!("GLB container: {e}"),
        other => other.to_string(),
    }
}

/// The crate's checks of the JSON (indices, enum values, required
/// extensions), after the one it would panic on: gltf-json 1.4.1 indexes
/// `accessors` with a primitive's `POSITION` before checking it.
fn validate(root: &gltf::json::Root) -> Result<(), String> {
    use gltf::json::validation::{Checked, Validate};
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let position = prim
                .attributes
                .get(&Checked::Valid(gltf::Semantic::Positions));
            if position.is_some_and(|i| i.value() >= root.accessors.len()) {
                return Err(format!(
                    "meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: index out of range"
                ));
            }
        }
    }
    let mut errors = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path, e| {
        errors.push((path(), e))
    });
    match errors.as_slice() {
        [] => Ok(()),
        [(path, e)] => Err(format!("{path}: {}", describe(e))),
        [(path, e), rest @ ..] => Err(format!(
            "{path}: {} (and {} more problems)",
            describe(e),
            rest.len()
        )),
    }
}

/// Decodes `%XX` escapes of a URI reference.
fn percent_decode(uri: &str) -> Result<String, String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("malformed %-escape in URI {uri:?}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("URI {uri:?} is not UTF-8 once decoded"))
}

/// The payload of a `data:` URI (base64 only).
fn data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let (head, data) = uri.split_once(',').ok_or("malformed data URI (no comma)")?;
    if !head.ends_with(";base64") {
        return Err("data URI is not base64".into());
    }
    base64::engine::general_purpose::STANDARD
        .decode(data)
        .map_err(|e| format!("data URI: {e}"))
}

/// The parsed document and its buffers' bytes.
struct Loader {
    document: gltf::Document,
    buffers: Vec<Vec<u8>>,
}

/// One primitive in its mesh's space, read once however many nodes use it.
struct Primitive {
    /// Distinct positions, in order of first use.
    positions: Vec<DVec3>,
    /// Per vertex, its position in `positions`.
    position_of: Vec<u32>,
    /// Normals and, per triangle corner, the normal's index.
    normals: Vec<DVec3>,
    /// Triangles as vertex indices, counter-clockwise from the front.
    triangles: Vec<[u32; 3]>,
    corner_normals: Vec<[u32; 3]>,
    material: Option<usize>,
}

impl Loader {
    fn new(bytes: &[u8], buffer: &dyn Fn(&str) -> Result<Vec<u8>, String>) -> Result<Self, String> {
        if bytes.starts_with(b"glTF") {
            // The crate subtracts the header size from the declared length.
            let declared = bytes
                .get(8..12)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
            match declared {
                Some(n) if n >= 20 => {}
                Some(n) => return Err(format!("GLB header: length {n} is too small")),
                None => return Err("GLB header: truncated".into()),
            }
        }
        let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(parse_error)?;
        validate(gltf.document.as_json())?;
        let mut buffers = Vec::new();
        for b in gltf.document.buffers() {
            let at = format!("buffers[{}]", b.index());
            let data = match b.source() {
                gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                    format!("{at}: refers to the GLB binary chunk, which this file does not have")
                })?,
                gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                    data_uri(uri).map_err(|e| format!("{at}: {e}"))?
                }
                gltf::buffer::Source::Uri(uri) if uri.contains("://") => {
                    return Err(format!(
                        "{at}: URI {uri:?}: only relative file names and data: URIs are read"
                    ));
                }
                gltf::buffer::Source::Uri(uri) => {
                    let name = percent_decode(uri).map_err(|e| format!("{at}: {e}"))?;
                    buffer(&name).map_err(|e| format!("{at}: {e}"))?
                }
            };
            if data.len() < b.length() {
                return Err(format!(
                    "{at}: holds {} bytes, byteLength says {}",
                    data.len(),
                    b.length()
                ));
            }
            buffers.push(data);
        }
        Ok(Loader {
            document: gltf.document,
            buffers,
        })
    }

    /// Every component of `accessor`'s elements, as f64, `dims` per element.
    fn read(&self, accessor: &gltf::Accessor, dims: usize) -> Result<Vec<f64>, String> {
        let at = format!("accessors[{}]", accessor.index());
        let count = accessor.count();
        if count > MAX_VERTICES {
            return Err(format!("{at}: count {count} is more than {MAX_VERTICES}"));
        }
        let kind = accessor.data_type();
        let element = kind.size() * dims;
        let mut out = vec![0.0; count * dims];
        if let Some(view) = accessor.view() {
            let (data, stride) = self.view_bytes(&view, element, &at)?;
            if count > 0 {
                let need = (count - 1)
                    .checked_mul(stride)
                    .and_then(|n| n.checked_add(accessor.offset()))
                    .and_then(|n| n.checked_add(element));
                if need.is_none_or(|n| n > data.len()) {
                    return Err(format!(
                        "{at}: {count} elements from byteOffset {} do not fit in bufferViews[{}] ({} bytes)",
                        accessor.offset(),
                        view.index(),
                        data.len()
                    ));
                }
            }
            for i in 0..count {
                let start = accessor.offset() + i * stride;
                for c in 0..dims {
                    out[i * dims + c] = component(kind, &data[start + c * kind.size()..]);
                }
            }
        }
        if let Some(sparse) = accessor.sparse() {
            let n = sparse.count();
            if n > count {
                return Err(format!("{at}: sparse count {n} is more than count {count}"));
            }
            let indices = sparse.indices();
            let index_kind = match indices.index_type() {
                gltf::accessor::sparse::IndexType::U8 => DataType::U8,
                gltf::accessor::sparse::IndexType::U16 => DataType::U16,
                gltf::accessor::sparse::IndexType::U32 => DataType::U32,
            };
            let values = sparse.values();
            let sparse_at = format!("{at}.sparse");
            let (index_data, _) =
                self.view_bytes(&indices.view(), index_kind.size(), &sparse_at)?;
            let (value_data, _) = self.view_bytes(&values.view(), element, &sparse_at)?;
            let fits = |offset: usize, size: usize, data: &[u8]| {
                n.checked_mul(size)
                    .and_then(|b| b.checked_add(offset))
                    .is_some_and(|end| end <= data.len())
            };
            if !fits(indices.offset(), index_kind.size(), index_data)
                || !fits(values.offset(), element, value_data)
            {
                return Err(format!(
                    "{sparse_at}: {n} entries do not fit in their buffer views"
                ));
            }
            for k in 0..n {
                let index = component(
                    index_kind,
                    &index_data[indices.offset() + k * index_kind.size()..],
                ) as usize;
                if index >= count {
                    return Err(format!(
                        "{sparse_at}: index {index} is out of range ({count} elements)"
                    ));
                }
                let start = values.offset() + k * element;
                for c in 0..dims {
                    out[index * dims + c] = component(kind, &value_data[start + c * kind.size()..]);
                }
            }
        }
        Ok(out)
    }

    /// A buffer view's bytes and its stride for elements of `element` bytes.
    fn view_bytes(
        &self,
        view: &gltf::buffer::View,
        element: usize,
        at: &str,
    ) -> Result<(&[u8], usize), String> {
        let buffer = &self.buffers[view.buffer().index()];
        let range = view.offset()..view.offset().saturating_add(view.length());
        let data = buffer.get(range.clone()).ok_or_else(|| {
            format!(
                "bufferViews[{}]: bytes {}..{} lie outside buffers[{}] ({} bytes)",
                view.index(),
                range.start,
                range.end,
                view.buffer().index(),
                buffer.len()
            )
        })?;
        let stride = view.stride().unwrap_or(element);
        if stride < element {
            return Err(format!(
                "bufferViews[{}]: byteStride {stride} is less than the {element} bytes of an element of {at}",
                view.index()
            ));
        }
        Ok((data, stride))
    }

    /// A `VEC3` `FLOAT` attribute as finite vectors.
    fn vec3s(&self, accessor: &gltf::Accessor, at: &str) -> Result<Vec<DVec3>, String> {
        if accessor.dimensions() != Dimensions::Vec3 || accessor.data_type() != DataType::F32 {
            return Err(format!(
                "{at}: accessors[{}] must be VEC3 of FLOAT (it is {:?} of {:?})",
                accessor.index(),
                accessor.dimensions(),
                accessor.data_type()
            ));
        }
        let flat = self.read(accessor, 3)?;
        let out: Vec<DVec3> = flat
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "accessors[{}]: element {i} is not finite ({})",
                accessor.index(),
                out[i]
            ));
        }
        Ok(out)
    }

    fn primitive(
        &self,
        prim: &gltf::Primitive,
        at: &str,
        crease_degrees: f64,
    ) -> Result<Primitive, String> {
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            return Err(format!(
                "{at}: mode {mode:?} is not supported (only triangles, triangle strips and triangle fans are drawn)"
            ));
        }
        // Validation has made sure there is one.
        let Some(position_accessor) = prim.get(&gltf::Semantic::Positions) else {
            return Err(format!("{at}: no POSITION attribute"));
        };
        let vertices = self.vec3s(&position_accessor, &format!("{at}.attributes.POSITION"))?;
        if let Some(i) = vertices
            .iter()
            .position(|p| p.abs().max_element() > MAX_COORDINATE)
        {
            return Err(format!(
                "accessors[{}]: element {i} is farther than {MAX_COORDINATE:e} from the origin",
                position_accessor.index()
            ));
        }
        let file_normals = match prim.get(&gltf::Semantic::Normals) {
            Some(a) => {
                let normals = self.vec3s(&a, &format!("{at}.attributes.NORMAL"))?;
                if normals.len() != vertices.len() {
                    return Err(format!(
                        "{at}: NORMAL has {} elements, POSITION {}",
                        normals.len(),
                        vertices.len()
                    ));
                }
                Some(normals)
            }
            None => None,
        };
        let indices: Vec<u32> = match prim.indices() {
            Some(a) => {
                let ok = a.dimensions() == Dimensions::Scalar
                    && matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32);
                if !ok {
                    return Err(format!(
                        "{at}.indices: accessors[{}] must be SCALAR of UNSIGNED_BYTE, _SHORT or _INT (it is {:?} of {:?})",
                        a.index(),
                        a.dimensions(),
                        a.data_type()
                    ));
                }
                let values = self.read(&a, 1)?;
                let n = vertices.len();
                if let Some(k) = values.iter().position(|&v| v as usize >= n) {
                    return Err(format!(
                        "{at}.indices: index {} (element {k} of accessors[{}]) is out of range ({n} vertices)",
                        values[k],
                        a.index()
                    ));
                }
                values.into_iter().map(|v| v as u32).collect()
            }
            None => (0..vertices.len() as u32).collect(),
        };
        let triangles: Vec<[u32; 3]> = match mode {
            Mode::Triangles => indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
            Mode::TriangleStrip => indices
                .windows(3)
                .enumerate()
                .map(|(i, w)| {
                    if i % 2 == 0 {
                        [w[0], w[1], w[2]]
                    } else {
                        [w[1], w[0], w[2]]
                    }
                })
                .collect(),
            _ => (1..indices.len().saturating_sub(1))
                .map(|i| [indices[i], indices[i + 1], indices[0]])
                .collect(),
        };
        // Equal positions share one index, so the crease rule sees edges.
        let mut first: HashMap<[u64; 3], u32> = HashMap::new();
        let mut positions = Vec::new();
        let position_of: Vec<u32> = vertices
            .iter()
            .map(|&p| {
                let key = (p + DVec3::ZERO).to_array().map(f64::to_bits);
                *first.entry(key).or_insert_with(|| {
                    positions.push(p);
                    positions.len() as u32 - 1
                })
            })
            .collect();
        let (normals, corner_normals) = match file_normals {
            Some(n) => (
                n.iter().map(|v| v.normalize_or_zero()).collect(),
                triangles.clone(),
            ),
            None => {
                let corners: Vec<u32> = triangles
                    .iter()
                    .flatten()
                    .map(|&v| position_of[v as usize])
                    .collect();
                let starts: Vec<usize> = (0..=triangles.len()).map(|t| 3 * t).collect();
                let faces = Faces {
                    corners: &corners,
                    starts: &starts,
                };
                let (normals, of) =
                    corner_normals(&positions, faces, Smoothing::Crease(crease_degrees));
                let per_triangle = of.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                (normals, per_triangle)
            }
        };
        Ok(Primitive {
            positions,
            position_of,
            normals,
            triangles,
            corner_normals,
            material: prim.material().index(),
        })
    }

    /// The material for a glTF material index (None: the scene's default).
    fn material(&self, index: Option<usize>) -> Result<MeshMaterial, String> {
        let Some(i) = index else {
            return Ok(MeshMaterial {
                name: String::new(),
                ka: None,
                kd: None,
                ks: None,
                ns: None,
                texture: None,
            });
        };
        let Some(m) = self.document.materials().nth(i) else {
            return Err(format!("materials[{i}]: index out of range"));
        };
        let pbr = m.pbr_metallic_roughness();
        let at = format!("materials[{i}].pbrMetallicRoughness");
        let unit = |key: &str, v: f32| {
            if (0.0..=1.0).contains(&v) {
                Ok(f64::from(v))
            } else {
                Err(format!("{at}.{key}: {v} is outside [0, 1]"))
            }
        };
        let base = pbr.base_color_factor();
        let mut rgb = [0.0; 3];
        for (k, out) in rgb.iter_mut().enumerate() {
            *out = unit(&format!("baseColorFactor[{k}]"), base[k])?;
        }
        let base = DVec3::from_array(rgb);
        let metallic = unit("metallicFactor", pbr.metallic_factor())?;
        let roughness = unit("roughnessFactor", pbr.roughness_factor())?;
        let kd = base * (1.0 - metallic);
        let ks = DVec3::splat(DIELECTRIC_SPECULAR * (1.0 - metallic)) + base * metallic;
        // Blinn-Phong lobe of about the same width as GGX with α = roughness².
        let alpha = roughness * roughness;
        let ns = (2.0 / (alpha * alpha) - 2.0).min(MAX_ROUGHNESS_NS);
        Ok(MeshMaterial {
            name: m
                .name()
                .map_or_else(|| format!("materials[{i}]"), str::to_owned),
            ka: Some(kd),
            kd: Some(kd),
            ks: Some(ks),
            ns: Some(ns),
            texture: None,
        })
    }

    /// The scene's mesh instances: (node, mesh, world matrix), depth first.
    fn instances(&self) -> Result<Vec<(usize, usize, DMat4)>, String> {
        let doc = &self.document;
        let roots: Vec<usize> = match doc.default_scene().or_else(|| doc.scenes().next()) {
            Some(scene) => scene.nodes().map(|n| n.index()).collect(),
            None => {
                let mut child = vec![false; doc.nodes().len()];
                for n in doc.nodes() {
                    for c in n.children() {
                        child[c.index()] = true;
                    }
                }
                (0..child.len()).filter(|&i| !child[i]).collect()
            }
        };
        let nodes: Vec<gltf::Node> = doc.nodes().collect();
        let mut seen = vec![false; nodes.len()];
        let mut out = Vec::new();
        let mut stack: Vec<(usize, DMat4)> =
            roots.iter().rev().map(|&r| (r, DMat4::IDENTITY)).collect();
        while let Some((i, parent)) = stack.pop() {
            if std::mem::replace(&mut seen[i], true) {
                return Err(format!(
                    "nodes[{i}]: appears twice in the scene's hierarchy (a node has at most one parent)"
                ));
            }
            let world = parent * local_matrix(&nodes[i])?;
            if let Some(mesh) = nodes[i].mesh() {
                out.push((i, mesh.index(), world));
            }
            let children: Vec<usize> = nodes[i].children().map(|c| c.index()).collect();
            stack.extend(children.iter().rev().map(|&c| (c, world)));
        }
        Ok(out)
    }

    fn flatten(self, crease_degrees: f64) -> Result<(Mesh, Vec<MeshMaterial>), String> {
        let mut read: HashMap<(usize, usize), Primitive> = HashMap::new();
        let mut material_index: HashMap<Option<usize>, u32> = HashMap::new();
        let mut materials = Vec::new();
        let mut mesh = Mesh::default();
        for (node, mesh_index, world) in self.instances()? {
            let Some(gmesh) = self.document.meshes().nth(mesh_index) else {
                return Err(format!("nodes[{node}].mesh: index out of range"));
            };
            let linear = DMat3::from_mat4(world);
            let mirrored = linear.determinant() < 0.0;
            // A singular matrix flattens the mesh: no normal survives it.
            let normal_m = normal_matrix(&world).unwrap_or(DMat3::ZERO);
            for prim in gmesh.primitives() {
                let key = (mesh_index, prim.index());
                let p = match read.entry(key) {
                    Entry::Occupied(e) => e.into_mut(),
                    Entry::Vacant(e) => {
                        let at = format!("meshes[{mesh_index}].primitives[{}]", prim.index());
                        e.insert(self.primitive(&prim, &at, crease_degrees)?)
                    }
                };
                let material = match material_index.get(&p.material) {
                    Some(&m) => m,
                    None => {
                        materials.push(self.material(p.material)?);
                        let m = materials.len() as u32 - 1;
                        material_index.insert(p.material, m);
                        m
                    }
                };
                let base = mesh.positions.len() as u32;
                let normal_base = mesh.normals.len() as u32;
                if mesh.positions.len() + p.positions.len() > MAX_VERTICES
                    || mesh.triangles.len() + p.triangles.len() > MAX_VERTICES
                {
                    return Err(format!(
                        "the scene's mesh instances have more than {MAX_VERTICES} positions or triangles"
                    ));
                }
                for &q in &p.positions {
                    let w = world.transform_point3(q);
                    if !w.is_finite() || w.abs().max_element() > MAX_COORDINATE {
                        return Err(format!(
                            "nodes[{node}]: meshes[{mesh_index}] lies farther than {MAX_COORDINATE:e} from the origin once transformed"
                        ));
                    }
                    mesh.positions.push(w);
                }
                mesh.normals.extend(
                    p.normals
                        .iter()
                        .map(|&n| (normal_m * n).normalize_or_zero()),
                );
                for (t, n) in p.triangles.iter().zip(&p.corner_normals) {
                    let mut positions = t.map(|v| base + p.position_of[v as usize]);
                    let mut normals = n.map(|k| normal_base + k);
                    if mirrored {
                        positions.swap(1, 2);
                        normals.swap(1, 2);
                    }
                    mesh.triangles.push(MeshTriangle {
                        positions,
                        normals,
                        material,
                    });
                }
            }
        }
        Ok((mesh, materials))
    }
}

/// One component of type `kind` at the start of `bytes` (little-endian).
fn component(kind: DataType, b: &[u8]) -> f64 {
    match kind {
        DataType::I8 => f64::from(b[0] as i8),
        DataType::U8 => f64::from(b[0]),
        DataType::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
        DataType::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
        DataType::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        DataType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
    }
}

/// A node's own transform in f64: its matrix, or T × R × S with the
/// quaternion normalised in f64.
fn local_matrix(node: &gltf::Node) -> Result<DMat4, String> {
    let at = format!("nodes[{}]", node.index());
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            let m = DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)));
            if !m.is_finite() {
                return Err(format!("{at}.matrix: not finite"));
            }
            if m.row(3) != DVec4::W {
                return Err(format!(
                    "{at}.matrix: the last row is {}, not (0, 0, 0, 1)",
                    m.row(3)
                ));
            }
            Ok(m)
        }
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let t = DVec3::from_array(translation.map(f64::from));
            let s = DVec3::from_array(scale.map(f64::from));
            let q = DVec4::from_array(rotation.map(f64::from));
            if !t.is_finite() || !s.is_finite() || !q.is_finite() {
                return Err(format!(
                    "{at}: translation, rotation or scale is not finite"
                ));
            }
            let q = q
                .try_normalize()
                .ok_or_else(|| format!("{at}.rotation: the zero quaternion is no rotation"))?;
            Ok(DMat4::from_scale_rotation_translation(
                s,
                DQuat::from_vec4(q),
                t,
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::normals::DEFAULT_CREASE_DEGREES;

    /// A little-endian buffer of f32s then u16 indices, as a data URI.
    fn data_uri_of(bytes: &[u8]) -> String {
        format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(bytes)
        )
    }

    fn f32_bytes(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    /// A glTF with one square (no normals) in `nodes`, drawn by `indices`.
    fn square_by(nodes: &str, extra_primitive: &str, indices: &[u16]) -> String {
        let mut bin = f32_bytes(&[0., 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.]);
        bin.extend(indices.iter().flat_map(|v| v.to_le_bytes()));
        format!(
            r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": {nodes},
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1, "material": 0{extra_primitive}}}]}}],
  "materials": [{{"name": "paint", "pbrMetallicRoughness": {{"baseColorFactor": [0.5, 0.25, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5}}}}],
  "buffers": [{{"byteLength": {len}, "uri": "{uri}"}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 48, "byteLength": {index_bytes}}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
    {{"bufferView": 1, "componentType": 5123, "count": {count}, "type": "SCALAR"}}
  ]
}}"#,
            len = bin.len(),
            uri = data_uri_of(&bin),
            index_bytes = 2 * indices.len(),
            count = indices.len(),
        )
    }

    fn square(nodes: &str, extra_primitive: &str) -> String {
        square_by(nodes, extra_primitive, &[0, 1, 2, 0, 2, 3])
    }

    /// `text` with its one buffer URI replaced.
    fn with_uri(text: &str, uri: &str) -> String {
        let old = text
            .split("\"uri\": \"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        text.replace(old, uri)
    }

    fn no_files(name: &str) -> Result<Vec<u8>, String> {
        Err(format!("cannot read {name:?}: not found"))
    }

    fn load(text: &str) -> Result<(Mesh, Vec<MeshMaterial>), String> {
        parse_gltf(text.as_bytes(), "t.gltf", &no_files, DEFAULT_CREASE_DEGREES)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn a_square_under_a_node_hierarchy() {
        // Parent: translate (1, 2, 3) and turn 180° about y; child: scale x by 2.
        let nodes = r#"[
            {"children": [1], "translation": [1, 2, 3], "rotation": [0, 1, 0, 0]},
            {"mesh": 0, "scale": [2, 1, 1]}
        ]"#;
        let (m, mats) = load(&square(nodes, "")).unwrap();
        // (x, y, 0) -> (2x, y, 0) -> (-2x + 1, y + 2, 3).
        assert_eq!(
            m.positions,
            [
                DVec3::new(1.0, 2.0, 3.0),
                DVec3::new(-1.0, 2.0, 3.0),
                DVec3::new(-1.0, 3.0, 3.0),
                DVec3::new(1.0, 3.0, 3.0)
            ]
        );
        assert_eq!(m.triangles.len(), 2);
        // Facing +z before, -z after the half turn; flat (one normal).
        assert_eq!(m.normals, [DVec3::NEG_Z]);
        for t in &m.triangles {
            let [a, b, c] = t.positions.map(|i| m.positions[i as usize]);
            assert!((b - a).cross(c - a).dot(DVec3::NEG_Z) > 0.0);
            assert_eq!(t.material, 0);
        }
        assert_eq!(mats.len(), 1);
        assert_eq!(mats[0].name, "paint");
        assert_eq!(mats[0].kd, Some(DVec3::new(0.5, 0.25, 1.0)));
        assert_eq!(mats[0].ka, mats[0].kd);
        assert_eq!(mats[0].ks, Some(DVec3::splat(0.04)));
        assert_eq!(mats[0].ns, Some(30.0));
    }

    #[test]
    fn a_mirroring_matrix_keeps_the_winding_outward() {
        let nodes = r#"[{"mesh": 0, "matrix": [-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]"#;
        let (m, _) = load(&square(nodes, "")).unwrap();
        for t in &m.triangles {
            let [a, b, c] = t.positions.map(|i| m.positions[i as usize]);
            // A mirror in x keeps the +z normal; the winding must agree.
            assert!((b - a).cross(c - a).z > 0.0, "{t:?}");
        }
        assert_eq!(m.normals, [DVec3::Z]);
    }

    #[test]
    fn strips_and_fans() {
        // The square as the strip 0 1 3 2 and as the fan 0 1 2 3.
        let node = r#"[{"mesh": 0}]"#;
        for (mode, indices) in [(5, [0, 1, 3, 2]), (6, [0, 1, 2, 3])] {
            let text = square_by(node, &format!(r#", "mode": {mode}"#), &indices);
            let (m, _) = load(&text).unwrap();
            assert_eq!(m.triangles.len(), 2, "mode {mode}");
            let area: f64 = m
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.positions.map(|i| m.positions[i as usize]);
                    (b - a).cross(c - a).z / 2.0
                })
                .sum();
            assert_eq!(area, 1.0, "mode {mode}: both triangles counter-clockwise");
        }
    }

    #[test]
    fn malformed_files_name_the_element() {
        let ok = square(r#"[{"mesh": 0}]"#, "");
        let cases = [
            (ok[..ok.len() / 2].to_owned(), "t.gltf: invalid JSON: EOF while parsing"),
            (
                ok.replace(r#""POSITION": 0"#, r#""POSITION": 7"#),
                r#"t.gltf: meshes[0].primitives[0].attributes["POSITION"]: index out of range"#,
            ),
            (
                ok.replace(r#""count": 4, "type": "VEC3""#, r#""count": 5, "type": "VEC3""#),
                "t.gltf: accessors[0]: 5 elements from byteOffset 0 do not fit in bufferViews[0] (48 bytes)",
            ),
            (
                ok.replace(r#", "material": 0"#, r#", "material": 0, "mode": 1"#),
                "t.gltf: meshes[0].primitives[0]: mode Lines is not supported",
            ),
            (
                ok.replace(r#""type": "SCALAR""#, r#""type": "VEC2""#),
                "t.gltf: meshes[0].primitives[0].indices: accessors[1] must be SCALAR",
            ),
            (
                ok.replace(r#""nodes": [{"mesh": 0}]"#, r#""nodes": [{"mesh": 0, "children": [0]}]"#),
                "t.gltf: nodes[0]: appears twice",
            ),
            (
                ok.replace(r#""baseColorFactor": [0.5"#, r#""baseColorFactor": [1.5"#),
                "t.gltf: materials[0].pbrMetallicRoughness.baseColorFactor[0]: 1.5 is outside [0, 1]",
            ),
            (
                with_uri(&ok, "missing%20file.bin"),
                "t.gltf: buffers[0]: cannot read \"missing file.bin\": not found",
            ),
            (
                with_uri(&ok, "https://example.invalid/x.bin"),
                "t.gltf: buffers[0]: URI \"https://example.invalid/x.bin\": only relative file names",
            ),
        ];
        for (text, want) in cases {
            let e = load(&text).unwrap_err();
            assert!(e.starts_with(want), "expected {want:?}, got {e:?}");
            assert!(!e.contains('\n'), "{e}");
        }
        // An index past the vertices.
        let mut bin = f32_bytes(&[0., 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.]);
        bin.extend([0u16, 1, 9, 0, 2, 3].iter().flat_map(|v| v.to_le_bytes()));
        let text = with_uri(&ok, &data_uri_of(&bin));
        assert_eq!(
            load(&text).unwrap_err(),
            "t.gltf: meshes[0].primitives[0].indices: index 9 (element 2 of accessors[1]) is out of range (4 vertices)"
        );
        // GLB containers with a bad header or truncated chunks.
        for glb in [
            &b"glTF\x02\0\0\0\x05\0\0\0"[..],
            b"glTF\x02\0\0\0",
            b"glTF\x02\0\0\0\x40\0\0\0\x10\0\0\0JSON{}",
        ] {
            let e = parse_gltf(glb, "t.glb", &no_files, 40.0)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("t.glb: GLB"), "{e}");
        }
    }

    #[test]
    fn the_gltf_and_glb_assets_hold_the_same_scene() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        let (a, ma) = load_gltf(&dir.join("cubes.gltf"), DEFAULT_CREASE_DEGREES).unwrap();
        let (b, mb) = load_gltf(&dir.join("cubes.glb"), DEFAULT_CREASE_DEGREES).unwrap();
        assert_eq!((&a, &ma), (&b, &mb));
        // Three cubes, 8 welded corners each; red, blue and the default.
        assert_eq!((a.positions.len(), a.triangles.len()), (24, 36));
        assert!(a.is_closed() && a.signed_volume() > 0.0);
        let names: Vec<&str> = ma.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["red", "blue", ""]);
        assert_eq!(mb[1].ns, Some(510.0));
        assert_eq!(mb[2].kd, None);
    }

    #[test]
    fn sparse_accessors_override_their_base() {
        // Vertex 2 becomes a copy of vertex 1, (1, 0, 0): index 2 from the
        // index view at byte 4, the value from the position view at byte 12.
        let sparse = r#", "sparse": {"count": 1, "indices": {"bufferView": 1, "byteOffset": 4, "componentType": 5123}, "values": {"bufferView": 0, "byteOffset": 12}}"#;
        let text = square(r#"[{"mesh": 0}]"#, "").replace(
            r#""max": [1,1,0]}"#,
            &format!(r#""max": [1,1,0]{sparse}}}"#),
        );
        let (m, _) = load(&text).unwrap();
        assert_eq!(
            m.positions,
            [DVec3::ZERO, DVec3::X, DVec3::Y],
            "(1, 1, 0) replaced and the copy welded"
        );
        assert_eq!(m.triangles[0].positions, [0, 1, 1]);
    }

    #[test]
    fn metallic_and_rough_materials() {
        let text = square(r#"[{"mesh": 0}]"#, "")
            .replace(r#""metallicFactor": 0.0"#, r#""metallicFactor": 1.0"#)
            .replace(r#""roughnessFactor": 0.5"#, r#""roughnessFactor": 1.0"#);
        let (_, mats) = load(&text).unwrap();
        assert_eq!(
            mats[0].kd,
            Some(DVec3::ZERO),
            "metals have no diffuse colour"
        );
        assert_eq!(mats[0].ks, Some(DVec3::new(0.5, 0.25, 1.0)));
        assert_eq!(mats[0].ns, Some(0.0));
        let smooth = square(r#"[{"mesh": 0}]"#, "")
            .replace(r#""roughnessFactor": 0.5"#, r#""roughnessFactor": 0.0"#);
        assert_eq!(load(&smooth).unwrap().1[0].ns, Some(MAX_ROUGHNESS_NS));
        let none = square(r#"[{"mesh": 0}]"#, "").replace(r#", "material": 0"#, "");
        let (_, mats) = load(&none).unwrap();
        assert_eq!((mats.len(), mats[0].kd), (1, None), "the scene's default");
    }

    /// Random edits of a valid glTF (and of a GLB built from it) never
    /// panic, and every error is one line naming the file.
    #[test]
    fn random_edits_never_panic() {
        use rand::{Rng, SeedableRng};
        let text = square(
            r#"[{"children": [1], "rotation": [0, 0.6, 0, 0.8]}, {"mesh": 0, "scale": [2, 1, 1]}]"#,
            "",
        );
        let pieces = [
            "0", "1", "-1", "9", "4294967295", "1e39", "null", "[]", "{}", "\"\"", ",", "5120", "5126",
            "\"VEC2\"", "\"MAT4\"", "\"sparse\": {\"count\": 1, \"indices\": {\"bufferView\": 1, \"componentType\": 5121}, \"values\": {\"bufferView\": 0}}",
        ];
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut failures = 0;
        for round in 0..3000 {
            let mut t = text.clone().into_bytes();
            for _ in 0..rng.random_range(1..4) {
                let at = rng.random_range(0..t.len());
                let end = (at + rng.random_range(0..4)).min(t.len());
                let piece = pieces[rng.random_range(0..pieces.len())].as_bytes();
                t.splice(at..end, piece.iter().copied());
            }
            let bytes = if round % 3 == 0 {
                // As a GLB with an empty BIN chunk and a random declared length.
                let mut glb = b"glTF\x02\0\0\0".to_vec();
                glb.extend((rng.random_range(0..t.len() as u32 + 40)).to_le_bytes());
                glb.extend((t.len() as u32).to_le_bytes());
                glb.extend(b"JSON");
                glb.extend(&t);
                glb
            } else {
                t
            };
            match parse_gltf(&bytes, "fuzz.gltf", &no_files, 40.0) {
                Ok((m, mats)) => {
                    for tri in &m.triangles {
                        assert!(tri
                            .positions
                            .iter()
                            .all(|&i| (i as usize) < m.positions.len()));
                        assert!(tri.normals.iter().all(|&i| (i as usize) < m.normals.len()));
                        assert!((tri.material as usize) < mats.len());
                    }
                }
                Err(e) => {
                    failures += 1;
                    let e = e.to_string();
                    assert!(e.starts_with("fuzz.gltf: ") && !e.contains('\n'), "{e}");
                }
            }
        }
        assert!(
            failures > 100 && failures < 3000,
            "{failures} of 3000 failed"
        );
    }
}
