//! Render settings: every quality knob of a frame, set from the command line (`--set KEY=VALUE`)
//! and, later, the editor.

use crate::light::ShadowFilter;

/// Forward shading of everything, or a G-buffer then a lighting pass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum RenderPath {
    /// One pass shades every draw with every light.
    #[default]
    Forward,
    /// G-buffer, then deferred lighting; transparent draws still go forward.
    Deferred,
}

/// How HDR colour is mapped to the display.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Tonemapper {
    /// Narkowicz's fit of the ACES filmic curve.
    #[default]
    Aces,
    /// Troy Sobotka's AgX (polynomial fit).
    Agx,
    /// x / (1 + x).
    Reinhard,
    /// Clamp.
    None,
}

/// When a frame has a sky pass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SkyMode {
    /// When the scene has a skybox.
    #[default]
    Auto,
    /// Always: the skybox, or a procedural sky from the environment's colours and the sun.
    On,
    /// Never.
    Off,
}

/// What the lit passes show instead of shading, to look inside the renderer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DebugView {
    /// The shaded image.
    #[default]
    None,
    /// How many lights each pixel loops over, as a heat map (its cluster's, when clustered).
    Clusters,
}

/// Every quality knob of a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Forward or deferred.
    pub path: RenderPath,
    /// Shadow maps at all (each light still chooses whether it casts).
    pub shadows: bool,
    /// Overrides every light's shadow-map size when set.
    pub shadow_size: Option<u32>,
    /// Overrides every light's shadow filter when set.
    pub shadow_filter: Option<ShadowFilter>,
    /// The side in texels of the shadow atlas every spot and point light's shadow is a region
    /// of (a power of two): the budget those shadows share.
    pub shadow_atlas_size: u32,
    /// Keep the shadow maps from frame to frame and render again only the faces whose view or
    /// casters changed (on by default). Off: the maps are transient, their memory shared with
    /// later passes, and every face is rendered every frame.
    pub shadow_cache: bool,
    /// How far from the camera directional shadows reach, in metres: the sun's map covers what
    /// the camera sees up to here (or the whole scene, when that is smaller).
    pub shadow_distance: f32,
    /// Bloom on or off.
    pub bloom: bool,
    /// Luminance above which pixels bloom.
    pub bloom_threshold: f32,
    /// Strength of the bloom added back.
    pub bloom_intensity: f32,
    /// Levels of the down/up chain.
    pub bloom_levels: u32,
    /// Exposure multiplier before tonemapping.
    pub exposure: f32,
    /// The tonemapping curve.
    pub tonemapper: Tonemapper,
    /// Standard deviation in pixels of a separable Gaussian blur of the HDR image; 0 is off.
    pub blur: f32,
    /// Convert the image to grey (Rec. 709 luminance).
    pub grayscale: bool,
    /// The editor's ground grid on the y = 0 plane, fading with distance. A view option, never
    /// kept with a scene.
    pub grid: bool,
    /// The sky pass: the scene's skybox when it has one (`Auto`, the default), also a
    /// procedural sky when it has none (`On`), or never (`Off`).
    pub sky: SkyMode,
    /// Shade every material with this light model instead of its own (quality comparisons).
    pub light_model: Option<crate::material::LightModel>,
    /// Multiple-scattering energy compensation of the GGX lobe, from the DFG lookup table.
    pub energy_compensation: bool,
    /// Keep the passes culling would drop as having no visible effect (shadow maps that see no
    /// caster, zero-strength bloom, the sky): what `coal bench frame` compares culling against.
    pub force_passes: bool,
    /// Draws that share mesh, material and winding in a pass are one instanced draw (on by
    /// default); off records one draw call per draw, for comparing the two.
    pub instancing: bool,
    /// The froxel grid lights are culled into (tiles across, tiles down, depth slices), or
    /// `None` to shade every light at every pixel (the reference the grid is measured against).
    pub light_clusters: Option<[u32; 3]>,
    /// A debug view in place of shading. A view option, never kept with a scene.
    pub debug: DebugView,
    /// Count each colour image's NaN and infinite texels on the device after its last writer
    /// (`coal render --check-finite`). Not a setting files or `--set` change: a diagnostic.
    pub check_finite: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            path: RenderPath::Forward,
            shadows: true,
            shadow_size: None,
            shadow_filter: None,
            shadow_atlas_size: crate::plan::atlas::DEFAULT_SHADOW_ATLAS,
            shadow_cache: true,
            shadow_distance: 100.0,
            bloom: true,
            bloom_threshold: 1.0,
            bloom_intensity: 0.05,
            bloom_levels: 5,
            exposure: 1.0,
            tonemapper: Tonemapper::Aces,
            blur: 0.0,
            grayscale: false,
            grid: false,
            sky: SkyMode::Auto,
            light_model: None,
            energy_compensation: true,
            force_passes: false,
            instancing: true,
            light_clusters: Some(DEFAULT_LIGHT_CLUSTERS),
            debug: DebugView::None,
            check_finite: false,
        }
    }
}

/// The default froxel grid: 32x18 tiles (square at 16:9, 40 pixels at 720p) and 48
/// exponential depth slices. Finer than 16x9x24: on lavapipe at 720p with 1,024 lights the
/// pixels' shorter lists save far more than the culling pass costs (`coal bench frame --set
/// light_clusters=...`; `coal bench quality` shows each grid's time).
pub const DEFAULT_LIGHT_CLUSTERS: [u32; 3] = [32, 18, 48];

/// The most tiles a grid has along x or y, and the most depth slices (the culling pass gives
/// each slice of a tile one invocation of a 64-wide workgroup).
pub const MAX_CLUSTER_DIM: u32 = 64;

/// Parses `WxHxD` (each 1..=[`MAX_CLUSTER_DIM`]) or `off`.
fn parse_clusters(v: &str) -> Option<Option<[u32; 3]>> {
    if v == "off" {
        return Some(None);
    }
    let dims: Vec<u32> = v.split('x').map(|n| n.parse::<u32>().ok()).collect::<Option<_>>()?;
    let dims: [u32; 3] = dims.try_into().ok()?;
    dims.iter().all(|n| (1..=MAX_CLUSTER_DIM).contains(n)).then_some(Some(dims))
}

/// A `--set` that could not be applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--set {assignment}: {message}")]
pub struct SettingError {
    /// The `KEY=VALUE` as given.
    pub assignment: String,
    /// What is wrong with it.
    pub message: String,
}

/// The keys `--set` accepts, with their values, for error messages and `--help`.
pub const SETTING_KEYS: &str = "path=forward|deferred, shadows=on|off, shadow_size=N, \
    shadow_filter=off|hw2x2|pcf3x3|pcf5x5|poisson16|pcss, shadow_atlas_size=N, shadow_cache=on|off, shadow_distance=X, bloom=on|off, bloom_threshold=X, \
    bloom_intensity=X, bloom_levels=N, exposure=X, tonemapper=aces|agx|reinhard|none, blur=SIGMA, \
    grayscale=on|off, grid=on|off, sky=auto|on|off, light_model=material|pbr|blinn_phong, energy_compensation=on|off, force_passes=on|off, \
    instancing=on|off, light_clusters=WxHxD|off, debug=none|clusters";

fn parse_bool(v: &str) -> Option<bool> {
    match v {
        "on" | "true" | "1" | "yes" => Some(true),
        "off" | "false" | "0" | "no" => Some(false),
        _ => None,
    }
}

impl RenderSettings {
    /// Applies one `KEY=VALUE`.
    pub fn set(&mut self, assignment: &str) -> Result<(), SettingError> {
        let fail = |message: String| SettingError { assignment: assignment.to_string(), message };
        let (key, value) = assignment
            .split_once('=')
            .map(|(k, v)| (k.trim(), v.trim()))
            .ok_or_else(|| fail(format!("expected KEY=VALUE; keys: {SETTING_KEYS}")))?;
        let bad = || fail(format!("'{value}' is not a valid value for {key}; keys: {SETTING_KEYS}"));
        let positive = |v: &str| v.parse::<f32>().ok().filter(|x| x.is_finite() && *x >= 0.0);
        match key {
            "path" => {
                self.path = match value {
                    "forward" => RenderPath::Forward,
                    "deferred" => RenderPath::Deferred,
                    _ => return Err(bad()),
                }
            }
            "shadows" => self.shadows = parse_bool(value).ok_or_else(bad)?,
            "shadow_size" => {
                let n = value.parse::<u32>().ok().filter(|n| (16..=16384).contains(n)).ok_or_else(bad)?;
                self.shadow_size = Some(n);
            }
            "shadow_filter" => self.shadow_filter = Some(ShadowFilter::from_name(value).ok_or_else(bad)?),
            "shadow_atlas_size" => {
                let n = value.parse::<u32>().ok();
                self.shadow_atlas_size =
                    n.filter(|n| n.is_power_of_two() && (256..=16384).contains(n)).ok_or_else(bad)?;
            }
            "shadow_cache" => self.shadow_cache = parse_bool(value).ok_or_else(bad)?,
            "shadow_distance" => {
                self.shadow_distance = positive(value).filter(|d| *d > 0.0).ok_or_else(bad)?
            }
            "bloom" => self.bloom = parse_bool(value).ok_or_else(bad)?,
            "bloom_threshold" => self.bloom_threshold = positive(value).ok_or_else(bad)?,
            "bloom_intensity" => self.bloom_intensity = positive(value).ok_or_else(bad)?,
            "bloom_levels" => {
                self.bloom_levels = value.parse::<u32>().ok().filter(|n| *n <= 12).ok_or_else(bad)?
            }
            "exposure" => self.exposure = positive(value).ok_or_else(bad)?,
            "blur" => self.blur = positive(value).filter(|b| *b <= 64.0).ok_or_else(bad)?,
            "grayscale" => self.grayscale = parse_bool(value).ok_or_else(bad)?,
            "grid" => self.grid = parse_bool(value).ok_or_else(bad)?,
            "sky" => {
                self.sky = match value {
                    "auto" => SkyMode::Auto,
                    _ => match parse_bool(value).ok_or_else(bad)? {
                        true => SkyMode::On,
                        false => SkyMode::Off,
                    },
                }
            }
            "light_model" => {
                self.light_model = match value {
                    "material" => None,
                    "pbr" => Some(crate::material::LightModel::Pbr),
                    "blinn_phong" => Some(crate::material::LightModel::BlinnPhong),
                    _ => return Err(bad()),
                }
            }
            "energy_compensation" => self.energy_compensation = parse_bool(value).ok_or_else(bad)?,
            "force_passes" => self.force_passes = parse_bool(value).ok_or_else(bad)?,
            "instancing" => self.instancing = parse_bool(value).ok_or_else(bad)?,
            "light_clusters" => self.light_clusters = parse_clusters(value).ok_or_else(bad)?,
            "debug" => {
                self.debug = match value {
                    "none" => DebugView::None,
                    "clusters" => DebugView::Clusters,
                    _ => return Err(bad()),
                }
            }
            "tonemapper" => {
                self.tonemapper = match value {
                    "aces" => Tonemapper::Aces,
                    "agx" => Tonemapper::Agx,
                    "reinhard" => Tonemapper::Reinhard,
                    "none" => Tonemapper::None,
                    _ => return Err(bad()),
                }
            }
            _ => return Err(fail(format!("unknown key '{key}'; keys: {SETTING_KEYS}"))),
        }
        Ok(())
    }

    /// Every setting as a `--set` key and value, in the order of [`SETTING_KEYS`]: what
    /// [`RenderSettings::set`] reads back to the same settings.
    pub fn assignments(&self) -> Vec<(String, String)> {
        let on = |b: bool| if b { "on" } else { "off" }.to_string();
        let mut out = vec![
            (
                "path",
                match self.path {
                    RenderPath::Forward => "forward".into(),
                    RenderPath::Deferred => "deferred".into(),
                },
            ),
            ("shadows", on(self.shadows)),
        ];
        if let Some(n) = self.shadow_size {
            out.push(("shadow_size", n.to_string()));
        }
        if let Some(f) = self.shadow_filter {
            out.push(("shadow_filter", f.name().to_string()));
        }
        out.extend([
            ("shadow_atlas_size", self.shadow_atlas_size.to_string()),
            ("shadow_cache", on(self.shadow_cache)),
            ("shadow_distance", self.shadow_distance.to_string()),
            ("bloom", on(self.bloom)),
            ("bloom_threshold", self.bloom_threshold.to_string()),
            ("bloom_intensity", self.bloom_intensity.to_string()),
            ("bloom_levels", self.bloom_levels.to_string()),
            ("exposure", self.exposure.to_string()),
            (
                "tonemapper",
                match self.tonemapper {
                    Tonemapper::Aces => "aces".into(),
                    Tonemapper::Agx => "agx".into(),
                    Tonemapper::Reinhard => "reinhard".into(),
                    Tonemapper::None => "none".into(),
                },
            ),
            ("blur", self.blur.to_string()),
            ("grayscale", on(self.grayscale)),
            ("grid", on(self.grid)),
            (
                "sky",
                match self.sky {
                    SkyMode::Auto => "auto".into(),
                    SkyMode::On => "on".into(),
                    SkyMode::Off => "off".into(),
                },
            ),
            (
                "light_model",
                match self.light_model {
                    None => "material".into(),
                    Some(crate::material::LightModel::Pbr) => "pbr".into(),
                    Some(crate::material::LightModel::BlinnPhong) => "blinn_phong".into(),
                },
            ),
            ("energy_compensation", on(self.energy_compensation)),
            ("force_passes", on(self.force_passes)),
            ("instancing", on(self.instancing)),
            ("light_clusters", self.light_clusters.map_or("off".into(), |[x, y, z]| format!("{x}x{y}x{z}"))),
            (
                "debug",
                match self.debug {
                    DebugView::None => "none".into(),
                    DebugView::Clusters => "clusters".into(),
                },
            ),
        ]);
        out.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
    }

    /// Settings from a list of `KEY=VALUE`, applied in order over the defaults.
    pub fn from_assignments<S: AsRef<str>>(assignments: &[S]) -> Result<RenderSettings, SettingError> {
        let mut settings = RenderSettings::default();
        for a in assignments {
            settings.set(a.as_ref())?;
        }
        Ok(settings)
    }

    /// Whether a frame of a scene with (or without) a skybox has a sky pass.
    pub fn sky_pass(&self, scene_has_skybox: bool) -> bool {
        match self.sky {
            SkyMode::Auto => scene_has_skybox || self.force_passes,
            SkyMode::On => true,
            SkyMode::Off => false,
        }
    }

    /// Whether bloom has any visible effect: on, with levels and strength.
    pub fn bloom_active(&self) -> bool {
        self.bloom && self.bloom_levels > 0 && self.bloom_intensity > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assignments_apply_in_order() {
        let s = RenderSettings::from_assignments(&["shadows=off", "path=deferred", "bloom=off", "bloom=on"])
            .unwrap();
        assert!(!s.shadows && s.bloom);
        assert_eq!(s.path, RenderPath::Deferred);
        let s = RenderSettings::from_assignments(&["light_model=blinn_phong", "energy_compensation=off"])
            .unwrap();
        assert_eq!(s.light_model, Some(crate::material::LightModel::BlinnPhong));
        assert!(!s.energy_compensation && !s.force_passes);
        assert!(RenderSettings::from_assignments(&["light_model=phong"]).is_err());
        assert!(RenderSettings::default().shadow_cache);
        let s = RenderSettings::from_assignments(&["shadow_cache=off"]).unwrap();
        assert!(!s.shadow_cache);
        assert!(s.assignments().contains(&("shadow_cache".to_owned(), "off".to_owned())));
    }

    #[test]
    fn unknown_key_and_bad_value_name_the_assignment() {
        let e = RenderSettings::from_assignments(&["shadow=off"]).unwrap_err();
        assert!(e.to_string().contains("shadow=off") && e.to_string().contains("unknown key"));
        let e = RenderSettings::from_assignments(&["exposure=-1"]).unwrap_err();
        assert!(e.to_string().contains("exposure=-1"));
        assert!(RenderSettings::from_assignments(&["exposure=NaN"]).is_err());
        assert!(RenderSettings::from_assignments(&["novalue"]).is_err());
    }

    #[test]
    fn zero_strength_bloom_is_not_active() {
        let s = RenderSettings::from_assignments(&["bloom_intensity=0"]).unwrap();
        assert!(!s.bloom_active());
        let s = RenderSettings::from_assignments(&["bloom_levels=0"]).unwrap();
        assert!(!s.bloom_active());
        assert!(RenderSettings::default().bloom_active());
    }

    #[test]
    fn light_clusters_parse_and_round_trip() {
        let s = RenderSettings::from_assignments(&["light_clusters=8x4x16"]).unwrap();
        assert_eq!(s.light_clusters, Some([8, 4, 16]));
        let off = RenderSettings::from_assignments(&["light_clusters=off"]).unwrap();
        assert_eq!(off.light_clusters, None);
        for bad in ["0x9x24", "16x9", "16x9x65", "16x9x24x1", "axbxc", "16x-9x24"] {
            assert!(RenderSettings::from_assignments(&[format!("light_clusters={bad}")]).is_err(), "{bad}");
        }
        let atlas = RenderSettings::from_assignments(&["shadow_atlas_size=2048"]).unwrap();
        assert_eq!(atlas.shadow_atlas_size, 2048);
        for bad in ["3000", "128", "32768", "-1"] {
            assert!(
                RenderSettings::from_assignments(&[format!("shadow_atlas_size={bad}")]).is_err(),
                "{bad}"
            );
        }
        let debug = RenderSettings::from_assignments(&["debug=clusters"]).unwrap();
        assert_eq!(debug.debug, DebugView::Clusters);
        assert!(RenderSettings::from_assignments(&["debug=heat"]).is_err());
        for settings in [s, off, debug, atlas, RenderSettings::default()] {
            let back: Vec<String> = settings.assignments().iter().map(|(k, v)| format!("{k}={v}")).collect();
            assert_eq!(RenderSettings::from_assignments(&back).unwrap(), settings);
        }
    }
}
