//! If anything pulls `std` into polypack-core, this fails to link with a duplicate
//! `panic_impl` lang item. Build with `cargo build --manifest-path nostd-check/Cargo.toml --release`.
#![no_std]
#![no_main]

use polypack_core::hash::Fnv1a;

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {}
}

/// Entry point (never run; the binary only has to link).
#[no_mangle]
pub extern "C" fn _start() -> ! {
    let mut h = Fnv1a::default();
    h.write(b"polypack");
    core::hint::black_box(h.finish());
    let r = [polypack_core::Length::from_bits(1 << 31)];
    let m = [polypack_core::Ratio::ONE];
    let spec = polypack_core::ModelSpec {
        radii: &r,
        masses: &m,
        box_x: polypack_core::Length::from_num(8),
        box_y: polypack_core::Length::from_num(8),
        damping: polypack_core::Ratio::ZERO,
        damping_ratio_cap: polypack_core::Ratio::ZERO,
        drag: polypack_core::Ratio::ZERO,
        dt: polypack_core::Ratio::from_bits(1 << 28),
        skin: polypack_core::Length::from_bits(1 << 29),
        wall_mass: polypack_core::Ratio::from_num(100),
        wall_load: polypack_core::Force::ZERO,
        wall_speed_cap: polypack_core::Speed::ZERO,
        gravity_kick: polypack_core::Speed::ZERO,
    };
    core::hint::black_box(polypack_core::Model::new(&spec).is_ok());
    loop {}
}

/// The prebuilt `core` references an unwinding personality even with `panic = "abort"`;
/// nothing ever unwinds here.
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}
