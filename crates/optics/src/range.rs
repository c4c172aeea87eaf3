//! Lists and ranges of object distances: `18,20,22`, `18:28:0.5` (start:stop:step, both ends included),
//! optionally followed by a unit (`457:711:25.4 mm`).

use crate::error::{OpticsError, Result};
use crate::units::{split_number_unit, LengthUnit};

/// Parses a distance list or range into millimetres. Items without a unit are in `default_unit`; a unit written at
/// the end applies to the whole list. `field` names the option for error messages.
///
/// ```
/// use wfiris_optics::range::parse_distances_mm;
/// use wfiris_optics::units::LengthUnit;
/// let d = parse_distances_mm("--distances-in", "18:28:0.5", LengthUnit::Inch).unwrap();
/// assert_eq!(d.len(), 21);
/// assert!((d[0] - 457.2).abs() < 1e-9 && (d[20] - 711.2).abs() < 1e-9);
/// ```
pub fn parse_distances_mm(field: &str, text: &str, default_unit: LengthUnit) -> Result<Vec<f64>> {
    let (body, unit) = split_trailing_unit(text);
    let unit = if unit.is_empty() {
        default_unit
    } else {
        LengthUnit::parse(field, unit)?
    };
    let values = parse_number_list(field, body)?;
    let mut out = Vec::with_capacity(values.len());
    for v in values {
        if v <= 0.0 {
            return Err(OpticsError::field(
                field,
                format!("distances must be > 0, got {v}"),
            ));
        }
        let mm = v * unit.mm();
        if !mm.is_finite() {
            return Err(OpticsError::field(
                field,
                format!("{} is too far to be a distance", crate::units::readable(v)),
            ));
        }
        out.push(mm);
    }
    Ok(out)
}

/// Parses a comma-separated list of numbers, or one inclusive `start:stop:step` range, with no unit.
pub fn parse_number_list(field: &str, text: &str) -> Result<Vec<f64>> {
    let text = text.trim();
    if text.is_empty() {
        return Err(OpticsError::field(field, "empty list"));
    }
    if text.contains(':') {
        return parse_range(field, text);
    }
    text.split(',')
        .map(|item| parse_finite(field, item))
        .collect()
}

/// The most values a range may expand to, so that a typo such as `18:28:0.0001` is refused rather than run.
pub const MAX_RANGE_LEN: usize = 100_000;

fn parse_range(field: &str, text: &str) -> Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(':').collect();
    if parts.len() != 3 {
        return Err(OpticsError::field(
            field,
            format!("a range is start:stop:step, got '{text}'"),
        ));
    }
    let start = parse_finite(field, parts[0])?;
    let stop = parse_finite(field, parts[1])?;
    let step = parse_finite(field, parts[2])?;
    if step == 0.0 {
        return Err(OpticsError::field(field, "range step must not be zero"));
    }
    let span = stop - start;
    if span != 0.0 && span.signum() != step.signum() {
        return Err(OpticsError::field(
            field,
            format!("step {step} never reaches {stop} from {start}"),
        ));
    }
    let steps = span / step;
    let whole = steps.round();
    if (steps - whole).abs() > 1e-6 * whole.abs().max(1.0) {
        return Err(OpticsError::field(
            field,
            format!("step {step} does not divide {start}..{stop} evenly"),
        ));
    }
    // Counted in floating point first: a span of 1e20 steps must not wrap an integer.
    if whole.is_nan() || whole + 1.0 > MAX_RANGE_LEN as f64 {
        return Err(OpticsError::field(
            field,
            format!(
                "range has {:.3e} values, more than {MAX_RANGE_LEN}",
                whole + 1.0
            ),
        ));
    }
    let count = whole as usize + 1;
    Ok((0..count).map(|i| start + step * i as f64).collect())
}

fn parse_finite(field: &str, item: &str) -> Result<f64> {
    let item = item.trim();
    let v: f64 = item
        .parse()
        .map_err(|_| OpticsError::field(field, format!("'{item}' is not a number")))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(OpticsError::field(
            field,
            format!("'{item}' is not a finite number"),
        ))
    }
}

/// Splits off a unit written after the last number (`"18:28:0.5 in"` → (`"18:28:0.5"`, `"in"`)).
fn split_trailing_unit(text: &str) -> (&str, &str) {
    let text = text.trim();
    let last = text.rsplit([',', ':']).next().unwrap_or(text);
    let (_, unit) = split_number_unit(last);
    if unit.is_empty() || last.trim().eq_ignore_ascii_case("nan") {
        return (text, "");
    }
    let body = &text[..text.len() - unit.len()];
    (body.trim_end(), unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_distance_that_overflows_in_millimetres_is_refused() {
        // Found by the fuzz target: 1e308 in is finite, 2.54e309 mm is not.
        let e = parse_distances_mm("d", "1e308", LengthUnit::Inch).unwrap_err();
        assert!(e.to_string().contains("too far"), "{e}");
    }

    #[test]
    fn ranges_include_both_ends() {
        let d = parse_number_list("d", "18:28:0.5").unwrap();
        assert_eq!(d.len(), 21);
        assert_eq!(d[0], 18.0);
        assert_eq!(d[20], 28.0);
        assert_eq!(parse_number_list("d", "28:18:-1").unwrap().len(), 11);
        assert_eq!(parse_number_list("d", "5:5:1").unwrap(), vec![5.0]);
    }

    #[test]
    fn lists_and_units() {
        let d = parse_distances_mm("d", "18, 21.5,28", LengthUnit::Inch).unwrap();
        for (got, want) in d.iter().zip([457.2, 546.1, 711.2]) {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
        assert_eq!(d.len(), 3);
        let d = parse_distances_mm("d", "500:600:50 mm", LengthUnit::Inch).unwrap();
        assert_eq!(d, vec![500.0, 550.0, 600.0]);
        let d = parse_distances_mm("d", "500mm", LengthUnit::Inch).unwrap();
        assert_eq!(d, vec![500.0]);
    }

    #[test]
    fn bad_ranges_are_errors_naming_the_field() {
        for bad in [
            "18:28:0",
            "18:28",
            "18:28:-1",
            "18:28:0.3",
            "",
            "a,b",
            "18:28:1e-9",
            "nan",
            "-3",
            "0",
            "18 ft",
        ] {
            let e = parse_distances_mm("--distances-in", bad, LengthUnit::Inch).unwrap_err();
            assert!(e.to_string().starts_with("--distances-in"), "{bad}: {e}");
        }
    }
}
