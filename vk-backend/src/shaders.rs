//! GLSL compiled at run time with shaderc: `#include` of shared files, errors located by file
//! and line, SPIR-V cached on disk keyed by a hash of every source that can reach the compiler.

use crate::context::Device;
use crate::error::{ShaderError, VkError, VkResult};
use ash::vk;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// The GLSL files of `shaders-glsl/`, embedded so the binary runs from anywhere.
const EMBEDDED: &[(&str, &str)] = &[
    ("common.glsl", include_str!("../../shaders-glsl/common.glsl")),
    ("frame.glsl", include_str!("../../shaders-glsl/frame.glsl")),
    ("material.glsl", include_str!("../../shaders-glsl/material.glsl")),
    ("surface_inputs.glsl", include_str!("../../shaders-glsl/surface_inputs.glsl")),
    ("alpha_test.glsl", include_str!("../../shaders-glsl/alpha_test.glsl")),
    ("instance.glsl", include_str!("../../shaders-glsl/instance.glsl")),
    ("shading.glsl", include_str!("../../shaders-glsl/shading.glsl")),
    ("gbuffer.frag", include_str!("../../shaders-glsl/gbuffer.frag")),
    ("deferred_lighting.frag", include_str!("../../shaders-glsl/deferred_lighting.frag")),
    ("lighting.glsl", include_str!("../../shaders-glsl/lighting.glsl")),
    ("forward.vert", include_str!("../../shaders-glsl/forward.vert")),
    ("forward.frag", include_str!("../../shaders-glsl/forward.frag")),
    ("shadow.glsl", include_str!("../../shaders-glsl/shadow.glsl")),
    ("shadow_math.glsl", include_str!("../../shaders-glsl/shadow_math.glsl")),
    ("shadow.vert", include_str!("../../shaders-glsl/shadow.vert")),
    ("shadow_masked.vert", include_str!("../../shaders-glsl/shadow_masked.vert")),
    ("shadow_masked.frag", include_str!("../../shaders-glsl/shadow_masked.frag")),
    ("color.glsl", include_str!("../../shaders-glsl/color.glsl")),
    ("post.glsl", include_str!("../../shaders-glsl/post.glsl")),
    ("fullscreen.vert", include_str!("../../shaders-glsl/fullscreen.vert")),
    ("tonemap.frag", include_str!("../../shaders-glsl/tonemap.frag")),
    ("ui.vert", include_str!("../../shaders-glsl/ui.vert")),
    ("ui.frag", include_str!("../../shaders-glsl/ui.frag")),
    ("bloom_bright.frag", include_str!("../../shaders-glsl/bloom_bright.frag")),
    ("bloom_down.frag", include_str!("../../shaders-glsl/bloom_down.frag")),
    ("bloom_up.frag", include_str!("../../shaders-glsl/bloom_up.frag")),
    ("blur.frag", include_str!("../../shaders-glsl/blur.frag")),
    ("grayscale.frag", include_str!("../../shaders-glsl/grayscale.frag")),
    ("grid.frag", include_str!("../../shaders-glsl/grid.frag")),
    ("sky.frag", include_str!("../../shaders-glsl/sky.frag")),
    ("brdf.glsl", include_str!("../../shaders-glsl/brdf.glsl")),
    ("brdf_test.comp", include_str!("../../shaders-glsl/brdf_test.comp")),
    ("dfg.glsl", include_str!("../../shaders-glsl/dfg.glsl")),
    ("packing.glsl", include_str!("../../shaders-glsl/packing.glsl")),
    ("shadow_test.comp", include_str!("../../shaders-glsl/shadow_test.comp")),
    ("dfg_lut.comp", include_str!("../../shaders-glsl/dfg_lut.comp")),
    ("furnace_test.comp", include_str!("../../shaders-glsl/furnace_test.comp")),
    ("finite_check.comp", include_str!("../../shaders-glsl/finite_check.comp")),
    ("clusters.glsl", include_str!("../../shaders-glsl/clusters.glsl")),
    ("light_cull.comp", include_str!("../../shaders-glsl/light_cull.comp")),
];

/// Bumped when anything that changes the SPIR-V for the same source changes (compiler options).
const CACHE_VERSION: &str = "coal-spirv-1 shaderc-0.10 vulkan1.3 O-perf g";

/// A shader and the defines it was compiled with: one variant a pipeline may use.
pub type ShaderVariant = (String, Vec<(String, String)>);

/// A set of GLSL sources, the compiler, and the on-disk SPIR-V cache.
pub struct ShaderLibrary {
    sources: BTreeMap<String, String>,
    /// The folder the sources were read from, for live reload; none for embedded sources.
    source_dir: Option<PathBuf>,
    cache_dir: Option<PathBuf>,
    compiler: Mutex<Option<shaderc::Compiler>>,
    hits: AtomicUsize,
    misses: AtomicUsize,
    /// Every variant compiled through this library: what a reload must compile again.
    used: Mutex<BTreeSet<ShaderVariant>>,
    /// SPIR-V a reload compiled (and checked) already, by cache key, so that rebuilding the
    /// pipelines does not compile it a second time when the disk cache is off.
    compiled: Mutex<HashMap<u128, Vec<u32>>>,
}

impl ShaderLibrary {
    /// The shaders built into the binary, or those under `COAL_SHADER_DIR` when it is set (for
    /// editing shaders without rebuilding); cached in [`default_cache_dir`].
    pub fn builtin() -> ShaderLibrary {
        let library = match std::env::var_os("COAL_SHADER_DIR") {
            Some(dir) => ShaderLibrary::from_dir(Path::new(&dir)).unwrap_or_else(|e| {
                tracing::warn!("COAL_SHADER_DIR={}: {e}; using the built-in shaders", dir.to_string_lossy());
                Self::embedded()
            }),
            None => Self::embedded(),
        };
        library.with_cache_dir(default_cache_dir().map(|d| d.join("spirv")))
    }

    fn embedded() -> ShaderLibrary {
        ShaderLibrary::from_sources(EMBEDDED.iter().map(|(n, s)| (n.to_string(), s.to_string())))
    }

    /// Every `.glsl`, `.vert`, `.frag` and `.comp` file directly under `dir`; the library
    /// remembers `dir` for [`ShaderLibrary::source_dir`].
    pub fn from_dir(dir: &Path) -> Result<ShaderLibrary, ShaderError> {
        let mut library = ShaderLibrary::from_sources(read_sources(dir)?);
        library.source_dir = Some(dir.to_path_buf());
        Ok(library)
    }

    /// The shaders under `dir` when one is given (failing if it cannot be read), else
    /// [`ShaderLibrary::builtin`]; cached in [`default_cache_dir`].
    pub fn from_dir_or_builtin(dir: Option<&Path>) -> Result<ShaderLibrary, ShaderError> {
        match dir {
            Some(dir) => {
                Ok(ShaderLibrary::from_dir(dir)?.with_cache_dir(default_cache_dir().map(|d| d.join("spirv"))))
            }
            None => Ok(ShaderLibrary::builtin()),
        }
    }

    /// The folder the sources were read from (none for the embedded shaders).
    pub fn source_dir(&self) -> Option<&Path> {
        self.source_dir.as_deref()
    }

    /// Whether `name` (a file name) is a shader source this library would read from its folder.
    pub fn is_source_name(name: &str) -> bool {
        let ext = Path::new(name).extension().and_then(|e| e.to_str()).unwrap_or_default();
        matches!(ext, "glsl" | "vert" | "frag" | "comp")
    }

    /// A library of in-memory sources (name, text), with no disk cache.
    pub fn from_sources(sources: impl IntoIterator<Item = (String, String)>) -> ShaderLibrary {
        ShaderLibrary {
            sources: sources.into_iter().collect(),
            source_dir: None,
            cache_dir: None,
            compiler: Mutex::new(None),
            hits: AtomicUsize::new(0),
            misses: AtomicUsize::new(0),
            used: Mutex::new(BTreeSet::new()),
            compiled: Mutex::new(HashMap::new()),
        }
    }

    /// Caches SPIR-V in `dir` (created on demand); `None` disables the cache.
    pub fn with_cache_dir(mut self, dir: Option<PathBuf>) -> ShaderLibrary {
        self.cache_dir = dir;
        self
    }

    /// (cache hits, compilations) so far.
    pub fn cache_stats(&self) -> (usize, usize) {
        (self.hits.load(Ordering::Relaxed), self.misses.load(Ordering::Relaxed))
    }

    /// Compiles `name` (stage from its extension) with `defines`, through the disk cache.
    pub fn compile(&self, name: &str, defines: &[(&str, &str)]) -> Result<Vec<u32>, ShaderError> {
        let error = |message: String| ShaderError { file: PathBuf::from(name), line: None, message };
        let source = self.sources.get(name).ok_or_else(|| error("no such shader in the library".into()))?;
        let kind = match Path::new(name).extension().and_then(|e| e.to_str()) {
            Some("vert") => shaderc::ShaderKind::Vertex,
            Some("frag") => shaderc::ShaderKind::Fragment,
            Some("comp") => shaderc::ShaderKind::Compute,
            _ => return Err(error("unknown shader stage (expected .vert, .frag or .comp)".into())),
        };

        let variant =
            (name.to_string(), defines.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect());
        self.used.lock().unwrap_or_else(|e| e.into_inner()).insert(variant);
        let key = self.cache_key(name, defines);
        if let Some(words) = self.compiled.lock().unwrap_or_else(|e| e.into_inner()).remove(&key) {
            return Ok(words);
        }
        let cached = self.cache_dir.as_ref().map(|d| d.join(format!("{key:032x}.spv")));
        if let Some(words) = cached.as_deref().and_then(read_spirv) {
            self.hits.fetch_add(1, Ordering::Relaxed);
            return Ok(words);
        }
        self.misses.fetch_add(1, Ordering::Relaxed);

        let mut options = shaderc::CompileOptions::new().map_err(|e| error(e.to_string()))?;
        options.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_3 as u32);
        options.set_optimization_level(shaderc::OptimizationLevel::Performance);
        options.set_generate_debug_info();
        for (k, v) in defines {
            options.add_macro_definition(k, Some(v));
        }
        options.set_include_callback(|requested, _kind, requesting, _depth| {
            let relative =
                Path::new(requesting).parent().map(|p| p.join(requested).to_string_lossy().into_owned());
            let found = self
                .sources
                .get_key_value(requested)
                .or_else(|| relative.as_deref().and_then(|r| self.sources.get_key_value(r)));
            match found {
                Some((file, text)) => {
                    Ok(shaderc::ResolvedInclude { resolved_name: file.clone(), content: text.clone() })
                }
                None => Err(format!("cannot find include \"{requested}\"")),
            }
        });
        let mut compiler = self.compiler.lock().unwrap_or_else(|e| e.into_inner());
        if compiler.is_none() {
            *compiler = Some(shaderc::Compiler::new().map_err(|e| error(e.to_string()))?);
        }
        let compiler = compiler.as_ref().ok_or_else(|| error("no compiler".into()))?;
        let artifact =
            compiler.compile_into_spirv(source, kind, name, "main", Some(&options)).map_err(|e| match e {
                shaderc::Error::CompilationError(_, log) => locate_error(name, &log),
                other => error(other.to_string()),
            })?;
        let words = artifact.as_binary().to_vec();
        if let Some(path) = cached {
            write_spirv(&path, &words);
        }
        Ok(words)
    }

    /// Compiles `name` and wraps it in a shader module.
    pub fn module(
        &self,
        device: &Arc<Device>,
        name: &str,
        defines: &[(&str, &str)],
    ) -> VkResult<ShaderModule> {
        let words = self.compile(name, defines)?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: `words` is SPIR-V produced by shaderc for Vulkan 1.3.
        let raw = unsafe { device.raw.create_shader_module(&info, None) }
            .map_err(VkError::call("vkCreateShaderModule"))?;
        device.set_name(raw, name);
        Ok(ShaderModule { raw, device: device.clone() })
    }

    /// Hash of the compiler configuration, the shader's name, its defines and every source it
    /// can include: an edit to one include changes the key of its includers only.
    fn cache_key(&self, name: &str, defines: &[(&str, &str)]) -> u128 {
        let mut hasher = Fnv128::default();
        hasher.write(CACHE_VERSION.as_bytes());
        hasher.write(name.as_bytes());
        for (k, v) in defines {
            hasher.write(k.as_bytes());
            hasher.write(v.as_bytes());
        }
        for file in self.reachable(name) {
            hasher.write(file.as_bytes());
            hasher.write(self.sources.get(&file).map_or("", String::as_str).as_bytes());
        }
        hasher.0
    }

    /// `name` and every file it includes, directly or through other includes (a missing file
    /// is in the set too: its absence is part of what the compiler sees).
    pub fn reachable(&self, name: &str) -> BTreeSet<String> {
        let mut seen = BTreeSet::new();
        let mut stack = vec![name.to_string()];
        while let Some(file) = stack.pop() {
            if !seen.insert(file.clone()) {
                continue;
            }
            if let Some(text) = self.sources.get(&file) {
                stack.extend(includes(text));
            }
        }
        seen
    }

    /// The sources of `dir` as they are now, and the names whose text differs from this
    /// library's (changed, added or removed).
    pub fn changes_on_disk(
        &self,
        dir: &Path,
    ) -> Result<(BTreeMap<String, String>, BTreeSet<String>), ShaderError> {
        let now = read_sources(dir)?;
        let names = self.sources.keys().chain(now.keys());
        let changed = names.filter(|n| self.sources.get(*n) != now.get(*n)).cloned().collect();
        Ok((now, changed))
    }

    /// The variants compiled so far whose sources reach one of `changed`.
    pub fn affected_variants(&self, changed: &BTreeSet<String>) -> Vec<ShaderVariant> {
        let used = self.used.lock().unwrap_or_else(|e| e.into_inner()).clone();
        used.into_iter().filter(|(name, _)| !self.reachable(name).is_disjoint(changed)).collect()
    }

    /// A library of `sources` with this one's folder, cache and record of variants: what a
    /// reload swaps in once every affected variant compiled.
    pub fn with_sources(&self, sources: BTreeMap<String, String>) -> ShaderLibrary {
        let mut library = ShaderLibrary::from_sources(sources);
        library.source_dir = self.source_dir.clone();
        library.cache_dir = self.cache_dir.clone();
        library.used = Mutex::new(self.used.lock().unwrap_or_else(|e| e.into_inner()).clone());
        library
    }

    /// Compiles each of `variants` and keeps the SPIR-V for the module calls that follow;
    /// every failure is returned, none is kept half-way.
    pub fn precompile(&self, variants: &[ShaderVariant]) -> Result<(), Vec<ShaderError>> {
        let mut errors = Vec::new();
        for (name, defines) in variants {
            let defines: Vec<(&str, &str)> = defines.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
            match self.compile(name, &defines) {
                Ok(words) => {
                    let key = self.cache_key(name, &defines);
                    self.compiled.lock().unwrap_or_else(|e| e.into_inner()).insert(key, words);
                }
                Err(e) if !errors.contains(&e) => errors.push(e),
                Err(_) => {}
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            self.compiled.lock().unwrap_or_else(|e| e.into_inner()).clear();
            Err(errors)
        }
    }

    /// Drops SPIR-V [`ShaderLibrary::precompile`] kept that no module call took.
    pub fn forget_precompiled(&self) {
        self.compiled.lock().unwrap_or_else(|e| e.into_inner()).clear();
    }
}

/// The files `text` names in `#include "file"` lines.
fn includes(text: &str) -> impl Iterator<Item = String> + '_ {
    text.lines().filter_map(|line| {
        let rest = line.trim_start().strip_prefix('#')?.trim_start().strip_prefix("include")?;
        let rest = rest.trim().strip_prefix('"')?;
        Some(rest.split('"').next()?.to_string())
    })
}

/// Every shader source directly under `dir`, by file name; an unreadable file (gone, not
/// UTF-8) is an error naming it.
fn read_sources(dir: &Path) -> Result<BTreeMap<String, String>, ShaderError> {
    let error = |file: &Path, e: std::io::Error| ShaderError {
        file: file.to_path_buf(),
        line: None,
        message: e.to_string(),
    };
    let mut sources = BTreeMap::new();
    for entry in std::fs::read_dir(dir).map_err(|e| error(dir, e))? {
        let path = entry.map_err(|e| error(dir, e))?.path();
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if ShaderLibrary::is_source_name(&name) && path.is_file() {
            sources.insert(name, std::fs::read_to_string(&path).map_err(|e| error(&path, e))?);
        }
    }
    Ok(sources)
}

/// Turns shaderc's log ("file:line: error: text", possibly in an included file) into a
/// [`ShaderError`] pointing at the first error.
fn locate_error(name: &str, log: &str) -> ShaderError {
    let first = log.lines().find(|l| l.contains(": error:")).unwrap_or(log);
    let located = first
        .split_once(": error:")
        .and_then(|(place, _)| place.rsplit_once(':'))
        .and_then(|(file, line)| line.trim().parse::<u32>().ok().map(|l| (file.to_string(), l)));
    match located {
        Some((file, line)) => {
            ShaderError { file: PathBuf::from(file), line: Some(line), message: log.trim().to_string() }
        }
        None => ShaderError { file: PathBuf::from(name), line: None, message: log.trim().to_string() },
    }
}

/// FNV-1a, 128-bit: stable across runs and Rust versions, unlike `DefaultHasher`.
struct Fnv128(u128);

impl Default for Fnv128 {
    fn default() -> Self {
        Fnv128(0x6c62272e07bb014262b821756295c58d)
    }
}

impl Fnv128 {
    fn write(&mut self, bytes: &[u8]) {
        const PRIME: u128 = 0x0000000001000000000000000000013B;
        for &b in bytes.iter().chain(&[0xff]) {
            self.0 ^= b as u128;
            self.0 = self.0.wrapping_mul(PRIME);
        }
    }
}

fn read_spirv(path: &Path) -> Option<Vec<u32>> {
    let bytes = std::fs::read(path).ok()?;
    if bytes.len() < 20 || bytes.len() % 4 != 0 {
        return None;
    }
    let words: Vec<u32> =
        bytes.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    // A truncated or foreign file must not reach the driver.
    (words[0] == 0x0723_0203).then_some(words)
}

/// Writes atomically (temporary file, then rename) so a crash never leaves half a module.
fn write_spirv(path: &Path, words: &[u32]) {
    let Some(dir) = path.parent() else { return };
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    let result = std::fs::create_dir_all(dir)
        .and_then(|_| std::fs::write(&tmp, &bytes))
        .and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = result {
        tracing::debug!("cannot cache SPIR-V in {}: {e}", path.display());
        let _ = std::fs::remove_file(&tmp);
    }
}

/// Where Coal caches compiled shaders and the pipeline cache: `COAL_CACHE_DIR`, else
/// `$XDG_CACHE_HOME/coal`, else `~/.cache/coal`. `COAL_CACHE_DIR=off` disables caching.
pub fn default_cache_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("COAL_CACHE_DIR") {
        return (dir != "off").then(|| PathBuf::from(dir));
    }
    std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .map(|d| d.join("coal"))
}

/// A compiled shader module.
pub struct ShaderModule {
    /// The Vulkan handle.
    pub raw: vk::ShaderModule,
    device: Arc<Device>,
}

impl Drop for ShaderModule {
    fn drop(&mut self) {
        // SAFETY: a module is only needed while pipelines are created from it; those calls
        // have returned by the time the module is dropped.
        unsafe { self.device.raw.destroy_shader_module(self.raw, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_in_main_file_names_file_and_line() {
        let err = locate_error("a.frag", "a.frag:7: error: 'x' : undeclared identifier\n1 error generated.");
        assert_eq!(err.file, PathBuf::from("a.frag"));
        assert_eq!(err.line, Some(7));
    }

    #[test]
    fn error_in_include_names_the_included_file() {
        let err = locate_error("a.frag", "inc.glsl:3: error: syntax error\n");
        assert_eq!(err.file, PathBuf::from("inc.glsl"));
        assert_eq!(err.line, Some(3));
    }

    #[test]
    fn cache_key_changes_with_what_the_shader_includes_and_nothing_else() {
        let lib = |inc: &str, other: &str| {
            ShaderLibrary::from_sources([
                ("a.frag".into(), "#include \"i.glsl\"\nx".into()),
                ("i.glsl".into(), format!("#include \"j.glsl\"\n{inc}")),
                ("j.glsl".into(), "2".into()),
                ("b.frag".into(), other.into()),
            ])
        };
        let key = |l: &ShaderLibrary| l.cache_key("a.frag", &[]);
        assert_ne!(key(&lib("1", "b")), key(&lib("2", "b")), "a direct include");
        assert_eq!(key(&lib("1", "b")), key(&lib("1", "c")), "a shader it does not include");
        assert_ne!(key(&lib("1", "b")), lib("1", "b").cache_key("a.frag", &[("K", "1")]));
        let reach: Vec<String> = lib("1", "b").reachable("a.frag").into_iter().collect();
        assert_eq!(reach, ["a.frag", "i.glsl", "j.glsl"], "includes of includes");
    }

    #[test]
    fn a_change_to_an_include_affects_only_the_variants_that_reach_it() {
        let lib = ShaderLibrary::from_sources([
            ("a.frag".into(), "#include \"i.glsl\"".into()),
            ("b.frag".into(), "void main() {}".into()),
            ("i.glsl".into(), "".into()),
        ]);
        for name in ["a.frag", "b.frag"] {
            // Uncompilable text: only the record of variants in use matters here.
            let _ = lib.compile(name, &[("K", "1")]);
        }
        let changed: BTreeSet<String> = ["i.glsl".to_string()].into();
        let affected = lib.affected_variants(&changed);
        assert_eq!(affected, [("a.frag".to_string(), vec![("K".to_string(), "1".to_string())])]);
    }
}
