//! One PSS/E record split into fields, and typed access to them with errors that name the file,
//! line, record kind and field.
//!
//! Fields are separated by commas or blanks; strings are in single (or double) quotes and may
//! hold blanks and commas; a `/` outside quotes ends the record (the rest of the line is a
//! comment in RAW files, the record terminator in DYR files). Two commas in a row give an
//! empty field, which takes the field's PSS/E default.

use crate::PsseError;

/// One field as written.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Token {
    pub(crate) text: String,
    pub(crate) quoted: bool,
}

/// Splits one line into its fields; also says whether a `/` ended it.
pub(crate) fn split(line: &str) -> Result<(Vec<Token>, bool), String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut in_token = false;
    // A token just ended at a blank: a comma that follows separates, it adds no empty field.
    let mut after_token = false;
    let mut chars = line.chars();
    let mut slash = false;
    while let Some(c) = chars.next() {
        match c {
            '\'' | '"' => {
                if in_token {
                    return Err(format!("a quote inside the field '{cur}'"));
                }
                let mut s = String::new();
                loop {
                    match chars.next() {
                        Some(q) if q == c => break,
                        Some(q) => s.push(q),
                        None => return Err(format!("unterminated string {c}{s}")),
                    }
                }
                out.push(Token {
                    text: s,
                    quoted: true,
                });
                after_token = true;
            }
            '/' => {
                slash = true;
                break;
            }
            ',' => {
                if in_token {
                    out.push(plain(&mut cur));
                    in_token = false;
                } else if !after_token {
                    out.push(plain(&mut cur));
                }
                after_token = false;
            }
            c if c.is_whitespace() => {
                if in_token {
                    out.push(plain(&mut cur));
                    in_token = false;
                    after_token = true;
                }
            }
            c => {
                cur.push(c);
                in_token = true;
            }
        }
    }
    if in_token {
        out.push(plain(&mut cur));
    }
    Ok((out, slash))
}

fn plain(cur: &mut String) -> Token {
    Token {
        text: std::mem::take(cur),
        quoted: false,
    }
}

/// A record's fields with where they came from.
#[derive(Debug, Clone)]
pub(crate) struct Record<'f> {
    pub(crate) file: &'f str,
    pub(crate) line: usize,
    /// Record kind for messages: `bus`, `load`, `generator`, …
    pub(crate) kind: &'static str,
    pub(crate) fields: Vec<Token>,
}

impl Record<'_> {
    pub(crate) fn err(&self, message: impl Into<String>) -> PsseError {
        PsseError::at(
            self.file,
            self.line,
            format!("{} record: {}", self.kind, message.into()),
        )
    }

    fn field_err(&self, index: usize, name: &str, message: impl Into<String>) -> PsseError {
        self.err(format!("field {} ({name}) {}", index + 1, message.into()))
    }

    /// Refuses a record with more fields than its kind has in this version.
    pub(crate) fn at_most(&self, count: usize, version: u32) -> Result<(), PsseError> {
        if self.fields.len() > count {
            Err(self.err(format!(
                "{} fields, at most {count} in a version {version} {} record",
                self.fields.len(),
                self.kind
            )))
        } else {
            Ok(())
        }
    }

    fn get(&self, index: usize) -> Option<&Token> {
        self.fields
            .get(index)
            .filter(|t| t.quoted || !t.text.is_empty())
    }

    /// A number; `default` when the field is empty or left out (an error when there is none).
    pub(crate) fn real(
        &self,
        index: usize,
        name: &str,
        default: Option<f64>,
    ) -> Result<f64, PsseError> {
        match self.get(index) {
            None => default.ok_or_else(|| {
                self.field_err(
                    index,
                    name,
                    format!("is missing: the record has {} fields", self.fields.len()),
                )
            }),
            Some(t) => parse_real(&t.text).ok_or_else(|| {
                self.field_err(index, name, format!("'{}' is not a number", t.text))
            }),
        }
    }

    /// An integer (written `3` or `3.0`).
    pub(crate) fn int(
        &self,
        index: usize,
        name: &str,
        default: Option<i64>,
    ) -> Result<i64, PsseError> {
        let v = self.real(index, name, default.map(|d| d as f64))?;
        if v.fract() == 0.0 && v.abs() < 1e15 {
            Ok(v as i64)
        } else {
            Err(self.field_err(index, name, format!("{v} is not an integer")))
        }
    }

    /// A bus number: a positive integer.
    pub(crate) fn bus(&self, index: usize, name: &str) -> Result<u32, PsseError> {
        let v = self.int(index, name, None)?;
        u32::try_from(v)
            .ok()
            .filter(|b| *b > 0)
            .ok_or_else(|| self.field_err(index, name, format!("{v} is not a bus number")))
    }

    /// A string, trimmed (PSS/E pads names and ids with blanks).
    pub(crate) fn text(&self, index: usize, default: &str) -> String {
        self.get(index)
            .map_or(default, |t| t.text.as_str())
            .trim()
            .to_owned()
    }
}

/// A Fortran-style number: `1.0`, `-2`, `1.0E-3`, `1.0D-3`.
pub(crate) fn parse_real(text: &str) -> Option<f64> {
    let t = text.replace(['D', 'd'], "E");
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(line: &str) -> Vec<String> {
        split(line)
            .expect("splits")
            .0
            .into_iter()
            .map(|t| t.text)
            .collect()
    }

    #[test]
    fn commas_blanks_quotes_and_comments() {
        assert_eq!(texts("1, 'A B, C' ,2.5 / x, y"), ["1", "A B, C", "2.5"]);
        assert_eq!(
            texts("  1 'GENROU' 1   8.0  /"),
            ["1", "GENROU", "1", "8.0"]
        );
        assert_eq!(texts("1,,3"), ["1", "", "3"]);
        assert_eq!(texts("1 , 2"), ["1", "2"]);
        assert!(split("1, 'open").is_err());
    }
}
