//! The shadow lookup's arithmetic (shaders-glsl/shadow_math.glsl) and the G-buffer packing
//! (packing.glsl), evaluated on the device by shadow_test.comp over hard cases: zero and
//! tied light directions, N.L zero and negative, zero texel sizes, depths outside 0..1, a zero
//! near plane, zero-length and huge normals, roughness outside 0..1. Every output finite and
//! inside its bound. Under the validation layer, zero messages.

mod common;

use coal_vk::harness::run_compute;

const INPUTS: usize = 4;
const OUTPUTS: usize = 5;

#[derive(Clone, Copy, Debug)]
struct Case {
    dir: [f32; 3],
    n_dot_l: f32,
    texel: f32,
    texels: f32,
    receiver: f32,
    blocker: f32,
    extra: [f32; 4],
    normal: [f32; 3],
    roughness: f32,
}

/// The major-axis face as shadow_math.glsl defines it (ties to the lower face).
fn expected_face(d: [f32; 3]) -> usize {
    let a = d.map(f32::abs);
    if a[0] >= a[1] && a[0] >= a[2] {
        if d[0] >= 0.0 {
            0
        } else {
            1
        }
    } else if a[1] >= a[2] {
        if d[1] >= 0.0 {
            2
        } else {
            3
        }
    } else if d[2] >= 0.0 {
        4
    } else {
        5
    }
}

fn cases() -> Vec<Case> {
    let dirs = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 1.0],
        [0.3, -0.9, 0.31],
        [1e-30, -1e-30, 0.0],
        [1e20, 3e20, -2e20],
    ];
    let n_dot_l = [-1.0, 0.0, 1e-6, 0.5, 1.0];
    let texels = [(0.0, 0.0), (1e-3, 1.0), (1.0, 3.0)];
    let depths = [(0.5, 0.2), (0.2, 0.5), (1.0, 0.0), (0.0, 0.0), (-0.1, 1.5), (0.999999, 0.999998)];
    let extras = [[1.0, 0.05, 0.0, 10.0], [6.0, 0.1, 0.02, 5.0], [6.0, 0.1, 0.0, 0.0], [1.0, 0.0, 1e-6, 1e3]];
    let normals = [[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [3.0, -4.0, 12.0], [1e-12, 0.0, 0.0], [1e10, 1e10, 0.0]];
    let roughness = [0.0, 0.045, 0.5, 1.0, -1.0, 2.0];
    let mut out = Vec::new();
    let mut k = 0usize;
    for &dir in &dirs {
        for &n_dot_l in &n_dot_l {
            for &(texel, count) in &texels {
                for &(receiver, blocker) in &depths {
                    for &extra in &extras {
                        // Normals and roughness cycle with the other inputs: every pair appears.
                        k += 1;
                        out.push(Case {
                            dir,
                            n_dot_l,
                            texel,
                            texels: count,
                            receiver,
                            blocker,
                            extra,
                            normal: normals[k % normals.len()],
                            roughness: roughness[(k / normals.len()) % roughness.len()],
                        });
                    }
                }
            }
        }
    }
    out
}

fn run(cases: &[Case]) -> Vec<[[f32; 4]; OUTPUTS]> {
    let (device, log, shaders) = common::validated_compute_device();
    let inputs: Vec<[f32; 4]> = cases
        .iter()
        .flat_map(|c| {
            [
                [c.dir[0], c.dir[1], c.dir[2], c.n_dot_l],
                [c.texel, c.texels, c.receiver, c.blocker],
                c.extra,
                [c.normal[0], c.normal[1], c.normal[2], c.roughness],
            ]
        })
        .collect();
    let out = run_compute(&device, &shaders, "shadow_test.comp", &inputs, INPUTS, OUTPUTS)
        .unwrap_or_else(|e| panic!("shadow_test.comp: {e}"));
    drop(device);
    common::assert_clean(&log);
    out.chunks_exact(OUTPUTS).map(|c| std::array::from_fn(|i| c[i])).collect()
}

#[test]
fn shadow_math_and_gbuffer_packing_are_finite_and_bounded_over_the_hard_cases() {
    let cases = cases();
    let results = run(&cases);
    assert_eq!(results.len(), cases.len());
    for (c, o) in cases.iter().zip(&results) {
        assert!(o.iter().flatten().all(|x| x.is_finite()), "non-finite output {o:?} for {c:?}");
        let face = o[0][0] as usize;
        assert_eq!(face, expected_face(c.dir), "{c:?}");

        let most = c.texels * c.texel;
        let offset = o[0][1];
        assert!((0.0..=most * 1.0001).contains(&offset), "offset {offset} of at most {most}: {c:?}");
        if c.n_dot_l <= 0.0 {
            assert!((offset - most).abs() <= most * 1e-5, "grazing light gets the full offset: {c:?}");
        }
        if c.n_dot_l == 1.0 {
            assert!((offset - 0.15 * most).abs() <= most * 1e-5, "light on the normal keeps 15%: {c:?}");
        }

        let (near, far) = (c.extra[2].max(1e-6), c.extra[3].max(c.extra[2].max(1e-6) * (1.0 + 1e-4)));
        for z in [o[0][2], o[0][3]] {
            assert!(z >= near * 0.999 && z <= far * 1.001, "linear depth {z} outside [{near}, {far}]: {c:?}");
        }

        let cube = c.extra[0] > 1.5;
        let tile = o[1];
        assert!(tile[0] < tile[2] && tile[1] < tile[3], "empty tile {tile:?}");
        assert!(tile.iter().all(|t| (0.0..=1.0).contains(t)), "tile {tile:?} outside the map");
        let (width, height) = if cube { (1.0 / 3.0, 0.5) } else { (1.0, 1.0) };
        assert!(((tile[2] - tile[0]) - (width - 1.0 / 192.0)).abs() < 1e-5, "tile width {tile:?}");
        assert!(((tile[3] - tile[1]) - (height - 1.0 / 128.0)).abs() < 1e-5, "tile height {tile:?}");
        let centre = [o[2][0], o[2][1]];
        assert!(centre[0] > tile[0] && centre[0] < tile[2] && centre[1] > tile[1] && centre[1] < tile[3]);

        for penumbra in [o[2][2], o[2][3]] {
            assert!(penumbra >= 0.0, "negative penumbra {penumbra}: {c:?}");
        }
        if c.blocker >= c.receiver {
            assert_eq!(o[2][3], 0.0, "no penumbra without a blocker in front: {c:?}");
        }

        // Packing: a unit normal (up for degenerate ones), roughness clamped to 0..1 and kept to
        // 1/256 through half floats, both flags exact.
        let len = (c.normal.iter().map(|x| (*x as f64).powi(2)).sum::<f64>()).sqrt();
        let unit = if len > 1e-10 && len < 1e15 {
            c.normal.map(|x| (x as f64 / len) as f32)
        } else {
            [0.0, 1.0, 0.0]
        };
        let packed = o[3];
        let packed_len = packed[..3].iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((packed_len - 1.0).abs() < 1e-5, "packed normal not unit: {packed:?} for {c:?}");
        for i in 0..3 {
            assert!((o[4][i] - unit[i]).abs() < 2e-3, "normal {:?} came back as {:?}", unit, o[4]);
        }
        let receives = face % 2 == 0;
        let blinn = face > 2;
        let flags = if receives { 2.0 } else { 0.0 } + if blinn { 4.0 } else { 0.0 };
        let back = o[4][3] - flags;
        assert!(
            (0.0..=1.0).contains(&back) && (back - c.roughness.clamp(0.0, 1.0)).abs() <= 1.0 / 256.0,
            "roughness {} with flags {flags} came back as {} (face {face})",
            c.roughness,
            o[4][3]
        );
    }
}
