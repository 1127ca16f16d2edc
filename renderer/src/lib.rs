//! Ray tracing through curved spacetimes. Not implemented yet.
