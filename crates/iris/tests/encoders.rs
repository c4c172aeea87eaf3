//! The encoders against analytic responses, not against their own earlier output.
//!
//! Facts used:
//! - the band-pass filters are real and even in frequency (zero phase) and keep only positive frequencies, so a pure
//!   sinusoid cos(kθ + φ) inside the pass band has the analytic response A·e^{i(kθ + φ)}, A > 0: the phase bits of a
//!   cell at θ_c are the signs of cos(kθ_c + φ) and sin(kθ_c + φ);
//! - the Hilbert encoder's three bands (f₀, f₀/2, f₀/4, one octave each side on a raised-cosine log scale) do not
//!   overlap at the other bands' centres, so a sum of three sinusoids at the band centres is seen one per band;
//! - the instantaneous frequency of cos(k₀θ + β·sin θ) is k₀ + β·cos θ cycles per revolution, so the Hilbert
//!   frequency bit is set where cos θ_c > 0 and clear where cos θ_c < 0;
//! - a rotation of the iris by a whole number of cells is a rotation of the code;
//! - texture marked invalid carries no bits; a texture without structure carries no bits at all; the fragile-bit
//!   mask hides the requested fraction of the weakest responses.

use std::f64::consts::TAU;

use wfiris_iris::{EncoderConfig, EncoderKind, IrisCode, IrisConfig, MatchConfig, Texture};

const ANGULAR: usize = 512;
const RADIAL: usize = 64;
const KINDS: [&str; 3] = ["log-gabor", "gabor", "hilbert"];

/// The one place that says how an encoder kind is chosen.
fn encoder_config(kind: &str) -> EncoderConfig {
    EncoderConfig {
        kind: kind.parse().expect("a known encoder"),
        ..Default::default()
    }
}

fn encode_with(cfg: &EncoderConfig, texture: &Texture) -> IrisCode {
    cfg.build(texture.angular)
        .expect("valid encoder settings")
        .encode(texture)
}

fn encode(kind: &str, texture: &Texture) -> IrisCode {
    encode_with(&encoder_config(kind), texture)
}

/// A fully valid texture whose sample in row `row` at θ = 2πj/angular is `f(row, θ)`.
fn texture(mut f: impl FnMut(usize, f64) -> f64) -> Texture {
    let mut values = Vec::with_capacity(ANGULAR * RADIAL);
    for row in 0..RADIAL {
        for j in 0..ANGULAR {
            values.push(f(row, TAU * j as f64 / ANGULAR as f64) as f32);
        }
    }
    Texture {
        angular: ANGULAR,
        radial: RADIAL,
        values,
        valid: vec![true; ANGULAR * RADIAL],
    }
}

/// Reproducible white noise in [−0.5, 0.5) (xorshift64*).
fn random_texture(seed: u64) -> Texture {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = move || {
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    texture(|_, _| next())
}

/// θ of the texture column that code cell `col` samples.
fn cell_theta(code: &IrisCode, col: usize) -> f64 {
    let step = ANGULAR / code.cols();
    TAU * (col * step) as f64 / ANGULAR as f64
}

/// Checks bit `bit` of code rows `rows` against `predict(θ_c)` wherever the bit is valid, and for cells where
/// `counted(θ_c)`, that at least `min_valid_fraction` of them are valid. Returns the number of valid bits checked.
fn check_bits(
    code: &IrisCode,
    rows: std::ops::Range<usize>,
    bit: usize,
    predict: impl Fn(f64) -> bool,
    counted: impl Fn(f64) -> bool,
    min_valid_fraction: f64,
    what: &str,
) -> usize {
    let (mut valid, mut cells, mut wrong) = (0, 0, Vec::new());
    for row in rows {
        for col in 0..code.cols() {
            let theta = cell_theta(code, col);
            let (value, ok) = code.get(row, col, bit);
            if !counted(theta) {
                continue;
            }
            cells += 1;
            if ok {
                valid += 1;
                if value != predict(theta) {
                    wrong.push((row, col));
                }
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{what}: {} of {valid} valid bits disagree with the analytic prediction, e.g. (row, col) {:?}",
        wrong.len(),
        &wrong[..wrong.len().min(8)]
    );
    let fraction = valid as f64 / cells.max(1) as f64;
    assert!(
        fraction >= min_valid_fraction,
        "{what}: only {valid} of {cells} bits valid"
    );
    valid
}

/// Code rows of each Hilbert band, fine to coarse: 1/2, 1/4, the rest.
fn hilbert_band_rows(rows: usize) -> [std::ops::Range<usize>; 3] {
    let (a, b) = (rows / 2, rows / 4);
    [0..a, a..a + b, a + b..rows]
}

#[test]
fn phase_bits_of_a_sinusoid_are_the_signs_of_its_analytic_signal() {
    for kind in ["log-gabor", "gabor"] {
        // The centre frequency and two off-centre ones still well inside the pass band: the filters are zero-phase,
        // so the response phase is the input's whatever the gain.
        for k_cycles in [16.0, 13.0, 19.0] {
            for phase_rad in [0.3, 2.0, -2.5] {
                let tex = texture(|_, t| (k_cycles * t + phase_rad).cos());
                let code = encode(kind, &tex);
                let what = format!("{kind}, {k_cycles} cycles, phase {phase_rad}");
                let all = |_: f64| true;
                check_bits(
                    &code,
                    0..code.rows(),
                    0,
                    |t| (k_cycles * t + phase_rad).cos() > 0.0,
                    all,
                    0.7,
                    &format!("{what}, Re bit"),
                );
                check_bits(
                    &code,
                    0..code.rows(),
                    1,
                    |t| (k_cycles * t + phase_rad).sin() > 0.0,
                    all,
                    0.7,
                    &format!("{what}, Im bit"),
                );
            }
        }
    }
}

#[test]
fn each_code_row_reads_its_own_ring() {
    // The inner half of the iris (rows 0..32) carries one phase, the outer half the opposite quadrant. Code rows
    // well inside either half must follow their half (row 0 is next to the pupil).
    let (inner_rad, outer_rad) = (0.4, 0.4 + std::f64::consts::PI);
    let k_cycles = 16.0;
    let tex = texture(|row, t| {
        let phase = if row < RADIAL / 2 {
            inner_rad
        } else {
            outer_rad
        };
        (k_cycles * t + phase).cos()
    });
    // (kind, code rows inside the inner half, code rows inside the outer half), far enough from row 32 that the
    // radial smoothing does not reach across.
    let cases: [(&str, Vec<usize>, Vec<usize>); 3] = [
        ("log-gabor", vec![0, 1, 2], vec![5, 6, 7]),
        ("gabor", vec![0, 1], vec![6, 7]),
        // finest band: 4 rows of 16 texture rows each
        ("hilbert", vec![0], vec![3]),
    ];
    for (kind, inner, outer) in cases {
        let code = encode(kind, &tex);
        for (rows, phase) in [(inner, inner_rad), (outer, outer_rad)] {
            for row in rows {
                check_bits(
                    &code,
                    row..row + 1,
                    0,
                    |t| (k_cycles * t + phase).cos() > 0.0,
                    |_| true,
                    0.6,
                    &format!("{kind} row {row}"),
                );
            }
        }
    }
}

#[test]
fn hilbert_phase_bit_is_the_sign_of_each_bands_own_sinusoid() {
    // One sinusoid at each band centre; each band must see only its own.
    let f0 = encoder_config("hilbert").cycles_per_revolution as f64;
    let components = [(f0, 0.3), (f0 / 2.0, 2.0), (f0 / 4.0, -1.0)];
    let tex = texture(|_, t| components.iter().map(|&(k, p)| (k * t + p).cos()).sum());
    for code_bits in [2048, 8192] {
        let cfg = EncoderConfig {
            code_bits,
            ..encoder_config("hilbert")
        };
        let code = encode_with(&cfg, &tex);
        for (band, rows) in hilbert_band_rows(code.rows()).into_iter().enumerate() {
            let (k, p) = components[band];
            check_bits(
                &code,
                rows,
                0,
                |t| (k * t + p).cos() > 0.0,
                |_| true,
                0.7,
                &format!("{code_bits} bits, band {band} ({k} cycles)"),
            );
        }
    }
}

#[test]
fn hilbert_frequency_bit_follows_the_instantaneous_frequency_of_a_chirp() {
    // cos(k₀θ + β sin θ + φ): instantaneous frequency k₀ + β cos θ cycles per revolution, above the band centre k₀
    // where cos θ > 0. Each band gets its own chirp, sweeping ±¼ of its centre.
    let f0 = encoder_config("hilbert").cycles_per_revolution as f64;
    let centres = [f0, f0 / 2.0, f0 / 4.0];
    for (band, &k0) in centres.iter().enumerate() {
        let beta = k0 / 4.0;
        let tex = texture(|_, t| (k0 * t + beta * t.sin() + 0.7).cos());
        let code = encode("hilbert", &tex);
        let rows = hilbert_band_rows(code.rows())[band].clone();
        // Away from the crossings at θ = ±π/2 the sweep is at least β/2 from the centre.
        check_bits(
            &code,
            rows,
            1,
            |t| t.cos() > 0.0,
            |t| t.cos().abs() > 0.5,
            0.9,
            &format!("band {band} ({k0} cycles, sweep ±{beta})"),
        );
    }
}

#[test]
fn hilbert_frequency_bit_is_clear_below_and_set_above_the_band_for_steady_tones() {
    // Steady tones just off the finest band's centre: every valid frequency bit says which side they are on.
    let f0 = encoder_config("hilbert").cycles_per_revolution as f64;
    for (k_cycles, above) in [(f0 + 3.0, true), (f0 - 3.0, false)] {
        let tex = texture(|_, t| (k_cycles * t + 1.1).cos());
        // Every cell has the same |frequency offset|: with no fragile masking, every bit counts.
        let cfg = EncoderConfig {
            fragile_fraction: 0.0,
            ..encoder_config("hilbert")
        };
        let code = encode_with(&cfg, &tex);
        let rows = hilbert_band_rows(code.rows())[0].clone();
        let rows_len = rows.len();
        let (mut valid, mut wrong) = (0, 0);
        for row in rows {
            for col in 0..code.cols() {
                let (value, ok) = code.get(row, col, 1);
                if ok {
                    valid += 1;
                    wrong += (value != above) as usize;
                }
            }
        }
        assert_eq!(
            valid,
            rows_len * code.cols(),
            "{k_cycles} cycles: masked bits"
        );
        assert_eq!(wrong, 0, "{k_cycles} cycles: {wrong} of {valid} wrong");
    }
}

#[test]
fn rotating_the_iris_by_whole_cells_rotates_the_code() {
    let tex = random_texture(7);
    for kind in KINDS {
        let code = encode(kind, &tex);
        let step = ANGULAR / code.cols();
        for shift_cells in [1isize, 5, -3, 37] {
            let shift_samples = shift_cells * step as isize;
            let mut rotated = tex.clone();
            for row in 0..RADIAL {
                for j in 0..ANGULAR {
                    let from = (j as isize - shift_samples).rem_euclid(ANGULAR as isize) as usize;
                    rotated.values[row * ANGULAR + j] = tex.values[row * ANGULAR + from];
                }
            }
            let got = encode(kind, &rotated);
            let want = code.rotated(shift_cells);
            let (mut both_valid, mut differ, mut mask_differ) = (0, 0, 0);
            for row in 0..code.rows() {
                for col in 0..code.cols() {
                    for bit in 0..2 {
                        let (a, am) = got.get(row, col, bit);
                        let (b, bm) = want.get(row, col, bit);
                        mask_differ += (am != bm) as usize;
                        if am && bm {
                            both_valid += 1;
                            differ += (a != b) as usize;
                        }
                    }
                }
            }
            assert_eq!(
                differ, 0,
                "{kind}, {shift_cells} cells: {differ} of {both_valid} bits differ"
            );
            // Masks may differ only where a response sits on the fragile threshold (rounding in the FFT).
            assert!(
                mask_differ * 100 <= code.len_bits(),
                "{kind}, {shift_cells} cells: {mask_differ} mask bits differ"
            );
            assert!(
                both_valid * 10 >= code.len_bits() * 7,
                "{kind}: {both_valid}"
            );
        }
    }
}

#[test]
fn invalid_texture_gives_masked_cells() {
    // Texture rows 0..16 (the inner quarter) are invalid for θ in [π/2, π): texture columns 128..256, code cells
    // 32..64 at 128 columns.
    let (bad_rows, bad_cols) = (0..16usize, 128..256usize);
    let mut tex = random_texture(11);
    for row in bad_rows.clone() {
        for j in bad_cols.clone() {
            tex.valid[row * ANGULAR + j] = false;
        }
    }
    // Code rows whose texture rows are mostly the bad ones: single-band codes have 8 texture rows a code row;
    // Hilbert has 16 a row in the finest band (row 0), 32 in the others (rows 4 and 6, half bad).
    let cases = [
        ("log-gabor", vec![0usize, 1]),
        ("gabor", vec![0, 1]),
        ("hilbert", vec![0, 4, 6]),
    ];
    for (kind, masked_rows) in cases {
        let code = encode(kind, &tex);
        let step = ANGULAR / code.cols();
        let (mut kept, mut cells) = (0, 0);
        for row in 0..code.rows() {
            for col in 0..code.cols() {
                let j = col * step;
                // The cell's centre is in the wedge, a margin of 2 cells (8 columns) inside its edges.
                let inside = j >= bad_cols.start + 8 && j + 8 < bad_cols.end;
                // The cell's filter (¼ period at the coarsest band: 32 columns) does not reach the wedge.
                let far = j + 32 + 8 < bad_cols.start || j >= bad_cols.end + 32 + 8;
                for bit in 0..2 {
                    let (_, ok) = code.get(row, col, bit);
                    if masked_rows.contains(&row) && inside {
                        assert!(!ok, "{kind}: row {row} cell {col} bit {bit} is valid");
                    }
                    if !masked_rows.contains(&row) || far {
                        cells += 1;
                        kept += ok as usize;
                    }
                }
            }
        }
        // Elsewhere only the fragile bits (20 %) are masked.
        let fraction = kept as f64 / cells as f64;
        assert!(
            (fraction - 0.8).abs() < 0.05,
            "{kind}: {fraction} of the clean bits valid"
        );
    }
}

#[test]
fn fragile_fraction_masks_that_fraction_of_the_bits() {
    let tex = random_texture(3);
    for kind in KINDS {
        for fragile in [0.0f32, 0.2, 0.5] {
            let cfg = EncoderConfig {
                fragile_fraction: fragile,
                ..encoder_config(kind)
            };
            let code = encode_with(&cfg, &tex);
            let valid = code.valid_bits() as f64 / code.len_bits() as f64;
            assert!(
                (valid - (1.0 - fragile as f64)).abs() < 0.01,
                "{kind}, fragile {fragile}: {valid} of the bits valid"
            );
        }
    }
}

#[test]
fn a_texture_without_structure_carries_no_bits() {
    let flat = texture(|_, _| 0.4);
    let other = random_texture(5);
    let matching = MatchConfig::default();
    for kind in KINDS {
        let code = encode(kind, &flat);
        assert_eq!(
            code.valid_bits(),
            0,
            "{kind}: a constant iris has valid bits"
        );
        let s = wfiris_iris::compare(&encode(kind, &other), &code, &matching).unwrap();
        assert!(!s.accepted(&matching), "{kind}: {s:?}");
        assert_eq!(s.compared_bits, 0, "{kind}: {s:?}");
    }
}

#[test]
fn bad_encoder_settings_are_errors_naming_the_field() {
    let cases = [
        (
            EncoderConfig {
                code_bits: 1000,
                ..encoder_config("gabor")
            },
            ANGULAR,
            "encoder.code_bits",
        ),
        (
            // 16384 bits need 512 cells a row.
            EncoderConfig {
                code_bits: 16384,
                ..encoder_config("gabor")
            },
            256,
            "encoder.code_bits",
        ),
        (
            EncoderConfig {
                cycles_per_revolution: ANGULAR as f32 / 4.0,
                ..encoder_config("log-gabor")
            },
            ANGULAR,
            "encoder.cycles_per_revolution",
        ),
        (
            EncoderConfig {
                fragile_fraction: 0.95,
                ..encoder_config("hilbert")
            },
            ANGULAR,
            "encoder.fragile_fraction",
        ),
    ];
    for (cfg, angular, field) in cases {
        match cfg.build(angular) {
            Ok(_) => panic!("{cfg:?} was accepted"),
            Err(e) => assert!(e.to_string().starts_with(field), "{field}: {e}"),
        }
    }
    // An unknown encoder cannot be built at all: it is refused where it is read.
    let e = "wavelet".parse::<EncoderKind>().unwrap_err();
    assert!(e.contains("wavelet") && e.contains("log-gabor"), "{e}");
    let e = IrisConfig::from_toml("[encoder]\nkind = \"wavelet\"\n", "r.toml")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("r.toml: line 2 (encoder.kind)"), "{e}");
}
