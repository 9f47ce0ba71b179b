//! The few nalgebra types the core is written in.

/// The scalar type of every coordinate.
pub type Real = f64;
/// A disk centre.
pub type Point = nalgebra::Point2<Real>;
/// A displacement.
pub type Vector = nalgebra::Vector2<Real>;
