//! The whole chain, image → segmentation → texture → code, with one configuration.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::code::{IrisCode, MatchConfig};
use crate::encoder::{Encoder, EncoderConfig};
use crate::error::{IrisError, Result};
use crate::normalize::{normalize, NormalizeConfig, Texture};
use crate::segment::{iso_quality, segment, QualityPolicy, SegmentConfig, Segmentation};
use wfiris_image::GreyImage;

/// Every recognition setting, as a TOML/JSON-friendly tree with documented defaults.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IrisConfig {
    pub segment: SegmentConfig,
    pub normalize: NormalizeConfig,
    pub encoder: EncoderConfig,
    pub matching: MatchConfig,
    /// An acceptance policy on the ISO/IEC 29794-6 metrics (`[quality]`); none by default (docs/quality.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quality: Option<QualityPolicy>,
}

/// Largest normalised texture: angular samples (Φ) and radial samples (P); a Φ×P texture and its mask are
/// ~5·Φ·P bytes a image, encoders keep a few rings of Φ complex samples.
pub const MAX_ANGULAR: usize = 4096;
pub const MAX_RADIAL: usize = 512;
/// Largest working side of segmentation, px: the searched image is at most this on its shorter side.
pub const MAX_WORKING_SIDE_PX: usize = 2048;

fn check(ok: bool, field: &str, reason: String) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(IrisError::InvalidParameter {
            field: field.to_string(),
            reason,
        })
    }
}

fn fraction(field: &str, v: f32, lo: f32, hi: f32) -> Result<()> {
    check(
        v.is_finite() && v >= lo && v <= hi,
        field,
        format!("must be in [{lo}, {hi}], got {v}"),
    )
}

impl IrisConfig {
    /// Checks every setting against its range (docs/formats.md): nothing that could silently weaken a decision
    /// (a threshold outside (0, 1], a NaN) or allocate without bound (a texture of 10⁸ rings) gets through.
    pub fn validate(&self) -> Result<()> {
        let s = &self.segment;
        for (f, (lo, hi)) in [
            ("segment.pupil_radius_frac", s.pupil_radius_frac),
            ("segment.limbus_pupil_ratio", s.limbus_pupil_ratio),
        ] {
            check(
                lo.is_finite() && hi.is_finite() && 0.0 < lo && lo < hi,
                f,
                format!("must be [low, high] with 0 < low < high, got [{lo}, {hi}]"),
            )?;
        }
        fraction("segment.pupil_radius_frac", s.pupil_radius_frac.1, 0.0, 1.0)?;
        fraction(
            "segment.max_limbus_radius_frac",
            s.max_limbus_radius_frac,
            0.01,
            2.0,
        )?;
        fraction("segment.blur_sigma_px", s.blur_sigma_px, 0.0, 20.0)?;
        fraction("segment.lash_sigmas", s.lash_sigmas, 0.0, 100.0)?;
        fraction("segment.specular_sigmas", s.specular_sigmas, 0.0, 100.0)?;
        fraction(
            "segment.min_usable_fraction",
            s.min_usable_fraction,
            0.0,
            1.0,
        )?;
        check(
            (48..=MAX_WORKING_SIDE_PX).contains(&s.working_side_px),
            "segment.working_side_px",
            format!(
                "must be in 48..={MAX_WORKING_SIDE_PX}, got {}",
                s.working_side_px
            ),
        )?;
        let n = &self.normalize;
        check(
            (8..=MAX_ANGULAR).contains(&n.angular),
            "normalize.angular",
            format!("must be in 8..={MAX_ANGULAR}, got {}", n.angular),
        )?;
        check(
            (2..=MAX_RADIAL).contains(&n.radial),
            "normalize.radial",
            format!("must be in 2..={MAX_RADIAL}, got {}", n.radial),
        )?;
        let (r0, r1) = n.radial_range;
        check(
            r0.is_finite() && r1.is_finite() && (0.0..1.0).contains(&r0) && r0 < r1 && r1 <= 1.0,
            "normalize.radial_range",
            format!("must be [start, end] with 0 ≤ start < end ≤ 1, got [{r0}, {r1}]"),
        )?;
        let e = &self.encoder;
        fraction("encoder.min_valid_fraction", e.min_valid_fraction, 0.0, 1.0)?;
        let m = &self.matching;
        check(
            m.threshold.is_finite() && m.threshold > 0.0 && m.threshold <= 1.0,
            "matching.threshold",
            format!("must be in (0, 1], got {}", m.threshold),
        )?;
        check(
            m.max_shift < n.angular / 2,
            "matching.max_shift",
            format!("must be below half the code's columns, got {}", m.max_shift),
        )?;
        // Daugman's normalisation multiplies a score's distance from 0.5 by √(n / reference_bits): a small
        // reference would turn an impostor's 0.45 into a match. At most a factor of 2 (n ≤ the code's bits).
        let min_reference = e.code_bits as f64 / 4.0;
        check(
            m.reference_bits.is_finite()
                && m.reference_bits >= 1.0
                && (!m.normalise_bits || m.reference_bits >= min_reference),
            "matching.reference_bits",
            format!(
                "must be ≥ 1, and with normalise_bits at least a quarter of the code's bits ({min_reference}), \
                 got {}",
                m.reference_bits
            ),
        )?;
        check(
            m.min_compared_bits >= 1 && m.min_compared_bits as usize <= e.code_bits,
            "matching.min_compared_bits",
            format!(
                "must be in 1..={} (the code's bits), got {}",
                e.code_bits, m.min_compared_bits
            ),
        )?;
        if let Some(policy) = &self.quality {
            policy.validate()?;
        }
        Ok(())
    }

    /// The settings as a TOML file (for `--print-config`); single-precision values written as they were given
    /// (0.03, not 0.029999999329447746).
    pub fn to_toml(&self) -> String {
        fn shortest(v: &mut toml::Value) {
            match v {
                toml::Value::Float(f) if (*f as f32) as f64 == *f => {
                    *f = format!("{}", *f as f32)
                        .parse()
                        .expect("a float's own text");
                }
                toml::Value::Array(a) => a.iter_mut().for_each(shortest),
                toml::Value::Table(t) => t.iter_mut().for_each(|(_, v)| shortest(v)),
                _ => {}
            }
        }
        let mut value = toml::Value::try_from(self).expect("plain settings serialise");
        shortest(&mut value);
        toml::to_string(&value).expect("a TOML value serialises")
    }

    /// Reads a recognition settings file (TOML; docs/recognition.md); `origin` (a path, say) starts error messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        Ok(wfiris_config::from_toml(text, origin)?)
    }

    /// Reads a recognition settings file from disk.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = wfiris_config::read_settings_file(path).map_err(|e| IrisError::File {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }
}

/// One image, encoded, with what was found on the way.
#[derive(Debug, Clone)]
pub struct Encoded {
    pub code: IrisCode,
    pub segmentation: Segmentation,
    pub texture: Texture,
}

/// A configured recognition pipeline: build once, encode many images (from any thread).
pub struct Pipeline {
    config: IrisConfig,
    encoder: Box<dyn Encoder>,
}

impl Pipeline {
    pub fn new(config: IrisConfig) -> Result<Self> {
        config.validate()?;
        let encoder = config.encoder.build(config.normalize.angular)?;
        Ok(Self { config, encoder })
    }

    pub fn config(&self) -> &IrisConfig {
        &self.config
    }

    pub fn encoder(&self) -> &dyn Encoder {
        self.encoder.as_ref()
    }

    /// Every setting that changes a code, as stored with templates: the encoder's descriptor and the
    /// normalisation's radial sampling (codes made with others are not compared).
    pub fn descriptor(&self) -> String {
        let n = &self.config.normalize;
        format!(
            "{};radial={};radial_range={}..{}",
            self.encoder.descriptor(),
            n.radial,
            n.radial_range.0,
            n.radial_range.1
        )
    }

    /// Segments, normalises and encodes one image; with a `[quality]` policy, refuses an image that fails it
    /// ([`IrisError::QualityRejected`], naming each metric, its value and the limit).
    pub fn encode(&self, img: &GreyImage) -> Result<Encoded> {
        let segmentation = self.segment_checked(img)?;
        Ok(self.finish(img, segmentation))
    }

    /// The first two stages of [`Pipeline::encode`] (segmentation, the `[quality]` policy, the rubber sheet)
    /// without the encoder: the texture that [`Pipeline::encode_texture`] or another encoder turns into a code.
    /// Segmentation is by far the costliest stage, so a search over encoder settings unwraps each image once.
    pub fn normalized(&self, img: &GreyImage) -> Result<(Segmentation, Texture)> {
        let segmentation = self.segment_checked(img)?;
        let texture = normalize(img, &segmentation, &self.config.normalize);
        Ok((segmentation, texture))
    }

    /// Encodes a texture with this pipeline's encoder (the last stage of [`Pipeline::encode`]). For other encoder
    /// settings build that encoder once with [`EncoderConfig::build`] and call its `encode`.
    pub fn encode_texture(&self, texture: &Texture) -> IrisCode {
        self.encoder.encode(texture)
    }

    fn segment_checked(&self, img: &GreyImage) -> Result<Segmentation> {
        let segmentation = segment(img, &self.config.segment)?;
        if let Some(policy) = &self.config.quality {
            policy.accept(&iso_quality(img, &segmentation)?)?;
        }
        Ok(segmentation)
    }

    /// [`Pipeline::encode`] without the `[quality]` policy (for reporting quality rather than acting on it).
    pub fn encode_unchecked(&self, img: &GreyImage) -> Result<Encoded> {
        let segmentation = segment(img, &self.config.segment)?;
        Ok(self.finish(img, segmentation))
    }

    fn finish(&self, img: &GreyImage, segmentation: Segmentation) -> Encoded {
        let texture = normalize(img, &segmentation, &self.config.normalize);
        let code = self.encoder.encode(&texture);
        Encoded {
            code,
            segmentation,
            texture,
        }
    }

    /// Encodes an eye [`crate::locate::locate_eyes`] found in `frame`: its window's crop with the segmentation the
    /// search made (so the same boundaries, and no code bit from the window's pixels past the frame's edge), after
    /// this pipeline's `[quality]` policy on the search's quality record (whose margins are the frame's). The search
    /// segments with [`crate::locate::LocateConfig::segment`]: give it this pipeline's settings for the code
    /// [`Pipeline::encode`] of the crop would give.
    pub fn encode_found(
        &self,
        frame: &GreyImage,
        eye: &crate::locate::FoundEye,
    ) -> Result<Encoded> {
        if let Some(policy) = &self.config.quality {
            policy.accept(&eye.iso)?;
        }
        Ok(self.finish(&eye.window.crop(frame), eye.segmentation.clone()))
    }

    /// Reads and encodes an image file; errors name the file.
    pub fn encode_file(&self, path: &Path) -> Result<Encoded> {
        let img = GreyImage::open(path)?;
        self.encode(&img)
            .map_err(|e| e.with_origin(&path.display().to_string()))
    }
}
