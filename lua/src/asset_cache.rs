//! What scripts loaded into the scene's assets, so each model and texture source is loaded once
//! per host (kept in the host's state; the `assets` API fills it).

use coal_engine::frame::{ModelId, ModelSource, SceneAssets};
use coal_engine::texture::{fallback_texture, load_texture, ColorSpace};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Where a model came from, as the cache keys it.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) enum ModelKey {
    Plane,
    Cube,
    Sphere,
    File(PathBuf),
}

/// What scripts loaded into the scene's assets, so each source is loaded once per host.
#[derive(Default)]
pub(crate) struct AssetCache {
    pub(crate) models: HashMap<ModelKey, ModelId>,
    textures: HashMap<(PathBuf, bool), usize>,
}

impl AssetCache {
    /// The model already in `assets` for `key`: loaded by a script, or by the scene file.
    pub(crate) fn find(&self, assets: &SceneAssets, key: &ModelKey) -> Option<ModelId> {
        if let Some(id) = self.models.get(key) {
            return Some(*id);
        }
        let source = match key {
            ModelKey::Plane => ModelSource::Plane,
            ModelKey::Cube => ModelSource::Cube,
            ModelKey::Sphere => ModelSource::Sphere,
            ModelKey::File(p) => ModelSource::File(p.clone()),
        };
        assets.models.iter().position(|m| m.source == source).map(|i| ModelId(i as u32))
    }

    /// The texture for `path`, loaded once; a missing one is the checker, with a warning.
    pub(crate) fn texture(
        &mut self,
        assets: &mut SceneAssets,
        warnings: &mut Vec<String>,
        path: &Path,
        linear: bool,
    ) -> usize {
        *self.textures.entry((path.to_owned(), linear)).or_insert_with(|| {
            let space = if linear { ColorSpace::Linear } else { ColorSpace::Srgb };
            let texture = load_texture(path, space).unwrap_or_else(|e| {
                warnings.push(format!("{e} (using the fallback texture)"));
                fallback_texture()
            });
            assets.textures.push(texture.into());
            assets.textures.len() - 1
        })
    }
}
