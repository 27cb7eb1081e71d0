#!/usr/bin/env bash
# Installs the system packages Coal needs on Debian/Ubuntu, once: the Vulkan loader and
# headers, Mesa's drivers (lavapipe, the CPU Vulkan device), the Khronos validation layer,
# vulkaninfo, shaderc/glslang/SPIRV-Tools static libraries (linked into coal-vk), and Xvfb for
# the window tests (xdotool sends them input). Quiet when everything is present. Sourced or run; needs root or sudo only
# when something is missing.
set -euo pipefail

packages=(libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools
          libshaderc-dev glslang-dev glslc spirv-tools xvfb xdotool)
missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "coal: installing ${missing[*]}" >&2
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if ! command -v cargo >/dev/null 2>&1; then
    echo "coal: cargo is not on PATH; install Rust (https://rustup.rs) first" >&2
    exit 1
fi
# rust-toolchain.toml pins the toolchain the editor's gizmo crate needs; rustup no longer installs
# it on first use, so ask for it (a no-op when it is there).
if command -v rustup >/dev/null 2>&1; then
    rustup toolchain install --no-self-update >/dev/null 2>&1 || rustup toolchain install
fi
