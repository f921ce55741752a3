//! Passage times: the `time` column as detectors write it — an ISO 8601 date or date-time
//! (`2026-03-01`, `2026-03-01T14:05`, `2026-03-01 14:05:30Z`, with `.fff` seconds or a
//! `±HH:MM` offset) or seconds since 1970-01-01 UTC — as UTC seconds, and back as text.

/// Seconds in a day.
pub const DAY: f64 = 86_400.0;

/// Days since 1970-01-01 of a civil date (Howard Hinnant's `days_from_civil`).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The civil date of a day number (the inverse of `days_from_civil`).
fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

fn days_in_month(y: i64, m: i64) -> i64 {
    match m {
        4 | 6 | 9 | 11 => 30,
        2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        2 => 28,
        _ => 31,
    }
}

/// A time as UTC seconds since 1970-01-01; the error says what was expected.
pub fn parse(s: &str) -> Result<f64, String> {
    let s = s.trim();
    let bad = || {
        format!(
            "time = '{s}': expected an ISO 8601 date or date-time (2026-03-01, 2026-03-01T14:05:30Z) or seconds since 1970"
        )
    };
    if s.is_empty() {
        return Err("time is missing: the fleet orders passages by time".into());
    }
    if let Ok(x) = s.parse::<f64>() {
        return if x.is_finite() && x.abs() < 1e11 {
            Ok(x)
        } else {
            Err(bad())
        };
    }
    let num = |t: &str| -> Result<i64, String> {
        if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
            return Err(bad());
        }
        t.parse().map_err(|_| bad())
    };
    let (date, rest) = match s.find(['T', ' ']) {
        Some(i) => (&s[..i], s[i + 1..].trim()),
        None => (s, ""),
    };
    let mut parts = date.split('-');
    let (y, m, d) = (
        num(parts.next().unwrap_or(""))?,
        num(parts.next().unwrap_or(""))?,
        num(parts.next().unwrap_or(""))?,
    );
    if parts.next().is_some() || !(1900..=2200).contains(&y) || !(1..=12).contains(&m) {
        return Err(bad());
    }
    if d < 1 || d > days_in_month(y, m) {
        return Err(bad());
    }
    let mut secs = days_from_civil(y, m, d) as f64 * DAY;
    if rest.is_empty() {
        return Ok(secs);
    }
    // The clock, then a zone: Z, +HH:MM, -HH:MM (none: UTC).
    let (clock, offset) = match rest.find(['Z', 'z', '+', '-']) {
        Some(i) => (&rest[..i], &rest[i..]),
        None => (rest, ""),
    };
    let mut hms = clock.split(':');
    let h = num(hms.next().unwrap_or(""))?;
    let mi = num(hms.next().unwrap_or(""))?;
    let sec: f64 = match hms.next() {
        None => 0.0,
        Some(t) => t.parse::<f64>().map_err(|_| bad())?,
    };
    if hms.next().is_some() || h > 23 || mi > 59 || !(0.0..61.0).contains(&sec) {
        return Err(bad());
    }
    secs += (h * 3600 + mi * 60) as f64 + sec;
    if let Some(o) = offset.strip_prefix(['+', '-']) {
        let sign = if offset.starts_with('-') { -1.0 } else { 1.0 };
        let (oh, om) = o.split_once(':').unwrap_or((o, "0"));
        let (oh, om) = (num(oh)?, num(om)?);
        if oh > 14 || om > 59 {
            return Err(bad());
        }
        secs -= sign * (oh * 3600 + om * 60) as f64;
    } else if !(offset.is_empty() || offset.eq_ignore_ascii_case("z")) {
        return Err(bad());
    }
    Ok(secs)
}

/// UTC seconds as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn format(secs: f64) -> String {
    let day = (secs / DAY).floor() as i64;
    let (y, m, d) = civil_from_days(day);
    let s = (secs - day as f64 * DAY).round() as i64;
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        s / 3600,
        s % 3600 / 60,
        s % 60
    )
}

/// UTC seconds as the date `YYYY-MM-DD`.
pub fn date(secs: f64) -> String {
    let (y, m, d) = civil_from_days((secs / DAY).floor() as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_times_are_utc_seconds() {
        // 2000-03-01 is day 11 017 since 1970 (the Unix epoch's civil calendar).
        assert_eq!(parse("2000-03-01").unwrap(), 11_017.0 * DAY);
        assert_eq!(parse("1970-01-01T00:00:00Z").unwrap(), 0.0);
        assert_eq!(
            parse("2026-03-01T14:05:30Z").unwrap(),
            parse("2026-03-01 14:05:30").unwrap()
        );
        // An offset of +02:00 is two hours before UTC's same clock.
        assert_eq!(
            parse("2026-03-01T14:05:30+02:00").unwrap(),
            parse("2026-03-01T12:05:30Z").unwrap()
        );
        assert_eq!(
            parse("2024-02-29").unwrap() + DAY,
            parse("2024-03-01").unwrap()
        );
        assert_eq!(parse("1700000000").unwrap(), 1.7e9);
        for s in [
            "2026-03-01T14:05:30Z",
            "2024-02-29T23:59:59Z",
            "1999-12-31T00:00:00Z",
        ] {
            assert_eq!(format(parse(s).unwrap()), s);
        }
        assert_eq!(date(parse("2026-12-20T23:00:00Z").unwrap()), "2026-12-20");
    }

    #[test]
    fn a_bad_time_is_an_error_saying_what_is_expected() {
        for s in [
            "",
            "2023-02-29",
            "2026-13-01",
            "yesterday",
            "2026-01-01T25:00",
            "nan",
            "1e300",
        ] {
            let e = parse(s).unwrap_err();
            assert!(e.contains("time"), "{s}: {e}");
        }
    }
}
