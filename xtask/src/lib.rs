//! What `cargo xtask` and the end-to-end tests share: building the STM32F405 firmware and
//! running it under QEMU on a pseudo-terminal ([`qemu`]), big generated CAM programs
//! ([`cam`]) and S-curve solve times beside Ruckig's ([`ruckig`]). Development tooling, not part of
//! paw's libraries (it calls `cargo build`).

pub mod cam;
pub mod qemu;
pub mod ruckig;
