//! The template file format: a stored iris code, versioned and checksummed.
//!
//! Layout (all integers little-endian):
//!
//! | bytes | field |
//! |---|---|
//! | 8 | magic `WFIRIS\0T` |
//! | 2 | format version (1) |
//! | 2 | length D of the encoder descriptor |
//! | D | encoder descriptor, UTF-8 (every parameter that changes the code) |
//! | 2, 2, 1 | rows, cols, bits per cell |
//! | 4 | number W of u64 words in the code (the mask has as many) |
//! | 8·W | code words |
//! | 8·W | mask words |
//! | 4 | CRC-32 (IEEE) of everything before it |

use crate::code::IrisCode;
use crate::error::{IrisError, Result};

pub const MAGIC: &[u8; 8] = b"WFIRIS\0T";
pub const VERSION: u16 = 1;

/// A code with the descriptor of the encoder that made it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Template {
    pub encoder: String,
    pub code: IrisCode,
}

impl Template {
    pub fn to_bytes(&self) -> Vec<u8> {
        let c = &self.code;
        let d = self.encoder.as_bytes();
        let mut out = Vec::with_capacity(32 + d.len() + 16 * c.code_words().len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(d.len() as u16).to_le_bytes());
        out.extend_from_slice(d);
        out.extend_from_slice(&(c.rows() as u16).to_le_bytes());
        out.extend_from_slice(&(c.cols() as u16).to_le_bytes());
        out.push(c.bits_per_cell() as u8);
        out.extend_from_slice(&(c.code_words().len() as u32).to_le_bytes());
        for w in c.code_words().iter().chain(c.mask_words()) {
            out.extend_from_slice(&w.to_le_bytes());
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let bad = |m: &str| IrisError::Template(m.to_string());
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(bad("not a wfiris template (bad magic)"));
        }
        if bytes.len() < MAGIC.len() + 4 + 4 {
            return Err(bad("truncated"));
        }
        let (body, crc) = bytes.split_at(bytes.len() - 4);
        let mut r = Reader {
            b: body,
            at: MAGIC.len(),
        };
        let version = r.u16()?;
        if version != VERSION {
            return Err(IrisError::Template(format!(
                "format version {version} is not supported (this build reads {VERSION})"
            )));
        }
        let stored = u32::from_le_bytes(crc.try_into().expect("4 bytes"));
        if crc32fast::hash(body) != stored {
            return Err(bad("checksum mismatch (damaged or truncated)"));
        }
        let dlen = r.u16()? as usize;
        let encoder = String::from_utf8(r.take(dlen)?.to_vec())
            .map_err(|_| bad("encoder descriptor is not UTF-8"))?;
        let rows = r.u16()? as usize;
        let cols = r.u16()? as usize;
        let bpc = r.take(1)?[0] as usize;
        let words = r.u32()? as usize;
        if rows == 0
            || cols == 0
            || bpc == 0
            || words > 1 << 16
            || words as u64 != rows as u64 * (cols as u64 * bpc as u64).div_ceil(64)
        {
            return Err(bad("implausible code dimensions"));
        }
        let mut read_words = |n: usize| -> Result<Vec<u64>> {
            (0..n)
                .map(|_| Ok(u64::from_le_bytes(r.take(8)?.try_into().expect("8 bytes"))))
                .collect()
        };
        let code = read_words(words)?;
        let mask = read_words(words)?;
        if r.at != body.len() {
            return Err(bad("trailing bytes after the mask"));
        }
        Ok(Template {
            encoder,
            code: IrisCode::from_words(rows, cols, bpc, code, mask)?,
        })
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| IrisError::Template("truncated".into()))?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(
            self.take(2)?.try_into().expect("2 bytes"),
        ))
    }

    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Template {
        let mut code = IrisCode::new(8, 128, 2);
        for c in 0..128 {
            code.set(c % 8, c, c % 2, c % 3 == 0, c % 5 != 0);
        }
        Template {
            encoder: "log-gabor;f0=16".into(),
            code,
        }
    }

    #[test]
    fn round_trips() {
        let t = sample();
        assert_eq!(Template::from_bytes(&t.to_bytes()).unwrap(), t);
    }

    #[test]
    fn damage_of_any_kind_is_an_error() {
        let bytes = sample().to_bytes();
        for cut in [0, 5, 12, bytes.len() / 2, bytes.len() - 1] {
            assert!(Template::from_bytes(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        for i in [10, 20, bytes.len() / 2, bytes.len() - 2] {
            let mut b = bytes.clone();
            b[i] ^= 0x40;
            let e = Template::from_bytes(&b).unwrap_err().to_string();
            assert!(e.starts_with("template:"), "{e}");
        }
        let e = Template::from_bytes(b"\x89PNG\r\n\x1a\n....")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad magic"), "{e}");
        let mut v2 = bytes.clone();
        v2[8] = 2;
        let n = v2.len() - 4;
        let crc = crc32fast::hash(&v2[..n]);
        v2[n..].copy_from_slice(&crc.to_le_bytes());
        assert!(Template::from_bytes(&v2)
            .unwrap_err()
            .to_string()
            .contains("version 2"));
    }
}
