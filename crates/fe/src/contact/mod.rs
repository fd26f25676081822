//! Contact: rigid plates on the body's nodes ([`plate`]) and the node-to-segment penalty
//! between two deformable surfaces ([`segment`]).

pub mod pairing;
mod plate;
pub mod segment;

pub use pairing::{ContactError, ContactSet, NodeTouch};
pub use plate::{auto_penalty, NodeContact, RigidPlate};
