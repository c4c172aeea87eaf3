//! Joint design of a Wavefront Coded phase mask and its decoding filters for the iris recognition task (paper
//! Sec. 5): a parameterised mask family, a merit function evaluated from the OTF through focus, the decoding
//! filters and the fabrication limits, a derivative-free optimiser, and Monte Carlo tolerancing through the
//! imaging-volume experiment.

pub mod otf;
pub mod quadrature;
