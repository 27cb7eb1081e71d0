//! The BRDF the passes include (shaders-glsl/brdf.glsl), evaluated on the device by
//! brdf_test.comp over grids that hold the hard cases: N.V zero and negative, N.L zero and
//! negative, N.H = 1, roughness 0 and 1, metallic 0 and 1, f0 = 1, zero-length and unnormalised
//! vectors. Every output must be finite and inside its bound, and well-conditioned points must
//! match a CPU reference of the same formulas in f64. All under the validation layer, with zero
//! messages.

mod common;

use coal_vk::harness::run_compute;
use std::f64::consts::PI;

/// vec4s per invocation in and out; must match brdf_test.comp.
const INPUTS: usize = 4;
const OUTPUTS: usize = 6;

/// Filament's clamps, as brdf.glsl uses them: fp32 constants, widened, so that the reference
/// clamps at exactly the values the shader does.
const MIN_PERCEPTUAL_ROUGHNESS: f64 = 0.045_f32 as f64;
const MIN_ROUGHNESS: f64 = 0.002025_f32 as f64;
const MIN_N_DOT_V: f64 = 1e-4_f32 as f64;

const N_DOT_V: [f64; 7] = [-1.0, -0.5, 0.0, 1e-6, 0.01, 0.5, 1.0];
const N_DOT_L: [f64; 5] = [-1.0, 0.0, 1e-6, 0.5, 1.0];
const ROUGHNESS: [f32; 4] = [0.0, 0.045, 0.5, 1.0];
const METALLIC: [f32; 2] = [0.0, 1.0];
/// White (f0 = 1 when metallic), a colour, black.
const BASE_COLOR: [[f32; 3]; 3] = [[1.0, 1.0, 1.0], [0.9, 0.5, 0.1], [0.0, 0.0, 0.0]];
/// Raw cosines fed straight to the scalar term functions, out-of-range ones included.
const RAW_COSINES: [f32; 9] = [-1.0, -0.5, -1e-6, 0.0, 1e-6, 0.01, 0.5, 1.0, 1.5];

/// One grid point: what goes into the shader.
#[derive(Clone, Copy, Debug)]
struct Case {
    n: [f32; 3],
    v: [f32; 3],
    l: [f32; 3],
    perceptual_roughness: f32,
    metallic: f32,
    base_color: [f32; 3],
    c1: f32,
    c2: f32,
    /// The light is at or below the horizon of an exactly representable normal, so the result
    /// must be exactly zero.
    below_horizon: bool,
}

impl Case {
    fn inputs(&self) -> [[f32; 4]; INPUTS] {
        let [n, v, l, b] = [self.n, self.v, self.l, self.base_color];
        [
            [n[0], n[1], n[2], self.perceptual_roughness],
            [v[0], v[1], v[2], self.metallic],
            [l[0], l[1], l[2], self.c1],
            [b[0], b[1], b[2], self.c2],
        ]
    }
}

/// What brdf_test.comp writes for one grid point.
#[derive(Clone, Copy, Debug)]
struct Terms {
    d: f64,
    v: f64,
    f: [f64; 3],
    specular: [f64; 3],
    diffuse: [f64; 3],
    total: [f64; 3],
    n_dot_v: f64,
    n_dot_l: f64,
    n_dot_l_raw: f64,
    n_dot_h: f64,
    v_dot_h: f64,
    roughness: f64,
}

/// The scalar term functions on raw arguments (output 5).
#[derive(Clone, Copy, Debug)]
struct RawTerms {
    d: f64,
    v: f64,
    f_c2: f64,
    f_c1: f64,
}

fn decode(out: &[[f32; 4]]) -> (Terms, RawTerms) {
    let o = |i: usize, c: usize| out[i][c] as f64;
    let rgb = |i: usize| [o(i, 0), o(i, 1), o(i, 2)];
    let terms = Terms {
        d: o(0, 0),
        v: o(0, 1),
        n_dot_v: o(0, 2),
        n_dot_l: o(0, 3),
        f: rgb(1),
        n_dot_h: o(1, 3),
        total: rgb(2),
        n_dot_l_raw: o(2, 3),
        specular: rgb(3),
        v_dot_h: o(3, 3),
        diffuse: rgb(4),
        roughness: o(4, 3),
    };
    (terms, RawTerms { d: o(5, 0), v: o(5, 1), f_c2: o(5, 2), f_c1: o(5, 3) })
}

/// Runs brdf_test.comp over `cases` on a validated device, then destroys the device and asserts
/// the layer reported nothing (leaks included).
fn evaluate(cases: &[Case]) -> Vec<[[f32; 4]; OUTPUTS]> {
    let (device, log, shaders) = common::validated_compute_device();
    let inputs: Vec<[f32; 4]> = cases.iter().flat_map(|c| c.inputs()).collect();
    let out = run_compute(&device, &shaders, "brdf_test.comp", &inputs, INPUTS, OUTPUTS)
        .unwrap_or_else(|e| panic!("brdf_test.comp: {e}"));
    drop(device);
    common::assert_clean(&log);
    assert_eq!(out.len(), cases.len() * OUTPUTS);
    out.chunks_exact(OUTPUTS).map(|c| std::array::from_fn(|i| c[i])).collect()
}

// ---- CPU reference: brdf.glsl's formulas in f64 ----

type V3 = [f64; 3];

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn safe_normalize(v: V3, fallback: V3) -> V3 {
    let len2 = dot(v, v);
    if len2 > 1e-20 {
        let s = 1.0 / len2.sqrt();
        [v[0] * s, v[1] * s, v[2] * s]
    } else {
        fallback
    }
}
fn wide(v: [f32; 3]) -> V3 {
    v.map(f64::from)
}

fn d_ggx_sin2(roughness: f64, n_dot_h: f64, sin2: f64) -> f64 {
    let alpha = roughness.clamp(MIN_ROUGHNESS, 1.0);
    let a = n_dot_h.clamp(0.0, 1.0) * alpha;
    let k = alpha / (sin2.max(0.0) + a * a).max(alpha * alpha);
    k * k / PI
}

fn v_smith_ggx_correlated(roughness: f64, n_dot_v: f64, n_dot_l: f64) -> f64 {
    let alpha = roughness.clamp(MIN_ROUGHNESS, 1.0);
    let (nv, nl) = (n_dot_v.clamp(MIN_N_DOT_V, 1.0), n_dot_l.clamp(0.0, 1.0));
    let a2 = alpha * alpha;
    let lambda_v = nl * ((nv - a2 * nv) * nv + a2).sqrt();
    let lambda_l = nv * ((nl - a2 * nl) * nl + a2).sqrt();
    0.5 / (lambda_v + lambda_l)
}

fn f_schlick(f0: f64, v_dot_h: f64) -> f64 {
    let f0 = f0.clamp(0.0, 1.0);
    f0 + (1.0 - f0) * (1.0 - v_dot_h.clamp(0.0, 1.0)).powi(5)
}

fn reference(case: &Case) -> Terms {
    let v = safe_normalize(wide(case.v), [0.0, 0.0, 1.0]);
    let n = safe_normalize(wide(case.n), v);
    let l = safe_normalize(wide(case.l), n);
    let h = safe_normalize(add(v, l), n);
    let metal = (case.metallic as f64).clamp(0.0, 1.0);
    let albedo = wide(case.base_color).map(|c| c.clamp(0.0, 1.0));
    let perceptual = (case.perceptual_roughness as f64).clamp(MIN_PERCEPTUAL_ROUGHNESS, 1.0);
    let roughness = perceptual * perceptual;
    let n_dot_l_raw = dot(n, l);
    let n_dot_v = dot(n, v).clamp(MIN_N_DOT_V, 1.0);
    let n_dot_l = n_dot_l_raw.clamp(0.0, 1.0);
    let n_dot_h = dot(n, h).clamp(0.0, 1.0);
    let v_dot_h = dot(v, h).clamp(0.0, 1.0);
    let nxh = cross(n, h);
    let d = d_ggx_sin2(roughness, n_dot_h, dot(nxh, nxh));
    let vis = v_smith_ggx_correlated(roughness, n_dot_v, n_dot_l);
    let f = albedo.map(|a| f_schlick(0.04 + (a - 0.04) * metal, v_dot_h));
    let specular = f.map(|f| d * vis * f);
    let diffuse = std::array::from_fn(|i| albedo[i] * (1.0 - metal) / PI * (1.0 - f[i]));
    let total = std::array::from_fn(|i| (specular[i] + diffuse[i]) * n_dot_l);
    Terms {
        d,
        v: vis,
        f,
        specular,
        diffuse,
        total,
        n_dot_v,
        n_dot_l,
        n_dot_l_raw,
        n_dot_h,
        v_dot_h,
        roughness,
    }
}

// ---- The grid ----

/// Unit vector with cosine `c` to +Z, at azimuth `phi` around it.
fn from_cosine(c: f64, phi: f64) -> V3 {
    let s = (1.0 - c * c).max(0.0).sqrt();
    [s * phi.cos(), s * phi.sin(), c]
}

/// Tangent frames: +Z exactly, and a tilted orthonormal one (rows: tangent, bitangent, normal).
fn frames() -> [[V3; 3]; 2] {
    let n = safe_normalize([0.3, -0.5, 0.8], [0.0, 0.0, 1.0]);
    let t = safe_normalize(cross([0.0, 1.0, 0.0], n), [1.0, 0.0, 0.0]);
    let b = cross(n, t);
    [[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [t, b, n]]
}

fn to_world(frame: &[V3; 3], local: V3, scale: f64) -> [f32; 3] {
    std::array::from_fn(|i| {
        ((frame[0][i] * local[0] + frame[1][i] * local[1] + frame[2][i] * local[2]) * scale) as f32
    })
}

/// Every combination of the hard-case values, in both frames, with unit, unnormalised and
/// zero-length normals; l at azimuth 0, 90 and 180 degrees from v (180 with N.V = N.L puts h
/// exactly on n: N.H = 1, and N.V = N.L = 0 there makes l = -v, with no half vector at all).
fn hard_case_grid() -> Vec<Case> {
    let mut cases = Vec::new();
    let mut raw = 0usize;
    for (fi, frame) in frames().iter().enumerate() {
        for normal_scale in [1.0, 3.0, 0.0] {
            if fi == 1 && normal_scale == 0.0 {
                continue; // A zero normal is the same in every frame.
            }
            for &nv in &N_DOT_V {
                for &nl in &N_DOT_L {
                    for phi in [0.0, 0.5 * PI, PI] {
                        for &perceptual_roughness in &ROUGHNESS {
                            for &metallic in &METALLIC {
                                for &base_color in &BASE_COLOR {
                                    raw += 1;
                                    cases.push(Case {
                                        n: to_world(frame, [0.0, 0.0, 1.0], normal_scale),
                                        v: to_world(frame, from_cosine(nv, 0.0), 1.0),
                                        l: to_world(frame, from_cosine(nl, phi), 1.0),
                                        perceptual_roughness,
                                        metallic,
                                        base_color,
                                        c1: RAW_COSINES[raw % RAW_COSINES.len()],
                                        c2: RAW_COSINES[(raw / RAW_COSINES.len()) % RAW_COSINES.len()],
                                        below_horizon: fi == 0 && normal_scale != 0.0 && nl <= 0.0,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    cases
}

/// Degenerate vectors: zero or denormal-length v, l and n, and l = -v.
fn degenerate_cases() -> Vec<Case> {
    let z = [0.0f32, 0.0, 1.0];
    let grazing = [1.0f32, 0.0, 0.0];
    let oblique = [0.6f32, 0.0, 0.8];
    let vectors = [[0.0f32; 3], [1e-25, 0.0, 1e-25], [0.0, 0.0, 1e-8], z, grazing, oblique, [-0.6, 0.0, 0.8]];
    let mut cases = Vec::new();
    for &n in &vectors {
        for &v in &vectors {
            for &l in &vectors {
                for &perceptual_roughness in &ROUGHNESS {
                    for &metallic in &METALLIC {
                        let i = cases.len();
                        cases.push(Case {
                            n,
                            v,
                            l,
                            perceptual_roughness,
                            metallic,
                            base_color: [1.0, 1.0, 1.0],
                            c1: RAW_COSINES[i % RAW_COSINES.len()],
                            c2: RAW_COSINES[(i / 3) % RAW_COSINES.len()],
                            below_horizon: false,
                        });
                    }
                }
            }
        }
    }
    // l = -v exactly (no half vector), and l = v (N.H = 1 off the normal).
    for (v, l) in [(oblique, [-0.6, 0.0, -0.8]), (oblique, oblique), (z, z)] {
        for &perceptual_roughness in &ROUGHNESS {
            cases.push(Case {
                n: z,
                v,
                l,
                perceptual_roughness,
                metallic: 1.0,
                base_color: [1.0, 1.0, 1.0],
                c1: 1.0,
                c2: 0.0,
                below_horizon: l[2] < 0.0,
            });
        }
    }
    cases
}

// ---- Bounds ----

fn check_bounds(case: &Case, out: &[[f32; 4]; OUTPUTS]) {
    let context = || format!("{case:?} -> {out:?}");
    assert!(out.iter().flatten().all(|x| x.is_finite()), "non-finite output: {}", context());
    let (t, raw) = decode(out);
    let slack = 1.0 + 1e-4;

    let alpha = t.roughness;
    assert!((MIN_ROUGHNESS * 0.999..=1.0).contains(&alpha), "alpha: {}", context());
    assert!((MIN_N_DOT_V..=1.0).contains(&t.n_dot_v), "N.V clamp: {}", context());
    assert!((0.0..=1.0).contains(&t.n_dot_l), "N.L clamp: {}", context());
    assert!((0.0..=1.0).contains(&t.n_dot_h) && (0.0..=1.0).contains(&t.v_dot_h), "{}", context());

    // GGX peaks at N.H = 1 with 1 / (pi alpha^2).
    let d_max = 1.0 / (PI * alpha * alpha);
    assert!(t.d >= 0.0 && t.d <= d_max * slack, "D out of [0, {d_max}]: {}", context());
    // Height-correlated Smith: each lambda is at least N.L N.V and at least alpha times a cosine.
    let v_max = (0.5 / (alpha * (t.n_dot_v + t.n_dot_l))).min(if t.n_dot_l > 0.0 {
        0.25 / (t.n_dot_l * t.n_dot_v)
    } else {
        f64::INFINITY
    });
    assert!(t.v >= 0.0 && t.v <= v_max * slack, "V out of [0, {v_max}]: {}", context());
    for c in 0..3 {
        let f0 = 0.04 + (case.base_color[c] as f64 - 0.04) * case.metallic as f64;
        assert!(t.f[c] >= f0 - 1e-6 && t.f[c] <= 1.0, "F out of [f0, 1]: {}", context());
        assert!(t.specular[c] >= 0.0 && t.specular[c] <= d_max * v_max * slack, "{}", context());
        assert!(t.diffuse[c] >= 0.0 && t.diffuse[c] <= (1.0 / PI) * slack, "diffuse: {}", context());
        let total_max = (d_max * v_max + 1.0 / PI) * t.n_dot_l * slack;
        assert!(t.total[c] >= 0.0 && t.total[c] <= total_max, "total out of [0, {total_max}]: {}", context());
        // brdf_direct is exactly the sum of the lobes times the clamped N.L.
        let sum = (t.specular[c] + t.diffuse[c]) * t.n_dot_l;
        assert!((t.total[c] - sum).abs() <= 1e-6 * sum.max(1.0), "total != lobes: {}", context());
    }
    if t.n_dot_l_raw <= 0.0 || case.below_horizon {
        assert_eq!(t.total, [0.0; 3], "light below the horizon must contribute nothing: {}", context());
    }

    // The scalar functions on raw, unclamped arguments stay inside the same bounds.
    let d_raw_max = 1.0 / (PI * MIN_ROUGHNESS * MIN_ROUGHNESS);
    assert!(raw.d >= 0.0 && raw.d <= d_raw_max * slack, "raw D: {}", context());
    let v_raw_max = 0.5 / (MIN_ROUGHNESS * MIN_N_DOT_V);
    assert!(raw.v >= 0.0 && raw.v <= v_raw_max * slack, "raw V: {}", context());
    for f in [raw.f_c1, raw.f_c2] {
        assert!((0.0..=1.0).contains(&f), "raw F: {}", context());
    }
}

fn rel_close(gpu: f64, cpu: f64, rel: f64, floor: f64) -> bool {
    (gpu - cpu).abs() <= rel * cpu.abs().max(floor)
}

fn check_reference(case: &Case, out: &[[f32; 4]; OUTPUTS], rel: f64) {
    let (t, _) = decode(out);
    let r = reference(case);
    let context = || format!("{case:?}\n gpu {t:?}\n cpu {r:?}");
    assert!(rel_close(t.d, r.d, rel, 0.0), "D: {}", context());
    assert!(rel_close(t.v, r.v, rel, 0.0), "V: {}", context());
    for c in 0..3 {
        assert!(rel_close(t.f[c], r.f[c], rel, 0.0), "F: {}", context());
        assert!(rel_close(t.total[c], r.total[c], rel, 0.0), "total: {}", context());
    }
}

// ---- Tests ----

#[test]
fn brdf_is_finite_and_bounded_over_the_hard_case_grid() {
    let mut cases = hard_case_grid();
    cases.extend(degenerate_cases());
    let outputs = evaluate(&cases);
    for (case, out) in cases.iter().zip(&outputs) {
        check_bounds(case, out);
    }

    // Where the inputs are well conditioned (no clamp active, no highlight narrower than fp32
    // can resolve), the device agrees with the f64 reference of the same formulas.
    let mut compared = 0;
    for (case, out) in cases.iter().zip(&outputs) {
        let r = reference(case);
        let unit_normal = (dot(wide(case.n), wide(case.n)) - 1.0).abs() < 1e-3;
        if unit_normal && case.perceptual_roughness >= 0.5 && r.n_dot_l_raw >= 0.01 && r.n_dot_v >= 0.01 {
            check_reference(case, out, 1e-4);
            compared += 1;
        }
    }
    assert!(compared > 100, "only {compared} grid points compared with the reference");
}

#[test]
fn brdf_matches_known_values() {
    let z = [0.0f32, 0.0, 1.0];
    let case = |perceptual_roughness, metallic, base_color, v, l| Case {
        n: z,
        v,
        l,
        perceptual_roughness,
        metallic,
        base_color,
        c1: 0.5,
        c2: 0.5,
        below_horizon: false,
    };
    let oblique_v = [0.6f32, 0.0, 0.8];
    let mirror_l = [-0.6f32, 0.0, 0.8];
    let cases = [
        // Head-on: N.V = N.L = N.H = 1, so D = 1 / (pi alpha^2), V = 1/4, F = f0.
        case(0.5, 1.0, [1.0, 1.0, 1.0], z, z),
        case(0.5, 0.0, [0.9, 0.5, 0.1], z, z),
        // Roughness 0 is clamped to Filament's 0.045: D peaks at 1 / (pi 0.002025^2).
        case(0.0, 1.0, [1.0, 1.0, 1.0], z, z),
        case(1.0, 0.0, [0.9, 0.5, 0.1], z, z),
        // The mirror direction of an oblique view: N.H = 1 with N.V = N.L = 0.8.
        case(0.045, 1.0, [0.9, 0.5, 0.1], oblique_v, mirror_l),
        case(0.5, 0.0, [0.9, 0.5, 0.1], oblique_v, [0.0, 0.6, 0.8]),
        case(0.7, 1.0, [0.9, 0.5, 0.1], [0.0, 0.28, 0.96], [0.8, 0.0, 0.6]),
        // Grazing view, clamped to N.V = 1e-4.
        case(0.5, 0.0, [0.9, 0.5, 0.1], [1.0, 0.0, 0.0], [0.0, 0.6, 0.8]),
    ];
    let outputs = evaluate(&cases);
    for (case, out) in cases.iter().zip(&outputs) {
        check_bounds(case, out);
        check_reference(case, out, 1e-4);
    }

    // And the closed forms of the head-on cases, independent of the reference code.
    let (head_on, _) = decode(&outputs[0]);
    let alpha = 0.25;
    assert!(rel_close(head_on.d, 1.0 / (PI * alpha * alpha), 1e-5, 0.0), "{head_on:?}");
    assert!(rel_close(head_on.v, 0.25, 1e-5, 0.0), "{head_on:?}");
    assert!(rel_close(head_on.total[0], 1.0 / (4.0 * PI * alpha * alpha), 1e-5, 0.0), "{head_on:?}");
    let (dielectric, _) = decode(&outputs[1]);
    assert!(rel_close(dielectric.f[0], 0.04, 1e-5, 0.0), "{dielectric:?}");
    let expected_diffuse = 0.9 * 0.96 / PI;
    assert!(rel_close(dielectric.diffuse[0], expected_diffuse, 1e-5, 0.0), "{dielectric:?}");
    let (smoothest, _) = decode(&outputs[2]);
    let d_peak = 1.0 / (PI * MIN_ROUGHNESS * MIN_ROUGHNESS);
    assert!(rel_close(smoothest.d, d_peak, 1e-4, 0.0), "{smoothest:?}");
}
