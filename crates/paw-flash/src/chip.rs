//! The STM32F405's facts that flashing depends on, in one place: where its flash is, how it
//! is divided into sectors, the product ID its bootloader reports, and AN3155's answer bytes.
//! The flashing client and the simulated bootloader (`paw_sim::bootloader`) both read them.

/// AN3155 acknowledge.
pub const ACK: u8 = 0x79;
/// AN3155 negative acknowledge.
pub const NACK: u8 = 0x1F;
/// Start of the main flash.
pub const FLASH_BASE: u32 = 0x0800_0000;
/// Size of the STM32F405's flash.
pub const FLASH_SIZE: u32 = 1024 * 1024;
/// The STM32F405/407's product ID, as Get ID reports it.
pub const STM32F40X_PID: u16 = 0x0413;

/// Start and size of each flash sector: 4 × 16 KiB, 64 KiB, 7 × 128 KiB (RM0090 table 5).
pub fn sectors() -> [(u32, u32); 12] {
    let k = 1024;
    let mut s = [(0, 0); 12];
    let mut addr = FLASH_BASE;
    for (i, slot) in s.iter_mut().enumerate() {
        let size = match i {
            0..=3 => 16 * k,
            4 => 64 * k,
            _ => 128 * k,
        };
        *slot = (addr, size);
        addr += size;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sectors_tile_the_whole_flash_without_a_gap() {
        let s = sectors();
        assert_eq!(s[0].0, FLASH_BASE);
        for w in s.windows(2) {
            assert_eq!(w[0].0 + w[0].1, w[1].0);
        }
        let last = s[11];
        assert_eq!(last.0 + last.1, FLASH_BASE + FLASH_SIZE);
    }
}
