//! scadbeam renders OpenSCAD models straight from their CSG tree.
//!
//! The pipeline is a straight line, one module per stage: [`syntax`] (source text to AST) →
//! evaluation → CSG tree → rendering → [`output`]. Diagnostics of every stage are data ([`diag`]).

#![warn(missing_docs)]

#[cfg(feature = "mimalloc")]
pub mod alloc;
pub mod csg;
pub mod diag;
pub mod eval;
pub mod output;
pub mod render;
pub mod syntax;
