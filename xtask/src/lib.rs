//! What `cargo xtask` and the end-to-end tests share: building the STM32F405 firmware and
//! running it under QEMU on a pseudo-terminal ([`qemu`]), and big generated CAM programs
//! ([`cam`]). Development tooling, not part of
//! paw's libraries (it calls `cargo build`).

pub mod cam;
pub mod qemu;
