//! Helpers the workspace's tests share (a dev-dependency only; nothing here ships): a global
//! allocator that counts allocations ([`alloc`]), the shipped robot models ([`models`]), and
//! a mutation harness for fuzzing text formats ([`mutate`]), and a deterministic generator
//! for random states ([`rng::Lcg`]).
#![warn(missing_docs)]
pub mod alloc;
pub mod models;
pub mod mutate;
pub mod rng;
