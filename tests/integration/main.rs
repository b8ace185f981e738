//! Integration tests: the paper's statements, physical properties of the
//! model, and the `seisig` binary driven end to end.

mod body_track;
mod cli;
mod detect;
mod detect_chain;
mod dispersion;
mod engine;
mod exact;
mod figures;
mod full_wave;
mod geometry;
mod hardening;
mod identify;
mod layered;
mod layered_pass_by;
mod levels;
mod paper;
mod properties;
mod reference;
mod review;
mod robustness;
mod roughness;
mod signals;
mod stdout;
mod steady;
mod sweep;
mod tolerances;
