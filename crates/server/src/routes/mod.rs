//! HTTP handlers, one module per endpoint family.

pub mod health;
