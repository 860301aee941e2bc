pub mod bench;
pub mod dynamics;
pub mod eval;
pub mod export;
pub mod ik;
pub mod inspect;
pub mod run;
pub mod serve;
