//! What a light is, apart from where it sits: its kind and its shadow-map settings. Both the
//! scene's [`Light`](crate::scene::Light) component and the frame's
//! [`FrameLight`](crate::frame::FrameLight) carry them, so they live below both.

/// The kind of a light.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LightKind {
    /// Parallel rays along the entity's -Z axis (the sun).
    #[default]
    Directional,
    /// From the entity's position in every direction.
    Point,
    /// From the entity's position along its -Z axis, within a cone.
    Spot,
}

/// How a shadow map is filtered.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShadowFilter {
    /// One sample, hard edges.
    Off,
    /// One hardware 2x2 compare.
    Hardware2x2,
    /// 3x3 percentage-closer filtering.
    #[default]
    Pcf3x3,
    /// 5x5 PCF with bilinear-compare taps.
    Pcf5x5,
    /// 16 Poisson-disk taps.
    Poisson16,
    /// Percentage-closer soft shadows.
    Pcss,
}

impl ShadowFilter {
    /// Every filter, cheapest first.
    pub const ALL: [ShadowFilter; 6] = [
        ShadowFilter::Off,
        ShadowFilter::Hardware2x2,
        ShadowFilter::Pcf3x3,
        ShadowFilter::Pcf5x5,
        ShadowFilter::Poisson16,
        ShadowFilter::Pcss,
    ];

    /// Its name in `--set shadow_filter=`, Lua scripts and the editor.
    pub fn name(self) -> &'static str {
        match self {
            ShadowFilter::Off => "off",
            ShadowFilter::Hardware2x2 => "hw2x2",
            ShadowFilter::Pcf3x3 => "pcf3x3",
            ShadowFilter::Pcf5x5 => "pcf5x5",
            ShadowFilter::Poisson16 => "poisson16",
            ShadowFilter::Pcss => "pcss",
        }
    }

    /// The filter called `name` (see [`ShadowFilter::name`]).
    pub fn from_name(name: &str) -> Option<ShadowFilter> {
        ShadowFilter::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// A light's shadow-map settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    /// Shadow-map width and height in texels.
    pub resolution: u32,
    /// Constant depth bias (in depth-buffer units).
    pub constant_bias: f32,
    /// Slope-scaled depth bias factor.
    pub slope_bias: f32,
    /// Offset along the normal, in shadow-map texels, growing as the light grazes the surface.
    pub normal_offset: f32,
    /// Filter.
    pub filter: ShadowFilter,
    /// Render only back faces into the map (front faces culled): closed casters then need
    /// less bias, but open or single-sided ones (a ground plane) stop casting.
    pub cull_front_faces: bool,
    /// Size of the emitter for PCSS's soft edges: the diameter in metres of a point or spot
    /// light, the angular diameter in degrees of a directional one.
    pub source_size: f32,
}

impl Default for ShadowSettings {
    fn default() -> Self {
        ShadowSettings {
            resolution: 2048,
            constant_bias: 1.0,
            slope_bias: 1.5,
            normal_offset: 1.0,
            filter: ShadowFilter::Pcf3x3,
            cull_front_faces: false,
            source_size: 0.2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ShadowFilter;

    #[test]
    fn every_shadow_filter_name_parses_back_to_it_and_others_do_not() {
        for f in ShadowFilter::ALL {
            assert_eq!(ShadowFilter::from_name(f.name()), Some(f));
        }
        assert_eq!(ShadowFilter::from_name("PCSS"), None, "names are lowercase");
        assert_eq!(ShadowFilter::from_name("pcf"), None);
    }
}
