//! scadbeam renders OpenSCAD models straight from their CSG tree.
//!
//! The pipeline is a straight line, one module per stage: [`syntax`] (source text to AST) →
//! evaluation → CSG tree → rendering → [`output`]. Diagnostics of every stage are data ([`diag`]).
//!
//! For snapshot tests of models, [`snapshot`] loads a model from a string or a path and gives
//! what suits `insta::assert_snapshot!`, and a PNG comparison with a tolerance:
//!
//! ```
//! use scadbeam::snapshot::{Model, View};
//!
//! let model = Model::from_source("difference() { cube(8, center = true); cylinder(h = 9, r = 2, center = true); }")
//!     .expect("parses");
//! insta::assert_snapshot!(model.ascii_mask(&View::top(10, 10)), @r"
//! ..........
//! ..........
//! ..######..
//! ..######..
//! ..##..##..
//! ..##..##..
//! ..######..
//! ..######..
//! ..........
//! ..........
//! ");
//! assert!(model.csg_tree().starts_with("difference"));
//! ```

#![warn(missing_docs)]

/// Declares a module that is part of the implementation, not of the API: private to the crate,
/// except with the `internals` feature, which this crate's own tests and benchmarks turn on
/// (through their dev-dependency on the crate itself) to reach the pieces they check one by one.
/// With the feature the module is public but hidden from the documentation: nothing in it is
/// promised to stay.
macro_rules! internal_mod {
    ($(#[$meta:meta])* $name:ident) => {
        $(#[$meta])*
        #[cfg(feature = "internals")]
        #[doc(hidden)]
        pub mod $name;
        $(#[$meta])*
        #[cfg(not(feature = "internals"))]
        pub(crate) mod $name;
    };
}

#[cfg(feature = "mimalloc")]
pub mod alloc;
pub mod csg;
pub mod diag;
pub mod eval;
internal_mod!(
    /// File readers (DXF, SVG) the evaluator and the 2D stage share.
    formats
);
pub mod geom2d;
pub mod mesh;
pub mod output;
pub mod pipeline;
pub mod render;
pub mod snapshot;
pub mod syntax;

/// The README's Rust examples, compiled and run as doc tests (`cargo test --doc`), so that
/// what a new user copies works from their own crate.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
