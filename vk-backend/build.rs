//! Links Debian's static glslang and SPIRV-Tools libraries that `libshaderc_combined.a` leaves out.
//!
//! shaderc-sys with `prefer-static-linking` links `libshaderc_combined.a`, which on Debian 12 lacks
//! glslang and SPIRV-Tools; linking the shared `libshaderc.so` fails under rust-lld. See
//! shared/TOOLCHAIN.md. With the `shaderc-from-source` feature shaderc builds everything itself.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    if std::env::var_os("CARGO_FEATURE_SHADERC_FROM_SOURCE").is_some() {
        return;
    }
    let dir = std::env::var("SHADERC_LIB_DIR").unwrap_or_else(|_| "/usr/lib/x86_64-linux-gnu".into());
    println!("cargo:rustc-link-search=native={dir}");
    for lib in [
        "glslang",
        "MachineIndependent",
        "OSDependent",
        "OGLCompiler",
        "GenericCodeGen",
        "SPIRV",
        "SPIRV-Tools-opt",
        "SPIRV-Tools",
    ] {
        println!("cargo:rustc-link-lib=static={lib}");
    }
}
