//! Properties of the template file format, for any code of the sizes the encoders make and any descriptor:
//! writing then reading gives back exactly the template; and since every byte is covered by the magic, the version
//! or the CRC-32 (which detects every error burst up to 32 bits), changing any single byte or cutting the file
//! anywhere is an error — never a panic and never a different template.

use proptest::prelude::*;
use wfiris_iris::template::Template;
use wfiris_iris::IrisCode;

/// (rows, cols) of the encoders' codes: 2048, 4096, 8192 and 16384 bits at 2 bits a cell.
const GRIDS: [(usize, usize); 4] = [(8, 128), (8, 256), (16, 256), (16, 512)];

/// A code with the given bits and validity, cell by cell.
fn code_from(rows: usize, cols: usize, bits: &[(bool, bool)]) -> IrisCode {
    let mut code = IrisCode::new(rows, cols, 2);
    let mut it = bits.iter().cycle();
    for row in 0..rows {
        for col in 0..cols {
            for bit in 0..2 {
                let &(value, valid) = it.next().expect("a cycle never ends");
                code.set(row, col, bit, value, valid);
            }
        }
    }
    code
}

fn template_strategy() -> impl Strategy<Value = Template> {
    (
        0..GRIDS.len(),
        prop::collection::vec(any::<(bool, bool)>(), 1..4096),
        any::<u64>(),
        "\\PC{0,80}",
    )
        .prop_map(|(grid, bits, salt, encoder)| {
            let (rows, cols) = GRIDS[grid];
            // Cycling the random bits would repeat with a short period; mix in a per-cell pseudo-random flip.
            let mut code = code_from(rows, cols, &bits);
            let mut x = salt | 1;
            for row in 0..rows {
                for col in 0..cols {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    let (v, m) = code.get(row, col, (x & 1) as usize);
                    code.set(row, col, (x & 1) as usize, v ^ (x & 2 != 0), m);
                }
            }
            Template { encoder, code }
        })
}

/// Every bit and mask bit, read through the public accessors.
fn cells(code: &IrisCode) -> Vec<(bool, bool)> {
    let mut out = Vec::with_capacity(code.len_bits());
    for row in 0..code.rows() {
        for col in 0..code.cols() {
            for bit in 0..code.bits_per_cell() {
                out.push(code.get(row, col, bit));
            }
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn templates_round_trip_exactly(t in template_strategy()) {
        let bytes = t.to_bytes();
        let back = Template::from_bytes(&bytes).unwrap();
        prop_assert_eq!(&back.encoder, &t.encoder);
        prop_assert_eq!(
            (back.code.rows(), back.code.cols(), back.code.bits_per_cell()),
            (t.code.rows(), t.code.cols(), 2)
        );
        prop_assert_eq!(cells(&back.code), cells(&t.code));
        prop_assert_eq!(back.code.valid_bits(), t.code.valid_bits());
        prop_assert_eq!(&back, &t);
        // Writing what was read gives the same bytes.
        prop_assert_eq!(back.to_bytes(), bytes);
    }

    #[test]
    fn any_changed_byte_is_an_error(t in template_strategy(), at in any::<prop::sample::Index>(), flip in 1u8..=255) {
        let mut bytes = t.to_bytes();
        let i = at.index(bytes.len());
        bytes[i] ^= flip;
        let r = Template::from_bytes(&bytes);
        prop_assert!(r.is_err(), "byte {} of {} xor {:#04x} was accepted: {:?}", i, bytes.len(), flip, r);
    }

    #[test]
    fn any_truncation_is_an_error(t in template_strategy(), at in any::<prop::sample::Index>()) {
        let bytes = t.to_bytes();
        let cut = at.index(bytes.len());
        let r = Template::from_bytes(&bytes[..cut]);
        prop_assert!(r.is_err(), "cut at {} of {} was accepted: {:?}", cut, bytes.len(), r);
    }

    #[test]
    fn extra_bytes_are_an_error(t in template_strategy(), extra in prop::collection::vec(any::<u8>(), 1..16)) {
        let mut bytes = t.to_bytes();
        bytes.extend_from_slice(&extra);
        prop_assert!(Template::from_bytes(&bytes).is_err());
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..256)) {
        // Anything may come back from a random file, but only an error or a template that writes back the same.
        if let Ok(t) = Template::from_bytes(&bytes) {
            prop_assert_eq!(t.to_bytes(), bytes);
        }
    }
}

/// A file with a correct header and checksum around `fields` (descriptor length onwards): what a careless or hostile
/// writer could produce, since a CRC is no protection against a file made on purpose.
fn forged(fields: &[u8]) -> Vec<u8> {
    let mut bytes = b"WFIRIS\0T".to_vec();
    bytes.extend_from_slice(&1u16.to_le_bytes());
    bytes.extend_from_slice(fields);
    let crc = crc32fast::hash(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    bytes
}

/// The fields after the version: descriptor, dimensions, word count and `words_given` code and mask words.
fn fields(
    descriptor: &str,
    rows: u16,
    cols: u16,
    bits_per_cell: u8,
    words: u32,
    words_given: usize,
) -> Vec<u8> {
    let mut f = (descriptor.len() as u16).to_le_bytes().to_vec();
    f.extend_from_slice(descriptor.as_bytes());
    f.extend_from_slice(&rows.to_le_bytes());
    f.extend_from_slice(&cols.to_le_bytes());
    f.push(bits_per_cell);
    f.extend_from_slice(&words.to_le_bytes());
    for i in 0..2 * words_given {
        f.extend_from_slice(&(i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15).to_le_bytes());
    }
    f
}

#[test]
fn the_forging_helper_makes_readable_templates() {
    // 8 × 128 × 2 bits = 4 words a row, 32 in all.
    let t = Template::from_bytes(&forged(&fields("x", 8, 128, 2, 32, 32))).unwrap();
    assert_eq!(
        (t.code.rows(), t.code.cols(), t.code.bits_per_cell()),
        (8, 128, 2)
    );
    assert_eq!(t.encoder, "x");
}

#[test]
fn forged_dimensions_that_disagree_with_the_word_count_are_an_error() {
    // The header claims 65535 × 65535 cells of 255 bits (≈ 137 GB of words) but carries none: this must be refused,
    // not allocated.
    for (rows, cols, bpc, words) in [
        (65535u16, 65535u16, 255u8, 0u32),
        (65535, 65535, 255, 1),
        (8, 128, 2, 31),
        (8, 128, 2, 33),
        (1, 1, 1, 0),
    ] {
        let bytes = forged(&fields("forged", rows, cols, bpc, words, words as usize));
        assert!(
            Template::from_bytes(&bytes).is_err(),
            "{rows}×{cols}×{bpc} with {words} words was accepted"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn forged_headers_never_panic(
        rows in any::<u16>(),
        cols in any::<u16>(),
        bpc in any::<u8>(),
        words in 0u32..64,
        words_given in 0usize..64,
    ) {
        let bytes = forged(&fields("forged", rows, cols, bpc, words, words_given));
        // An error, or a template that is what the header says and writes back the same bytes.
        if let Ok(t) = Template::from_bytes(&bytes) {
            prop_assert_eq!((t.code.rows(), t.code.cols(), t.code.bits_per_cell()), (rows as usize, cols as usize, bpc as usize));
            prop_assert_eq!(t.code.code_words().len(), words as usize);
            prop_assert_eq!(t.to_bytes(), bytes);
        }
    }
}

#[test]
fn every_cut_of_the_largest_code_is_an_error() {
    let (rows, cols) = GRIDS[GRIDS.len() - 1];
    let bits: Vec<(bool, bool)> = (0..97).map(|i| (i % 3 == 0, i % 7 != 0)).collect();
    let t = Template {
        encoder: "hilbert;f0=16;bands=3;rows=16;cols=512;angular=512;fragile=0.2".into(),
        code: code_from(rows, cols, &bits),
    };
    let bytes = t.to_bytes();
    for cut in 0..bytes.len() {
        assert!(Template::from_bytes(&bytes[..cut]).is_err(), "cut at {cut}");
    }
    assert_eq!(Template::from_bytes(&bytes).unwrap(), t);
}
