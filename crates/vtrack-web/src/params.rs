//! Request parameters: the query string and path segments, percent-decoded, each checked
//! against the parameters the route knows; a bad one is named in the 400 it gets.

use std::collections::BTreeMap;

/// A parameter that is not as the route expects: (parameter, what is wrong).
#[derive(Debug, PartialEq)]
pub struct Bad(pub String, pub String);

/// Percent-decodes (and `+` as a space in a query) into UTF-8 without control characters.
pub fn decode(s: &str, plus_is_space: bool) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'%' => {
                let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
                out.push(u8::from_str_radix(hex, 16).ok()?);
                i += 3;
            }
            b'+' if plus_is_space => {
                out.push(b' ');
                i += 1;
            }
            c => {
                out.push(c);
                i += 1;
            }
        }
    }
    let s = String::from_utf8(out).ok()?;
    (!s.chars().any(char::is_control)).then_some(s)
}

/// The query's parameters, each at most once, each one of `known`.
pub fn query(q: Option<&str>, known: &[&str]) -> Result<BTreeMap<String, String>, Bad> {
    let mut out = BTreeMap::new();
    for pair in q.unwrap_or("").split('&').filter(|p| !p.is_empty()) {
        let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
        let k = decode(k, true).ok_or_else(|| Bad(k.into(), "not a valid name".into()))?;
        if !known.contains(&k.as_str()) {
            return Err(Bad(
                k,
                if known.is_empty() {
                    "this page takes no parameters".into()
                } else {
                    format!("not a parameter here (known: {})", known.join(", "))
                },
            ));
        }
        let v = decode(v, true)
            .ok_or_else(|| Bad(k.clone(), "not valid percent-encoded UTF-8 text".into()))?;
        if v.len() > 200 {
            return Err(Bad(k, "longer than 200 bytes".into()));
        }
        if out.insert(k.clone(), v).is_some() {
            return Err(Bad(k, "given twice".into()));
        }
    }
    Ok(out)
}

/// A number parameter within [lo, hi], or the default when absent or empty.
pub fn number(
    q: &BTreeMap<String, String>,
    name: &str,
    default: f64,
    lo: f64,
    hi: f64,
) -> Result<f64, Bad> {
    match q.get(name).map(String::as_str) {
        None | Some("") => Ok(default),
        Some(v) => match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && (lo..=hi).contains(&x) => Ok(x),
            _ => Err(Bad(name.into(), format!("'{v}': a number in [{lo}, {hi}]"))),
        },
    }
}

/// A whole-number parameter within [lo, hi].
pub fn count(
    q: &BTreeMap<String, String>,
    name: &str,
    default: usize,
    lo: usize,
    hi: usize,
) -> Result<usize, Bad> {
    match q.get(name).map(String::as_str) {
        None | Some("") => Ok(default),
        Some(v) => match v.trim().parse::<usize>() {
            Ok(x) if (lo..=hi).contains(&x) => Ok(x),
            _ => Err(Bad(
                name.into(),
                format!("'{v}': a whole number in [{lo}, {hi}]"),
            )),
        },
    }
}

/// A parameter that is one of `allowed`.
pub fn choice(
    q: &BTreeMap<String, String>,
    name: &str,
    default: &str,
    allowed: &[&str],
) -> Result<String, Bad> {
    match q.get(name).map(String::as_str) {
        None | Some("") => Ok(default.into()),
        Some(v) if allowed.contains(&v) => Ok(v.into()),
        Some(v) => Err(Bad(
            name.into(),
            format!("'{v}': one of {}", allowed.join(", ")),
        )),
    }
}

/// A name parameter (a station or vehicle), or none when absent or empty: letters, digits,
/// spaces and `- _ . : , ( ) # +` only (no quotes, semicolons or angle brackets: a name
/// never needs them, and a request that sends them is refused, not searched for).
pub fn name(q: &BTreeMap<String, String>, name: &str) -> Result<Option<String>, Bad> {
    match q.get(name).filter(|v| !v.is_empty()) {
        None => Ok(None),
        Some(v)
            if v.chars()
                .all(|c| c.is_alphanumeric() || " -_.:,()#+".contains(c)) =>
        {
            Ok(Some(v.clone()))
        }
        Some(v) => Err(Bad(
            name.into(),
            format!(
                "'{}': a name of letters, digits, spaces and - _ . : , ( ) # +",
                v.escape_default()
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_and_plus_decode_and_controls_are_refused() {
        assert_eq!(decode("V00244%3A3%3AR", false).unwrap(), "V00244:3:R");
        assert_eq!(decode("a+b", true).unwrap(), "a b");
        assert_eq!(decode("a+b", false).unwrap(), "a+b");
        assert_eq!(decode("%2e%2e%2F", false).unwrap(), "../");
        assert!(decode("%0a", false).is_none());
        assert!(decode("%zz", false).is_none());
        assert!(decode("%f", false).is_none());
        assert!(decode("%ff%fe", false).is_none());
    }

    #[test]
    fn unknown_repeated_and_out_of_range_parameters_are_named() {
        let k = ["limit", "order"];
        assert_eq!(query(Some("x=1"), &k).unwrap_err().0, "x");
        assert_eq!(query(Some("limit=1&limit=2"), &k).unwrap_err().0, "limit");
        let q = query(Some("limit=9999&order=p_cfr"), &k).unwrap();
        assert_eq!(count(&q, "limit", 100, 1, 500).unwrap_err().0, "limit");
        let q = query(Some("limit=nan"), &k).unwrap();
        assert!(count(&q, "limit", 100, 1, 500).is_err());
        assert!(number(&q, "limit", 0.0, 0.0, 1.0).is_err());
        let q = query(Some("order=p_cfr%27%3B+DROP+TABLE+wheels%3B--"), &k).unwrap();
        assert_eq!(
            choice(&q, "order", "p_cfr", &["p_cfr", "median"])
                .unwrap_err()
                .0,
            "order"
        );
        let q = query(None, &k).unwrap();
        assert_eq!(count(&q, "limit", 100, 1, 500).unwrap(), 100);
        let k = ["station"];
        let q = query(Some("station=KAI%2C+north"), &k).unwrap();
        assert_eq!(name(&q, "station").unwrap().as_deref(), Some("KAI, north"));
        let q = query(Some("station=S1%27+OR+1%3D1+--"), &k).unwrap();
        assert_eq!(name(&q, "station").unwrap_err().0, "station");
    }
}
