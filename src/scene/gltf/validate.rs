//! What the glTF 2.0 specification requires of a file, checked before any of the `gltf`
//! crate's readers run: they index buffers with the file's numbers and trust them.
//!
//! Every check names the element ("accessor 3", "node 7") and what is wrong with it.
//! Section numbers are those of the glTF 2.0 specification.

use gltf::json;
use json::accessor::{ComponentType, Type};
use json::mesh::Semantic;
use json::validation::Checked;

/// Extensions that change nothing the renderer must understand to draw the file right,
/// or that it reads: a file that requires any other is refused (§3.12).
pub(super) const SUPPORTED_EXTENSIONS: [&str; 5] = [
    "KHR_lights_punctual",
    "KHR_materials_ior",
    "KHR_materials_transmission",
    "KHR_materials_emissive_strength",
    "KHR_texture_transform",
];

/// §4.4: a `.glb` container's header and chunks lie within the file (the crate's reader
/// slices by the lengths it holds). Runs before the container is parsed.
pub(super) fn check_glb(bytes: &[u8]) -> Result<(), String> {
    let word = |at: usize| -> Option<u32> {
        Some(u32::from_le_bytes(
            bytes.get(at..at.checked_add(4)?)?.try_into().ok()?,
        ))
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err("GLB header is shorter than 12 bytes".into());
    };
    if version != 2 {
        return Err(format!("GLB version {version} is not 2"));
    }
    let length = length as usize;
    if length < 12 || length > bytes.len() {
        return Err(format!(
            "GLB header's length {length} is not from 12 to the file's {} bytes",
            bytes.len()
        ));
    }
    let mut at = 12;
    while at < length {
        let (Some(chunk), Some(_)) = (word(at), word(at + 4)) else {
            return Err(format!("GLB chunk header at byte {at} is cut short"));
        };
        let end = (at + 8)
            .checked_add(chunk as usize)
            .filter(|&end| end <= length)
            .ok_or_else(|| {
                format!("GLB chunk at byte {at} of {chunk} bytes passes the end of the file")
            })?;
        at = end;
    }
    Ok(())
}

/// Checks the whole document; the message names the first element that breaks a rule.
pub(super) fn check(root: &json::Root) -> Result<(), String> {
    check_version(&root.asset)?;
    for name in &root.extensions_required {
        if !SUPPORTED_EXTENSIONS.contains(&name.as_str()) {
            return Err(format!(
                "requires extension {}, which is not supported (supported: {})",
                truncate(name),
                SUPPORTED_EXTENSIONS.join(", ")
            ));
        }
    }
    // The crate's own validation indexes accessors through the primitives' attributes
    // before it reports a bad index: those go first.
    check_primitive_references(root)?;
    check_with_crate(root)?;
    for (i, view) in root.buffer_views.iter().enumerate() {
        check_view(root, view).map_err(|m| format!("bufferView {i}: {m}"))?;
    }
    for (i, accessor) in root.accessors.iter().enumerate() {
        check_accessor(root, accessor).map_err(|m| format!("accessor {i}: {m}"))?;
    }
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            check_primitive(root, primitive)
                .map_err(|message| format!("mesh {m} primitive {p}: {message}"))?;
        }
    }
    for (i, image) in root.images.iter().enumerate() {
        check_image(image).map_err(|m| format!("image {i}: {m}"))?;
    }
    check_node_forest(root)?;
    for (i, camera) in root.cameras.iter().enumerate() {
        check_camera(camera).map_err(|m| format!("camera {i}: {m}"))?;
    }
    let lights = root
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
        .map_or(&[][..], |l| &l.lights[..]);
    for (i, light) in lights.iter().enumerate() {
        check_light(light).map_err(|m| format!("KHR_lights_punctual light {i}: {m}"))?;
    }
    Ok(())
}

/// §3.2: `asset.version` is `major.minor`; a reader takes any 2.x, and refuses a file
/// whose `minVersion` is newer than 2.0.
fn check_version(asset: &json::Asset) -> Result<(), String> {
    let parse = |v: &str| -> Option<(u32, u32)> {
        let (major, minor) = v.split_once('.')?;
        Some((major.parse().ok()?, minor.parse().ok()?))
    };
    match parse(&asset.version) {
        Some((2, _)) => {}
        Some(_) => {
            return Err(format!(
                "asset.version \"{}\" is not glTF 2.x",
                truncate(&asset.version)
            ));
        }
        None => {
            return Err(format!(
                "asset.version \"{}\" is not of the form major.minor",
                truncate(&asset.version)
            ));
        }
    }
    if let Some(min) = &asset.min_version {
        match parse(min) {
            Some((2, 0)) => {}
            _ => {
                return Err(format!(
                    "asset.minVersion \"{}\" is newer than 2.0",
                    truncate(min)
                ));
            }
        }
    }
    Ok(())
}

fn check_primitive_references(root: &json::Root) -> Result<(), String> {
    let accessors = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let targets = primitive.targets.iter().flatten().flat_map(|t| {
                [&t.positions, &t.normals, &t.tangents]
                    .into_iter()
                    .flatten()
                    .map(|i| ("a morph target".to_string(), i.value()))
            });
            let attributes = primitive
                .attributes
                .iter()
                .map(|(semantic, i)| (semantic_name(semantic), i.value()));
            let indices = primitive
                .indices
                .iter()
                .map(|i| ("indices".to_string(), i.value()));
            for (what, index) in attributes.chain(indices).chain(targets) {
                if index >= accessors {
                    return Err(format!(
                        "mesh {m} primitive {p}: {what} names accessor {index}, but the file has {accessors}"
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The `gltf` crate's own checks (index ranges, required properties), first error only.
fn check_with_crate(root: &json::Root) -> Result<(), String> {
    use json::validation::Validate;
    let mut first: Option<String> = None;
    root.validate(root, json::Path::new, &mut |path, error| {
        if first.is_none() {
            first = Some(format!("{}: {error}", truncate(path().as_str())));
        }
    });
    first.map_or(Ok(()), Err)
}

/// §3.6.2: a view lies inside its buffer; a stride is 4 to 252 and a multiple of 4.
fn check_view(root: &json::Root, view: &json::buffer::View) -> Result<(), String> {
    let buffer = &root.buffers[view.buffer.value()];
    let offset = view.byte_offset.map_or(0, |o| o.0);
    let length = view.byte_length.0;
    if length == 0 {
        return Err("byteLength is 0".into());
    }
    let end = offset
        .checked_add(length)
        .ok_or("byteOffset + byteLength overflows")?;
    if end > buffer.byte_length.0 {
        return Err(format!(
            "bytes {offset}..{end} lie outside buffer {}, which has {}",
            view.buffer.value(),
            buffer.byte_length.0
        ));
    }
    if let Some(stride) = view.byte_stride
        && (!(4..=252).contains(&stride.0) || !stride.0.is_multiple_of(4))
    {
        return Err(format!(
            "byteStride {} is not a multiple of 4 from 4 to 252",
            stride.0
        ));
    }
    Ok(())
}

fn component_size(component: ComponentType) -> u64 {
    match component {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// §3.6.2.4: the size of one element, with the column padding of small matrices.
fn element_size(kind: Type, component: ComponentType) -> u64 {
    let size = component_size(component);
    let column = |rows: u64| (rows * size).next_multiple_of(4);
    match kind {
        Type::Scalar => size,
        Type::Vec2 => 2 * size,
        Type::Vec3 => 3 * size,
        Type::Vec4 => 4 * size,
        Type::Mat2 => 2 * column(2),
        Type::Mat3 => 3 * column(3),
        Type::Mat4 => 4 * column(4),
    }
}

/// `count` elements of `element` bytes, `stride` apart, from `offset` of a view of
/// `length` bytes: the end of the last one, if it lies inside the view.
fn fits(offset: u64, stride: u64, count: u64, element: u64, length: u64) -> Result<(), String> {
    let end = count
        .checked_sub(1)
        .and_then(|n| n.checked_mul(stride))
        .and_then(|n| n.checked_add(element))
        .and_then(|n| n.checked_add(offset))
        .ok_or("its byteOffset, count and stride overflow")?;
    if end > length {
        return Err(format!(
            "its {count} elements end at byte {end} of a bufferView of {length}"
        ));
    }
    Ok(())
}

/// §3.6.2: an accessor has at least one element, and every element lies inside its
/// view, aligned to its component size.
fn check_accessor(root: &json::Root, accessor: &json::Accessor) -> Result<(), String> {
    let (Checked::Valid(component), Checked::Valid(kind)) =
        (&accessor.component_type, &accessor.type_)
    else {
        return Err("unknown componentType or type".into());
    };
    let component = component.0;
    let count = accessor.count.0;
    if count == 0 {
        return Err("count is 0".into());
    }
    let element = element_size(*kind, component);
    let size = component_size(component);
    if let Some(view_index) = accessor.buffer_view {
        let view = &root.buffer_views[view_index.value()];
        let offset = accessor.byte_offset.map_or(0, |o| o.0);
        let stride = view.byte_stride.map_or(element, |s| s.0 as u64);
        if stride < element {
            return Err(format!(
                "bufferView {}'s byteStride {stride} is less than its element's {element} bytes",
                view_index.value()
            ));
        }
        let view_offset = view.byte_offset.map_or(0, |o| o.0);
        if !offset.is_multiple_of(size) || !view_offset.wrapping_add(offset).is_multiple_of(size) {
            return Err(format!(
                "byteOffset {offset} is not aligned to its {size}-byte components"
            ));
        }
        fits(offset, stride, count, element, view.byte_length.0)?;
    } else if accessor.byte_offset.is_some_and(|o| o.0 != 0) {
        return Err("has a byteOffset but no bufferView".into());
    }
    if let Some(sparse) = &accessor.sparse {
        let n = sparse.count.0;
        if n == 0 || n > count {
            return Err(format!(
                "sparse.count {n} is not from 1 to the accessor's count {count}"
            ));
        }
        let Checked::Valid(index_type) = &sparse.indices.component_type else {
            return Err("unknown sparse.indices.componentType".into());
        };
        if !matches!(
            index_type.0,
            ComponentType::U8 | ComponentType::U16 | ComponentType::U32
        ) {
            return Err("sparse.indices are not unsigned integers".into());
        }
        let index_size = component_size(index_type.0);
        for (what, view, offset, element) in [
            (
                "sparse.indices",
                sparse.indices.buffer_view,
                sparse.indices.byte_offset.0,
                index_size,
            ),
            (
                "sparse.values",
                sparse.values.buffer_view,
                sparse.values.byte_offset.0,
                element,
            ),
        ] {
            let view = &root.buffer_views[view.value()];
            if view.byte_stride.is_some() {
                return Err(format!("{what}' bufferView has a byteStride"));
            }
            fits(offset, element, n, element, view.byte_length.0)
                .map_err(|m| format!("{what}: {m}"))?;
        }
    }
    Ok(())
}

fn semantic_name(semantic: &Checked<Semantic>) -> String {
    match semantic {
        Checked::Valid(s) => truncate(&s.to_string()).to_string(),
        Checked::Invalid => "an unknown attribute".into(),
    }
}

/// §3.7.2.1: the types each attribute may have, one count for all of a primitive's
/// attributes, and indices that are unsigned scalars in a view without a stride.
fn check_primitive(root: &json::Root, primitive: &json::mesh::Primitive) -> Result<(), String> {
    use ComponentType::{F32, U8, U16, U32};
    let mut count = None;
    if !primitive
        .attributes
        .contains_key(&Checked::Valid(Semantic::Positions))
    {
        return Err("has no POSITION attribute".into());
    }
    for (semantic, index) in &primitive.attributes {
        let accessor = &root.accessors[index.value()];
        let (Checked::Valid(component), Checked::Valid(kind), Checked::Valid(semantic)) =
            (&accessor.component_type, &accessor.type_, semantic)
        else {
            continue;
        };
        let (component, normalized) = (component.0, accessor.normalized);
        let allowed = match semantic {
            Semantic::Positions | Semantic::Normals => *kind == Type::Vec3 && component == F32,
            Semantic::Tangents => *kind == Type::Vec4 && component == F32,
            Semantic::TexCoords(_) => {
                *kind == Type::Vec2
                    && (component == F32 || (normalized && matches!(component, U8 | U16)))
            }
            Semantic::Colors(_) => {
                matches!(kind, Type::Vec3 | Type::Vec4)
                    && (component == F32 || (normalized && matches!(component, U8 | U16)))
            }
            // Skinning is not drawn: any type the file gives is ignored.
            _ => true,
        };
        let name = semantic_name(&Checked::Valid(semantic.clone()));
        if !allowed {
            return Err(format!(
                "{name} (accessor {}) is a {kind:?} of {component:?}{}, which glTF does not allow",
                index.value(),
                if normalized { ", normalized" } else { "" }
            ));
        }
        if accessor.sparse.is_none() && accessor.buffer_view.is_none() {
            return Err(format!(
                "{name} (accessor {}) has no bufferView",
                index.value()
            ));
        }
        match count {
            None => count = Some((name, accessor.count.0)),
            Some((ref first, n)) if n != accessor.count.0 => {
                return Err(format!(
                    "{name} has {} elements but {first} has {n}",
                    accessor.count.0
                ));
            }
            Some(_) => {}
        }
    }
    if let Some(index) = primitive.indices {
        let accessor = &root.accessors[index.value()];
        let unsigned = matches!(
            &accessor.component_type,
            Checked::Valid(c) if matches!(c.0, U8 | U16 | U32)
        );
        if accessor.type_ != Checked::Valid(Type::Scalar) || !unsigned || accessor.normalized {
            return Err(format!(
                "indices (accessor {}) are not unsigned integer scalars",
                index.value()
            ));
        }
        match accessor.buffer_view {
            None => {
                return Err(format!(
                    "indices (accessor {}) have no bufferView",
                    index.value()
                ));
            }
            Some(view) if root.buffer_views[view.value()].byte_stride.is_some() => {
                return Err(format!(
                    "indices (accessor {}) lie in bufferView {}, which has a byteStride",
                    index.value(),
                    view.value()
                ));
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// §5.17: an image has a URI or a bufferView, not both, and a bufferView needs a
/// mimeType (the crate's reader assumes both).
fn check_image(image: &json::Image) -> Result<(), String> {
    match (&image.uri, &image.buffer_view, &image.mime_type) {
        (Some(_), None, _) | (None, Some(_), Some(_)) => Ok(()),
        (Some(_), Some(_), _) => Err("has both a uri and a bufferView".into()),
        (None, Some(_), None) => Err("has a bufferView but no mimeType".into()),
        (None, None, _) => Err("has neither a uri nor a bufferView".into()),
    }
}

/// §3.5.3: nodes form disjoint strict trees: a node has at most one parent, no node is
/// its own ancestor, and a scene lists only roots.
fn check_node_forest(root: &json::Root) -> Result<(), String> {
    let n = root.nodes.len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for (i, node) in root.nodes.iter().enumerate() {
        for child in node.children.iter().flatten() {
            let c = child.value();
            if c == i {
                return Err(format!("node {i} is its own child"));
            }
            if let Some(p) = parent[c] {
                return Err(format!("node {c} is a child of both node {p} and node {i}"));
            }
            parent[c] = Some(i);
        }
    }
    // With one parent each, a cycle is a walk up that returns to where it began; a
    // node's state says whether its way up is unknown, being walked or known to end.
    #[derive(Clone, Copy, PartialEq)]
    enum Walk {
        Unknown,
        OnPath,
        Ends,
    }
    let mut state = vec![Walk::Unknown; n];
    let mut path = Vec::new();
    for start in 0..n {
        let mut node = Some(start);
        while let Some(i) = node {
            match state[i] {
                Walk::Ends => break,
                Walk::OnPath => {
                    return Err(format!("node {i} is its own ancestor (a cycle of nodes)"));
                }
                Walk::Unknown => {
                    state[i] = Walk::OnPath;
                    path.push(i);
                    node = parent[i];
                }
            }
        }
        for i in path.drain(..) {
            state[i] = Walk::Ends;
        }
    }
    for (s, scene) in root.scenes.iter().enumerate() {
        for node in &scene.nodes {
            if let Some(p) = parent[node.value()] {
                return Err(format!(
                    "scene {s} lists node {}, which is a child of node {p}, not a root",
                    node.value()
                ));
            }
        }
    }
    Ok(())
}

/// §5.12: the ranges of a camera's projection.
fn check_camera(camera: &json::Camera) -> Result<(), String> {
    let positive = |x: f32| x.is_finite() && x > 0.0;
    if let Some(p) = &camera.perspective {
        if !(positive(p.yfov) && p.yfov < std::f32::consts::PI) {
            return Err(format!("yfov {} is not in (0, π)", p.yfov));
        }
        if !positive(p.znear) {
            return Err(format!("znear {} is not positive", p.znear));
        }
        if let Some(zfar) = p.zfar.filter(|&f| f <= p.znear || f.is_nan()) {
            return Err(format!("zfar {zfar} is not beyond znear {}", p.znear));
        }
        if let Some(aspect) = p.aspect_ratio.filter(|&a| !positive(a)) {
            return Err(format!("aspectRatio {aspect} is not positive"));
        }
    }
    if let Some(o) = &camera.orthographic {
        if !(o.xmag.is_finite() && o.ymag.is_finite() && o.xmag != 0.0 && o.ymag != 0.0) {
            return Err(format!(
                "xmag {} and ymag {} must be finite and non-zero",
                o.xmag, o.ymag
            ));
        }
        if !(o.znear.is_finite() && o.znear >= 0.0 && o.zfar.is_finite() && o.zfar > o.znear) {
            return Err(format!(
                "znear {} and zfar {} must satisfy 0 ≤ znear < zfar",
                o.znear, o.zfar
            ));
        }
    }
    Ok(())
}

/// KHR_lights_punctual: colour in [0, 1], intensity ≥ 0, range > 0, and
/// 0 ≤ innerConeAngle < outerConeAngle ≤ π/2.
fn check_light(light: &json::extensions::scene::khr_lights_punctual::Light) -> Result<(), String> {
    if !light.color.iter().all(|c| (0.0..=1.0).contains(c)) {
        return Err(format!("color {:?} is not in [0, 1]", light.color));
    }
    if !(light.intensity.is_finite() && light.intensity >= 0.0) {
        return Err(format!(
            "intensity {} is negative or not finite",
            light.intensity
        ));
    }
    if let Some(range) = light.range.filter(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(format!("range {range} is not positive"));
    }
    if let Some(spot) = &light.spot {
        let (inner, outer) = (spot.inner_cone_angle, spot.outer_cone_angle);
        if !(inner >= 0.0 && inner < outer && outer <= std::f32::consts::FRAC_PI_2) {
            return Err(format!(
                "spot cone angles inner {inner} and outer {outer} must satisfy 0 ≤ inner < outer ≤ π/2"
            ));
        }
    }
    Ok(())
}

/// At most 64 characters of text taken from the file, for messages.
pub(super) fn truncate(s: &str) -> &str {
    &s[..s.char_indices().nth(64).map_or(s.len(), |(i, _)| i)]
}

/// §3.6.2.3: each sparse index names an element of its accessor (the crate's reader
/// writes at that index). Runs once the buffers are loaded; views are already checked.
pub(super) fn check_sparse_indices(root: &json::Root, buffers: &[Vec<u8>]) -> Result<(), String> {
    for (i, accessor) in root.accessors.iter().enumerate() {
        let Some(sparse) = &accessor.sparse else {
            continue;
        };
        let Checked::Valid(component) = sparse.indices.component_type else {
            continue;
        };
        let view = &root.buffer_views[sparse.indices.buffer_view.value()];
        let size = component_size(component.0) as usize;
        let start = (view.byte_offset.map_or(0, |o| o.0) + sparse.indices.byte_offset.0) as usize;
        let bytes = &buffers[view.buffer.value()][start..start + size * sparse.count.0 as usize];
        for (k, chunk) in bytes.chunks_exact(size).enumerate() {
            let mut le = [0u8; 8];
            le[..size].copy_from_slice(chunk);
            let index = u64::from_le_bytes(le);
            if index >= accessor.count.0 {
                return Err(format!(
                    "accessor {i}: sparse index {k} is {index}, past its {} elements",
                    accessor.count.0
                ));
            }
        }
    }
    Ok(())
}
