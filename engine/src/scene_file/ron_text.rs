//! RON text with the position of every value: what lets a save rewrite only what changed.
//!
//! [`parse`] reads the subset of RON that scene files use (structs with named fields, tuples,
//! enum variants and `Some(..)`, lists, maps, strings, numbers, identifiers, comments) into a
//! tree of [`Node`]s whose spans point into the text. The parser is iterative over an explicit
//! stack, so a hostile file nested a million deep is an error, not a stack overflow.

use std::ops::Range;

/// Nesting deeper than this is refused (scene files nest about 6 deep).
const MAX_DEPTH: usize = 128;

/// A value and where it is in the text.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Node {
    pub kind: Kind,
    /// Bytes of the value, from its first character (a struct's name, if any) to its last.
    pub span: Range<usize>,
}

/// What a value is.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Kind {
    /// A number, string, character, identifier or `true`/`false`.
    Atom,
    /// `name?(field: value, ...)`; `open` is the byte of the `(`.
    Struct { name: Option<Range<usize>>, open: usize, fields: Vec<Field> },
    /// `name?(value, ...)`: a tuple, an enum variant with data, or `Some(..)`.
    Tuple { name: Option<Range<usize>>, open: usize, items: Vec<Node> },
    /// `[value, ...]`.
    List { open: usize, items: Vec<Node> },
    /// `{key: value, ...}`.
    Map { open: usize, entries: Vec<(Node, Node)> },
}

/// One named field of a struct.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Field {
    pub name: String,
    /// From the field's name to the end of its value.
    pub span: Range<usize>,
    pub value: Node,
}

/// Why text is not RON this module reads: the byte where it went wrong and what was expected.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ParseError {
    pub at: usize,
    pub message: String,
}

/// Parses one value (optionally preceded by a byte-order mark and comments) covering `text`.
/// Where the blanks and comments that start at byte `at` of `text` end.
pub(crate) fn skip_blanks(text: &str, at: usize) -> usize {
    let mut p = Parser { text: text.as_bytes(), at };
    match p.skip_blank() {
        Ok(()) => p.at,
        Err(_) => at,
    }
}

pub(crate) fn parse(text: &str) -> Result<Node, ParseError> {
    let mut p = Parser { text: text.as_bytes(), at: 0 };
    if text.starts_with('\u{feff}') {
        p.at = 3;
    }
    let node = p.value()?;
    p.skip_blank()?;
    if p.at != p.text.len() {
        return Err(p.error("end of file"));
    }
    Ok(node)
}

/// A container being read: what it is so far and where it opened.
enum Open {
    Struct {
        name: Option<Range<usize>>,
        start: usize,
        open: usize,
        fields: Vec<Field>,
        field: Option<(String, usize)>,
    },
    Tuple {
        name: Option<Range<usize>>,
        start: usize,
        open: usize,
        items: Vec<Node>,
    },
    List {
        open: usize,
        items: Vec<Node>,
    },
    Map {
        open: usize,
        entries: Vec<(Node, Node)>,
        key: Option<Node>,
    },
}

struct Parser<'a> {
    text: &'a [u8],
    at: usize,
}

impl Parser<'_> {
    fn error(&self, expected: &str) -> ParseError {
        let found = match self.text.get(self.at) {
            Some(c) => format!("'{}'", char::from(*c).escape_default()),
            None => "the end of the file".into(),
        };
        ParseError { at: self.at, message: format!("expected {expected}, found {found}") }
    }

    fn peek(&self) -> Option<u8> {
        self.text.get(self.at).copied()
    }

    /// Skips whitespace and comments (`//` lines and nested `/* */` blocks).
    fn skip_blank(&mut self) -> Result<(), ParseError> {
        loop {
            match (self.peek(), self.text.get(self.at + 1)) {
                // RON's blanks (ron's `is_whitespace_char`): ASCII ones with the vertical tab,
                // and a few Unicode ones.
                (Some(c), _) if c.is_ascii_whitespace() || c == 0x0b => self.at += 1,
                (Some(c), _) if c >= 0x80 && self.unicode_blank().is_some() => {
                    self.at += self.unicode_blank().unwrap_or(1);
                }
                (Some(b'/'), Some(b'/')) => {
                    while self.peek().is_some_and(|c| c != b'\n') {
                        self.at += 1;
                    }
                }
                (Some(b'/'), Some(b'*')) => {
                    let start = self.at;
                    self.at += 2;
                    let mut depth = 1;
                    while depth > 0 {
                        match (self.peek(), self.text.get(self.at + 1)) {
                            (None, _) => {
                                return Err(ParseError { at: start, message: "unterminated comment".into() })
                            }
                            (Some(b'*'), Some(b'/')) => {
                                depth -= 1;
                                self.at += 2;
                            }
                            (Some(b'/'), Some(b'*')) => {
                                depth += 1;
                                self.at += 2;
                            }
                            _ => self.at += 1,
                        }
                    }
                }
                _ => return Ok(()),
            }
        }
    }

    /// The length of the whitespace character at `at`, if one is there.
    fn unicode_blank(&self) -> Option<usize> {
        let rest =
            std::str::from_utf8(&self.text[self.at..(self.at + 4).min(self.text.len())]).ok().or_else(
                || (1..4).rev().find_map(|n| std::str::from_utf8(self.text.get(self.at..self.at + n)?).ok()),
            )?;
        let c = rest.chars().next()?;
        matches!(c, '\u{85}' | '\u{200E}' | '\u{200F}' | '\u{2028}' | '\u{2029}').then(|| c.len_utf8())
    }

    fn ident(&mut self) -> Option<Range<usize>> {
        let start = self.at;
        // `r"..."` and `r#"..."#` are raw strings, not identifiers.
        if self.peek() == Some(b'r') && self.text.get(self.at + 1) == Some(&b'"') {
            return None;
        }
        if self.text[self.at..].starts_with(b"r#")
            && self.text.get(self.at + 2).is_some_and(|c| *c == b'"' || *c == b'#')
        {
            return None;
        }
        // `r#name` raw identifiers.
        if self.text[self.at..].starts_with(b"r#")
            && self.text.get(self.at + 2).is_some_and(|c| ident_start(*c))
        {
            self.at += 2;
        }
        if !self.peek().is_some_and(ident_start) {
            self.at = start;
            return None;
        }
        while self.peek().is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_' || c >= 0x80) {
            self.at += 1;
        }
        Some(start..self.at)
    }

    /// A string, raw string, character or number; `at` is on its first byte.
    fn atom(&mut self) -> Result<Range<usize>, ParseError> {
        let start = self.at;
        match self.peek() {
            Some(q @ (b'"' | b'\'')) => {
                self.at += 1;
                loop {
                    match self.peek() {
                        None => return Err(ParseError { at: start, message: "unterminated string".into() }),
                        Some(b'\\') => self.at += 2,
                        Some(c) if c == q => {
                            self.at += 1;
                            break;
                        }
                        Some(_) => self.at += 1,
                    }
                }
            }
            Some(b'r') if matches!(self.text.get(self.at + 1), Some(b'"' | b'#')) => {
                self.at += 1;
                let hashes = self.text[self.at..].iter().take_while(|c| **c == b'#').count();
                self.at += hashes;
                if self.peek() != Some(b'"') {
                    return Err(self.error("'\"' of a raw string"));
                }
                self.at += 1;
                let close: Vec<u8> = std::iter::once(b'"').chain(std::iter::repeat_n(b'#', hashes)).collect();
                match self.text[self.at..].windows(close.len()).position(|w| w == close.as_slice()) {
                    Some(i) => self.at += i + close.len(),
                    None => return Err(ParseError { at: start, message: "unterminated raw string".into() }),
                }
            }
            Some(c) if c.is_ascii_digit() || matches!(c, b'-' | b'+' | b'.') => {
                self.at += 1;
                while self
                    .peek()
                    .is_some_and(|c| c.is_ascii_alphanumeric() || matches!(c, b'.' | b'_' | b'+' | b'-'))
                {
                    // A sign only continues a number right after an exponent.
                    let c = self.text[self.at];
                    if matches!(c, b'+' | b'-') && !matches!(self.text[self.at - 1], b'e' | b'E') {
                        break;
                    }
                    self.at += 1;
                }
            }
            _ => return Err(self.error("a value")),
        }
        Ok(start..self.at)
    }

    /// Reads one value, containers included, with an explicit stack.
    fn value(&mut self) -> Result<Node, ParseError> {
        let mut stack: Vec<Open> = Vec::new();
        loop {
            // Read the start of a value: an atom completes at once, a container is pushed.
            self.skip_blank()?;
            let start = self.at;
            let mut done: Option<Node> = None;
            if let Some(name) = self.ident() {
                let after = self.at;
                self.skip_blank()?;
                if self.peek() == Some(b'(') {
                    self.open_paren(&mut stack, Some(name), start)?;
                } else {
                    self.at = after;
                    done = Some(Node { kind: Kind::Atom, span: start..after });
                }
            } else {
                match self.peek() {
                    Some(b'(') => self.open_paren(&mut stack, None, start)?,
                    Some(b'[') => {
                        self.at += 1;
                        stack.push(Open::List { open: start, items: Vec::new() });
                    }
                    Some(b'{') => {
                        self.at += 1;
                        stack.push(Open::Map { open: start, entries: Vec::new(), key: None });
                    }
                    _ => done = Some(Node { kind: Kind::Atom, span: self.atom()? }),
                }
            }
            if stack.len() > MAX_DEPTH {
                return Err(ParseError { at: start, message: format!("nested deeper than {MAX_DEPTH}") });
            }
            // Close containers while the next character ends them; hand `done` to its parent.
            loop {
                let Some(top) = stack.last_mut() else {
                    return done.ok_or_else(|| self.error("a value"));
                };
                if let Some(node) = done.take() {
                    self.add(top, node)?;
                    self.skip_blank()?;
                    let closing = closer(top);
                    match self.peek() {
                        Some(b',') => {
                            self.at += 1;
                            self.skip_blank()?;
                        }
                        Some(c) if c == closing => {}
                        Some(b':') if matches!(top, Open::Map { key: Some(_), .. }) => {
                            self.at += 1;
                        }
                        _ => return Err(self.error(&format!("',' or '{}'", char::from(closing)))),
                    }
                }
                self.skip_blank()?;
                let top = stack.last_mut().expect("checked above");
                if self.peek() == Some(closer(top)) {
                    self.at += 1;
                    let open = stack.pop().expect("checked above");
                    done = Some(self.close(open)?);
                    continue;
                }
                // Inside a struct, a field's name comes before its value.
                if let Open::Struct { field, .. } = top {
                    if field.is_none() {
                        let field_start = self.at;
                        let Some(name) = self.ident() else { return Err(self.error("a field name")) };
                        self.skip_blank()?;
                        if self.peek() != Some(b':') {
                            return Err(self.error("':'"));
                        }
                        self.at += 1;
                        // `r#id` names the field `id`, as serde sees it.
                        let name = String::from_utf8_lossy(&self.text[name]);
                        let name = name.strip_prefix("r#").unwrap_or(&name).to_owned();
                        *field = Some((name, field_start));
                    }
                }
                break;
            }
        }
    }

    /// After a `(` (and an optional name): a struct when `ident :` follows, else a tuple.
    fn open_paren(
        &mut self,
        stack: &mut Vec<Open>,
        name: Option<Range<usize>>,
        start: usize,
    ) -> Result<(), ParseError> {
        let open = self.at;
        self.at += 1;
        self.skip_blank()?;
        let save = self.at;
        let is_struct = self.ident().is_some() && {
            self.skip_blank()?;
            self.peek() == Some(b':')
        };
        self.at = save;
        stack.push(if is_struct {
            Open::Struct { name, start, open, fields: Vec::new(), field: None }
        } else {
            Open::Tuple { name, start, open, items: Vec::new() }
        });
        Ok(())
    }

    fn add(&self, top: &mut Open, node: Node) -> Result<(), ParseError> {
        match top {
            Open::Struct { fields, field, .. } => {
                let (name, start) = field.take().ok_or_else(|| self.error("a field name"))?;
                fields.push(Field { name, span: start..node.span.end, value: node });
            }
            Open::Tuple { items, .. } | Open::List { items, .. } => items.push(node),
            Open::Map { entries, key, .. } => match key.take() {
                None => *key = Some(node),
                Some(k) => entries.push((k, node)),
            },
        }
        Ok(())
    }

    fn close(&self, open: Open) -> Result<Node, ParseError> {
        let end = self.at;
        Ok(match open {
            Open::Struct { name, start, open, fields, field } => {
                if field.is_some() {
                    return Err(self.error("a field value"));
                }
                Node { kind: Kind::Struct { name, open, fields }, span: start..end }
            }
            Open::Tuple { name, start, open, items } => {
                Node { kind: Kind::Tuple { name, open, items }, span: start..end }
            }
            Open::List { open, items } => Node { kind: Kind::List { open, items }, span: open..end },
            Open::Map { open, entries, key } => {
                if key.is_some() {
                    return Err(self.error("a map value"));
                }
                Node { kind: Kind::Map { open, entries }, span: open..end }
            }
        })
    }
}

fn ident_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_' || c >= 0x80
}

fn closer(open: &Open) -> u8 {
    match open {
        Open::Struct { .. } | Open::Tuple { .. } => b')',
        Open::List { .. } => b']',
        Open::Map { .. } => b'}',
    }
}

impl Node {
    /// The field called `name`, for a struct.
    pub fn field(&self, name: &str) -> Option<&Field> {
        match &self.kind {
            Kind::Struct { fields, .. } => fields.iter().find(|f| f.name == name),
            _ => None,
        }
    }

    /// The items of a tuple or a list.
    pub fn items(&self) -> Option<&[Node]> {
        match &self.kind {
            Kind::Tuple { items, .. } | Kind::List { items, .. } => Some(items),
            _ => None,
        }
    }
}

/// `node` written on one line in the style of scene files: `(a: 1.0, b: Some("x"))`.
pub(crate) fn inline(text: &str, node: &Node) -> String {
    let mut out = String::new();
    write_inline(text, node, &mut out);
    out
}

fn write_inline(text: &str, node: &Node, out: &mut String) {
    let name = |n: &Option<Range<usize>>, out: &mut String| {
        if let Some(n) = n {
            out.push_str(&text[n.clone()]);
        }
    };
    match &node.kind {
        Kind::Atom => out.push_str(&text[node.span.clone()]),
        Kind::Struct { name: n, fields, .. } => {
            name(n, out);
            out.push('(');
            for (i, f) in fields.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                out.push_str(&f.name);
                out.push_str(": ");
                write_inline(text, &f.value, out);
            }
            out.push(')');
        }
        Kind::Tuple { name: n, items, .. } => {
            name(n, out);
            out.push('(');
            join(text, items, out);
            out.push(')');
        }
        Kind::List { items, .. } => {
            out.push('[');
            join(text, items, out);
            out.push(']');
        }
        Kind::Map { entries, .. } => {
            out.push('{');
            for (i, (k, v)) in entries.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                write_inline(text, k, out);
                out.push_str(": ");
                write_inline(text, v, out);
            }
            out.push('}');
        }
    }
}

fn join(text: &str, items: &[Node], out: &mut String) {
    for (i, item) in items.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        write_inline(text, item, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn struct_fields_and_spans_point_into_the_text() {
        let text = "// header\n(version: 1, entities: [(id: 0, name: Some(\"a\"))])";
        let node = parse(text).unwrap();
        let version = node.field("version").unwrap();
        assert_eq!(&text[version.value.span.clone()], "1");
        let entities = node.field("entities").unwrap().value.items().unwrap();
        let name = entities[0].field("name").unwrap();
        assert_eq!(&text[name.span.clone()], "name: Some(\"a\")");
        assert_eq!(inline(text, &entities[0]), "(id: 0, name: Some(\"a\"))");
    }

    #[test]
    fn tuples_maps_comments_and_trailing_commas_parse() {
        let text =
            "\u{feff}( a: (1.0, -2e-3, +3,), /* x /* nested */ */ b: {\"k\": [r#\"q\"#, 'c',]}, c: () ,)";
        let node = parse(text).unwrap();
        assert_eq!(node.field("a").unwrap().value.items().unwrap().len(), 3);
        assert!(matches!(node.field("b").unwrap().value.kind, Kind::Map { .. }));
        assert!(matches!(node.field("c").unwrap().value.kind, Kind::Tuple { .. }));
    }

    #[test]
    fn broken_text_is_an_error_with_a_position() {
        for bad in ["(a: 1", "(a 1)", "(a: 1,, b: 2)", "[1, 2", "\"open", "(a: 1) x", "/* open", "(a: )"] {
            assert!(parse(bad).is_err(), "{bad} parsed");
        }
    }

    #[test]
    fn a_million_deep_nesting_is_an_error_not_a_stack_overflow() {
        let text = "[".repeat(1_000_000) + &"]".repeat(1_000_000);
        let e = parse(&text).unwrap_err();
        assert!(e.message.contains("nested deeper"), "{}", e.message);
    }
}
