fn main() {
    // No C runtime: the binary provides `_start` itself.
    println!("cargo:rustc-link-arg-bins=-nostartfiles");
    println!("cargo:rustc-link-arg-bins=-static");
    // memcpy and memset come from the C library; the core itself links nothing else.
    println!("cargo:rustc-link-arg-bins=-lc");
}
