//! Pictures: top-down scenes, animations, charts and membership-function plots.
pub mod charts;
pub mod membership;
pub mod scene;
