//! Contacts: closing the fingers until they touch ([`locate()`]) and turning the touching link
//! patches into point contacts with normals and friction ([`analyse`]); links of the hand that
//! overlap each other where the fingers stopped ([`overlap`]).

pub mod analyse;
pub mod clearance;
pub mod flat;
pub mod locate;
pub mod overlap;

pub use locate::{locate, Configuration, ContactSearch, LocateOptions, Located, LocatorState};

#[cfg(test)]
mod test_fixtures;
#[cfg(test)]
mod test_locate;
