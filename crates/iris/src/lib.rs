//! Iris recognition for wfiris, the same code for real and simulated captures.
//!
//! A [`GreyImage`] is [`segment`]ed into pupil and limbus [`Circle`]s, eyelids and noise masks; [`normalize`]
//! unwraps the iris into a [`Texture`] (Daugman's rubber sheet); an [`Encoder`] turns it into an [`IrisCode`] with its
//! mask; a [`Probe`] compares codes by masked fractional Hamming distance over rotations, scored as s = 1 − 2·HD.
//! [`Pipeline`] runs the whole chain with one [`IrisConfig`]; [`template`] stores codes in a checked binary format.
//!
//! The segmentation stages live in [`segment`]'s modules (pupil, limbus, eyelids, noise, quality), the encoders one
//! per file in [`encoder`]; [`evaluate`] runs the genuine/impostor protocol over a folder and [`metrics`] gives its
//! error rates; [`crossval`] runs it K-fold over identities, choosing the encoder and matching settings on the
//! training folds only. [`iso_quality`] gives a frame's ISO/IEC 29794-6 quality ([`IsoQuality`]); an optional
//! [`QualityPolicy`] (`[quality]` in the settings) makes [`Pipeline::encode`] refuse frames that fail it.
//!
//! ```
//! use wfiris_iris::{compare, IrisConfig, Pipeline};
//! use wfiris_synth::{render, EyeIdentity, SceneConfig, Side};
//!
//! let pipeline = Pipeline::new(IrisConfig::default()).unwrap();
//! let scene = SceneConfig::default();
//! let eye = EyeIdentity::new(scene.seed, 1, Side::Left);
//! let (first, truth) = render(&eye, 1, &scene);
//! let (second, _) = render(&eye, 2, &scene);
//! let a = pipeline.encode(&first).unwrap();
//! let b = pipeline.encode(&second).unwrap();
//! // The pupil is found where it was drawn, and two captures of one eye match.
//! assert!((a.segmentation.pupil.x - truth.pupil.x).abs() < 3.0);
//! let cfg = &pipeline.config().matching;
//! let s = compare(&b.code, &a.code, cfg).unwrap();
//! assert!(s.accepted(cfg), "{s:?}");
//! ```

pub mod code;
pub mod crossval;
pub mod encoder;
pub mod error;
pub mod evaluate;
pub mod locate;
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
pub use segment::{
    iso_quality, pupil_edge_blur_px, segment, IsoQuality, Quality, QualityFailure, QualityPolicy,
    SegmentConfig, Segmentation,
};
pub use wfiris_image::{Circle, Eyelid, GreyImage};
