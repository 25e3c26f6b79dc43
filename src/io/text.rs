//! A byte-level tokenizer shared by the text formats (OBJ, OFF, STL ASCII, PLY ASCII, Medit,
//! Gmsh, VTK legacy, TetGen), tracking line numbers for error messages.
//!
//! Numbers are parsed bit-exactly: floats by `fast-float2` (correctly rounded, the same result
//! as `str::parse::<f64>`), integers by a checked decimal parser. Every failure is an
//! [`Error::Parse`] naming the file and the line of the offending token.
//!
//! Hand-written because the formats need a whitespace tokenizer with line tracking, optional
//! `#` comments and line-oriented access at once, at several hundred MB/s; no crate offers
//! that combination. Cost: O(size), one pass, no allocation.

use crate::error::{Error, Result};
use std::path::Path;

/// Check that `bytes` are UTF-8 text; the error names the byte offset and line of the first
/// invalid byte.
pub(crate) fn check_utf8(path: &Path, bytes: &[u8]) -> Result<()> {
    match std::str::from_utf8(bytes) {
        Ok(_) => Ok(()),
        Err(e) => {
            let at = e.valid_up_to();
            let line = 1 + bytes[..at].iter().filter(|&&c| c == b'\n').count();
            Err(Error::parse(
                path,
                format!("line {line} (byte {at})"),
                "not UTF-8 text (binary data in a text format?)",
            ))
        }
    }
}

/// At most how many records of at least `min_bytes` each can the remaining `remaining` bytes
/// hold: a safe cap for `reserve` when a header announces `count` records.
#[inline]
pub(crate) fn reserve_cap(count: usize, remaining: usize, min_bytes: usize) -> usize {
    count.min(remaining / min_bytes.max(1) + 1)
}

#[inline]
fn is_inline_ws(c: u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\r' | 0x0b | 0x0c)
}

/// Tokenizer over the bytes of a text file.
pub(crate) struct Lexer<'a> {
    path: &'a Path,
    b: &'a [u8],
    pos: usize,
    /// Line (1-based) of `pos`.
    at_line: usize,
    /// Line of the last token returned.
    tok_line: usize,
    /// Byte offset of the last token returned.
    tok_start: usize,
    comment: Option<u8>,
    /// Report byte offsets instead of lines (for files that mix text and binary data).
    bytes_loc: bool,
    /// Bytes that end a token: whitespace and the comment byte.
    delim: [bool; 256],
}

impl<'a> Lexer<'a> {
    /// A tokenizer over `bytes` (which the caller has checked to be UTF-8 where required);
    /// `comment` starts a comment running to the end of its line.
    pub fn new(path: &'a Path, bytes: &'a [u8], comment: Option<u8>) -> Self {
        Lexer {
            path,
            b: bytes,
            pos: 0,
            at_line: 1,
            tok_line: 1,
            tok_start: 0,
            comment,
            bytes_loc: false,
            delim: {
                let mut d = [false; 256];
                for c in [b' ', b'\t', b'\n', b'\r', 0x0b, 0x0c] {
                    d[c as usize] = true;
                }
                if let Some(c) = comment {
                    d[c as usize] = true;
                }
                d
            },
        }
    }

    pub fn path(&self) -> &'a Path {
        self.path
    }

    /// Byte offset of the next unread byte.
    pub fn pos(&self) -> usize {
        self.pos
    }

    /// The whole input.
    pub fn bytes(&self) -> &'a [u8] {
        self.b
    }

    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.b.len() - self.pos
    }

    /// Line of the last token returned (or of the current position before any token).
    pub fn line(&self) -> usize {
        self.tok_line
    }

    /// Line of the current position.
    pub fn cur_line(&self) -> usize {
        self.at_line
    }

    /// Report errors by byte offset instead of line (once binary data has been met).
    pub fn set_byte_locations(&mut self, on: bool) {
        self.bytes_loc = on;
    }

    /// A parse error at the line of the last token.
    pub fn err(&self, msg: impl Into<String>) -> Error {
        if self.bytes_loc {
            return Error::parse(self.path, format!("byte {}", self.tok_start), msg);
        }
        Error::parse(self.path, format!("line {}", self.tok_line), msg)
    }

    /// A parse error at line `line`.
    pub fn err_at(&self, line: usize, msg: impl Into<String>) -> Error {
        Error::parse(self.path, format!("line {line}"), msg)
    }

    /// A parse error for a file that ends where `what` was expected.
    pub fn eof(&self, what: &str) -> Error {
        let loc = if self.bytes_loc {
            format!("byte {}", self.pos)
        } else {
            format!("line {}", self.at_line)
        };
        Error::parse(
            self.path,
            loc,
            format!("unexpected end of file: expected {what} (truncated file?)"),
        )
    }

    fn skip_comment(&mut self) {
        while self.pos < self.b.len() && self.b[self.pos] != b'\n' {
            self.pos += 1;
        }
    }

    /// Skip whitespace, newlines and comments.
    #[inline]
    pub fn skip_ws(&mut self) {
        while self.pos < self.b.len() {
            let c = self.b[self.pos];
            if c == b'\n' {
                self.at_line += 1;
                self.pos += 1;
            } else if is_inline_ws(c) {
                self.pos += 1;
            } else if Some(c) == self.comment {
                self.skip_comment();
            } else {
                break;
            }
        }
    }

    /// Skip spaces and tabs (and a comment) but not a newline.
    #[inline]
    pub fn skip_inline_ws(&mut self) {
        while self.pos < self.b.len() {
            let c = self.b[self.pos];
            if is_inline_ws(c) {
                self.pos += 1;
            } else if Some(c) == self.comment {
                self.skip_comment();
            } else {
                break;
            }
        }
    }

    #[inline]
    fn scan_token(&mut self) -> &'a [u8] {
        let start = self.pos;
        let b = self.b;
        let mut p = self.pos;
        while p < b.len() && !self.delim[b[p] as usize] {
            p += 1;
        }
        self.pos = p;
        self.tok_line = self.at_line;
        self.tok_start = start;
        &b[start..p]
    }

    /// The next token anywhere (across lines), or `None` at the end of the input.
    #[inline]
    pub fn next(&mut self) -> Option<&'a [u8]> {
        self.skip_ws();
        if self.pos >= self.b.len() {
            self.tok_line = self.at_line;
            return None;
        }
        Some(self.scan_token())
    }

    /// The next token on the current line, or `None` at the end of the line / input (the
    /// newline is not consumed).
    #[inline]
    pub fn next_in_line(&mut self) -> Option<&'a [u8]> {
        self.skip_inline_ws();
        if self.pos >= self.b.len() || self.b[self.pos] == b'\n' {
            return None;
        }
        Some(self.scan_token())
    }

    /// Whether only whitespace/comments remain on the current line.
    pub fn at_eol(&mut self) -> bool {
        self.skip_inline_ws();
        self.pos >= self.b.len() || self.b[self.pos] == b'\n'
    }

    /// Skip the rest of the current line including its newline.
    pub fn skip_line(&mut self) {
        while self.pos < self.b.len() {
            let c = self.b[self.pos];
            self.pos += 1;
            if c == b'\n' {
                self.at_line += 1;
                return;
            }
        }
    }

    /// The rest of the current line (without the newline, trailing `\r` trimmed), consuming
    /// the newline.
    pub fn rest_of_line(&mut self) -> &'a [u8] {
        let start = self.pos;
        while self.pos < self.b.len() && self.b[self.pos] != b'\n' {
            self.pos += 1;
        }
        let mut end = self.pos;
        if end > start && self.b[end - 1] == b'\r' {
            end -= 1;
        }
        self.tok_line = self.at_line;
        if self.pos < self.b.len() {
            self.pos += 1;
            self.at_line += 1;
        }
        &self.b[start..end]
    }

    /// Whether the input is exhausted (after skipping whitespace and comments).
    pub fn at_end(&mut self) -> bool {
        self.skip_ws();
        self.pos >= self.b.len()
    }

    /// Move to byte `pos` (which must be at a line start at line `line`).
    pub fn seek(&mut self, pos: usize, line: usize) {
        self.pos = pos.min(self.b.len());
        self.at_line = line;
    }

    /// The next token; an error naming `what` at the end of the input.
    #[inline]
    pub fn token(&mut self, what: &str) -> Result<&'a [u8]> {
        match self.next() {
            Some(t) => Ok(t),
            None => Err(self.eof(what)),
        }
    }

    /// The next token on this line; an error naming `what` if the line ends.
    #[inline]
    pub fn token_in_line(&mut self, what: &str) -> Result<&'a [u8]> {
        match self.next_in_line() {
            Some(t) => Ok(t),
            None => {
                self.tok_line = self.at_line;
                if self.pos >= self.b.len() {
                    Err(self.eof(what))
                } else {
                    Err(self.err(format!("line ends where {what} was expected")))
                }
            }
        }
    }

    /// Parse `tok` as a finite f64 (`what` names it in errors).
    #[inline]
    pub fn parse_f64(&self, tok: &[u8], what: &str) -> Result<f64> {
        parse_f64(tok)
            .map_err(|m| self.err(format!("{what}: {m} {:?}", String::from_utf8_lossy(tok))))
    }

    /// Parse `tok` as a decimal integer.
    #[inline]
    pub fn parse_i64(&self, tok: &[u8], what: &str) -> Result<i64> {
        parse_i64(tok).ok_or_else(|| {
            self.err(format!(
                "{what}: expected an integer, found {:?}",
                String::from_utf8_lossy(tok)
            ))
        })
    }

    /// Parse `tok` as a non-negative integer that fits `usize`.
    #[inline]
    pub fn parse_count(&self, tok: &[u8], what: &str) -> Result<usize> {
        let v = self.parse_i64(tok, what)?;
        if v < 0 {
            return Err(self.err(format!("{what}: negative value {v}")));
        }
        usize::try_from(v).map_err(|_| self.err(format!("{what}: {v} is too large")))
    }

    /// Parse `tok` as an i32 label.
    #[inline]
    pub fn parse_i32(&self, tok: &[u8], what: &str) -> Result<i32> {
        let v = self.parse_i64(tok, what)?;
        i32::try_from(v).map_err(|_| self.err(format!("{what}: {v} does not fit a 32-bit label")))
    }

    /// The next token as a finite f64.
    #[inline]
    pub fn f64(&mut self, what: &str) -> Result<f64> {
        let t = self.token(what)?;
        self.parse_f64(t, what)
    }

    /// The next token as an integer.
    #[inline]
    pub fn i64(&mut self, what: &str) -> Result<i64> {
        let t = self.token(what)?;
        self.parse_i64(t, what)
    }

    /// The next token as a count.
    #[inline]
    pub fn count(&mut self, what: &str) -> Result<usize> {
        let t = self.token(what)?;
        self.parse_count(t, what)
    }

    /// The next token, which must equal `word` (ASCII case-insensitively).
    pub fn expect(&mut self, word: &str) -> Result<()> {
        let t = self.token(word)?;
        if t.eq_ignore_ascii_case(word.as_bytes()) {
            Ok(())
        } else {
            Err(self.err(format!(
                "expected {word:?}, found {:?}",
                String::from_utf8_lossy(t)
            )))
        }
    }

    /// A 0-based vertex index from the integer token `tok` in a file whose numbering starts
    /// at `base`, checked against `n` vertices.
    #[inline]
    pub fn parse_index(&self, tok: &[u8], base: i64, n: usize, what: &str) -> Result<u32> {
        let v = self.parse_i64(tok, what)?;
        index(v, base, n).ok_or_else(|| {
            self.err(format!(
                "{what} {v} out of range (valid: {base}..={})",
                n as i64 - 1 + base
            ))
        })
    }
}

/// `v - base` as a vertex id if it lies in `0..n`.
#[inline]
pub(crate) fn index(v: i64, base: i64, n: usize) -> Option<u32> {
    let i = v.checked_sub(base)?;
    if i >= 0 && (i as u64) < n as u64 && i < u32::MAX as i64 {
        Some(i as u32)
    } else {
        None
    }
}

/// Correctly rounded f64 from a decimal token; refuses NaN, infinities and trailing junk.
#[inline]
pub(crate) fn parse_f64(tok: &[u8]) -> std::result::Result<f64, &'static str> {
    match fast_float2::parse::<f64, _>(tok) {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err("non-finite number"),
        Err(_) => Err("not a number:"),
    }
}

/// Checked decimal integer (optional sign).
#[inline]
pub(crate) fn parse_i64(tok: &[u8]) -> Option<i64> {
    let (neg, digits) = match tok.first()? {
        b'-' => (true, &tok[1..]),
        b'+' => (false, &tok[1..]),
        _ => (false, tok),
    };
    if digits.is_empty() || digits.len() > 19 {
        // 19 digits fit an i64 only sometimes; longer never (leading zeros aside).
        if digits.len() > 19 {
            return std::str::from_utf8(tok).ok()?.parse().ok();
        }
        return None;
    }
    let mut v: u64 = 0;
    for &c in digits {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        v = v.checked_mul(10)?.checked_add(d as u64)?;
    }
    if neg {
        if v <= i64::MAX as u64 + 1 {
            Some((v as i64).wrapping_neg())
        } else {
            None
        }
    } else {
        i64::try_from(v).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers() {
        assert_eq!(parse_i64(b"0"), Some(0));
        assert_eq!(parse_i64(b"-17"), Some(-17));
        assert_eq!(parse_i64(b"+5"), Some(5));
        assert_eq!(parse_i64(b"9223372036854775807"), Some(i64::MAX));
        assert_eq!(parse_i64(b"-9223372036854775808"), Some(i64::MIN));
        assert_eq!(parse_i64(b"9223372036854775808"), None);
        assert_eq!(parse_i64(b"000000000000000000001"), Some(1));
        assert_eq!(parse_i64(b"1.0"), None);
        assert_eq!(parse_i64(b"-"), None);
        assert_eq!(parse_i64(b""), None);
        assert_eq!(parse_i64(b"12a"), None);
    }

    #[test]
    fn floats_match_std_bit_exactly() {
        for s in [
            "0.1",
            "-0.0",
            "1e-310",
            "2.2250738585072011e-308",
            "8.5184700000000002e-01",
            "179769313486231570000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000",
            "1",
            ".5",
            "5.",
            "1E5",
            "0.30000000000000004",
        ] {
            let a = parse_f64(s.as_bytes()).unwrap();
            let b: f64 = s.parse().unwrap();
            assert_eq!(a.to_bits(), b.to_bits(), "{s}");
        }
        assert!(parse_f64(b"nan").is_err());
        assert!(parse_f64(b"inf").is_err());
        assert!(parse_f64(b"-infinity").is_err());
        assert!(parse_f64(b"1e400").is_err());
        assert!(parse_f64(b"1.0x").is_err());
        assert!(parse_f64(b"").is_err());
    }

    #[test]
    fn lexer_lines_and_comments() {
        let p = Path::new("t");
        let src = b"a b # c d\r\n\n  e\tf\n#x\ng";
        let mut l = Lexer::new(p, src, Some(b'#'));
        assert_eq!(l.next(), Some(&b"a"[..]));
        assert_eq!(l.line(), 1);
        assert_eq!(l.next_in_line(), Some(&b"b"[..]));
        assert_eq!(l.next_in_line(), None);
        assert_eq!(l.next(), Some(&b"e"[..]));
        assert_eq!(l.line(), 3);
        assert_eq!(l.next(), Some(&b"f"[..]));
        assert_eq!(l.next(), Some(&b"g"[..]));
        assert_eq!(l.line(), 5);
        assert_eq!(l.next(), None);
        let e = l.eof("x").to_string();
        assert!(e.contains("t: line 5"), "{e}");
    }
}
