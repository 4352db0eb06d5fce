//! Compiles the C logger shim: the FMI 2.0 logger callback is variadic, which stable Rust cannot define.

fn main() {
    println!("cargo::rerun-if-changed=csrc/logger.c");
    cc::Build::new()
        .file("csrc/logger.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("fmi_master_logger");
}
