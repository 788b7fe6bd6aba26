//! HTTP handlers, one module per endpoint family.

pub mod body;
pub mod figures;
pub mod flows;
pub mod hazard_layer;
pub mod health;
pub mod params;
pub mod place;
pub mod png;
pub mod route;
pub mod simulate;
pub mod tiles;
pub mod zones;
