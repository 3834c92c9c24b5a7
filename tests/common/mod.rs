//! Shared test helpers: running the binary, a seeded wrench-set generator and a brute-force hull
//! oracle.
#![allow(dead_code)]

pub mod brute_hull;
pub mod cli;
pub mod wrench_sets;
