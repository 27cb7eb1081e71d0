//! Coal's engine core: everything about a scene that does not touch the GPU.
//!
//! This crate owns asset loading (OBJ/MTL meshes and materials, textures with
//! mip chains), the mesh vertex layout the renderer uploads as is, bounding
//! boxes, and the camera with the clip-space conventions the renderer uses
//! directly (reversed-Z, infinite far plane, depth 0..1, clip y down).
//!
//! It must not depend on, name, or assume any graphics API: it produces plain
//! data (`Vec<Vertex>`, RGBA8 mips, matrices) for a backend crate to upload.
//! Loaders never panic on bad files; they return [`AssetError`] naming the
//! file (and line), or a result with warnings.
//!
//! ```
//! use coal_engine::{glam::Vec3, Camera, MeshData};
//!
//! let cube = MeshData::cuboid(Vec3::splat(0.5));
//! let camera = Camera::framing(&cube.aabb, 45f32.to_radians(), Vec3::NEG_Z);
//! let clip_from_world = camera.view_projection(16.0 / 9.0);
//! assert!(clip_from_world.is_finite());
//! ```

#![warn(missing_docs)]
#![warn(unsafe_op_in_unsafe_fn)]

mod asset_file;
mod asset_reload;
pub mod bench_stats;
pub mod camera;
pub mod display_list;
pub mod error;
pub mod frame;
pub mod frustum;
pub mod gltf;
pub mod graph;
pub mod light;
pub mod material;
pub mod math;
pub mod mesh;
pub mod numerics;
pub mod obj;
pub mod picking;
pub mod plan;
pub mod profile;
pub mod scene;
pub mod scene_file;
pub mod settings;
pub mod skybox;
pub mod texture;
pub mod ui;

pub use glam;

pub use crate::gltf::{load_gltf, load_gltf_bytes, GltfModel};
pub use asset_reload::Reloaded;
pub use camera::{Camera, FlyController, FlyInput, OrbitController};
pub use error::AssetError;
pub use material::{LightModel, Material};
pub use math::Aabb;
pub use mesh::{MeshData, Vertex};
pub use obj::{load_obj, load_obj_bytes, ObjModel};
pub use texture::{fallback_texture, load_texture, load_textures_parallel, ColorSpace, TextureData};
