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

/// `text` for an error message: control characters escaped, at most `QUOTE` characters.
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
///
/// One pass over the line's bytes: every character G-code gives meaning to is ASCII, and in
/// UTF-8 no byte of a longer character is one, so bytes decide everything; a character beyond
/// ASCII is looked at only where it stands (whitespace, or an error). Columns count characters:
/// the bytes before, less the continuation bytes among them.
pub fn lex_line_into(text: &str, words: &mut Vec<Word>) -> Result<(), (usize, String)> {
    words.clear();
    let b = text.as_bytes();
    let ascii = text.is_ascii();
    let body = checksummed_body(text)?;
    // Continuation bytes before `i` (none in an ASCII line): column = i + 1 − this.
    let mut cont = 0;
    let continuation = |range: &[u8]| range.iter().filter(|&&c| c & 0xc0 == 0x80).count();
    let mut i = 0;
    while i < body {
        let c = b[i];
        let col = i + 1 - cont;
        match c {
            b';' => break,
            b'(' => {
                let Some(k) = memchr::memchr(b')', &b[i..body]) else {
                    return Err((col, "comment `(` is never closed".into()));
                };
                if !ascii {
                    cont += continuation(&b[i..i + k]);
                }
                i += k + 1;
            }
            b'\t'..=b'\r' | b' ' => i += 1,
            c if c.is_ascii_alphabetic() => {
                let letter = char::from(c.to_ascii_uppercase());
                i += 1;
                while i < body && b[i] == b' ' {
                    i += 1;
                }
                let start = i;
                let (len, number) = scan_number(&b[start..body]);
                i += len;
                let num = &text[start..i];
                if !num.is_empty()
                    && i + 1 < body
                    && matches!(b[i], b'e' | b'E')
                    && matches!(b[i + 1], b'0'..=b'9' | b'+' | b'-' | b'.')
                    && spaced(&b[..body])
                {
                    return Err((
                        col,
                        format!(
                            "`{letter}{}{}…`: exponent notation is not G-code (it would read as \
                             {letter}{} and an E word); write the number out, or put a space \
                             before E",
                            quote(num),
                            char::from(b[i]),
                            quote(num)
                        ),
                    ));
                }
                // A bare letter (as in `G28 X`) carries NaN; the interpreter decides if that is allowed.
                let value = if num.is_empty() {
                    f64::NAN
                } else {
                    number.ok_or_else(|| {
                        (
                            col,
                            format!("`{letter}{}`: `{}` is not a number", quote(num), quote(num)),
                        )
                    })?
                };
                words.push(Word { letter, value, col });
            }
            _ => {
                // Beyond ASCII (the only bytes left that are not errors at once): its character.
                let other = text[i..]
                    .chars()
                    .next()
                    .unwrap_or(char::REPLACEMENT_CHARACTER);
                if c >= 0x80 && other.is_whitespace() {
                    cont += other.len_utf8() - 1;
                    i += other.len_utf8();
                    continue;
                }
                return Err((
                    col,
                    format!("unexpected character `{}`", quote(&other.to_string())),
                ));
            }
        }
    }
    Ok(())
}

/// Whether a line (its words' bytes) has a space before a letter: compact lines (`G1X5Y3E2`)
/// glue every word to the next; in a line with spaces between its words, a number glued to an
/// E (`X1e3`) is an exponent someone meant, and ambiguous. Asked only where a number runs into
/// an E (rare), not of every line. Whitespace beyond ASCII counts as it does between words.
fn spaced(b: &[u8]) -> bool {
    let text = String::from_utf8_lossy(b);
    let chars: Vec<char> = text.chars().collect();
    chars
        .windows(2)
        .any(|w| white(w[0]) && w[1].is_ascii_alphabetic())
}

/// Where the line's words end (a byte index): at a checksum `*NN` outside comments (RepRap
/// convention: the XOR of every byte before the `*`), which is checked, or at the end.
fn checksummed_body(text: &str) -> Result<usize, (usize, String)> {
    let b = text.as_bytes();
    if memchr::memchr(b'*', b).is_none() {
        return Ok(b.len()); // no checksum anywhere
    }
    let col = |i: usize| text[..i].chars().count() + 1;
    let mut in_paren = false;
    for (i, &c) in b.iter().enumerate() {
        match c {
            b'(' if !in_paren => in_paren = true,
            b')' if in_paren => in_paren = false,
            b';' if !in_paren => return Ok(b.len()),
            b'*' if !in_paren => {
                let digits = text[i + 1..].split(';').next().unwrap_or("").trim();
                let want: u8 = digits
                    .parse()
                    .map_err(|_| (col(i), format!("malformed checksum `*{}`", quote(digits))))?;
                let got = b[..i].iter().fold(0u8, |a, b| a ^ b);
                if got != want {
                    return Err((
                        col(i),
                        format!("checksum mismatch: line says {want}, bytes give {got}"),
                    ));
                }
                return Ok(i);
            }
            _ => {}
        }
    }
    Ok(b.len())
}

/// `char::is_whitespace`, with ASCII (nearly every character) decided at once.
fn white(c: char) -> bool {
    if c.is_ascii() {
        matches!(c, '\t'..='\r' | ' ')
    } else {
        c.is_whitespace()
    }
}

/// A number as G-code writes it at the start of `b` — `5`, `5.`, `.5`, `-.25`, `+1`, nothing
/// else — read in the one pass that finds where it ends: the length of the run of digits,
/// points and signs there (what the word's number is), and its value if the run is a number.
fn scan_number(b: &[u8]) -> (usize, Option<f64>) {
    let (negative, mut i) = match b.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    };
    // The digits as an integer (the integer part, then the fraction's), and how many follow
    // the point: two tight loops, the common case.
    let digit = |i: usize| b.get(i).map(|c| c.wrapping_sub(b'0')).filter(|&d| d < 10);
    let (mut m, start) = (0u64, i);
    while let Some(d) = digit(i) {
        m = m.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    let (mut after, point) = (0usize, b.get(i) == Some(&b'.'));
    if point {
        i += 1;
        while let Some(d) = digit(i) {
            m = m.wrapping_mul(10).wrapping_add(u64::from(d));
            i += 1;
            after += 1;
        }
    }
    let n = i - start - usize::from(point); // digits
                                            // Anything else of the run (a second point, a sign inside) makes it no number; the run
                                            // goes on to its end all the same (that is the word's number as written).
    let mut ok = n > 0;
    while let Some(&c) = b.get(i) {
        if !matches!(c, b'0'..=b'9' | b'.' | b'+' | b'-') {
            break;
        }
        ok = false;
        i += 1;
    }
    if !ok {
        return (i, None); // empty, a lone point or sign, two points, a sign inside
    }
    // Up to 15 digits and 22 decimals, m and 10^k are exact doubles and one division rounds
    // correctly: the value `str::parse` gives (its own fast path). Longer ones go to it.
    let v = if n <= 15 && after <= 22 {
        m as f64 / POW10[after]
    } else {
        // The run is ASCII (digits, a point, a sign).
        let s = core::str::from_utf8(&b[..i]).unwrap_or("");
        let parsed: Option<f64> = s.parse().ok().or_else(|| format!("{s}0").parse().ok());
        match parsed {
            Some(v) => v.abs(),
            None => return (i, None),
        }
    };
    let v = if negative { -v } else { v };
    (i, v.is_finite().then_some(v))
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

    /// The whole of `s` as a number.
    fn parse_number(s: &str) -> Option<f64> {
        match scan_number(s.as_bytes()) {
            (len, v) if len == s.len() => v,
            _ => None,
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
