//! NumPy `.npz` archives: `.npy` arrays (format 1.0, little-endian) in an uncompressed zip.
//!
//! Written by hand rather than with a zip crate: an archive of stored entries is a few
//! fixed headers and a CRC-32, and writing it here fixes every byte (entry times are the zip
//! epoch, 1980-01-01 00:00), so the same packing gives the same file. `numpy.load` reads it
//! (`tests/readers/check.py`).

use std::io;

/// One array: its NumPy type, shape and little-endian data.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// Entry name without `.npy`.
    pub name: &'static str,
    /// NumPy type string (`<f8`, `<i8`, `|b1`, `<U24`, ...).
    descr: String,
    /// Shape (empty for a scalar).
    shape: Vec<usize>,
    /// Data, C order.
    data: Vec<u8>,
}

impl Array {
    /// `f64` values of the given shape.
    pub fn f64(name: &'static str, shape: &[usize], values: &[f64]) -> Array {
        Array {
            name,
            descr: "<f8".into(),
            shape: shape.to_vec(),
            data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }

    /// `i64` values of the given shape.
    pub fn i64(name: &'static str, shape: &[usize], values: &[i64]) -> Array {
        Array {
            name,
            descr: "<i8".into(),
            shape: shape.to_vec(),
            data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }

    /// Booleans of the given shape.
    pub fn bool(name: &'static str, shape: &[usize], values: &[bool]) -> Array {
        Array {
            name,
            descr: "|b1".into(),
            shape: shape.to_vec(),
            data: values.iter().map(|&v| u8::from(v)).collect(),
        }
    }

    /// A scalar string (NumPy's fixed-width UTF-32).
    pub fn text(name: &'static str, s: &str) -> Array {
        let chars: Vec<char> = s.chars().collect();
        Array {
            name,
            descr: format!("<U{}", chars.len().max(1)),
            shape: vec![],
            data: if chars.is_empty() {
                vec![0; 4]
            } else {
                chars
                    .iter()
                    .flat_map(|&c| (c as u32).to_le_bytes())
                    .collect()
            },
        }
    }

    /// The `.npy` file: magic, version 1.0, the header dict padded so the data starts on a
    /// 64-byte boundary, the data.
    fn npy(&self) -> Vec<u8> {
        let shape = match self.shape.as_slice() {
            [] => "()".to_string(),
            [n] => format!("({n},)"),
            dims => format!(
                "({})",
                dims.iter()
                    .map(|d| d.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let mut header = format!(
            "{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}",
            self.descr
        );
        // 10 bytes of magic, version and length before the header, which ends in '\n'.
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = Vec::with_capacity(10 + header.len() + self.data.len());
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(&self.data);
        out
    }
}

/// CRC-32 (IEEE 802.3, the zip checksum).
fn crc32(bytes: &[u8]) -> u32 {
    let mut table = [0u32; 256];
    for (i, t) in table.iter_mut().enumerate() {
        let mut c = i as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
        *t = c;
    }
    !bytes.iter().fold(!0u32, |c, &b| {
        table[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8)
    })
}

/// The zip epoch (1980-01-01 00:00) as MS-DOS time and date: every entry's time.
const DOS_TIME: u16 = 0;
const DOS_DATE: u16 = (1 << 5) | 1;

/// The `.npz` bytes of `arrays` (stored, not compressed). Refuses an archive past the
/// 4 GiB of a zip without its 64-bit extension.
pub fn archive(arrays: &[Array]) -> io::Result<Vec<u8>> {
    let too_big = || io::Error::other("an .npz past 4 GiB (a zip without ZIP64)");
    let mut out = Vec::new();
    let mut central = Vec::new();
    for a in arrays {
        let name = format!("{}.npy", a.name);
        let data = a.npy();
        let (crc, size) = (
            crc32(&data),
            u32::try_from(data.len()).map_err(|_| too_big())?,
        );
        let offset = u32::try_from(out.len()).map_err(|_| too_big())?;
        let common = |v: &mut Vec<u8>| {
            v.extend_from_slice(&20u16.to_le_bytes()); // version needed: 2.0
            v.extend_from_slice(&0u16.to_le_bytes()); // flags
            v.extend_from_slice(&0u16.to_le_bytes()); // stored
            v.extend_from_slice(&DOS_TIME.to_le_bytes());
            v.extend_from_slice(&DOS_DATE.to_le_bytes());
            v.extend_from_slice(&crc.to_le_bytes());
            v.extend_from_slice(&size.to_le_bytes());
            v.extend_from_slice(&size.to_le_bytes());
            v.extend_from_slice(&(name.len() as u16).to_le_bytes());
            v.extend_from_slice(&0u16.to_le_bytes()); // extra field length
        };
        out.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        common(&mut out);
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(&data);
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&20u16.to_le_bytes()); // made by: 2.0
        common(&mut central);
        central.extend_from_slice(&0u16.to_le_bytes()); // comment length
        central.extend_from_slice(&0u16.to_le_bytes()); // disk
        central.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
        central.extend_from_slice(&0u32.to_le_bytes()); // external attributes
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(name.as_bytes());
    }
    let start = u32::try_from(out.len()).map_err(|_| too_big())?;
    let length = u32::try_from(central.len()).map_err(|_| too_big())?;
    let entries = u16::try_from(arrays.len()).map_err(|_| too_big())?;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes()); // this disk
    out.extend_from_slice(&0u16.to_le_bytes()); // disk of the directory
    out.extend_from_slice(&entries.to_le_bytes());
    out.extend_from_slice(&entries.to_le_bytes());
    out.extend_from_slice(&length.to_le_bytes());
    out.extend_from_slice(&start.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes()); // comment length
    u32::try_from(out.len()).map_err(|_| too_big())?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_of_the_check_string() {
        // The standard check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn npy_headers_align_the_data_and_state_the_shape() {
        let a = Array::f64("x", &[2, 3], &[0.0; 6]).npy();
        assert_eq!(&a[..8], b"\x93NUMPY\x01\x00");
        let len = u16::from_le_bytes([a[8], a[9]]) as usize;
        assert_eq!((10 + len) % 64, 0);
        let header = std::str::from_utf8(&a[10..10 + len]).expect("ascii");
        assert!(header.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"));
        assert!(header.ends_with('\n'));
        assert_eq!(a.len(), 10 + len + 48);
        let s = Array::text("u", "SI").npy();
        assert!(std::str::from_utf8(&s[10..])
            .unwrap_or("")
            .contains("'<U2'"));
    }

    #[test]
    fn an_archive_lists_its_entries_and_is_the_same_bytes_twice() {
        let arrays = [
            Array::i64("n", &[3], &[1, 2, 3]),
            Array::bool("p", &[2], &[true, false]),
        ];
        let z = archive(&arrays).expect("archive");
        assert_eq!(z, archive(&arrays).expect("archive"));
        // End of central directory: two entries.
        let end = z.len() - 22;
        assert_eq!(&z[end..end + 4], &0x0605_4b50u32.to_le_bytes());
        assert_eq!(u16::from_le_bytes([z[end + 10], z[end + 11]]), 2);
        assert_eq!(&z[..4], &0x0403_4b50u32.to_le_bytes());
        assert!(z.windows(5).any(|w| w == b"n.npy"));
    }
}
