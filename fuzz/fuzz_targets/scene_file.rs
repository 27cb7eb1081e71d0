//! libFuzzer target: see `coal_fuzz::scene_file` for what is checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| coal_fuzz::scene_file(data, "fuzz-input"));
