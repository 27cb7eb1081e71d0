//! libFuzzer target: see `coal_fuzz::image` for what is checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| coal_fuzz::image(data, "fuzz-input"));
