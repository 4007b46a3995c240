//! Lines to words: comments, line numbers, checksums, numbers in every spelling slicers use.

use std::fmt;

/// One word: a letter and its number, with the column it started at (1-based).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Word {
    /// The letter, upper case.
    pub letter: char,
    /// The number.
    pub value: f64,
    /// Column of the letter.
    pub col: usize,
}

/// A mistake in a G-code file, with where it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct GcodeError {
    /// File name as given.
    pub file: String,
    /// Line, 1-based.
    pub line: usize,
    /// Column, 1-based.
    pub col: usize,
    /// What is wrong.
    pub msg: String,
}

impl fmt::Display for GcodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}: {}", self.file, self.line, self.col, self.msg)
    }
}

/// Splits one line into words. Errors carry only the column; the caller adds file and line.
pub fn lex_line(text: &str) -> Result<Vec<Word>, (usize, String)> {
    // A checksum `*NN` covers every byte before the `*` (RepRap convention).
    let body = match text.find('*') {
        Some(star) if !text[..star].contains(';') => {
            let digits = text[star + 1..].split(';').next().unwrap_or("").trim();
            let want: u8 = digits
                .parse()
                .map_err(|_| (star + 1, format!("malformed checksum `*{digits}`")))?;
            let got = text[..star].bytes().fold(0u8, |a, b| a ^ b);
            if got != want {
                return Err((
                    star + 1,
                    format!("checksum mismatch: line says {want}, bytes give {got}"),
                ));
            }
            &text[..star]
        }
        _ => text,
    };
    let chars: Vec<(usize, char)> = body.char_indices().collect();
    let mut words = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let (pos, c) = chars[i];
        let col = body[..pos].chars().count() + 1;
        match c {
            ';' => break,
            '(' => {
                match chars[i..].iter().position(|&(_, ch)| ch == ')') {
                    Some(k) => i += k + 1,
                    None => return Err((col, "comment `(` is never closed".into())),
                }
                continue;
            }
            c if c.is_whitespace() => {
                i += 1;
                continue;
            }
            c if c.is_ascii_alphabetic() => {
                let letter = c.to_ascii_uppercase();
                i += 1;
                while i < chars.len() && chars[i].1 == ' ' {
                    i += 1;
                }
                let start = i;
                while i < chars.len()
                    && (chars[i].1.is_ascii_digit() || matches!(chars[i].1, '.' | '+' | '-'))
                {
                    i += 1;
                }
                let num: String = chars[start..i].iter().map(|&(_, ch)| ch).collect();
                // A bare letter (as in `G28 X`) carries NaN; the interpreter decides if that is allowed.
                let value = if num.is_empty() {
                    f64::NAN
                } else {
                    parse_number(&num)
                        .ok_or_else(|| (col, format!("`{letter}{num}`: `{num}` is not a number")))?
                };
                words.push(Word { letter, value, col });
            }
            other => return Err((col, format!("unexpected character `{other}`"))),
        }
    }
    Ok(words)
}

/// Numbers as G-code writes them: `5`, `5.`, `.5`, `-.25`, `+1`; nothing else.
fn parse_number(s: &str) -> Option<f64> {
    let digits = s.strip_prefix(['+', '-']).unwrap_or(s);
    let ok = !digits.is_empty()
        && digits.chars().all(|c| c.is_ascii_digit() || c == '.')
        && digits.matches('.').count() <= 1
        && digits != ".";
    if !ok {
        return None;
    }
    let v: f64 = s.parse().ok().or_else(|| format!("{s}0").parse().ok())?;
    v.is_finite().then_some(v)
}
