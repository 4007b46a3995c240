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

/// The longest piece of the input an error message quotes; longer ones are cut with `…`.
const QUOTE: usize = 24;

/// `text` for an error message: control characters escaped, at most [`QUOTE`] characters.
pub fn quote(text: &str) -> String {
    let mut out: String = text
        .chars()
        .take(QUOTE)
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect();
    if text.chars().nth(QUOTE).is_some() {
        out.push('…');
    }
    out
}

/// Splits one line into words, in time linear in its length. Errors carry only the column
/// (1-based, in characters); the caller adds file and line.
pub fn lex_line(text: &str) -> Result<Vec<Word>, (usize, String)> {
    let mut words = Vec::with_capacity(8);
    lex_line_into(text, &mut words)?;
    Ok(words)
}

/// [`lex_line`] into `words` (cleared first: a buffer a reader keeps from line to line).
pub fn lex_line_into(text: &str, words: &mut Vec<Word>) -> Result<(), (usize, String)> {
    words.clear();
    // Nearly every line is ASCII: its bytes are its characters, so nothing is copied.
    if text.is_ascii() {
        lex_chars(text, text.as_bytes(), words)
    } else {
        lex_chars(text, &text.chars().collect::<Vec<char>>(), words)
    }
}

/// [`lex_line`] over the line's characters (`chars`: its bytes when it is ASCII).
fn lex_chars<C: Copy + Into<char>>(
    text: &str,
    chars: &[C],
    words: &mut Vec<Word>,
) -> Result<(), (usize, String)> {
    let ascii = chars.len() == text.len();
    let at = |i: usize| -> char { chars[i].into() };
    let body = checksummed_body(text, chars)?;
    // Compact lines (`G1X5Y3E2`) glue every word to the next; in a line with spaces between its
    // words, a number glued to an E (`X1e3`) is an exponent someone meant, and ambiguous. Asked
    // only where a number runs into an E (rare), not of every line.
    let spaced = || {
        chars[..body].windows(2).any(|w| {
            let (a, b): (char, char) = (w[0].into(), w[1].into());
            white(a) && b.is_ascii_alphabetic()
        })
    };
    let mut i = 0;
    while i < body {
        let c = at(i);
        let col = i + 1;
        match c {
            ';' => break,
            '(' => {
                match chars[i..body].iter().position(|&ch| ch.into() == ')') {
                    Some(k) => i += k + 1,
                    None => return Err((col, "comment `(` is never closed".into())),
                }
                continue;
            }
            c if white(c) => {
                i += 1;
                continue;
            }
            c if c.is_ascii_alphabetic() => {
                let letter = c.to_ascii_uppercase();
                i += 1;
                while i < body && at(i) == ' ' {
                    i += 1;
                }
                let start = i;
                while i < body && (at(i).is_ascii_digit() || matches!(at(i), '.' | '+' | '-')) {
                    i += 1;
                }
                let num: std::borrow::Cow<str> = if ascii {
                    text[start..i].into()
                } else {
                    chars[start..i]
                        .iter()
                        .map(|&c| c.into())
                        .collect::<String>()
                        .into()
                };
                if !num.is_empty()
                    && i + 1 < body
                    && matches!(at(i), 'e' | 'E')
                    && (at(i + 1).is_ascii_digit() || matches!(at(i + 1), '+' | '-' | '.'))
                    && spaced()
                {
                    return Err((
                        col,
                        format!(
                            "`{letter}{}{}…`: exponent notation is not G-code (it would read as \
                             {letter}{} and an E word); write the number out, or put a space \
                             before E",
                            quote(&num),
                            at(i),
                            quote(&num)
                        ),
                    ));
                }
                // A bare letter (as in `G28 X`) carries NaN; the interpreter decides if that is allowed.
                let value = if num.is_empty() {
                    f64::NAN
                } else {
                    parse_number(&num).ok_or_else(|| {
                        (
                            col,
                            format!(
                                "`{letter}{}`: `{}` is not a number",
                                quote(&num),
                                quote(&num)
                            ),
                        )
                    })?
                };
                words.push(Word { letter, value, col });
            }
            other => {
                return Err((
                    col,
                    format!("unexpected character `{}`", quote(&other.to_string())),
                ))
            }
        }
    }
    Ok(())
}

/// Where the line's words end: at a checksum `*NN` outside comments (RepRap convention: the XOR
/// of every byte before the `*`), which is checked, or at the end.
fn checksummed_body<C: Copy + Into<char>>(
    text: &str,
    chars: &[C],
) -> Result<usize, (usize, String)> {
    if memchr::memchr(b'*', text.as_bytes()).is_none() {
        return Ok(chars.len()); // no checksum anywhere
    }
    let mut in_paren = false;
    let mut byte = 0;
    for (i, &c) in chars.iter().enumerate() {
        let c: char = c.into();
        match c {
            '(' if !in_paren => in_paren = true,
            ')' if in_paren => in_paren = false,
            ';' if !in_paren => return Ok(chars.len()),
            '*' if !in_paren => {
                let rest: String = chars[i + 1..].iter().map(|&c| c.into()).collect();
                let digits = rest.split(';').next().unwrap_or("").trim();
                let want: u8 = digits
                    .parse()
                    .map_err(|_| (i + 1, format!("malformed checksum `*{}`", quote(digits))))?;
                let got = text.as_bytes()[..byte].iter().fold(0u8, |a, b| a ^ b);
                if got != want {
                    return Err((
                        i + 1,
                        format!("checksum mismatch: line says {want}, bytes give {got}"),
                    ));
                }
                return Ok(i);
            }
            _ => {}
        }
        byte += c.len_utf8();
    }
    Ok(chars.len())
}

/// `char::is_whitespace`, with ASCII (nearly every character) decided at once.
fn white(c: char) -> bool {
    if c.is_ascii() {
        matches!(c, '\t'..='\r' | ' ')
    } else {
        c.is_whitespace()
    }
}

/// Numbers as G-code writes them: `5`, `5.`, `.5`, `-.25`, `+1`; nothing else.
fn parse_number(s: &str) -> Option<f64> {
    let b = s.as_bytes();
    let (negative, digits) = match b.first() {
        Some(b'-') => (true, &b[1..]),
        Some(b'+') => (false, &b[1..]),
        _ => (false, b),
    };
    // One pass: the digits as an integer, and how many follow the point.
    let (mut m, mut n, mut after, mut point) = (0u64, 0u32, 0i32, false);
    for &c in digits {
        match c {
            b'0'..=b'9' => {
                n += 1;
                m = m.wrapping_mul(10).wrapping_add(u64::from(c - b'0'));
                after += i32::from(point);
            }
            b'.' if !point => point = true,
            _ => return None,
        }
    }
    if n == 0 {
        return None; // empty, or a lone point
    }
    // Up to 15 digits and 22 decimals, m and 10^k are exact doubles and one division rounds
    // correctly: the value `str::parse` gives (its own fast path). Longer ones go to it.
    let v = if n <= 15 && after <= 22 {
        m as f64 / POW10[after as usize]
    } else {
        let v: f64 = s.parse().ok().or_else(|| format!("{s}0").parse().ok())?;
        v.abs()
    };
    let v = if negative { -v } else { v };
    v.is_finite().then_some(v)
}

/// 10⁰ … 10²², each exact as an f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_whitespace_is_decided_as_the_standard_library_decides_it() {
        for c in (0u8..=127)
            .map(char::from)
            .chain(['\u{a0}', '\u{2003}', 'é'])
        {
            assert_eq!(white(c), c.is_whitespace(), "{c:?}");
        }
    }

    #[test]
    fn numbers_read_exactly_as_the_standard_parser_reads_them() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..200_000 {
            let int = next() % 10u64.pow((next() % 8) as u32 + 1);
            let places = (next() % 9) as usize;
            let frac = next() % 10u64.pow(places as u32);
            let sign = ["", "-", "+"][(next() % 3) as usize];
            let s = match places {
                0 => format!("{sign}{int}"),
                p => format!("{sign}{int}.{frac:0p$}"),
            };
            let want: f64 = s.parse().unwrap();
            let got = parse_number(&s).unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "{s}");
        }
        for (s, want) in [("5.", 5.0), (".5", 0.5), ("-.25", -0.25), ("-0", -0.0)] {
            assert_eq!(
                parse_number(s).map(f64::to_bits),
                Some(f64::to_bits(want)),
                "{s}"
            );
        }
        for s in ["", ".", "-", "1.2.3", "1e3", "--1", "+-1"] {
            assert_eq!(parse_number(s), None, "{s}");
        }
        let long = "123456789012345678901234567890.123456789";
        assert_eq!(parse_number(long), long.parse().ok());
    }
}
