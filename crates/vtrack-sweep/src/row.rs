//! One committed case as stored in `cases/INDEX-ID.json` and as a row of the sweep's table:
//! its index and id, status, axis inputs and outputs.

use crate::plan::AxisValue;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A committed case: its inputs, status and outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub index: usize,
    pub id: String,
    /// `ok`, `failed` (the run diverged) or `invalid` (the configuration is).
    pub status: String,
    pub error: String,
    pub inputs: Vec<(String, Input)>,
    /// Outputs by name (absent where the run has no such quantity).
    pub outputs: BTreeMap<String, Option<f64>>,
}

/// An axis value as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Input {
    Num(f64),
    Text(String),
}

impl From<&AxisValue> for Input {
    fn from(v: &AxisValue) -> Self {
        match v {
            AxisValue::Num(x) => Input::Num(*x),
            AxisValue::Text(s) => Input::Text(s.clone()),
        }
    }
}
