//! Compiles every GLSL file in `shaders/` to SPIR-V in `OUT_DIR` with shaderc (STYLE 5), so
//! the program embeds its shaders instead of loading them by a path relative to the working
//! directory. A shader that does not compile fails the build with shaderc's message.

use std::path::{Path, PathBuf};

fn main() {
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let shader_dir = Path::new("shaders");
    println!("cargo:rerun-if-changed={}", shader_dir.display());
    let compiler = shaderc::Compiler::new().expect("shaderc could not start a compiler");
    let mut options = shaderc::CompileOptions::new().expect("shaderc could not make options");
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_0 as u32,
    );
    options.set_optimization_level(shaderc::OptimizationLevel::Performance);
    let mut entries: Vec<PathBuf> = std::fs::read_dir(shader_dir)
        .expect("the shaders/ directory is readable")
        .map(|entry| entry.expect("a readable directory entry").path())
        .collect();
    entries.sort();
    let mut failures = Vec::new();
    for path in entries {
        let kind = match path.extension().and_then(|e| e.to_str()) {
            Some("vert") => shaderc::ShaderKind::Vertex,
            Some("frag") => shaderc::ShaderKind::Fragment,
            Some("comp") => shaderc::ShaderKind::Compute,
            _ => continue,
        };
        println!("cargo:rerun-if-changed={}", path.display());
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .expect("shader file names are UTF-8");
        let source = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        match compiler.compile_into_spirv(&source, kind, name, "main", Some(&options)) {
            Ok(artifact) => {
                let target = out_dir.join(format!("{name}.spv"));
                std::fs::write(&target, artifact.as_binary_u8())
                    .unwrap_or_else(|e| panic!("cannot write {}: {e}", target.display()));
            }
            Err(err) => failures.push(format!("{}: {err}", path.display())),
        }
    }
    if !failures.is_empty() {
        // A build script fails the build by exiting non-zero; cargo shows this text.
        eprintln!("shader compilation failed:\n{}", failures.join("\n"));
        std::process::exit(1);
    }
}
