//! With the `python` feature (the wheel), build the FMUs' C library (`rust/fmi/`, a cdylib with
//! no Python inside) in a target directory of its own and hand its path to the Python module,
//! which embeds the binary so that exporting an FMU needs no Rust toolchain.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

/// FMI's platform folders for a Rust target (3.0's, and 2.0's where the standard names one), and
/// the shared library's file name there.
fn platform(target: &str, os: &str) -> (String, &'static str, &'static str) {
    let arch = target.split('-').next().unwrap_or_default();
    let fmi3_os = match os {
        "macos" => "darwin",
        other => other,
    };
    let fmi2 = match (arch, os) {
        ("x86_64", "linux") => "linux64",
        ("x86_64", "macos") => "darwin64",
        ("x86_64", "windows") => "win64",
        _ => "",
    };
    let file = match os {
        "macos" => "libembcore_fmi.dylib",
        "windows" => "embcore_fmi.dll",
        _ => "libembcore_fmi.so",
    };
    (format!("{arch}-{fmi3_os}"), fmi2, file)
}

/// Whether the FMU crate is a member of this workspace (a clone), so that the lock file pins its
/// dependencies. In an sdist maturin has dropped the workspace: the crate is then a workspace of
/// its own, started from this lock file's versions.
fn in_workspace(root: &Path) -> bool {
    std::fs::read_to_string(root.join("Cargo.toml")).is_ok_and(|manifest| manifest.contains("[workspace]") && manifest.contains("\"rust/fmi\""))
}

/// One git command in the crate's folder; `None` outside a git checkout (an sdist) or without git.
fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).current_dir(env::var_os("CARGO_MANIFEST_DIR")?).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The commit the wheel is built from, `-dirty` when tracked files differ from it, `unknown`
/// outside a git checkout. The build script reruns when HEAD, the branch it names or the index
/// moves.
fn git_hash() -> String {
    let Some(hash) = git(&["rev-parse", "HEAD"]) else {
        return "unknown".into();
    };
    for file in ["HEAD", "index"] {
        if let Some(path) = git(&["rev-parse", "--path-format=absolute", "--git-path", file]) {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
        if let Some(path) = git(&["rev-parse", "--path-format=absolute", "--git-path", &branch]) {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    if dirty { format!("{hash}-dirty") } else { hash }
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    // EMBCORE_FMI_INNER marks the inner build below, which must not start another.
    if env::var_os("CARGO_FEATURE_PYTHON").is_none() || env::var_os("EMBCORE_FMI_INNER").is_some() {
        return;
    }
    for path in ["rust", "Cargo.toml", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={path}");
    }
    println!("cargo:rustc-env=EMBCORE_GIT_HASH={}", git_hash());
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    // OUT_DIR is <target>[/<triple>]/<profile>/build/<package>-<hash>/out.
    let profile_dir = out.ancestors().nth(3).expect("OUT_DIR lies in a profile directory");
    let profile = profile_dir.file_name().and_then(|n| n.to_str()).expect("a profile name").to_string();
    let (host, target) = (env::var("HOST").unwrap_or_default(), env::var("TARGET").unwrap_or_default());
    let target_root = if host == target { profile_dir.parent() } else { profile_dir.parent().and_then(|p| p.parent()) };
    let fmi_target = target_root.expect("a target directory").join("fmi");
    let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let manifest = root.join("rust").join("fmi").join("Cargo.toml");
    let mut cargo = Command::new(env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cargo.args(["build", "--lib"]);
    if in_workspace(&root) {
        cargo.arg("--locked");
    } else {
        let own = root.join("rust").join("fmi").join("Cargo.lock");
        if !own.exists() {
            std::fs::copy(root.join("Cargo.lock"), &own).expect("the sdist carries Cargo.lock");
        }
    }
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
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    for var in [
        "CARGO_TARGET_DIR", "CARGO_ENCODED_RUSTFLAGS", "RUSTFLAGS", "CARGO_BUILD_TARGET", "OUT_DIR", "TARGET", "HOST", "PROFILE",
        "OPT_LEVEL", "DEBUG", "NUM_JOBS", "RUSTC_WRAPPER", "RUSTC_WORKSPACE_WRAPPER", "CARGO_MANIFEST_DIR", "CARGO_PKG_NAME",
    ] {
        cargo.env_remove(var);
    }
    cargo.env("EMBCORE_FMI_INNER", "1");
    // The inner build's stdout would be read as this script's directives.
    cargo.stdout(std::io::stderr());
    let status = cargo.status().expect("cargo runs");
    assert!(status.success(), "building the FMU library (rust/fmi) failed");
    // The dev profile builds into `debug`, every other profile into its own name.
    let built_in = if host == target { fmi_target.join(&profile) } else { fmi_target.join(&target).join(&profile) };
    let (fmi3, fmi2, file) = platform(&target, &os);
    let library = built_in.join(file);
    println!("cargo:rerun-if-changed={}", library.display());
    println!("cargo:rustc-env=EMBCORE_FMI_LIBRARY={}", library.display());
    println!("cargo:rustc-env=EMBCORE_FMI_PLATFORM3={fmi3}");
    println!("cargo:rustc-env=EMBCORE_FMI_PLATFORM2={fmi2}");
    println!("cargo:rustc-env=EMBCORE_FMI_EXTENSION={}", file.rsplit('.').next().unwrap_or("so"));
}
