//! Working with finished runs: the spectrum of any channel over a window ([`spectrum`]), and
//! several runs on shared axes with their summaries side by side ([`compare`]).

pub mod compare;
pub mod spectrum;
