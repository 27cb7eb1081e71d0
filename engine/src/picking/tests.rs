use super::triangle::ShearedRay;
use super::*;
use crate::frame::{DrawItem, FrameScene, MaterialId, MeshId, SceneAssets};
use crate::math::Aabb;
use crate::mesh::{MeshData, Vertex};
use crate::Camera;
use glam::{Mat4, Quat, Vec3};

fn unit_box() -> Aabb {
    Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0))
}

fn ray(origin: Vec3, direction: Vec3) -> Ray {
    Ray::new(origin, direction).expect("a finite ray")
}

/// A small deterministic generator so failures reproduce.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    fn vec(&mut self, scale: f32) -> Vec3 {
        Vec3::new(self.next() - 0.5, self.next() - 0.5, self.next() - 0.5) * 2.0 * scale
    }
}

// --- rays -------------------------------------------------------------------------------------

#[test]
fn non_finite_or_zero_direction_gives_no_ray() {
    assert!(Ray::new(Vec3::ZERO, Vec3::ZERO).is_none());
    assert!(Ray::new(Vec3::NAN, Vec3::X).is_none());
    assert!(Ray::new(Vec3::ZERO, Vec3::new(f32::INFINITY, 0.0, 0.0)).is_none());
}

#[test]
fn negative_zero_direction_component_sets_the_sign_bit() {
    assert_eq!(ray(Vec3::ZERO, Vec3::new(0.0, -0.0, 1.0)).sign(), [0, 1, 0]);
    assert_eq!(ray(Vec3::ZERO, Vec3::new(0.0, -0.0, 1.0)).inv_direction().y, f32::NEG_INFINITY);
}

#[test]
fn zero_size_viewport_gives_no_ray_and_so_no_hit() {
    let cam = Camera::default();
    let (view, projection) = (cam.view(), cam.projection(1.0));
    for (w, h) in [(0.0, 600.0), (800.0, 0.0), (0.0, 0.0), (-1.0, 600.0), (f32::NAN, 600.0)] {
        assert!(Ray::from_screen(400.0, 300.0, w, h, &view, &projection).is_none(), "{w}x{h}");
    }
    assert!(Ray::from_screen(f32::NAN, 300.0, 800.0, 600.0, &view, &projection).is_none());
    assert!(Ray::from_screen(1.0, 1.0, 800.0, 600.0, &Mat4::ZERO, &projection).is_none());
    assert!(Ray::from_screen(1.0, 1.0, 800.0, 600.0, &view, &Mat4::from_scale(Vec3::NAN)).is_none());
}

#[test]
fn screen_ray_starts_on_the_near_plane_and_projects_back_onto_its_pixel() {
    let cam = Camera { eye: Vec3::new(3.0, 2.0, 6.0), target: Vec3::new(0.0, 0.5, 0.0), ..Camera::default() };
    let (w, h) = (800.0, 600.0);
    let (view, projection) = (cam.view(), cam.projection(w / h));
    let clip_from_world = projection * view;
    for (x, y) in [(400.0, 300.0), (0.5, 0.5), (799.5, 10.0), (123.0, 599.0)] {
        let r = Ray::from_screen(x, y, w, h, &view, &projection).expect("a ray");
        assert!(r.direction().is_normalized());
        let near = clip_from_world.project_point3(r.origin());
        assert!((near.z - 1.0).abs() < 1e-4, "origin depth {}", near.z);
        for t in [1.0, 10.0, 1e3] {
            let p = clip_from_world.project_point3(r.at(t));
            let pixel = ((p.x + 1.0) * 0.5 * w, (p.y + 1.0) * 0.5 * h);
            assert!((pixel.0 - x).abs() < 0.05 && (pixel.1 - y).abs() < 0.05, "{pixel:?} vs {x},{y}");
        }
    }
    // Framebuffer y grows downwards, so the top row looks up.
    let top = Ray::from_screen(400.0, 0.0, w, h, &Camera::default().view(), &projection).unwrap();
    assert!(top.direction().y > 0.0);
}

// --- slab test --------------------------------------------------------------------------------

#[test]
fn direction_component_of_plus_and_minus_zero_hits_and_misses_alike() {
    for zero in [0.0, -0.0] {
        let inside = ray(Vec3::new(0.5, 0.0, -5.0), Vec3::new(zero, 0.0, 1.0));
        let (t0, t1) = ray_aabb(&inside, &unit_box(), f32::INFINITY).expect("straddling ray hits");
        assert!((t0 - 4.0).abs() < 1e-5 && (t1 - 6.0).abs() < 1e-4, "{t0} {t1}");
        let outside = ray(Vec3::new(1.5, 0.0, -5.0), Vec3::new(zero, -zero, 1.0));
        assert_eq!(ray_aabb(&outside, &unit_box(), f32::INFINITY), None);
    }
}

#[test]
fn ray_parallel_to_slab_with_origin_on_its_plane_misses() {
    for zero in [0.0, -0.0] {
        for x in [-1.0, 1.0] {
            let on_plane = ray(Vec3::new(x, 0.0, -5.0), Vec3::new(zero, 0.0, 1.0));
            assert_eq!(ray_aabb(&on_plane, &unit_box(), f32::INFINITY), None, "x {x}, zero {zero}");
            // Even with the origin inside the box's other slabs and in front of it.
            let inside = ray(Vec3::new(x, 0.0, 0.0), Vec3::new(zero, 1.0, 0.0));
            assert_eq!(ray_aabb(&inside, &unit_box(), f32::INFINITY), None);
        }
    }
}

#[test]
fn zero_thickness_aabb_is_hit_obliquely() {
    let flat = Aabb::new(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0));
    let r = ray(Vec3::new(-2.0, 2.0, 0.5), Vec3::new(1.0, -1.0, 0.0));
    let (t0, t1) = ray_aabb(&r, &flat, f32::INFINITY).expect("oblique ray hits a flat box");
    let expected = 2.0 * 2f32.sqrt();
    assert!((t0 - expected).abs() < 1e-5 && t1 >= t0 && (t1 - expected).abs() < 1e-5, "{t0} {t1}");
}

#[test]
fn ray_exactly_through_an_edge_of_a_box_hits() {
    // Touches only the edge x = y = 1: before it x > 1, after it y > 1.
    let r = ray(Vec3::new(3.0, -1.0, 0.0), Vec3::new(-1.0, 1.0, 0.0));
    let (t0, t1) = ray_aabb(&r, &unit_box(), f32::INFINITY).expect("edge hit");
    assert!((t0 - 2.0 * 2f32.sqrt()).abs() < 1e-5 && t1 >= t0);
    let beside = ray(Vec3::new(3.0, -0.999, 0.0), Vec3::new(-1.0, 1.0, 0.0));
    assert!(ray_aabb(&beside, &unit_box(), f32::INFINITY).is_none());
}

#[test]
fn ray_exactly_through_a_corner_of_a_box_hits() {
    let r = ray(Vec3::new(3.0, -1.0, -1.0), Vec3::new(-1.0, 1.0, 1.0));
    let (t0, t1) = ray_aabb(&r, &unit_box(), f32::INFINITY).expect("corner hit");
    assert!((t0 - 2.0 * 3f32.sqrt()).abs() < 1e-5 && t1 >= t0);
    let beside = ray(Vec3::new(3.0, -1.0, -0.999), Vec3::new(-1.0, 1.0, 1.0));
    assert!(ray_aabb(&beside, &unit_box(), f32::INFINITY).is_none());
}

/// The slab test without Ize's exit padding, to show the padding matters.
fn unpadded_hit(r: &Ray, aabb: &Aabb) -> bool {
    let (lo, hi) = ((aabb.min - r.origin()) * r.inv_direction(), (aabb.max - r.origin()) * r.inv_direction());
    let (near, far) = (lo.min(hi), lo.max(hi));
    near.max_element().max(0.0) <= far.min_element()
}

#[test]
fn box_far_away_grazed_at_a_vertex_hits_thanks_to_the_padding() {
    let mut rng = Lcg(7);
    let mut unpadded_misses = 0;
    for _ in 0..2000 {
        let min = Vec3::splat(1e4) + rng.vec(100.0);
        let aabb = Aabb::new(min, min + Vec3::splat(0.5) + rng.vec(0.25).abs());
        // Approach the max corner along (-1, 1, 1)-like directions: x is still outside before
        // the corner, y and z are outside after it, so the ray touches nothing but the corner.
        let toward = Vec3::new(-1.0, 1.0, 1.0) + rng.vec(0.2).abs() * Vec3::new(-1.0, 1.0, 1.0);
        let r = ray(aabb.max - toward * 1e4, toward);
        assert!(ray_aabb(&r, &aabb, f32::INFINITY).is_some(), "{r:?} missed {aabb:?}");
        unpadded_misses += !unpadded_hit(&r, &aabb) as usize;
    }
    assert!(unpadded_misses > 0, "this test needs cases where rounding loses the corner");
}

#[test]
fn empty_or_nan_box_and_nan_or_negative_range_never_hit() {
    let r = ray(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
    assert_eq!(ray_aabb(&r, &Aabb::EMPTY, f32::INFINITY), None);
    assert_eq!(ray_aabb(&r, &Aabb { min: Vec3::NAN, max: Vec3::ONE }, f32::INFINITY), None);
    assert_eq!(ray_aabb(&r, &unit_box(), f32::NAN), None);
    assert_eq!(ray_aabb(&r, &unit_box(), -1.0), None);
    assert_eq!(ray_aabb(&r, &unit_box(), 3.0), None);
    assert_eq!(ray_aabb(&r, &unit_box(), 4.5), Some((4.0, 4.5)));
}

#[test]
fn exit_padding_is_two_gamma_three_per_ize() {
    let eps = f32::EPSILON * 0.5;
    assert_eq!(gamma(3), 3.0 * eps / (1.0 - 3.0 * eps));
    assert!(gamma(3) > 0.0 && gamma(3) < 1e-6);
}

// --- triangles and BVH ------------------------------------------------------------------------

fn mesh_from_positions(positions: &[Vec3], indices: Vec<u32>) -> MeshData {
    let vertices = positions
        .iter()
        .map(|p| Vertex {
            position: p.to_array(),
            normal: [0.0, 1.0, 0.0],
            uv: [0.0; 2],
            tangent: [1.0, 0.0, 0.0, 1.0],
            ..Vertex::default()
        })
        .collect();
    MeshData::new("test", vertices, indices, None)
}

#[test]
fn triangle_hit_reports_distance_and_barycentrics_of_the_hit_point() {
    let tri = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 2.0, 0.0)];
    let r = ray(Vec3::new(0.5, 0.25, 3.0), Vec3::NEG_Z);
    let (t, b) = ShearedRay::new(&r).intersect(tri, f32::INFINITY).expect("hit");
    assert!((t - 3.0).abs() < 1e-6);
    assert!((b.x + b.y + b.z - 1.0).abs() < 1e-6);
    let point = tri[0] * b.x + tri[1] * b.y + tri[2] * b.z;
    assert!(point.abs_diff_eq(r.at(t), 1e-6), "{point} vs {}", r.at(t));
    // Back faces hit too, and t_max cuts it off.
    let back = ray(Vec3::new(0.5, 0.25, -3.0), Vec3::Z);
    assert!(ShearedRay::new(&back).intersect(tri, f32::INFINITY).is_some());
    assert!(ShearedRay::new(&r).intersect(tri, 2.9).is_none());
}

#[test]
fn degenerate_triangles_never_hit_and_never_give_nan() {
    let collinear = [Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
    let repeated = [Vec3::ZERO, Vec3::Y, Vec3::Y];
    let point = [Vec3::ONE; 3];
    let mut rng = Lcg(3);
    for _ in 0..500 {
        let r = ray(rng.vec(3.0), rng.vec(1.0));
        let sheared = ShearedRay::new(&r);
        for tri in [collinear, repeated, point] {
            assert_eq!(sheared.intersect(tri, f32::INFINITY), None);
        }
    }
    // Straight through the segment the collinear triangle collapses to.
    let through = ray(Vec3::new(1.0, 0.0, 1.0), Vec3::NEG_Z);
    assert_eq!(ShearedRay::new(&through).intersect(collinear, f32::INFINITY), None);
    let mesh =
        mesh_from_positions(&[Vec3::ZERO, Vec3::X, Vec3::X * 2.0, Vec3::Y], vec![0, 1, 2, 3, 3, 3, 0, 1, 1]);
    let bvh = MeshBvh::build(&mesh);
    assert_eq!(bvh.triangle_count(), 0);
    assert_eq!(bvh.intersect(&mesh, &through, f32::INFINITY), None);
}

#[test]
fn ray_through_a_shared_edge_or_vertex_never_slips_between_triangles() {
    // A fan of triangles around the origin: every ray through the centre vertex or along a
    // shared spoke must hit at least one of them.
    let n = 7;
    let mut positions = vec![Vec3::ZERO];
    positions.extend((0..n).map(|i| {
        let a = i as f32 / n as f32 * std::f32::consts::TAU;
        Vec3::new(a.cos(), 0.3 * a.sin(), a.sin())
    }));
    let indices = (0..n).flat_map(|i| [0, 1 + i, 1 + (i + 1) % n]).collect();
    let mesh = mesh_from_positions(&positions, indices);
    let bvh = MeshBvh::build(&mesh);
    let mut rng = Lcg(11);
    for i in 0..n as usize {
        for _ in 0..50 {
            // A point on spoke i (the edge shared by two triangles), or the centre itself.
            let s = if rng.next() < 0.2 { 0.0 } else { rng.next() };
            let target = positions[1 + i] * s;
            let origin = target + Vec3::new(rng.next() - 0.5, 2.0, rng.next() - 0.5);
            let r = ray(origin, target - origin);
            assert!(bvh.intersect(&mesh, &r, f32::INFINITY).is_some(), "slipped through at {target}");
        }
    }
}

#[test]
fn bvh_finds_the_same_nearest_triangle_as_testing_every_triangle() {
    let mut mesh = MeshData::uv_sphere(1.0, 48, 24);
    // Scatter more triangles so the hierarchy has real depth.
    let mut rng = Lcg(5);
    for _ in 0..300 {
        let base = mesh.vertices.len() as u32;
        let c = rng.vec(2.0);
        let verts = [c + rng.vec(0.2), c + rng.vec(0.2), c + rng.vec(0.2)];
        mesh.vertices.extend(mesh_from_positions(&verts, vec![]).vertices);
        mesh.indices.extend([base, base + 1, base + 2]);
    }
    mesh.recompute_aabb();
    let bvh = MeshBvh::build(&mesh);
    for _ in 0..500 {
        let r = ray(rng.vec(4.0), rng.vec(1.0));
        let sheared = ShearedRay::new(&r);
        let brute = (0..mesh.triangle_count())
            .filter_map(|tri| {
                let i = &mesh.indices[3 * tri..3 * tri + 3];
                let p = |k: usize| Vec3::from(mesh.vertices[i[k] as usize].position);
                sheared.intersect([p(0), p(1), p(2)], f32::INFINITY).map(|(t, _)| t)
            })
            .min_by(f32::total_cmp);
        let fast = bvh.intersect(&mesh, &r, f32::INFINITY).map(|h| h.t);
        assert_eq!(fast, brute, "{r:?}");
    }
}

#[test]
fn bvh_of_coincident_triangles_builds_and_hits() {
    let tri = [Vec3::ZERO, Vec3::X, Vec3::Z];
    let positions: Vec<Vec3> = (0..300).flat_map(|_| tri).collect();
    let mesh = mesh_from_positions(&positions, (0..900).collect());
    let bvh = MeshBvh::build(&mesh);
    assert_eq!(bvh.triangle_count(), 300);
    let hit = bvh.intersect(&mesh, &ray(Vec3::new(0.2, 1.0, 0.2), Vec3::NEG_Y), f32::INFINITY);
    assert!((hit.expect("hit").t - 1.0).abs() < 1e-6);
}

#[test]
fn bvh_cache_builds_once_per_mesh_and_rebuilds_a_changed_mesh() {
    let mut cache = BvhCache::new();
    let cube = MeshData::cuboid(Vec3::ONE);
    assert_eq!(cache.get_or_build(MeshId(3), &cube).triangle_count(), 12);
    assert_eq!(cache.get_or_build(MeshId(3), &cube).triangle_count(), 12);
    assert_eq!(cache.len(), 1);
    let plane = MeshData::plane(1.0, 1.0);
    assert_eq!(cache.get_or_build(MeshId(3), &plane).triangle_count(), 2);
    cache.invalidate(MeshId(3));
    assert!(cache.is_empty());
}

// --- picking ----------------------------------------------------------------------------------

fn draw(mesh: u32, world: Mat4, assets: &SceneAssets, entity: Option<hecs::Entity>) -> DrawItem {
    DrawItem {
        mesh: MeshId(mesh),
        material: MaterialId(0),
        world,
        world_aabb: assets.meshes[mesh as usize].aabb.transformed(&world),
        casts_shadows: true,
        receives_shadows: true,
        transparent: false,
        emission_target: false,
        alpha_masked: false,
        entity,
    }
}

fn frame(draws: Vec<DrawItem>) -> FrameScene {
    FrameScene {
        camera: Camera::default(),
        lights: Vec::new(),
        sky_ambient: Vec3::ZERO,
        ground_ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        skybox: false,
        draws,
    }
}

fn cube_assets() -> SceneAssets {
    SceneAssets { meshes: vec![MeshData::cuboid(Vec3::splat(0.5)).into()], ..SceneAssets::default() }
}

#[test]
fn ray_through_empty_corner_of_rotated_box_aabb_selects_nothing() {
    let assets = cube_assets();
    let world = Mat4::from_quat(Quat::from_rotation_y(std::f32::consts::FRAC_PI_4));
    let scene = frame(vec![draw(0, world, &assets, None)]);
    let corner = scene.draws[0].world_aabb.max;
    // Straight down near the world box's (+x, +z) corner: inside the box, outside the cube.
    let r = ray(Vec3::new(corner.x - 0.05, 5.0, corner.z - 0.05), Vec3::NEG_Y);
    assert!(ray_aabb(&r, &scene.draws[0].world_aabb, f32::INFINITY).is_some());
    assert_eq!(pick(&scene, &assets, &mut BvhCache::new(), &r), None);
    // Through the middle it hits the cube's top face at y = 0.5.
    let centre = ray(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y);
    let hit = pick(&scene, &assets, &mut BvhCache::new(), &centre).expect("hit");
    assert!((hit.t - 4.5).abs() < 1e-5 && hit.point.abs_diff_eq(Vec3::new(0.0, 0.5, 0.0), 1e-5));
}

#[test]
fn nearer_surface_of_two_overlapping_objects_wins() {
    let assets = cube_assets();
    let mut world = hecs::World::new();
    let (near_entity, far_entity) = (world.spawn(()), world.spawn(()));
    // A cube turned 45 degrees about Y (half-size 1) whose world box reaches z = 0.81, ahead
    // of the unit cube's face at z = 0.5, while its own surface under the ray is at z = 0.41:
    // its box is entered first, yet the other cube's surface is nearer.
    let turned = Mat4::from_scale_rotation_translation(
        Vec3::splat(2.0),
        Quat::from_rotation_y(std::f32::consts::FRAC_PI_4),
        Vec3::new(0.0, 0.0, -0.6),
    );
    let far = draw(0, turned, &assets, Some(far_entity));
    let near = draw(0, Mat4::IDENTITY, &assets, Some(near_entity));
    let r = ray(Vec3::new(0.4, 0.1, 5.0), Vec3::NEG_Z);
    assert!(ray_aabb(&r, &far.world_aabb, f32::INFINITY).unwrap().0 < 4.5);
    for (draws, near_index) in [(vec![near, far], 0), (vec![far, near], 1)] {
        let hit = pick(&frame(draws), &assets, &mut BvhCache::new(), &r).expect("hit");
        assert_eq!(hit.entity, Some(near_entity));
        assert_eq!(hit.draw_index, near_index);
        assert!((hit.t - 4.5).abs() < 1e-5, "t {}", hit.t);
    }
}

#[test]
fn ray_missing_everything_picks_nothing() {
    let assets = cube_assets();
    let scene = frame(vec![
        draw(0, Mat4::IDENTITY, &assets, None),
        draw(0, Mat4::from_translation(Vec3::X * 3.0), &assets, None),
    ]);
    let mut cache = BvhCache::new();
    assert_eq!(pick(&scene, &assets, &mut cache, &ray(Vec3::new(0.0, 2.0, 5.0), Vec3::NEG_Z)), None);
    assert_eq!(pick(&scene, &assets, &mut cache, &ray(Vec3::new(0.0, 0.0, 5.0), Vec3::Z)), None);
    assert_eq!(pick(&frame(Vec::new()), &assets, &mut cache, &ray(Vec3::ZERO, Vec3::Z)), None);
}

#[test]
fn pick_through_a_scaled_draw_reports_the_world_distance() {
    let assets = cube_assets();
    let world = Mat4::from_scale_rotation_translation(
        Vec3::new(4.0, 0.5, 10.0),
        Quat::from_rotation_x(0.3),
        Vec3::new(1.0, 0.0, -2.0),
    );
    let scene = frame(vec![draw(0, world, &assets, None)]);
    let r = ray(Vec3::new(1.2, 0.05, 20.0), Vec3::new(0.0, -0.1, -1.0));
    let hit = pick(&scene, &assets, &mut BvhCache::new(), &r).expect("hit");
    assert!(hit.point.abs_diff_eq(r.at(hit.t), 1e-4));
    // The point lies on the transformed cube's surface: one object coordinate is +-0.5.
    let object = world.inverse().transform_point3(hit.point);
    assert!((object.abs().max_element() - 0.5).abs() < 1e-4, "{object}");
    assert!(((hit.point - r.origin()).length() - hit.t).abs() < 1e-4);
}

#[test]
fn draws_with_singular_or_non_finite_matrices_or_missing_meshes_are_skipped() {
    let assets = cube_assets();
    let mut bad = [
        draw(0, Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)), &assets, None),
        draw(0, Mat4::from_scale(Vec3::NAN), &assets, None),
        draw(0, Mat4::IDENTITY, &assets, None),
    ];
    bad[1].world_aabb = unit_box();
    bad[2].mesh = MeshId(9);
    let r = ray(Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z);
    assert_eq!(pick(&frame(bad.to_vec()), &assets, &mut BvhCache::new(), &r), None);
}

#[test]
fn pick_from_screen_centre_selects_the_object_in_front_of_the_camera() {
    let assets = cube_assets();
    let scene = frame(vec![
        draw(0, Mat4::from_translation(Vec3::new(0.0, 0.0, -3.0)), &assets, None),
        draw(0, Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)), &assets, None),
    ]);
    let cam = scene.camera;
    let r =
        Ray::from_screen(320.0, 240.0, 640.0, 480.0, &cam.view(), &cam.projection(640.0 / 480.0)).unwrap();
    let hit = pick(&scene, &assets, &mut BvhCache::new(), &r).expect("hit");
    assert_eq!(hit.draw_index, 1);
    assert!(hit.point.abs_diff_eq(Vec3::new(0.0, 0.0, 1.5), 1e-4), "{}", hit.point);
}

#[test]
fn a_pick_through_a_masked_gap_reaches_the_surface_behind_and_a_bar_stops_it() {
    use crate::frame::MaterialAsset;
    use crate::material::{AlphaMode, Material};
    use crate::texture::{ColorSpace, TextureData};
    let mut assets = SceneAssets::default();
    // A 2 m plane facing up (u along +X): the left half of its texture is opaque, the right clear.
    assets.meshes.push(MeshData::plane(2.0, 1.0).into());
    let texels = [[255, 255, 255, 255], [255, 255, 255, 0]].concat();
    assets.textures.push(TextureData::from_rgba8("half", 2, 1, ColorSpace::Srgb, texels).unwrap().into());
    let fence = Material { alpha_mode: AlphaMode::mask(0.5), ..Material::default() };
    assets.materials.push(MaterialAsset { base_color_texture: Some(0), ..MaterialAsset::new(fence) });
    assets.materials.push(MaterialAsset::default());
    let world = hecs::World::new().reserve_entities(2).collect::<Vec<_>>();
    let fence_draw = draw(0, Mat4::from_translation(Vec3::Y), &assets, Some(world[0]));
    let mut floor_draw = draw(0, Mat4::IDENTITY, &assets, Some(world[1]));
    floor_draw.material = MaterialId(1);
    let frame = frame(vec![fence_draw, floor_draw]);
    let mut cache = BvhCache::new();
    let mut down = |x: f32| pick(&frame, &assets, &mut cache, &ray(Vec3::new(x, 5.0, 0.3), Vec3::NEG_Y));
    let bar = down(-0.5).expect("the opaque half is hit");
    assert_eq!((bar.entity, bar.t), (Some(world[0]), 4.0));
    let gap = down(0.5).expect("the floor behind the gap is hit");
    assert_eq!((gap.entity, gap.t), (Some(world[1]), 5.0));
    // The same plane opaque: the gap no longer lets the ray through.
    assets.materials[0].material.alpha_mode = AlphaMode::Opaque;
    let solid = pick(&frame, &assets, &mut cache, &ray(Vec3::new(0.5, 5.0, 0.3), Vec3::NEG_Y)).unwrap();
    assert_eq!(solid.entity, Some(world[0]));
}
