//! The fabric, beam and contact parts against closed forms and published numbers, in one test
//! binary (one link instead of five).

mod capstan;
mod contact_patch;
mod elastica;
mod membrane_balloon;
mod plate_bending;
mod skin_membrane;
