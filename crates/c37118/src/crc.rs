//! CRC-CCITT as C37.118.2-2011 §6.2 and Annex B define it: polynomial x¹⁶ + x¹² + x⁵ + 1 (0x1021),
//! initial value 0xFFFF, no reflection, no final XOR ("CRC-16/CCITT-FALSE").

/// The checksum of `bytes` (a whole frame except its last two bytes).
pub fn crc_ccitt(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_value_of_the_crc_catalogue() {
        // CRC-16/CCITT-FALSE's published check value (Greg Cook's CRC catalogue): "123456789".
        assert_eq!(crc_ccitt(b"123456789"), 0x29B1);
        assert_eq!(crc_ccitt(b""), 0xFFFF);
    }
}
