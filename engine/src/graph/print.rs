//! The compiled graph as text for people and as JSON for tools; both name resources by their
//! description's name.
//!
//! JSON shape (stable; keys are never renamed, new keys may be added):
//! ```text
//! {
//!   "passes":  [{ "id": 0, "name": "gbuffer", "kind": "GBuffer",
//!                 "reads":    [{ "resource": "shadow0", "id": 0, "access": "DepthSampled" }],
//!                 "writes":   [{ "resource": "albedo",  "id": 1, "access": "ColorAttachment" }],
//!                 "barriers": [{ "resource": "albedo",  "id": 1, "from": null, "to": "ColorAttachment" }],
//!                 "attachments": [{ "resource": "albedo", "id": 1, "access": "ColorAttachment",
//!                                   "load": { "Clear": { "Color": [0.0, 0.0, 0.0, 1.0] } }, "store": "Store" }] }],
//!   "culled":  [{ "name": "bloom", "kind": "BloomBright", "reason": "nothing reads its outputs" }],
//!   "images":  [{ "id": 1, "name": "albedo", "format": "Rgba8Srgb", "size": "Output", "layers": 1,
//!                 "mips": 1, "imported": false, "final_access": null }],
//!   "buffers": [{ "id": 5, "name": "readback", "size": 4096, "imported": true, "final_access": "TransferDst" }]
//! }
//! ```
//! `kind` and `size` use serde's external tagging: unit variants are strings (`"GBuffer"`,
//! `"Output"`), others one-key objects (`{"Shadow":{"light":0,"face":0}}`,
//! `{"OutputScaled":{"num":1,"den":2}}`, `{"Fixed":{"width":2048,"height":2048}}`). A pass that
//! renders to part of its attachments has `"render_area": [x, y, width, height]`. `from` is
//! `null` for undefined contents; `final_access` is `null` for transients. `load` is `"Load"`,
//! `"DontCare"` or `{"Clear":{"Color":[r,g,b,a]}}` / `{"Clear":{"Depth":d}}`; `store` is `"Store"`
//! or `"DontCare"`.

use super::compile::CompiledGraph;
use super::kind::PassKind;
use super::resources::{Access, Format, ImageSize, LoadOp, ResourceId, StoreOp};
use serde::Serialize;
use std::fmt;

#[derive(Serialize)]
struct JsonGraph<'a> {
    passes: Vec<JsonPass<'a>>,
    culled: Vec<JsonCulled<'a>>,
    images: Vec<JsonImage<'a>>,
    buffers: Vec<JsonBuffer<'a>>,
}

#[derive(Serialize)]
struct JsonPass<'a> {
    id: u32,
    name: &'a str,
    kind: &'a PassKind,
    reads: Vec<JsonUse<'a>>,
    writes: Vec<JsonUse<'a>>,
    barriers: Vec<JsonBarrier<'a>>,
    attachments: Vec<JsonAttachment<'a>>,
    /// `[x, y, width, height]` when the pass renders to part of its attachments only.
    #[serde(skip_serializing_if = "Option::is_none")]
    render_area: Option<[u32; 4]>,
}

#[derive(Serialize)]
struct JsonAttachment<'a> {
    resource: &'a str,
    id: ResourceId,
    access: Access,
    load: LoadOp,
    store: StoreOp,
}

#[derive(Serialize)]
struct JsonUse<'a> {
    resource: &'a str,
    id: ResourceId,
    access: Access,
}

#[derive(Serialize)]
struct JsonBarrier<'a> {
    resource: &'a str,
    id: ResourceId,
    from: Option<Access>,
    to: Access,
}

#[derive(Serialize)]
struct JsonCulled<'a> {
    name: &'a str,
    kind: &'a PassKind,
    reason: &'a str,
}

#[derive(Serialize)]
struct JsonImage<'a> {
    id: ResourceId,
    name: &'a str,
    format: Format,
    size: ImageSize,
    layers: u32,
    mips: u32,
    imported: bool,
    final_access: Option<Access>,
}

#[derive(Serialize)]
struct JsonBuffer<'a> {
    id: ResourceId,
    name: &'a str,
    size: u64,
    imported: bool,
    final_access: Option<Access>,
}

impl CompiledGraph {
    fn name_of(&self, id: ResourceId) -> &str {
        self.resource_name(id).unwrap_or("?")
    }

    /// The graph as JSON text in the shape documented in this module (for tools and CI logs).
    pub fn to_json(&self) -> String {
        let uses = |list: &[(ResourceId, Access)]| -> Vec<JsonUse<'_>> {
            list.iter().map(|&(id, access)| JsonUse { resource: self.name_of(id), id, access }).collect()
        };
        let graph = JsonGraph {
            passes: (self.passes.iter())
                .map(|p| JsonPass {
                    id: p.id.0,
                    name: &p.name,
                    kind: &p.kind,
                    reads: uses(&p.reads),
                    writes: uses(&p.writes),
                    barriers: (p.barriers.iter())
                        .map(|b| JsonBarrier {
                            resource: self.name_of(b.resource),
                            id: b.resource,
                            from: b.from,
                            to: b.to,
                        })
                        .collect(),
                    attachments: (p.attachments.iter())
                        .map(|a| JsonAttachment {
                            resource: self.name_of(a.resource),
                            id: a.resource,
                            access: a.access,
                            load: a.load,
                            store: a.store,
                        })
                        .collect(),
                    render_area: p.render_area,
                })
                .collect(),
            culled: (self.culled.iter())
                .map(|c| JsonCulled { name: &c.name, kind: &c.kind, reason: &c.reason })
                .collect(),
            images: (self.images.iter())
                .map(|(id, desc, imported)| JsonImage {
                    id: *id,
                    name: &desc.name,
                    format: desc.format,
                    size: desc.size,
                    layers: desc.layers,
                    mips: desc.mips,
                    imported: *imported,
                    final_access: self.final_access(*id),
                })
                .collect(),
            buffers: (self.buffers.iter())
                .map(|(id, desc)| JsonBuffer {
                    id: *id,
                    name: &desc.name,
                    size: desc.size,
                    imported: self.final_access(*id).is_some(),
                    final_access: self.final_access(*id),
                })
                .collect(),
        };
        // Only strings, numbers, options and plain enums: serialising to a String cannot fail.
        serde_json::to_string(&graph).unwrap_or_default()
    }
}

/// One line per kept pass in execution order, then one per culled pass:
/// `name [kind] reads: a(Sampled), .. writes: b(ColorAttachment) barriers: b: undefined->ColorAttachment
/// ops: b: clear(0, 0, 0, 1)/store` (each attachment's load and store operation, then
/// ` in x,y WxH` for a pass with a render area)
/// and `name [kind] culled: <reason>`; an empty list prints as `-`.
impl fmt::Display for CompiledGraph {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let uses = |list: &[(ResourceId, Access)]| -> String {
            join(list.iter().map(|&(id, access)| format!("{}({access})", self.name_of(id))))
        };
        for p in &self.passes {
            let barriers = join(p.barriers.iter().map(|b| {
                let from = b.from.map_or_else(|| "undefined".to_owned(), |a| a.to_string());
                format!("{}: {from}->{}", self.name_of(b.resource), b.to)
            }));
            let mut ops = join(
                p.attachments.iter().map(|a| format!("{}: {}/{}", self.name_of(a.resource), a.load, a.store)),
            );
            if let Some([x, y, w, h]) = p.render_area {
                ops += &format!(" in {x},{y} {w}x{h}");
            }
            writeln!(
                f,
                "{} [{}] reads: {} writes: {} barriers: {barriers} ops: {ops}",
                p.name,
                p.kind,
                uses(&p.reads),
                uses(&p.writes)
            )?;
        }
        for c in &self.culled {
            writeln!(f, "{} [{}] culled: {}", c.name, c.kind, c.reason)?;
        }
        Ok(())
    }
}

fn join(items: impl Iterator<Item = String>) -> String {
    let list: Vec<String> = items.collect();
    if list.is_empty() {
        "-".into()
    } else {
        list.join(", ")
    }
}
