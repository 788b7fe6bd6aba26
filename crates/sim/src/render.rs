//! PNG plots (feature `render`).
