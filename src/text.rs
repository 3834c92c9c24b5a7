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
}
