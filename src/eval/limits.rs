//! The bounds on one evaluation: OpenSCAD 2021.01's own (call depth, tail-call iterations, the
//! ranges a `for` accepts, `TRACE:` lines) and ours against hostile or runaway models
//! ([`Limits`]: steps, vector length, nodes, echo bytes), with the messages that say one was
//! crossed. `Interp` counts against them in `eval::report`, which prints the messages.
//! See `docs/limits.md`.

/// Deepest nesting of non-tail function calls and module instantiations.
pub const MAX_CALL_DEPTH: usize = 10_000;
/// Most iterations of a tail-recursive function call.
pub const MAX_TAIL_ITERATIONS: usize = 1_000_000;
/// Most elements of a range that a list comprehension's `for` iterates over (fewer are refused).
pub const MAX_RANGE_ELEMENTS: u64 = 1_000_000;
/// The `for` module refuses ranges of this many elements or more (OpenSCAD 2021.01).
pub const MAX_FOR_MODULE_RANGE: u64 = 10_000;
/// Most iterations of a C-style `for` comprehension.
pub const MAX_FOR_C_ITERATIONS: usize = 1_000_000;
/// Most `TRACE:` lines after an error.
pub const MAX_TRACE_LINES: usize = 12;
/// Most elements of one vector that a comprehension or `concat` builds (the default of
/// [`Limits::max_vector_len`]).
pub const MAX_VECTOR_LEN: usize = 10_000_000;
/// Most evaluation steps (the default of [`Limits::max_steps`]).
pub const MAX_STEPS: u64 = 200_000_000;
/// Most nodes (primitives, transforms, groups) one evaluation makes (the default of
/// [`Limits::max_nodes`]).
pub const MAX_NODES: usize = 10_000_000;
/// Most bytes of `ECHO:` lines one evaluation prints (the default of
/// [`Limits::max_echo_bytes`]).
pub const MAX_ECHO_BYTES: usize = 256 << 20;

/// Bounds on one evaluation against hostile or runaway models: past each, evaluation stops with
/// an `ERROR:` line at the place that crossed it (OpenSCAD has none of these; it runs until it
/// is out of memory or time). See `docs/limits.md`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Steps: function calls, loop iterations (of comprehensions and of `for` modules) and
    /// elements copied by `concat`. 200,000,000 is about 20 s of evaluation.
    pub max_steps: u64,
    /// Elements of one vector built by a comprehension or `concat`.
    pub max_vector_len: usize,
    /// Nodes in the tree.
    pub max_nodes: usize,
    /// Bytes of `ECHO:` output.
    pub max_echo_bytes: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_steps: MAX_STEPS,
            max_vector_len: MAX_VECTOR_LEN,
            max_nodes: MAX_NODES,
            max_echo_bytes: MAX_ECHO_BYTES,
        }
    }
}

impl Limits {
    /// The error when evaluation takes more than [`Limits::max_steps`] steps.
    pub(crate) fn steps_message(&self) -> String {
        let max = self.max_steps;
        format!(
            "Evaluation stopped after {max} steps (function calls, loop iterations, copied elements)"
        )
    }

    /// The error when a vector grows past [`Limits::max_vector_len`] elements.
    pub(crate) fn vector_len_message(&self) -> String {
        let max = self.max_vector_len;
        format!("Vector too long: more than {max} elements")
    }

    /// The error when the tree grows past [`Limits::max_nodes`] nodes.
    pub(crate) fn nodes_message(&self) -> String {
        let max = self.max_nodes;
        format!("More than {max} nodes: the model is too large (primitive count limit)")
    }

    /// The error when `ECHO:` output grows past [`Limits::max_echo_bytes`] bytes.
    pub(crate) fn echo_message(&self) -> String {
        let max = self.max_echo_bytes;
        format!("Echo output exceeded {max} bytes")
    }
}
