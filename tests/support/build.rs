//! Compiles the C logger. It is C because `fmi2CallbackLogger` is variadic, which a Rust
//! function cannot be on stable.

fn main() {
    let logger = "../c/test_logger.c";
    println!("cargo:rerun-if-changed={logger}");
    println!("cargo:rerun-if-changed=../../fmi-headers");
    cc::Build::new()
        .file(logger)
        .include("../../fmi-headers")
        .std("c99")
        .warnings(true)
        .extra_warnings(true)
        .warnings_into_errors(true)
        .compile("fmi_test_logger");
}
