//! With the `firmware-sim` feature, compiles the small C face on simavr that runs the firmware
//! in a simulated ATmega328P (firmware/sim/simavr_shim.c) and links Debian's libsimavr.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    #[cfg(feature = "firmware-sim")]
    firmware_sim();
}

#[cfg(feature = "firmware-sim")]
fn firmware_sim() {
    let shim = "firmware/sim/simavr_shim.c";
    println!("cargo:rerun-if-changed={shim}");
    let header = std::path::Path::new("/usr/include/simavr/sim_avr.h");
    if !header.exists() {
        panic!(
            "the firmware-sim feature needs simavr's headers and library, which {} lacks; \
             install them with:\n  apt-get install -y simavr libsimavr-dev libelf-dev",
            header.display()
        );
    }
    cc::Build::new()
        .file(shim)
        .flag_if_supported("-Wall")
        .flag_if_supported("-Wextra")
        .warnings_into_errors(true)
        .compile("robofish_simavr_shim");
    println!("cargo:rustc-link-lib=simavr");
    println!("cargo:rustc-link-lib=elf");
}
