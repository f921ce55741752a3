//! Text mutations for the fuzz targets (shared by vtrack-io's and vtrack-app's `fuzz.rs`):
//! characters inserted, deleted or replaced at random places, from an alphabet of the
//! characters that matter to TOML and CSV.

use proptest::prelude::*;

/// Characters that matter to TOML and CSV, plus digits and letters.
pub const ALPHABET: &[char] = &[
    '[', ']', '{', '}', '=', '"', '\'', ',', ';', '.', '-', '+', 'e', 'E', '#', '\n', '\t', ' ',
    '0', '1', '5', '9', 'n', 'a', 'i', 'f', 't', 'r', 'u', '_', '\u{feff}', '\u{0}', 'é', ':',
];

#[derive(Clone, Debug)]
pub enum Edit {
    Insert(usize, char),
    Delete(usize),
    Replace(usize, char),
}

pub fn edit() -> impl Strategy<Value = Edit> {
    let ch = prop::sample::select(ALPHABET);
    prop_oneof![
        (any::<usize>(), ch.clone()).prop_map(|(i, c)| Edit::Insert(i, c)),
        any::<usize>().prop_map(Edit::Delete),
        (any::<usize>(), ch).prop_map(|(i, c)| Edit::Replace(i, c)),
    ]
}

/// `text` with the edits applied in order (positions taken modulo the length).
pub fn apply(text: &str, edits: &[Edit]) -> String {
    let mut v: Vec<char> = text.chars().collect();
    for e in edits {
        let n = v.len().max(1);
        match *e {
            Edit::Insert(i, c) => v.insert(i % (v.len() + 1), c),
            Edit::Delete(i) if !v.is_empty() => {
                v.remove(i % n);
            }
            Edit::Replace(i, c) if !v.is_empty() => v[i % n] = c,
            _ => {}
        }
    }
    v.into_iter().collect()
}
