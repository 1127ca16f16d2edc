//! `#[metric(...)]`: compile-time generation of metric kernels.
//!
//! Not implemented yet: this crate currently exports nothing. The attribute will parse its
//! arguments with `syn` and hand the metric to `cas`, emitting the same items as the
//! `metricgen` command-line tool.
