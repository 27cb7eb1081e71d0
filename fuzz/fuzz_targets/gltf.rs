//! libFuzzer target: see `coal_fuzz::gltf` for what is checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| coal_fuzz::gltf(data, "fuzz-input.gltf"));
