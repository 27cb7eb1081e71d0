//! Buffer bytes (GLB chunk, external file, base64 data URI) and bounds-checked accessor reads.
//!
//! The `gltf` crate's own reader trusts counts and strides (it subtracts from a zero count and
//! asserts on mismatched sizes), so accessors are read here with every offset checked against
//! the bytes really present: a hostile count can never allocate more than the buffer holds.

use base64::Engine as _;
use gltf::accessor::{DataType, Dimensions};
use std::path::Path;

/// Every buffer's bytes, by buffer index.
pub(super) type Buffers = Vec<Vec<u8>>;

/// Bytes of a `data:` URI (base64 only: glTF writes no other encoding), or `None` if `uri` is
/// not one.
pub(super) fn data_uri(uri: &str) -> Option<Result<Vec<u8>, String>> {
    let rest = uri.strip_prefix("data:")?;
    let Some((header, payload)) = rest.split_once(',') else {
        return Some(Err("a data URI without a ',' before its data".into()));
    };
    if !header.ends_with(";base64") {
        return Some(Err(format!("data URI '{header}' is not base64")));
    }
    Some(
        base64::engine::general_purpose::STANDARD
            .decode(payload)
            .map_err(|e| format!("bad base64 data URI: {e}")),
    )
}

/// Resolves a relative URI (percent escapes decoded) against the glTF file's folder.
pub(super) fn uri_path(dir: &Path, uri: &str) -> Result<std::path::PathBuf, String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = uri.get(i + 1..i + 3).and_then(|h| u8::from_str_radix(h, 16).ok());
            let Some(b) = hex else { return Err(format!("bad percent escape in URI '{uri}'")) };
            out.push(b);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let decoded = String::from_utf8(out).map_err(|_| format!("URI '{uri}' is not UTF-8"))?;
    if decoded.contains("://") {
        return Err(format!("URI '{decoded}' is not a local file; only relative paths and data URIs load"));
    }
    Ok(dir.join(decoded))
}

/// Loads every buffer, checking each holds at least the bytes its `byteLength` declares.
pub(super) fn load_buffers(
    doc: &gltf::Document,
    blob: Option<Vec<u8>>,
    dir: &Path,
) -> Result<Buffers, String> {
    let mut blob = blob;
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let what = format!("buffer {}", buffer.index());
        let bytes = match buffer.source() {
            gltf::buffer::Source::Bin => {
                blob.take().ok_or_else(|| format!("{what} is the GLB binary chunk, which is missing"))?
            }
            gltf::buffer::Source::Uri(uri) => match data_uri(uri) {
                Some(decoded) => decoded.map_err(|e| format!("{what}: {e}"))?,
                None => {
                    let path = uri_path(dir, uri).map_err(|e| format!("{what}: {e}"))?;
                    crate::asset_file::read_asset_file(&path).map_err(|e| format!("{what}: {e}"))?
                }
            },
        };
        if bytes.len() < buffer.length() {
            return Err(format!("{what} declares {} bytes but holds {}", buffer.length(), bytes.len()));
        }
        out.push(bytes);
    }
    Ok(out)
}

/// The bytes of a buffer view, checked against its buffer.
pub(super) fn view_bytes<'b>(view: &gltf::buffer::View, buffers: &'b Buffers) -> Result<&'b [u8], String> {
    let buffer = buffers.get(view.buffer().index()).ok_or("buffer view names a missing buffer")?;
    let end = view.offset().checked_add(view.length()).ok_or("buffer view range overflows")?;
    buffer.get(view.offset()..end).ok_or_else(|| {
        format!(
            "buffer view {} (bytes {}..{end}) runs past the end of buffer {} ({} bytes)",
            view.index(),
            view.offset(),
            view.buffer().index(),
            buffer.len()
        )
    })
}

fn component_count(d: Dimensions) -> usize {
    match d {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        Dimensions::Mat2 => 4,
        Dimensions::Mat3 => 9,
        Dimensions::Mat4 => 16,
    }
}

/// The accessor's elements as raw little-endian component bytes, one slice per element.
fn elements<'b>(accessor: &gltf::Accessor, buffers: &'b Buffers) -> Result<Vec<&'b [u8]>, String> {
    let what = format!("accessor {}", accessor.index());
    if accessor.sparse().is_some() {
        return Err(format!("{what} is sparse, which Coal does not read"));
    }
    let size = accessor.data_type().size() * component_count(accessor.dimensions());
    let count = accessor.count();
    let Some(view) = accessor.view() else {
        return Err(format!("{what} has no buffer view"));
    };
    let bytes = view_bytes(&view, buffers).map_err(|e| format!("{what}: {e}"))?;
    let stride = view.stride().unwrap_or(size);
    if stride < size {
        return Err(format!("{what}: byte stride {stride} is smaller than its {size}-byte elements"));
    }
    if count == 0 {
        return Ok(Vec::new());
    }
    let span = (count - 1).checked_mul(stride).and_then(|s| s.checked_add(size));
    let end = span.and_then(|s| s.checked_add(accessor.offset()));
    if end.is_none_or(|end| end > bytes.len()) {
        return Err(format!(
            "{what}: {count} elements of {size} bytes from offset {} run past the end of buffer view {} ({} bytes)",
            accessor.offset(),
            view.index(),
            bytes.len()
        ));
    }
    let base = accessor.offset();
    Ok((0..count).map(|i| &bytes[base + i * stride..base + i * stride + size]).collect())
}

/// One component as f32, normalised integers mapped to [0, 1] or [-1, 1] as glTF defines.
fn component(bytes: &[u8], ty: DataType, normalized: bool) -> f32 {
    let le2 = |b: &[u8]| [b[0], b[1]];
    match (ty, normalized) {
        (DataType::F32, _) => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        (DataType::U8, true) => f32::from(bytes[0]) / 255.0,
        (DataType::I8, true) => (f32::from(bytes[0] as i8) / 127.0).max(-1.0),
        (DataType::U16, true) => f32::from(u16::from_le_bytes(le2(bytes))) / 65535.0,
        (DataType::I16, true) => (f32::from(i16::from_le_bytes(le2(bytes))) / 32767.0).max(-1.0),
        (DataType::U8, false) => f32::from(bytes[0]),
        (DataType::I8, false) => f32::from(bytes[0] as i8),
        (DataType::U16, false) => f32::from(u16::from_le_bytes(le2(bytes))),
        (DataType::I16, false) => f32::from(i16::from_le_bytes(le2(bytes))),
        (DataType::U32, _) => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as f32,
    }
}

/// Reads a float (or normalised integer) accessor of exactly `N` components per element.
pub(super) fn read_floats<const N: usize>(
    accessor: &gltf::Accessor,
    buffers: &Buffers,
) -> Result<Vec<[f32; N]>, String> {
    if component_count(accessor.dimensions()) != N {
        return Err(format!(
            "accessor {} has {:?} elements where {N} components are needed",
            accessor.index(),
            accessor.dimensions()
        ));
    }
    let (ty, normalized) = (accessor.data_type(), accessor.normalized());
    if ty != DataType::F32 && !normalized {
        return Err(format!(
            "accessor {} holds {ty:?} that are not normalised; floats are needed",
            accessor.index()
        ));
    }
    let step = ty.size();
    Ok(elements(accessor, buffers)?
        .into_iter()
        .map(|e| std::array::from_fn(|c| component(&e[c * step..], ty, normalized)))
        .collect())
}

/// Reads an index accessor (unsigned 8, 16 or 32-bit scalars).
pub(super) fn read_indices(accessor: &gltf::Accessor, buffers: &Buffers) -> Result<Vec<u32>, String> {
    let ty = accessor.data_type();
    if accessor.dimensions() != Dimensions::Scalar
        || !matches!(ty, DataType::U8 | DataType::U16 | DataType::U32)
    {
        return Err(format!("index accessor {} is not unsigned integer scalars", accessor.index()));
    }
    // Decoded as integers: an f32 would round indices past 2^24.
    Ok(elements(accessor, buffers)?
        .into_iter()
        .map(|e| match ty {
            DataType::U8 => u32::from(e[0]),
            DataType::U16 => u32::from(u16::from_le_bytes([e[0], e[1]])),
            _ => u32::from_le_bytes([e[0], e[1], e[2], e[3]]),
        })
        .collect())
}
