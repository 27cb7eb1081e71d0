//! The white furnace test: a white metal (f0 = 1) under uniform radiance 1 must reflect 1 at
//! every roughness and view angle. furnace_test.comp integrates brdf.glsl's specular lobe by
//! GGX importance sampling and applies the energy compensation read from the DFG table the
//! device generated (vk-backend/src/dfg.rs). With compensation the result stays within 1% of
//! the background everywhere; without it the single-scattering lobe loses energy as roughness
//! grows, and the test prints and checks that loss. Under the validation layer, zero messages.

mod common;

use coal_vk::dfg::DfgLut;
use coal_vk::harness::run_compute_sampling;

const ROUGHNESS: [f32; 8] = [0.0, 0.045, 0.1, 0.25, 0.4, 0.6, 0.8, 1.0];
const N_DOT_V: [f32; 6] = [0.05, 0.1, 0.25, 0.5, 0.75, 1.0];
const SAMPLES: f32 = 16384.0;

/// (N.V, roughness, without compensation, with it, the table's albedo, its exact integral).
fn furnace() -> Vec<(f32, f32, [f32; 4])> {
    let (device, log, shaders) = common::validated_compute_device();
    let lut = DfgLut::generate(&device, &shaders).expect("DFG table");
    let cases: Vec<(f32, f32)> =
        ROUGHNESS.iter().flat_map(|&r| N_DOT_V.iter().map(move |&nv| (nv, r))).collect();
    let inputs: Vec<[f32; 4]> = cases.iter().map(|&(nv, r)| [nv, r, SAMPLES, 0.0]).collect();
    let out = run_compute_sampling(
        &device,
        &shaders,
        "furnace_test.comp",
        &inputs,
        1,
        1,
        (lut.image.view, lut.sampler.raw),
    )
    .unwrap_or_else(|e| panic!("furnace_test.comp: {e}"));
    drop(lut);
    drop(device);
    common::assert_clean(&log);
    cases.iter().zip(out).map(|(&(nv, r), o)| (nv, r, o)).collect()
}

#[test]
fn white_furnace_with_energy_compensation_stays_within_one_percent() {
    let results = furnace();
    println!("roughness   N.V   reflected (off)   reflected (on)   table E   exact E");
    for &(nv, r, [off, on, table, exact]) in &results {
        println!("{r:9.3} {nv:5.2} {off:17.4} {on:16.4} {table:9.4} {exact:9.4}");
    }
    for &(nv, r, [off, on, table, exact]) in &results {
        assert!([off, on, table, exact].iter().all(|x| x.is_finite()), "non-finite at N.V {nv}, r {r}");
        assert!(off <= 1.0 + 1e-3, "the single-scattering lobe cannot gain energy: {off} at N.V {nv}, r {r}");
        assert!((on - 1.0).abs() <= 0.01, "compensated furnace {on} at N.V {nv}, roughness {r}");
        // The table is a half-float image of the integral: within its rounding and interpolation.
        assert!((table - exact).abs() <= 0.005, "table {table} vs integral {exact} at N.V {nv}, r {r}");
    }
    // Without compensation: nothing lost on a mirror, more and more as roughness grows.
    let loss = |r: f32| {
        let at: Vec<f32> = results.iter().filter(|c| c.1 == r).map(|c| 1.0 - c.2[0]).collect();
        at.iter().sum::<f32>() / at.len() as f32
    };
    println!("mean loss without compensation: {:?}", ROUGHNESS.map(|r| (r, loss(r))));
    assert!(loss(0.045) < 0.01, "a mirror loses {}", loss(0.045));
    assert!(loss(1.0) > 0.2, "rough GGX loses {} (expected tens of percent)", loss(1.0));
    for pair in ROUGHNESS[1..].windows(2) {
        assert!(loss(pair[1]) >= loss(pair[0]) - 1e-3, "loss falls from r {} to {}", pair[0], pair[1]);
    }
}
