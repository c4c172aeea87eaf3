//! Iris recognition for wfiris, the same code for real and simulated captures.
//!
//! A [`GreyImage`] is [`segment`]ed into pupil and limbus [`Circle`]s, eyelids and noise masks; [`normalize`]
//! unwraps the iris into a [`Texture`] (Daugman's rubber sheet); an [`Encoder`] turns it into an [`IrisCode`] with its
//! mask; a [`Probe`] compares codes by masked fractional Hamming distance over rotations, scored as s = 1 − 2·HD.
//! [`Pipeline`] runs the whole chain with one [`IrisConfig`]; [`template`] stores codes in a checked binary format.

pub mod code;
pub mod encoder;
pub mod error;
pub mod evaluate;
pub mod metrics;
pub mod normalize;
pub mod pipeline;
pub mod segment;
pub mod template;

pub use code::{compare, IrisCode, MatchConfig, MatchScore, Probe};
pub use encoder::{Encoder, EncoderConfig, EncoderKind};
pub use error::{IrisError, Result};
pub use normalize::{normalize, NormalizeConfig, Texture};
pub use pipeline::{Encoded, IrisConfig, Pipeline};
pub use segment::{segment, Quality, SegmentConfig, Segmentation};
pub use wfiris_image::{Circle, Eyelid, GreyImage};
