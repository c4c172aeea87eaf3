//! Lengths with units, as written in camera files and on the command line.

use crate::error::{finite, OpticsError, Result};

/// Millimetres in one inch (exact, by definition).
pub const MM_PER_IN: f64 = 25.4;

/// The units a length may be written in.
pub const LENGTH_UNITS: &str = "nm, um, mm, cm, m, in";

/// A unit of length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthUnit {
    Nanometre,
    Micrometre,
    Millimetre,
    Centimetre,
    Metre,
    Inch,
}

impl LengthUnit {
    /// Parses a unit symbol (`mm`, `in`, `um`, `µm`, ...). `field` names the value for the error message.
    pub fn parse(field: &str, symbol: &str) -> Result<Self> {
        Ok(match symbol.trim() {
            "nm" => Self::Nanometre,
            "um" | "µm" | "μm" => Self::Micrometre,
            "mm" => Self::Millimetre,
            "cm" => Self::Centimetre,
            "m" => Self::Metre,
            "in" | "inch" | "inches" | "\"" => Self::Inch,
            other => {
                return Err(OpticsError::UnknownUnit {
                    field: field.to_string(),
                    unit: other.to_string(),
                    known: LENGTH_UNITS,
                })
            }
        })
    }

    /// Millimetres in one of this unit.
    pub fn mm(self) -> f64 {
        match self {
            Self::Nanometre => 1e-6,
            Self::Micrometre => 1e-3,
            Self::Millimetre => 1.0,
            Self::Centimetre => 10.0,
            Self::Metre => 1000.0,
            Self::Inch => MM_PER_IN,
        }
    }

    pub fn symbol(self) -> &'static str {
        match self {
            Self::Nanometre => "nm",
            Self::Micrometre => "um",
            Self::Millimetre => "mm",
            Self::Centimetre => "cm",
            Self::Metre => "m",
            Self::Inch => "in",
        }
    }
}

/// Splits `"21.5 in"` or `"21.5in"` into the number and the unit symbol (empty when absent).
pub(crate) fn split_number_unit(text: &str) -> (&str, &str) {
    let text = text.trim();
    let split = text
        .char_indices()
        .find(|&(_, c)| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .map(|(i, _)| i)
        .unwrap_or(text.len());
    // "nan" and "inf" are words, not units: keep them with the number so that finiteness is reported.
    let (number, unit) = text.split_at(split);
    let lower = text.to_ascii_lowercase();
    if number.trim().is_empty() && (lower.starts_with("nan") || lower.starts_with("inf")) {
        let (word, rest) = text.split_at(3);
        return (word, rest.trim());
    }
    (number.trim(), unit.trim())
}

/// Parses a length such as `"50 mm"` or `"21.5 in"` into millimetres; `default_unit` applies when none is written
/// (`None` makes a unit mandatory).
pub fn parse_length_mm(field: &str, text: &str, default_unit: Option<LengthUnit>) -> Result<f64> {
    let (number, unit) = split_number_unit(text);
    let value: f64 = number.parse().map_err(|_| {
        OpticsError::field(
            field,
            format!("expected a length such as '50 mm' or '21.5 in', got '{text}'"),
        )
    })?;
    finite(field, value)?;
    let unit = if unit.is_empty() {
        default_unit.ok_or_else(|| {
            OpticsError::field(
                field,
                format!("'{text}' has no unit (write e.g. '{value} mm' or '{value} in')"),
            )
        })?
    } else {
        LengthUnit::parse(field, unit)?
    };
    Ok(value * unit.mm())
}

/// Formats a length in millimetres in the unit it should be shown in, without trailing noise (`"21.5 in"`).
pub fn format_length(mm: f64, unit: LengthUnit) -> String {
    let value = mm / unit.mm();
    let rounded = (value * 1e9).round() / 1e9;
    format!("{rounded} {}", unit.symbol())
}

/// A number as people read it: plain when it is of ordinary size, in scientific notation when it is tiny or huge
/// (1e-300, not three hundred zeros).
pub fn readable(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_lengths_in_every_unit() {
        assert_eq!(parse_length_mm("f", "50 mm", None).unwrap(), 50.0);
        assert_eq!(parse_length_mm("f", "21.5in", None).unwrap(), 546.1);
        assert!((parse_length_mm("f", "4.65 um", None).unwrap() - 0.00465).abs() < 1e-12);
        assert!((parse_length_mm("f", "4.65 µm", None).unwrap() - 0.00465).abs() < 1e-12);
        assert_eq!(parse_length_mm("f", "2 cm", None).unwrap(), 20.0);
        assert_eq!(
            parse_length_mm("f", "18", Some(LengthUnit::Inch)).unwrap(),
            457.2
        );
    }

    #[test]
    fn rejects_unknown_units_missing_units_and_nan() {
        let e = parse_length_mm("lens.efl", "50 ft", None).unwrap_err();
        assert!(e.to_string().contains("lens.efl"), "{e}");
        assert!(e.to_string().contains("'ft'"), "{e}");
        let e = parse_length_mm("lens.efl", "50", None).unwrap_err();
        assert!(e.to_string().contains("no unit"), "{e}");
        let e = parse_length_mm("lens.efl", "NaN mm", None).unwrap_err();
        assert!(e.to_string().contains("finite"), "{e}");
        let e = parse_length_mm("lens.efl", "mm", None).unwrap_err();
        assert!(e.to_string().starts_with("lens.efl"), "{e}");
    }

    #[test]
    fn formats_round_trip() {
        let mm = parse_length_mm("x", &format_length(546.1, LengthUnit::Inch), None).unwrap();
        assert!((mm - 546.1).abs() < 1e-9);
    }
}
