//! What only the process needs, beside the library's pipeline: the flags ([`args`]),
//! `--watch` ([`watch`]), the progress bar ([`progress`]), the terminal preview ([`show`]),
//! the `--stats` file ([`stats`]) and the printing of what the stages said ([`report`]).

pub mod args;
pub mod progress;
pub mod report;
pub mod show;
pub mod stats;
pub mod watch;
