//! Live shader reload: the sources on disk compiled again where they changed, and the pipelines
//! made from them rebuilt, all or nothing. The old pipelines are dropped into the device's
//! retire list, so they are destroyed only once every frame in flight that uses them is done.

use super::Renderer;
use crate::error::{ShaderError, VkResult};
use crate::passes::ShadowPass;
use crate::shaders::ShaderVariant;
use std::collections::BTreeSet;
use std::path::Path;

/// Shaders made once at start-up into data (the DFG table): a change takes effect at the next
/// start.
const AT_START_ONLY: &[&str] = &["dfg_lut.comp", "finite_check.comp", "light_cull.comp"];

/// What [`Renderer::reload_shaders`] did.
#[derive(Debug, Default)]
pub struct ShaderReload {
    /// Source files whose text differs from the running library's (added and removed ones too).
    pub changed: Vec<String>,
    /// The variants compiled again: those in use whose sources reach a changed file.
    pub recompiled: Vec<ShaderVariant>,
    /// Pipelines rebuilt.
    pub pipelines: usize,
    /// Compile errors (or an unreadable file): when there is any, nothing was rebuilt and the
    /// old pipelines stay.
    pub errors: Vec<ShaderError>,
    /// Changed shaders used only at start-up, which take effect at the next start.
    pub at_next_start: Vec<String>,
}

impl Renderer {
    /// Reads the library's source folder again (nothing to do for embedded shaders), compiles
    /// every variant in use that reaches a changed file, and only if all of them compile swaps
    /// the new sources in and rebuilds the pipelines made from them. A compile error is
    /// returned in [`ShaderReload::errors`], not as `Err`: the renderer goes on as it was.
    /// `Err` is a device failure while rebuilding.
    pub fn reload_shaders(&mut self) -> VkResult<ShaderReload> {
        let Some(dir) = self.shaders.source_dir().map(Path::to_path_buf) else {
            return Ok(ShaderReload::default());
        };
        let (sources, changed) = match self.shaders.changes_on_disk(&dir) {
            Ok(found) => found,
            Err(e) => return Ok(ShaderReload { errors: vec![e], ..ShaderReload::default() }),
        };
        let mut report =
            ShaderReload { changed: changed.iter().cloned().collect(), ..ShaderReload::default() };
        if changed.is_empty() {
            return Ok(report);
        }
        let variants = self.shaders.affected_variants(&changed);
        let library = self.shaders.with_sources(sources);
        if let Err(errors) = library.precompile(&variants) {
            report.errors = errors;
            return Ok(report);
        }
        let names: BTreeSet<String> = variants.iter().map(|(name, _)| name.clone()).collect();
        self.shaders = library;
        let rebuilt = self.rebuild_pipelines(&|name: &str| names.contains(name));
        self.shaders.forget_precompiled();
        report.pipelines = rebuilt?;
        report.at_next_start =
            names.iter().filter(|n| AT_START_ONLY.contains(&n.as_str())).cloned().collect();
        report.recompiled = variants;
        Ok(report)
    }

    /// Rebuilds every pipeline whose shaders `changed` names, pass by pass; returns how many.
    fn rebuild_pipelines(&mut self, changed: &dyn Fn(&str) -> bool) -> VkResult<usize> {
        let (shaders, cache) = (&self.shaders, &self.pipeline_cache);
        let mut rebuilt = self.forward.reload(shaders, cache, changed)?;
        rebuilt += self.deferred.reload(shaders, cache, changed)?;
        rebuilt += self.post.reload(shaders, cache, changed)?;
        if let Some(ui) = self.ui.pass_mut() {
            rebuilt += ui.reload(shaders, cache, changed)?;
        }
        if ["shadow.vert", "shadow_masked.vert", "shadow_masked.frag"].into_iter().any(changed) {
            // The pass is only its pipelines and layout: make it again whole.
            let layouts = (self.forward.instance_layout.raw, self.forward.material_layout.raw);
            self.shadow = ShadowPass::new(&self.device, shaders, cache, layouts)?;
            self.shadow_cache.forget();
            rebuilt += 2;
        }
        Ok(rebuilt)
    }
}
