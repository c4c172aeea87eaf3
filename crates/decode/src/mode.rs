//! The decoding modes and the rule that a plain lens is not decoded.

use serde::{Deserialize, Serialize};
use wfiris_optics::Camera;

/// How captures are decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DecodeMode {
    /// The raw frame.
    None,
    /// One filter designed over every distance.
    Single,
    /// The paper's three filters (Sec. 5.C), chosen by an estimate of the distance.
    Bank3,
    /// One filter per design distance, chosen by a distance the decoder is told (in a simulation, the truth).
    Oracle,
}

impl DecodeMode {
    /// Every mode, as spelled on the command line and in files.
    pub const ALL: [DecodeMode; 4] = [Self::None, Self::Single, Self::Bank3, Self::Oracle];

    pub fn parse(text: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.as_str() == text)
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Single => "single",
            Self::Bank3 => "bank3",
            Self::Oracle => "oracle",
        }
    }

    /// The mode `camera` gets: a plain lens is not decoded (its in-focus image is already sharp; a filter for
    /// defocus would only add noise) — the one place this rule is written.
    pub fn for_camera(self, camera: &Camera) -> DecodeMode {
        if camera.mask().is_none() {
            DecodeMode::None
        } else {
            self
        }
    }
}

impl std::fmt::Display for DecodeMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}
