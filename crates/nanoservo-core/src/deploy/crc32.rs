//! CRC-32 as zlib, PNG and Ethernet compute it (CRC-32/ISO-HDLC: reflected polynomial
//! `0xEDB88320`, initial value and final XOR `0xFFFFFFFF`), the checksum of an export file.
//! Table-driven, the table built at compile time; 16 lines are not worth a dependency.

const TABLE: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// CRC-32/ISO-HDLC of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c = TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    c ^ 0xFFFF_FFFF
}

#[cfg(test)]
mod tests {
    use super::crc32;

    #[test]
    fn catalogue_check_values() {
        // the check value of the CRC catalogue (Greg Cook's "CRC RevEng") for CRC-32/ISO-HDLC,
        // and two values any zlib gives (`zlib.crc32(b"")`, `zlib.crc32(b"a")`)
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        assert_eq!(crc32(b"a"), 0xE8B7_BE43);
    }
}
