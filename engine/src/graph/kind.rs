//! What a pass is: an open set of kinds, each a static the pass's own file defines, so adding a
//! kind edits no list here. Kinds compare by address, never by name.

use super::resources::PassType;
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;
use std::fmt;
use std::hash::{Hash, Hasher};

/// A kind of pass: its name in reports, where it runs unless its builder says otherwise, the
/// names of its parameters, and why a frame leaves it out. Define one as a `static` (its
/// address is its identity).
#[derive(Debug)]
pub struct PassDef {
    /// Shown in `coal graph`, its JSON and profiles (`"Shadow"`, `"Tonemap"`).
    pub name: &'static str,
    /// Graphics, compute or transfer.
    pub pass_type: PassType,
    /// What each of a pass's (at most two) parameters means (`["light", "face"]`).
    pub params: &'static [&'static str],
    /// Why the planner leaves a pass of this kind out of a frame that does not force every pass
    /// (the editor's render-graph panel shows it).
    pub omitted: &'static str,
}

impl PassDef {
    /// A graphics kind without parameters.
    pub const fn graphics(name: &'static str) -> Self {
        Self { name, pass_type: PassType::Graphics, params: &[], omitted: "not needed by this scene" }
    }

    /// A compute kind without parameters.
    pub const fn compute(name: &'static str) -> Self {
        Self { pass_type: PassType::Compute, ..Self::graphics(name) }
    }

    /// A transfer kind without parameters.
    pub const fn transfer(name: &'static str) -> Self {
        Self { pass_type: PassType::Transfer, ..Self::graphics(name) }
    }

    /// This kind with named parameters.
    pub const fn with_params(self, params: &'static [&'static str]) -> Self {
        Self { params, ..self }
    }

    /// This kind with the reason a frame leaves it out.
    pub const fn omitted_when(self, omitted: &'static str) -> Self {
        Self { omitted, ..self }
    }
}

/// A pass's kind and its parameters for this pass (a light and a face, a mip level).
#[derive(Clone, Copy)]
pub struct PassKind {
    def: &'static PassDef,
    params: [u32; 2],
}

impl PassKind {
    /// A pass of kind `def` (parameters 0).
    pub const fn new(def: &'static PassDef) -> Self {
        Self { def, params: [0; 2] }
    }

    /// A pass of kind `def` with `params`, named by the kind's `params`.
    pub const fn with(def: &'static PassDef, params: [u32; 2]) -> Self {
        Self { def, params }
    }

    /// Its kind.
    pub fn def(&self) -> &'static PassDef {
        self.def
    }

    /// Whether it is of kind `def` (the same static, whatever the names).
    pub fn is(&self, def: &'static PassDef) -> bool {
        std::ptr::eq(self.def, def)
    }

    /// Parameter `i` (0 or 1; 0 past the end).
    pub fn param(&self, i: usize) -> u32 {
        self.params.get(i).copied().unwrap_or(0)
    }

    /// Where a pass of this kind runs unless its builder says otherwise.
    pub fn default_type(&self) -> PassType {
        self.def.pass_type
    }

    /// The named parameters, as many as the kind has.
    fn named(&self) -> impl Iterator<Item = (&'static str, u32)> + '_ {
        self.def.params.iter().copied().zip(self.params)
    }
}

impl PartialEq for PassKind {
    fn eq(&self, other: &Self) -> bool {
        std::ptr::eq(self.def, other.def) && self.params == other.params
    }
}

impl Eq for PassKind {}

impl Hash for PassKind {
    fn hash<H: Hasher>(&self, state: &mut H) {
        std::ptr::hash(self.def, state);
        self.params.hash(state);
    }
}

/// `Shadow(light 0, face 1)`, or the bare name for a kind without parameters.
impl fmt::Display for PassKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.def.name)?;
        if self.def.params.is_empty() {
            return Ok(());
        }
        let parts: Vec<String> = self.named().map(|(name, value)| format!("{name} {value}")).collect();
        write!(f, "({})", parts.join(", "))
    }
}

impl fmt::Debug for PassKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// A kind without parameters is its name (`"Tonemap"`); one with parameters a one-key object
/// (`{"Shadow":{"light":0,"face":1}}`), the shape `coal graph --json` documents.
impl Serialize for PassKind {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        if self.def.params.is_empty() {
            return serializer.serialize_str(self.def.name);
        }
        struct Params<'a>(&'a PassKind);
        impl Serialize for Params<'_> {
            fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                let mut map = serializer.serialize_map(Some(self.0.def.params.len()))?;
                for (name, value) in self.0.named() {
                    map.serialize_entry(name, &value)?;
                }
                map.end()
            }
        }
        let mut map = serializer.serialize_map(Some(1))?;
        map.serialize_entry(self.def.name, &Params(self))?;
        map.end()
    }
}

/// Kinds for the graph's own tests, named like the frame's.
#[cfg(test)]
pub(crate) mod test_kinds {
    use super::{PassDef, PassKind};

    static SHADOW_DEF: PassDef = PassDef::graphics("Shadow").with_params(&["light", "face"]);
    macro_rules! kinds {
        ($($kind:ident: $def:ident = $make:ident($name:literal);)*) => {
            $(static $def: PassDef = PassDef::$make($name);
              pub(crate) const $kind: PassKind = PassKind::new(&$def);)*
        };
    }
    kinds! {
        LIGHTING: LIGHTING_DEF = graphics("Lighting");
        FORWARD: FORWARD_DEF = graphics("Forward");
        TRANSPARENT: TRANSPARENT_DEF = graphics("Transparent");
        SKYBOX: SKYBOX_DEF = graphics("Skybox");
        BLOOM_BRIGHT: BLOOM_DEF = graphics("BloomBright");
        BLUR: BLUR_DEF = graphics("Blur");
        GRAYSCALE: GRAYSCALE_DEF = graphics("Grayscale");
        TONEMAP: TONEMAP_DEF = graphics("Tonemap");
        UI: UI_DEF = graphics("Ui");
        PRESENT: PRESENT_DEF = graphics("Present");
        READBACK: READBACK_DEF = transfer("Readback");
    }
    static BLOOM_DOWN_DEF: PassDef = PassDef::graphics("BloomDown").with_params(&["level"]);
    static BLOOM_UP_DEF: PassDef = PassDef::graphics("BloomUp").with_params(&["level"]);

    /// Bloom down level `level`.
    pub(crate) const fn bloom_down(level: u32) -> PassKind {
        PassKind::with(&BLOOM_DOWN_DEF, [level, 0])
    }

    /// Bloom up level `level`.
    pub(crate) const fn bloom_up(level: u32) -> PassKind {
        PassKind::with(&BLOOM_UP_DEF, [level, 0])
    }

    /// Face `face` of light `light`'s shadow map.
    pub(crate) const fn shadow(light: u32, face: u32) -> PassKind {
        PassKind::with(&SHADOW_DEF, [light, face])
    }
}

#[cfg(test)]
mod tests {
    use super::test_kinds::{shadow, FORWARD};
    use super::{PassDef, PassKind};

    static OTHER_FORWARD: PassDef = PassDef::graphics("Forward");

    #[test]
    fn kinds_are_told_apart_by_their_static_not_their_name() {
        let other = PassKind::new(&OTHER_FORWARD);
        assert_eq!(other.to_string(), FORWARD.to_string());
        assert_ne!(other, FORWARD);
        assert!(other.is(&OTHER_FORWARD) && !FORWARD.is(&OTHER_FORWARD));
        assert_ne!(shadow(0, 1), shadow(0, 2));
        assert_eq!(shadow(0, 1), shadow(0, 1));
    }

    #[test]
    fn parameters_print_by_name_and_serialize_as_a_one_key_object() {
        assert_eq!(shadow(2, 5).to_string(), "Shadow(light 2, face 5)");
        assert_eq!(serde_json::to_value(FORWARD).unwrap(), serde_json::json!("Forward"));
        assert_eq!(
            serde_json::to_value(shadow(2, 5)).unwrap(),
            serde_json::json!({ "Shadow": { "light": 2, "face": 5 } })
        );
    }
}
