//! The whole chain, image → segmentation → texture → code, with one configuration.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::code::{IrisCode, MatchConfig};
use crate::encoder::{Encoder, EncoderConfig};
use crate::error::{IrisError, Result};
use crate::normalize::{normalize, NormalizeConfig, Texture};
use crate::segment::{segment, SegmentConfig, Segmentation};
use wfiris_image::GreyImage;

/// Every recognition setting, as a TOML/JSON-friendly tree with documented defaults.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct IrisConfig {
    pub segment: SegmentConfig,
    pub normalize: NormalizeConfig,
    pub encoder: EncoderConfig,
    pub matching: MatchConfig,
}

impl IrisConfig {
    /// Reads a recognition settings file (TOML; docs/recognition.md); `origin` (a path, say) starts error messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        Ok(wfiris_config::from_toml(text, origin)?)
    }

    /// Reads a recognition settings file from disk.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| IrisError::File {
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
        let encoder = config.encoder.build(config.normalize.angular)?;
        Ok(Self { config, encoder })
    }

    pub fn config(&self) -> &IrisConfig {
        &self.config
    }

    pub fn encoder(&self) -> &dyn Encoder {
        self.encoder.as_ref()
    }

    /// Segments, normalises and encodes one image.
    pub fn encode(&self, img: &GreyImage) -> Result<Encoded> {
        let segmentation = segment(img, &self.config.segment)?;
        let texture = normalize(img, &segmentation, &self.config.normalize);
        let code = self.encoder.encode(&texture);
        Ok(Encoded {
            code,
            segmentation,
            texture,
        })
    }

    /// Reads and encodes an image file; errors name the file.
    pub fn encode_file(&self, path: &Path) -> Result<Encoded> {
        let img = GreyImage::open(path)?;
        self.encode(&img)
            .map_err(|e| e.with_origin(&path.display().to_string()))
    }
}
