pub mod bench;
pub mod dynamics;
pub mod eval;
pub mod export;
pub mod inspect;
