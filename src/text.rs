//! Wording for messages people read: counts with the noun in the right number.

/// `n` and the noun: "1 triangle", "3 triangles" (`plural` for any count other than 1).
pub fn count(n: usize, singular: &str, plural: &str) -> String {
    format!("{n} {}", if n == 1 { singular } else { plural })
}

/// "was" for one, "were" for any other count.
pub fn were(n: usize) -> &'static str {
    if n == 1 {
        "was"
    } else {
        "were"
    }
}

/// "is" for one, "are" for any other count.
pub fn are(n: usize) -> &'static str {
    if n == 1 {
        "is"
    } else {
        "are"
    }
}

/// "has" for one, "have" for any other count.
pub fn has(n: usize) -> &'static str {
    if n == 1 {
        "has"
    } else {
        "have"
    }
}

/// `x` with at most four significant digits and no trailing zeros, plainly between 0.001 and
/// 10 000 ("0.25", "1235") and in scientific notation outside ("2.4e-4", "1.5e6"), "0" for zero:
/// a quantity in a message, not a value to read back exactly.
pub fn sci(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let scientific = format!("{x:.3e}");
    let Some((mantissa, exponent)) = scientific.split_once('e') else {
        return scientific;
    };
    let exponent: i32 = exponent.parse().unwrap_or(0);
    if (-3..4).contains(&exponent) {
        let decimals = (3 - exponent).max(0) as usize;
        let plain = format!("{x:.decimals$}");
        if plain.contains('.') {
            return plain.trim_end_matches('0').trim_end_matches('.').to_string();
        }
        return plain;
    }
    let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
    format!("{mantissa}e{exponent}")
}

/// `x` with `decimals` decimals, or in exponent form with `exponent_decimals` where the decimals
/// would hide it (below 1e-4: 1.1e-8 is not 0.000000) or print a long row of digits (1e6 and
/// up, a volume of 1.8e25); 0 with the decimals.
pub fn decimals_or_exponent(x: f64, decimals: usize, exponent_decimals: usize) -> String {
    if x == 0.0 || (1e-4..1e6).contains(&x.abs()) {
        fixed(x, decimals)
    } else {
        format!("{x:.exponent_decimals$e}")
    }
}

/// Whether a quality value reads plainly with four decimals: 0, or from 1e-3 to 1e6 (at least
/// two significant digits, not a long row of them).
fn plain_quality(x: f64) -> bool {
    x == 0.0 || (1e-3..1e6).contains(&x.abs())
}

/// A quality value (ε, v, a signed distance) in a report: four decimals, or four significant
/// digits in exponent form below 1e-3 and from 1e6: an ε of 6.6e-5 had read "0.0001", one
/// under 5e-5 "0.0000" beside "force closure: yes", and 1.49e-4 "0.0001".
pub fn quality_value(x: f64) -> String {
    if plain_quality(x) {
        fixed(x, 4)
    } else {
        format!("{x:.3e}")
    }
}

/// A quality value before and after, "a -> b", in [`quality_value`]'s form (one form for both,
/// exponent where either needs it) with as many more digits (up to ten) as show that they
/// differ: a gain of 2e-6 had read "0.3390 -> 0.3390", one across 1e-4 "1.000e-4 -> 0.0001".
pub fn quality_change(a: f64, b: f64) -> String {
    let exponent = !(plain_quality(a) && plain_quality(b));
    let mut digits = 4;
    loop {
        let shown = |x: f64| {
            if exponent && x != 0.0 {
                format!("{x:.*e}", digits - 1)
            } else {
                fixed(x, digits)
            }
        };
        let (from, to) = (shown(a), shown(b));
        if from != to || a == b || digits == 10 {
            return format!("{from} -> {to}");
        }
        digits += 1;
    }
}

/// `x` with `decimals` decimals, where a value that rounds to zero reads "0.00" rather than
/// "-0.00" (a coordinate of -1e-17 m is no side of the origin).
pub fn fixed(x: f64, decimals: usize) -> String {
    let text = format!("{x:.decimals$}");
    match text.strip_prefix('-') {
        Some(magnitude) if magnitude.chars().all(|c| c == '0' || c == '.') => magnitude.into(),
        _ => text,
    }
}

/// [`fixed`] without trailing zeros: "180", "0.785398" (a limit in a message).
pub fn trimmed(x: f64, decimals: usize) -> String {
    let text = fixed(x, decimals);
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// [`fixed`] with a sign: "+0.000" for a value that rounds to zero (a normal's component of
/// -1e-17 is no direction).
pub fn signed_fixed(x: f64, decimals: usize) -> String {
    let text = fixed(x, decimals);
    if text.starts_with('-') {
        text
    } else {
        format!("+{text}")
    }
}

/// A 6-D wrench as "(f_x, f_y, f_z | τ_x, τ_y, τ_z)", each component by [`signed_fixed`] with
/// four decimals.
pub fn wrench(w: &[f64; 6]) -> String {
    let part = |p: &[f64]| p.iter().map(|&x| signed_fixed(x, 4)).collect::<Vec<_>>().join(", ");
    format!("({} | {})", part(&w[..3]), part(&w[3..]))
}

/// `s` as one CSV field (RFC 4180): as it is, or in double quotes, with its quotes doubled,
/// when it holds a comma, a quote or a line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The fields of one CSV line, each trimmed, where a field in double quotes may hold commas
/// and doubled quotes (as [`csv_field`] and spreadsheet programs write them); an error for a
/// quote that is not closed.
pub fn csv_fields(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            '"' if quoted => quoted = false,
            '"' if field.trim().is_empty() => {
                field.clear();
                quoted = true;
            }
            ',' if !quoted => fields.push(std::mem::take(&mut field).trim().to_string()),
            c => field.push(c),
        }
    }
    if quoted {
        return Err("a quoted field is not closed".into());
    }
    fields.push(field.trim().to_string());
    Ok(fields)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_agree_with_their_nouns_and_verbs() {
        assert_eq!(count(1, "triangle", "triangles"), "1 triangle");
        assert_eq!(count(0, "triangle", "triangles"), "0 triangles");
        assert_eq!(count(2, "part", "parts"), "2 parts");
        assert_eq!((were(1), were(3)), ("was", "were"));
        assert_eq!((are(1), are(0)), ("is", "are"));
        assert_eq!((has(1), has(2)), ("has", "have"));
    }

    #[test]
    fn quantities_keep_four_significant_digits_without_trailing_zeros() {
        assert_eq!(sci(2.3999999999999998e-4), "2.4e-4");
        assert_eq!(sci(1234.5678), "1235");
        assert_eq!(sci(12345.678), "1.235e4");
        assert_eq!(sci(-0.5), "-0.5");
        assert_eq!(sci(2.0), "2");
        assert_eq!(sci(0.0012346), "0.001235");
        assert_eq!(sci(0.0), "0");
        assert_eq!(sci(f64::INFINITY), "inf");
    }

    /// A small ε reads as a number, not 0.0000 beside "force closure: yes", and a change shows
    /// with the digits it needs: grasp 3's accepted gain of 2e-6 had read "0.3390 -> 0.3390".
    #[test]
    fn quality_values_show_small_values_and_changes() {
        assert_eq!(quality_value(6.5856e-5), "6.586e-5");
        assert_eq!(quality_value(0.150403), "0.1504");
        assert_eq!(quality_value(0.0), "0.0000");
        assert_eq!(quality_value(1.8e25), "1.800e25");
        assert_eq!(quality_value(-2e-5), "-2.000e-5");
        assert_eq!(quality_change(0.3390012, 0.3390032), "0.339001 -> 0.339003");
        assert_eq!(quality_change(0.1504, 0.155179), "0.1504 -> 0.1552");
        assert_eq!(quality_change(0.0, 0.0), "0.0000 -> 0.0000");
        assert_eq!(quality_change(1.0, 1.0 + 1e-12), "1.0000000000 -> 1.0000000000");
        assert_eq!(quality_change(6.58512e-5, 6.58538e-5), "6.5851e-5 -> 6.5854e-5");
        assert_eq!(quality_change(9.99999e-5, 1.00001e-4), "9.99999e-5 -> 1.00001e-4");
        assert_eq!(quality_change(0.0, 6.6e-5), "0.0000 -> 6.600e-5");
        assert_eq!(quality_value(1.49e-4), "1.490e-4");
        assert_eq!(quality_value(0.0067), "0.0067");
        assert_eq!(decimals_or_exponent(1.1e-8, 6, 6), "1.100000e-8");
    }

    #[test]
    fn signed_values_that_round_to_zero_read_plus_zero() {
        assert_eq!(signed_fixed(-1e-17, 3), "+0.000");
        assert_eq!(signed_fixed(-0.0, 3), "+0.000");
        assert_eq!(signed_fixed(-0.0004, 3), "+0.000");
        assert_eq!(signed_fixed(-0.0006, 3), "-0.001");
        assert_eq!(signed_fixed(0.25, 2), "+0.25");
        assert_eq!((trimmed(180.0, 6), trimmed(0.125125125, 6)), ("180".into(), "0.125125".into()));
        assert_eq!(
            (fixed(-0.001, 2), fixed(-0.01, 2), fixed(2.71, 1)),
            ("0.00".into(), "-0.01".into(), "2.7".into())
        );
        assert_eq!(
            wrench(&[0.5, -0.0, 1.0, -0.25, 0.0, 1e-9]),
            "(+0.5000, +0.0000, +1.0000 | -0.2500, +0.0000, +0.0000)"
        );
    }

    /// A field with a comma or a quote goes in quotes and reads back; plain fields stay plain.
    #[test]
    fn csv_fields_round_trip() {
        let reasons =
            ["", "skipped: link F1 distal starts inside the object", "a, b", "say \"hi\""];
        let line: Vec<String> = reasons.iter().map(|r| csv_field(r)).collect();
        let line = line.join(",");
        assert_eq!(
            line,
            ",skipped: link F1 distal starts inside the object,\"a, b\",\"say \"\"hi\"\"\""
        );
        assert_eq!(csv_fields(&line).unwrap(), reasons);
        assert_eq!(csv_fields(" 1 , true ,x").unwrap(), ["1", "true", "x"]);
        assert!(csv_fields("1,\"open").is_err());
    }
}
