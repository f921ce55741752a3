//! One module per command family: clap arguments → `vtrack-app` options → the workflow →
//! its report printed. No workflow logic and no file access here.

pub mod fleet;
pub mod kam;
pub mod post;
pub mod run;
pub mod sweep;
pub mod track;
pub mod wayside;
