//! With the `python` feature (the wheel), build the FMUs' C library (`rust/fmi/`, a cdylib with
//! no Python inside) in a target directory of its own and hand its path to the Python module,
//! which embeds the binary so that exporting an FMU needs no Rust toolchain.

use std::env;
use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    // EMBCORE_FMI_INNER marks the inner build below, which must not start another.
    if env::var_os("CARGO_FEATURE_PYTHON").is_none() || env::var_os("EMBCORE_FMI_INNER").is_some() {
        return;
    }
    for path in ["rust", "Cargo.toml", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={path}");
    }
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    // OUT_DIR is <target>[/<triple>]/<profile>/build/<package>-<hash>/out.
    let profile_dir = out.ancestors().nth(3).expect("OUT_DIR lies in a profile directory");
    let profile = profile_dir.file_name().and_then(|n| n.to_str()).expect("a profile name").to_string();
    let (host, target) = (env::var("HOST").unwrap_or_default(), env::var("TARGET").unwrap_or_default());
    let target_root = if host == target { profile_dir.parent() } else { profile_dir.parent().and_then(|p| p.parent()) };
    let fmi_target = target_root.expect("a target directory").join("fmi");
    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR")).join("Cargo.toml");
    let mut cargo = Command::new(env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cargo.args(["build", "--package", "embcore-fmi", "--lib", "--locked"]);
    cargo.arg("--profile").arg(if profile == "debug" { "dev" } else { &profile });
    cargo.arg("--manifest-path").arg(&manifest).arg("--target-dir").arg(&fmi_target);
    if host != target {
        cargo.arg("--target").arg(&target);
    }
    // The outer build's settings are not the C library's: above all its features (an inherited
    // CARGO_FEATURE_PYTHON would make the inner build script build the library again, forever).
    for (var, _) in env::vars_os() {
        let name = var.to_string_lossy();
        if name.starts_with("CARGO_FEATURE_") || name.starts_with("CARGO_CFG_") || name.starts_with("PYO3_") {
            cargo.env_remove(&var);
        }
    }
    for var in ["CARGO_TARGET_DIR", "CARGO_ENCODED_RUSTFLAGS", "RUSTFLAGS", "CARGO_BUILD_TARGET", "OUT_DIR", "TARGET", "HOST", "PROFILE", "OPT_LEVEL", "DEBUG", "NUM_JOBS", "RUSTC_WRAPPER", "CARGO_MANIFEST_DIR", "CARGO_PKG_NAME"] {
        cargo.env_remove(var);
    }
    cargo.env("EMBCORE_FMI_INNER", "1");
    let status = cargo.status().expect("cargo runs");
    assert!(status.success(), "building the FMU library (rust/fmi) failed");
    // The dev profile builds into `debug`, every other profile into its own name.
    let built_in = if host == target { fmi_target.join(&profile) } else { fmi_target.join(&target).join(&profile) };
    let library = built_in.join("libembcore_fmi.so");
    println!("cargo:rustc-env=EMBCORE_FMI_LIBRARY={}", library.display());
}
