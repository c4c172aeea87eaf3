//! Cross-validation over identities on synthetic eyes (no data needed): the choice made for a held-out fold does not
//! depend on that fold's images, and the held-out figures are counted on the fold's own pairs.
//!
//! The synthetic eyes match perfectly at every grid point (EER 0), which would make every choice a tie. So the
//! textures are made harder after unwrapping, as a camera would: each capture is rotated by up to ±40 of its 512
//! angular samples (±28°, ±10 code columns, beyond some of the grid's rotation ranges) and buried in white noise.

use wfiris_iris::crossval::{cross_validate, partition, CrossValidation, Grid, PreparedImage};
use wfiris_iris::{IrisConfig, Pipeline, Texture};
use wfiris_synth::{render, EyeIdentity, SceneConfig, Side};

/// Standard deviation of the added noise, in units of the texture's own (valid-sample) standard deviation.
const NOISE_ON_TEXTURE: f32 = 1.2;
/// Largest rotation of a capture, angular samples.
const MAX_ROTATION_SAMPLES: i64 = 40;
const IMAGES_PER_EYE: u32 = 3;

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Approximately standard normal (sum of 12 uniforms, minus 6).
    fn normal(&mut self) -> f32 {
        (0..12).map(|_| self.uniform()).sum::<f32>() - 6.0
    }
}

/// The texture rotated by a random number of samples and with noise added, deterministic per `seed`.
fn degrade(t: &Texture, seed: u64) -> Texture {
    let mut rng = XorShift(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let span = 2 * MAX_ROTATION_SAMPLES as u64 + 1;
    let shift = (rng.next() % span) as i64 - MAX_ROTATION_SAMPLES;
    let valid: Vec<f32> = t
        .values
        .iter()
        .zip(&t.valid)
        .filter(|(_, &ok)| ok)
        .map(|(&v, _)| v)
        .collect();
    let mean = valid.iter().sum::<f32>() / valid.len() as f32;
    let sd = (valid.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / valid.len() as f32).sqrt();
    let n = t.angular as i64;
    let mut out = t.clone();
    for row in 0..t.radial {
        for col in 0..t.angular {
            let from = row * t.angular + (col as i64 - shift).rem_euclid(n) as usize;
            let to = row * t.angular + col;
            out.values[to] = t.values[from] + NOISE_ON_TEXTURE * sd * rng.normal();
            out.valid[to] = t.valid[from];
        }
    }
    out
}

/// Eye folders 001L, 001R, … for `people` people drawn from `first_person` on, their textures degraded.
fn eyes(
    pipeline: &Pipeline,
    people: u32,
    first_person: u32,
    names_from: u32,
) -> Vec<PreparedImage> {
    let scene = SceneConfig::default();
    let mut out = Vec::new();
    for k in 0..people {
        for side in [Side::Left, Side::Right] {
            let person = first_person + k;
            let eye = EyeIdentity::new(scene.seed, person, side);
            let name = format!("{:03}{}", names_from + k, side.letter());
            for image in 1..=IMAGES_PER_EYE {
                let (img, _) = render(&eye, image, &scene);
                let (_, texture) = pipeline.normalized(&img).expect("a synthetic eye segments");
                let seed = (person as u64) << 20 | (side.letter() as u64) << 8 | image as u64;
                out.push(PreparedImage {
                    eye: name.clone(),
                    path: format!("{name}/{name}_{image}.png").into(),
                    texture: Ok(degrade(&texture, seed)),
                });
            }
        }
    }
    out
}

/// A grid small enough for a test, with real trade-offs: two of its rotation ranges are below the captures'.
fn grid() -> Grid {
    Grid {
        cycles_per_revolution: vec![8.0, 16.0, 32.0],
        fragile_fraction: vec![0.1, 0.3],
        max_shift: vec![4, 8, 12],
    }
}

fn run(images: &[PreparedImage]) -> CrossValidation {
    cross_validate(&IrisConfig::default(), images, 3, &grid(), &|_| {}).unwrap()
}

#[test]
fn the_choice_for_a_fold_does_not_depend_on_its_images() {
    let pipeline = Pipeline::new(IrisConfig::default()).unwrap();
    // 6 people, 12 eyes, 3 folds of 4 eyes (001L–002R, 003L–004R, 005L–006R).
    let images = eyes(&pipeline, 6, 1, 1);
    let names: Vec<String> = images.iter().map(|im| im.eye.clone()).collect();
    let folds = partition(&names, 3).unwrap();
    assert_eq!(folds[0], ["001L", "001R", "002L", "002R"]);
    let a = run(&images);

    // The first fold's eyes replaced by other people's (same folder names, so the same folds).
    let mut replaced = images.clone();
    let others = eyes(&pipeline, 2, 41, 1);
    let in_first: Vec<usize> = (0..images.len())
        .filter(|&i| folds[0].contains(&images[i].eye))
        .collect();
    assert_eq!(in_first.len(), others.len());
    for (&i, other) in in_first.iter().zip(others) {
        assert_eq!(replaced[i].eye, other.eye);
        replaced[i] = other;
    }
    let b = run(&replaced);

    let (fa, fb) = (&a.per_fold[0], &b.per_fold[0]);
    // The replacement reached the held-out fold's scores ...
    assert_ne!(fa.held_out_scores, fb.held_out_scores);
    // ... and the other folds' choices, whose training folds hold these eyes ...
    for f in 1..3 {
        assert_ne!(
            a.per_fold[f].grid_scores,
            b.per_fold[f].grid_scores,
            "fold {}",
            f + 1
        );
    }
    // ... but not the first fold's: every grid point's training figures, the choice and the threshold are the same.
    assert_eq!(fa.grid_scores, fb.grid_scores);
    assert_eq!(fa.chosen, fb.chosen);
    assert_eq!(fa.training, fb.training);

    // The choice was a choice: the criterion differs between grid points.
    let fnmr: Vec<f64> = fa
        .grid_scores
        .iter()
        .map(|g| g.fnmr_at_selection_fmr)
        .collect();
    assert!(
        fnmr.iter().any(|&v| v != fnmr[0]),
        "every grid point scores {}: nothing to choose",
        fnmr[0]
    );
}

#[test]
fn held_out_figures_count_the_folds_own_pairs() {
    let pipeline = Pipeline::new(IrisConfig::default()).unwrap();
    let images = eyes(&pipeline, 6, 1, 1);
    let r = run(&images);
    let k = IMAGES_PER_EYE as usize;
    for f in &r.per_fold {
        // 4 eyes of 3 images: 4·C(3,2) genuine pairs, C(12,2) − 12 impostor pairs; the training folds' 8 eyes:
        // 8·3 genuine, C(24,2) − 24 impostor.
        assert_eq!(f.held_out.genuine_pairs, 4 * k * (k - 1) / 2);
        assert_eq!(f.held_out.impostor_pairs, 12 * 11 / 2 - 12);
        assert_eq!(f.training.eyes, 8);
        assert_eq!(f.training.genuine_pairs, 8 * k * (k - 1) / 2);
        assert_eq!(f.training.impostor_pairs, 24 * 23 / 2 - 24);
        assert_eq!(f.held_out.images, 12);
        assert_eq!(f.held_out.fte, 0.0);
    }
    assert_eq!(r.pooled.genuine_pairs, 3 * 12);
    assert_eq!(r.pooled.impostor_pairs, 3 * 54);
    // The grid's 3 × 2 × 3 points with the default fragile fraction 0.2 added: 3 × 3 × 3.
    assert_eq!(r.grid_points, 3 * 3 * 3);
    assert_eq!(r.grid.fragile_fraction, vec![0.1, 0.2, 0.3]);
}
