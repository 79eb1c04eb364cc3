#!/bin/sh
# Installs what personviewer needs to build, run and test on Debian (as root, or through sudo):
# the Vulkan loader, Mesa's lavapipe (a CPU Vulkan driver), the Khronos validation layer,
# winit's X11 libraries, Xvfb + xdotool + ImageMagick for the window tests, and
# cmake/ninja/python3 for building shaderc from source, Node and the glTF validator for the
# glTF tests (below). Installs only what is missing, so a
# second run costs a few milliseconds. Also installs Rust through rustup when cargo is missing.
set -eu

packages="build-essential pkg-config cmake ninja-build python3 git
libvulkan1 mesa-vulkan-drivers vulkan-validationlayers
libx11-6 libx11-xcb1 libxcursor1 libxrandr2 libxi6 libxkbcommon0 libxkbcommon-x11-0
xvfb xdotool imagemagick x11-utils"

missing=""
for p in $packages; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed"; then
        missing="$missing $p"
    fi
done

if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi

if [ -n "$missing" ]; then
    echo "setup: installing Debian packages:$missing" >&2
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends $missing >&2
fi

if ! command -v cargo >/dev/null 2>&1 && [ ! -x "$HOME/.cargo/bin/cargo" ]; then
    echo "setup: installing Rust (rustup, stable)" >&2
    if ! command -v curl >/dev/null 2>&1; then
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq curl ca-certificates >&2
    fi
    curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal >&2
fi

# The glTF export's tests run the Khronos glTF Validator (npm package gltf-validator) and
# three.js (npm package three, whose GLTFLoader plays the export in scripts/three_pose.mjs),
# both pinned in scripts/package.json and package-lock.json, with Node: Debian's nodejs and npm
# when there is no node or npm, and the packages into scripts/node_modules (ignored by git) when
# one of them is not there yet.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    echo "setup: installing Debian packages: nodejs npm" >&2
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends nodejs npm >&2
fi
scripts_dir=$(cd "$(dirname "$0")" && pwd)
if [ ! -f "$scripts_dir/node_modules/gltf-validator/package.json" ] ||
    [ ! -f "$scripts_dir/node_modules/three/package.json" ]; then
    echo "setup: installing the glTF validator and three.js (npm gltf-validator, three) into scripts/node_modules" >&2
    (cd "$scripts_dir" && npm ci --no-audit --no-fund --loglevel=error >&2)
fi
