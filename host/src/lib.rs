//! polypack host: configuration, initial packing, the compaction protocol, packing analysis,
//! output files and the α sweep, around the deterministic `polypack-core` engine.
//!
//! Layers, lowest first (each uses only those before it): [`error`], [`engine`], [`setup`],
//! [`protocol`], [`io`], [`config`], [`analysis`], [`figures`], [`sweep`], [`cli`].

#![deny(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used))]

pub mod analysis;
pub mod cli;
pub mod config;
pub mod engine;
pub mod error;
pub mod figures;
pub mod io;
pub mod protocol;
pub mod setup;
pub mod sweep;
