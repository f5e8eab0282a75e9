//! A report summary's values as text with their units: the unit comes from the key's suffix
//! (`_m`, `_rad`, `_ns`, `_s`; `minutes`), the number is scaled to a prefix that keeps it
//! readable (0.000123 m → 123.0 µm) and shown to four significant digits.

use serde_json::Value;

/// A unit the summary's keys name, with the prefixes its values are shown in (largest
/// first, each with its factor to the unit the key names).
struct Unit {
    prefixes: &'static [(&'static str, f64)],
}

const METRE: Unit = Unit {
    prefixes: &[("m", 1.0), ("mm", 1e-3), ("µm", 1e-6), ("nm", 1e-9)],
};
const RADIAN: Unit = Unit {
    prefixes: &[("rad", 1.0), ("mrad", 1e-3), ("µrad", 1e-6)],
};
const SECOND: Unit = Unit {
    prefixes: &[("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9)],
};
const NANOSECOND: Unit = Unit {
    prefixes: &[("s", 1e9), ("ms", 1e6), ("µs", 1e3), ("ns", 1.0)],
};
const MINUTE: Unit = Unit {
    prefixes: &[("min", 1.0)],
};

/// The unit a key names by its last `_suffix` (or `minutes`), if any.
fn unit_of(key: &str) -> Option<&'static Unit> {
    let leaf = key.rsplit('.').next().unwrap_or(key);
    if leaf == "minutes" {
        return Some(&MINUTE);
    }
    match leaf.rsplit('_').next() {
        Some("m") => Some(&METRE),
        Some("rad") => Some(&RADIAN),
        Some("s") => Some(&SECOND),
        Some("ns") => Some(&NANOSECOND),
        _ => None,
    }
}

/// `x` to four significant digits (no exponent: the prefixes keep values near 1..1000).
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = 3 - x.abs().log10().floor() as i32;
    format!("{x:.*}", digits.clamp(0, 12) as usize)
}

/// The prefix of `unit` for values up to `magnitude` (in the key's unit): the largest one
/// the magnitude reaches, else the smallest.
fn prefix_for(unit: &Unit, magnitude: f64) -> (&'static str, f64) {
    let smallest = unit.prefixes[unit.prefixes.len() - 1];
    unit.prefixes
        .iter()
        .copied()
        .find(|(_, factor)| magnitude >= *factor)
        .filter(|_| magnitude > 0.0)
        .unwrap_or(if magnitude > 0.0 {
            smallest
        } else {
            unit.prefixes[0]
        })
}

/// Numbers in `unit`, all in the one prefix the largest of them needs.
fn with_unit(unit: &Unit, values: &[f64]) -> String {
    let magnitude = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (name, factor) = prefix_for(unit, magnitude);
    let shown: Vec<String> = values.iter().map(|v| significant(v / factor)).collect();
    match shown.as_slice() {
        [one] => format!("{one} {name}"),
        many => format!("({}) {name}", many.join(", ")),
    }
}

/// A summary value under `key` as text: numbers (and arrays of numbers) with the key's unit
/// and four significant digits, integers without a unit as they are, `null` as `none`.
pub fn format_value(key: &str, value: &Value) -> String {
    let unit = unit_of(key);
    match value {
        Value::Null => "none".to_owned(),
        Value::String(s) => s.clone(),
        Value::Number(n) => match (unit, n.as_f64()) {
            (Some(u), Some(x)) => with_unit(u, &[x]),
            (None, Some(x)) if !(n.is_u64() || n.is_i64()) => significant(x),
            _ => n.to_string(),
        },
        Value::Array(items) => {
            let numbers: Option<Vec<f64>> = items.iter().map(Value::as_f64).collect();
            match (unit, numbers) {
                _ if items.is_empty() => "none".to_owned(),
                (Some(u), Some(xs)) => with_unit(u, &xs),
                _ => items
                    .iter()
                    .map(|v| format_value(key, v))
                    .collect::<Vec<_>>()
                    .join("; "),
            }
        }
        v => v.to_string(),
    }
}

/// The summary's values as (key, text) rows, nested objects flattened to `a.b` keys.
pub fn summary_rows(prefix: &str, value: &Value, rows: &mut Vec<(String, String)>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                summary_rows(&key, v, rows);
            }
        }
        v => rows.push((prefix.to_owned(), format_value(prefix, v))),
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::format_value;

    #[test]
    fn values_get_the_keys_unit_scaled_to_four_significant_digits() {
        let cases = [
            ("final_error_m", json!(0.000123456), "123.5 µm"),
            ("min_obstacle_clearance_m", json!(0.0312), "31.20 mm"),
            (
                "goal_m",
                json!([0.75, 0.15, -0.11]),
                "(750.0, 150.0, -110.0) mm",
            ),
            ("obstacle.radius_m", json!(0.05), "50.00 mm"),
            ("max_tracking_error_rad", json!(0.004567), "4.567 mrad"),
            ("max_tracking_error_rad", json!(0.2), "200.0 mrad"),
            ("final_orientation_error_rad", json!(1.5), "1.500 rad"),
            ("wake_error_p99_ns", json!(35123), "35.12 µs"),
            ("compute_p99_ns", json!(812), "812.0 ns"),
            ("plant_rtt_p99_ns", json!(2_500_000), "2.500 ms"),
            ("tau_s", json!(2.5), "2.500 s"),
            ("hold_s", json!(0), "0 s"),
            ("minutes", json!(1.0234567), "1.023 min"),
            ("deadline_misses", json!(3), "3"),
            ("ticks", json!(12345), "12345"),
            ("robot", json!("ur5"), "ur5"),
            ("goal_reached", json!(true), "true"),
            ("replay.first_mismatch_tick", json!(null), "none"),
            (
                "fault_reasons",
                json!(["cycle 3: plant-lost", "at the end: none"]),
                "cycle 3: plant-lost; at the end: none",
            ),
            ("ratio", json!(0.123456), "0.1235"),
            ("fault_reasons", json!([]), "none"),
        ];
        for (key, value, text) in cases {
            assert_eq!(format_value(key, &value), text, "{key} = {value}");
        }
    }
}
