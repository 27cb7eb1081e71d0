//! Loading a scene's texture and model files again after they changed on disk (the editor's
//! live reload): a file that fails to load leaves the assets as they were.

use crate::frame::{ModelSource, SceneAssets, TextureFile};
use crate::texture::{load_texture, ColorSpace};
use crate::AssetError;
use std::path::{Path, PathBuf};

/// What [`SceneAssets::reload_file`] replaced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reloaded {
    /// Textures decoded again.
    pub textures: usize,
    /// Models rebuilt from their OBJ.
    pub models: usize,
    /// Problems that did not stop the reload (a texture of the model missing), naming files.
    pub warnings: Vec<String>,
}

impl SceneAssets {
    /// Every file the assets were loaded from: textures and OBJ models.
    pub fn source_files(&self) -> Vec<PathBuf> {
        let models = self.models.iter().filter_map(|m| match &m.source {
            ModelSource::File(p) => Some(p.clone()),
            _ => None,
        });
        let mut files: Vec<PathBuf> =
            self.texture_files.iter().map(|t| t.path.clone()).chain(models).collect();
        files.sort();
        files.dedup();
        files
    }

    /// Loads `path` again wherever the assets use it: each texture decoded from it, and each
    /// model made from it (rebuilt from the OBJ with new meshes and materials; the old ones
    /// stay unused until the scene is loaded again). On an error nothing changes.
    pub fn reload_file(&mut self, path: &Path) -> Result<Reloaded, AssetError> {
        let mut reloaded = Reloaded::default();
        let uses: Vec<TextureFile> = self.texture_files.iter().filter(|t| t.path == path).cloned().collect();
        // Decode once per colour space before replacing any, so an error leaves all in place.
        let mut decoded = Vec::new();
        for t in &uses {
            decoded.push((t.texture, load_texture(path, t.color_space)?));
        }
        let models: Vec<usize> = (self.models.iter().enumerate())
            .filter(|(_, m)| m.source == ModelSource::File(path.to_path_buf()))
            .map(|(i, _)| i)
            .collect();
        let model = if models.is_empty() { None } else { Some(crate::obj::load_obj(path)?) };
        for (index, texture) in decoded {
            self.textures[index] = std::sync::Arc::new(texture);
            reloaded.textures += 1;
        }
        if let Some(model) = model {
            reloaded.warnings.extend(model.warnings.iter().cloned());
            self.add_obj(path, model, &mut |assets, t, space| {
                Some(assets.texture_of(t, space, &mut reloaded))
            });
            let fresh = self.models.pop().expect("add_obj adds a model");
            for &i in &models {
                self.models[i].parts = fresh.parts.clone();
                self.models[i].aabb = fresh.aabb;
            }
            reloaded.models = models.len();
        }
        Ok(reloaded)
    }

    /// The texture loaded from `path`, loading it (or the fallback, with a warning) if no
    /// texture came from it yet.
    fn texture_of(&mut self, path: &Path, color_space: ColorSpace, reloaded: &mut Reloaded) -> usize {
        if let Some(t) = self.texture_files.iter().find(|t| t.path == path && t.color_space == color_space) {
            return t.texture;
        }
        let texture = load_texture(path, color_space).unwrap_or_else(|e| {
            reloaded.warnings.push(format!("{e} (using the fallback texture)"));
            crate::texture::fallback_texture()
        });
        self.textures.push(std::sync::Arc::new(texture));
        let index = self.textures.len() - 1;
        self.texture_files.push(TextureFile { texture: index, path: path.to_path_buf(), color_space });
        index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(path: &Path, rgba: [u8; 4]) {
        image::save_buffer(path, &rgba.repeat(4), 2, 2, image::ExtendedColorType::Rgba8).unwrap();
    }

    #[test]
    fn a_changed_texture_is_decoded_again_and_a_broken_one_keeps_the_old_texels() {
        let dir = std::env::temp_dir().join(format!("coal-asset-reload-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("t.png");
        png(&file, [255, 0, 0, 255]);
        let mut assets = SceneAssets::default();
        assets.textures.push(load_texture(&file, ColorSpace::Srgb).unwrap().into());
        assets.texture_files.push(TextureFile {
            texture: 0,
            path: file.clone(),
            color_space: ColorSpace::Srgb,
        });
        assert_eq!(assets.source_files(), std::slice::from_ref(&file));

        png(&file, [0, 255, 0, 255]);
        let reloaded = assets.reload_file(&file).unwrap();
        assert_eq!((reloaded.textures, reloaded.models), (1, 0));
        assert_eq!(&assets.textures[0].mips[0][..4], &[0, 255, 0, 255]);

        // Truncated mid-write, then garbage: an error naming the file, and the texels stay.
        std::fs::write(&file, &std::fs::read(&file).unwrap()[..20]).unwrap();
        let error = assets.reload_file(&file).unwrap_err().to_string();
        assert!(error.contains("t.png"), "{error}");
        std::fs::write(&file, [0x42; 64]).unwrap();
        assert!(assets.reload_file(&file).is_err());
        std::fs::remove_file(&file).unwrap();
        assert!(assets.reload_file(&file).unwrap_err().to_string().contains("t.png"));
        assert_eq!(&assets.textures[0].mips[0][..4], &[0, 255, 0, 255]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_changed_obj_rebuilds_its_model_in_place() {
        let dir = std::env::temp_dir().join(format!("coal-model-reload-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("m.obj");
        std::fs::write(&file, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let mut assets = SceneAssets::default();
        let id = assets.add_obj(&file, crate::obj::load_obj(&file).unwrap(), &mut |_, _, _| None);
        let before = assets.models[id.0 as usize].aabb;

        std::fs::write(&file, "v 0 0 0\nv 4 0 0\nv 0 4 0\nf 1 2 3\n").unwrap();
        let reloaded = assets.reload_file(&file).unwrap();
        assert_eq!(reloaded.models, 1);
        assert_eq!(assets.models.len(), 1, "the model is replaced, not added");
        assert_ne!(assets.models[id.0 as usize].aabb, before);

        std::fs::write(&file, "v 0 0 0\nf 1 2 9\n").unwrap();
        let kept = assets.models[id.0 as usize].clone();
        assert!(assets.reload_file(&file).is_err(), "a face past the vertices is refused");
        assert_eq!(assets.models[id.0 as usize].parts, kept.parts);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
