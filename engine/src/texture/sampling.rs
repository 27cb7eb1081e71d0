//! How a material reads one of its textures: which UV set, through which texture transform
//! (glTF's `KHR_texture_transform`) and with which sampler state (glTF samplers).

/// Addressing outside [0, 1].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// Tiles.
    #[default]
    Repeat,
    /// Tiles, every other copy mirrored.
    MirroredRepeat,
    /// The edge texel continues.
    ClampToEdge,
}

/// Texel filtering.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Filter {
    /// The nearest texel (pixel art, lookup tables).
    Nearest,
    /// Bilinear.
    #[default]
    Linear,
}

/// A sampler as materials describe it; the backend makes one Vulkan sampler per distinct value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerState {
    /// Addressing along u and v.
    pub wrap: [Wrap; 2],
    /// Filter when a texel covers more than a pixel.
    pub mag: Filter,
    /// Filter when a pixel covers more than a texel.
    pub min: Filter,
    /// Filter between mip levels, or `None` to read only the first level.
    pub mipmaps: Option<Filter>,
}

impl Default for SamplerState {
    /// Repeating trilinear: what a texture without a sampler gets.
    fn default() -> Self {
        SamplerState {
            wrap: [Wrap::Repeat; 2],
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmaps: Some(Filter::Linear),
        }
    }
}

/// `KHR_texture_transform`: `uv' = translate(offset) * rotate(rotation) * scale(scale) * uv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Added after rotation and scale.
    pub offset: [f32; 2],
    /// Radians; positive turns the image clockwise as it lies in UV space (v down).
    pub rotation: f32,
    /// Applied first.
    pub scale: [f32; 2],
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform { offset: [0.0; 2], rotation: 0.0, scale: [1.0; 2] }
    }
}

impl UvTransform {
    /// The transform with every non-finite part replaced by the identity's, so a hostile file
    /// cannot put NaN into a texture coordinate.
    pub fn sanitized(self) -> UvTransform {
        let finite = |x: f32, or: f32| if x.is_finite() { x } else { or };
        UvTransform {
            offset: self.offset.map(|x| finite(x, 0.0)),
            rotation: finite(self.rotation, 0.0),
            scale: self.scale.map(|x| finite(x, 1.0)),
        }
    }

    /// The two rows of the 2x3 matrix the shaders apply: `uv' = (dot(row0.xy, uv) + row0.z,
    /// dot(row1.xy, uv) + row1.z)`.
    pub fn rows(&self) -> [[f32; 3]; 2] {
        let (s, c) = self.rotation.sin_cos();
        let [sx, sy] = self.scale;
        let [ox, oy] = self.offset;
        // Rows (c, s) and (-s, c): what the extension's sample GLSL means and Khronos's
        // TextureTransformTest checks (its red marker catches the opposite turn, which the
        // GLSL read as column-major gives).
        [[c * sx, s * sy, ox], [-s * sx, c * sy, oy]]
    }

    /// Applies the transform to one coordinate (the shaders' arithmetic, for tests and picking).
    pub fn apply(&self, uv: [f32; 2]) -> [f32; 2] {
        let [r0, r1] = self.rows();
        [r0[0] * uv[0] + r0[1] * uv[1] + r0[2], r1[0] * uv[0] + r1[1] * uv[1] + r1[2]]
    }
}

/// How one texture slot of a material is read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TextureSampling {
    /// 0 or 1: the vertex's `uv` or `uv1`.
    pub uv_set: u8,
    /// Applied to the coordinate before the lookup.
    pub transform: UvTransform,
    /// Filtering and addressing.
    pub sampler: SamplerState,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_map_as_the_extensions_translate_rotate_scale_product_says() {
        // Offset (0, 1), a quarter turn, scale 2, worked through the extension's three matrices
        // by hand: scale first, then the rotation, then the offset.
        let t = UvTransform { offset: [0.0, 1.0], rotation: std::f32::consts::FRAC_PI_2, scale: [2.0, 2.0] };
        let near = |a: [f32; 2], b: [f32; 2]| (a[0] - b[0]).abs() < 1e-5 && (a[1] - b[1]).abs() < 1e-5;
        // (1, 0) -> (2, 0) -> (0, -2) -> (0, -1).
        assert!(near(t.apply([1.0, 0.0]), [0.0, -1.0]), "{:?}", t.apply([1.0, 0.0]));
        // (0, 1) -> (0, 2) -> (2, 0) -> (2, 1).
        assert!(near(t.apply([0.0, 1.0]), [2.0, 1.0]), "{:?}", t.apply([0.0, 1.0]));
        assert_eq!(UvTransform::default().apply([0.25, 0.75]), [0.25, 0.75]);
    }

    #[test]
    fn non_finite_parts_become_the_identity() {
        let t = UvTransform { offset: [f32::NAN, 2.0], rotation: f32::INFINITY, scale: [f32::NAN, 3.0] }
            .sanitized();
        assert_eq!(t, UvTransform { offset: [0.0, 2.0], rotation: 0.0, scale: [1.0, 3.0] });
        assert!(t.rows().iter().flatten().all(|x| x.is_finite()));
    }
}
