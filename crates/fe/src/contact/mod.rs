//! Contact between two deformable surfaces: the node-to-segment penalty ([`segment`]) and the
//! pairing of a model's surfaces on the system ([`pairing`]). Rigid plates are
//! [`crate::rigid_plate`] (re-exported here).

pub mod pairing;
pub mod segment;

pub use crate::rigid_plate::{auto_penalty, NodeContact, RigidPlate};
pub use pairing::{ContactError, ContactSet, FrictionState, NodeTouch, Uzawa};
