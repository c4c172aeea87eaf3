//! The whole recognition chain on synthetic eyes whose geometry and identity are known by construction
//! (`wfiris_synth::render` returns each image with its ground truth): the segmentation the pipeline reports lies on
//! the drawn circles, captures of one eye are accepted and captures of other eyes (including the same person's other
//! eye) are rejected at the configured threshold, a PNG written and read back encodes exactly as the image read back
//! does, and files that are missing, not images or not eyes are errors that name the file.

use std::path::{Path, PathBuf};

use wfiris_iris::{Circle, Encoded, GreyImage, IrisConfig, IrisError, Pipeline};
use wfiris_synth::{render, EyeIdentity, GroundTruth, SceneConfig, Side};

/// Centre and radius within this many pixels of the drawn circle.
const CIRCLE_TOLERANCE_PX: f32 = 3.0;

fn pipeline() -> Pipeline {
    Pipeline::new(IrisConfig::default()).unwrap()
}

fn capture(person: u32, side: Side, image: u32) -> (GreyImage, GroundTruth) {
    let scene = SceneConfig::default();
    render(&EyeIdentity::new(scene.seed, person, side), image, &scene)
}

fn circle_error_px(found: Circle, truth: Circle) -> f32 {
    let centre_px = ((found.x - truth.x).powi(2) + (found.y - truth.y).powi(2)).sqrt();
    centre_px.max((found.r - truth.r).abs())
}

/// A fresh directory under the system temporary directory, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir =
            std::env::temp_dir().join(format!("wfiris-iris-{tag}-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn segmentation_follows_the_drawn_circles_and_same_eyes_match() {
    let p = pipeline();
    let cfg = &p.config().matching;
    let eyes = [(3, Side::Left), (3, Side::Right), (8, Side::Left)];
    let mut encoded: Vec<((u32, Side), Encoded)> = Vec::new();
    for &(person, side) in &eyes {
        for image in 1..=2 {
            let (img, truth) = capture(person, side, image);
            let e = p.encode(&img).unwrap();
            let what = format!("{person}{side:?} image {image}");
            for (name, found, drawn) in [
                ("pupil", e.segmentation.pupil, truth.pupil),
                ("limbus", e.segmentation.limbus, truth.limbus),
            ] {
                let err = circle_error_px(found, drawn);
                assert!(
                    err <= CIRCLE_TOLERANCE_PX,
                    "{what}: {name} {found:?} is {err} px from the drawn {drawn:?}"
                );
            }
            // The code is the configured size, and it carries information.
            let (rows, cols) = p.config().encoder.grid().unwrap();
            assert_eq!((e.code.rows(), e.code.cols()), (rows, cols));
            assert_eq!(e.texture.angular, p.config().normalize.angular);
            assert!(
                e.code.valid_bits() as usize > e.code.len_bits() / 3,
                "{what}"
            );
            encoded.push(((person, side), e));
        }
    }
    for (i, (eye_a, a)) in encoded.iter().enumerate() {
        for (eye_b, b) in &encoded[i + 1..] {
            let s = wfiris_iris::compare(&a.code, &b.code, cfg).unwrap();
            if eye_a == eye_b {
                assert!(s.accepted(cfg), "{eye_a:?} with itself: {s:?}");
            } else {
                assert!(!s.accepted(cfg), "{eye_a:?} with {eye_b:?}: {s:?}");
            }
        }
    }
}

#[test]
fn a_written_png_encodes_as_the_image_read_back() {
    let p = pipeline();
    let dir = TempDir::new("pipeline-png");
    let (img, _) = capture(5, Side::Right, 1);
    let path = dir.path("eye.png");
    img.save_png(&path).unwrap();
    let from_file = p.encode_file(&path).unwrap();
    let read_back = GreyImage::open(&path).unwrap();
    let direct = p.encode(&read_back).unwrap();
    assert_eq!(from_file.code, direct.code);
    assert_eq!(from_file.segmentation, direct.segmentation);
    // The synthetic image is already 8-bit, so the file holds the same eye: it matches the unwritten image.
    let original = p.encode(&img).unwrap();
    let s = wfiris_iris::compare(&from_file.code, &original.code, &p.config().matching).unwrap();
    assert!(s.score > 0.9, "{s:?}");
}

fn assert_names_file(result: wfiris_iris::Result<Encoded>, path: &Path, why: &str) -> IrisError {
    let e = match result {
        Ok(_) => panic!("{}: {why} was encoded", path.display()),
        Err(e) => e,
    };
    let text = e.to_string();
    assert!(
        text.contains(&path.display().to_string()),
        "{why}: '{text}' does not name the file"
    );
    e
}

#[test]
fn unreadable_files_are_errors_naming_the_file() {
    let p = pipeline();
    let dir = TempDir::new("pipeline-errors");

    let missing = dir.path("no-such-eye.png");
    let e = assert_names_file(p.encode_file(&missing), &missing, "a missing file");
    assert!(matches!(e, IrisError::Image { .. }), "{e:?}");

    let text = dir.path("notes.png");
    std::fs::write(&text, "this is not an image, whatever its name says\n").unwrap();
    let e = assert_names_file(p.encode_file(&text), &text, "a text file");
    assert!(e.to_string().contains("not an image"), "{e}");

    let empty = dir.path("empty.png");
    std::fs::write(&empty, b"").unwrap();
    assert_names_file(p.encode_file(&empty), &empty, "an empty file");

    // A real image with no eye in it: refused, and the refusal names the file too.
    let blank = dir.path("blank.png");
    GreyImage::filled(320, 280, 0.5).save_png(&blank).unwrap();
    let e = assert_names_file(p.encode_file(&blank), &blank, "a blank image");
    assert!(matches!(e, IrisError::Refused { .. }), "{e:?}");
}

#[test]
fn an_image_unwrapped_once_encodes_as_the_whole_chain_does_at_any_encoder_setting() {
    let p = pipeline();
    let (img, _) = capture(5, Side::Right, 1);
    let whole = p.encode(&img).unwrap();
    let (seg, texture) = p.normalized(&img).unwrap();
    assert_eq!(seg, whole.segmentation);
    assert_eq!(texture, whole.texture);
    assert_eq!(p.encode_texture(&texture), whole.code);
    // Another centre frequency: the texture encoded by that encoder is the code of a pipeline built with it.
    let mut cfg = IrisConfig::default();
    cfg.encoder.cycles_per_revolution = 22.0;
    let other = Pipeline::new(cfg.clone()).unwrap();
    let encoder = cfg.encoder.build(cfg.normalize.angular).unwrap();
    assert_eq!(encoder.encode(&texture), other.encode(&img).unwrap().code);
    assert_ne!(encoder.encode(&texture), whole.code);
}
