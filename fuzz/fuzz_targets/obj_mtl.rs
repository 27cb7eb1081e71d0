//! libFuzzer target: see `coal_fuzz::obj_mtl` for what is checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| coal_fuzz::obj_mtl(data, "fuzz-input.obj"));
