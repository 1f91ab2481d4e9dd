//! The case text as it is written: tables, keys with their provenance comments.

use std::fmt::Write as _;

/// A TOML document under construction.
#[derive(Debug, Default)]
pub(super) struct Doc {
    pub(super) out: String,
}

impl Doc {
    /// A `# …` comment line.
    pub(super) fn comment(&mut self, text: &str) {
        for line in text.lines() {
            let _ = writeln!(self.out, "# {line}");
        }
    }

    /// A table header (`[case]`, `[[bus]]`, …) after a blank line.
    pub(super) fn table(&mut self, header: &str) {
        let _ = writeln!(self.out, "\n{header}");
    }

    /// `key = value  # source`; `value` is already TOML.
    pub(super) fn kv(&mut self, key: &str, value: &str, source: &str) {
        if source.is_empty() {
            let _ = writeln!(self.out, "{key} = {value}");
        } else {
            let _ = writeln!(self.out, "{key} = {value}  # {source}");
        }
    }

    /// `key = "text"  # source`.
    pub(super) fn kv_str(&mut self, key: &str, value: &str, source: &str) {
        self.kv(key, &string(value), source);
    }

    /// `key = number  # source`.
    pub(super) fn kv_num(&mut self, key: &str, value: f64, source: &str) {
        self.kv(key, &num(value), source);
    }
}

/// A TOML basic string.
pub(super) fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A TOML float: the shortest text of the value rounded to 12 significant digits (so 3 × 0.05
/// reads 0.15, and every RAW value, which has fewer digits, is written as read), always with a
/// point or an exponent (so TOML does not read an integer).
pub(super) fn num(v: f64) -> String {
    let v: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    let s = format!("{v}");
    if s.contains(['.', 'e', 'E', 'n', 'i']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// A TOML array of strings.
pub(super) fn strings<'a>(items: impl IntoIterator<Item = &'a str>) -> String {
    let v: Vec<String> = items.into_iter().map(string).collect();
    format!("[{}]", v.join(", "))
}
