//! Saving by editing the text a scene was loaded from: only the values that changed are
//! rewritten, so entity order, ids, number formatting, fields left out, and comments survive.
//!
//! Three trees take part: the file as loaded (`orig`, whose text is kept), and two canonical
//! serialisations of the scene, at load or last save (`base`) and now (`new`). Where `base`
//! and `new` agree, `orig` is left alone, however it is written; where they differ, the
//! smallest enclosing value of `orig` is replaced, or a field inserted or deleted.

use super::ron_text::{inline, parse, Field, Kind, Node};
use super::SceneDoc;
use std::collections::HashMap;
use std::ops::Range;

/// A canonical serialisation: compact RON and its tree.
struct Canon {
    text: String,
    root: Node,
}

impl Canon {
    fn of(doc: &SceneDoc) -> Result<Canon, String> {
        let text = ron::to_string(doc).map_err(|e| e.to_string())?;
        let root = parse(&text).map_err(|e| format!("canonical scene text: {}", e.message))?;
        Ok(Canon { text, root })
    }

    fn show(&self, node: &Node) -> String {
        inline(&self.text, node)
    }
}

/// Replacements of byte ranges of the original text.
struct Edits<'a> {
    text: &'a str,
    list: Vec<(Range<usize>, String)>,
}

/// `orig_text` edited so that it describes `new`, given that it described `base`.
pub(crate) fn patch_document(orig_text: &str, base: &SceneDoc, new: &SceneDoc) -> Result<String, String> {
    let orig = parse(orig_text).map_err(|e| format!("byte {}: {}", e.at, e.message))?;
    let (b, n) = (Canon::of(base)?, Canon::of(new)?);
    let mut edits = Edits { text: orig_text, list: Vec::new() };
    let Kind::Struct { .. } = &orig.kind else { return Err("the file is not a scene struct".into()) };
    diff_fields(&mut edits, &orig, &b, &b.root, &n, &n.root, &["entities", "version"]);
    if let (Some(o), Some(bf), Some(nf)) =
        (orig.field("entities"), b.root.field("entities"), n.root.field("entities"))
    {
        diff_entities(&mut edits, &o.value, &b, &bf.value, &n, &nf.value)?;
    } else if b.root.field("entities").map(|f| b.show(&f.value))
        != n.root.field("entities").map(|f| n.show(&f.value))
    {
        return Err("the file has no entity list".into());
    }
    // The version changes only with the contents: an unchanged scene saves byte for byte.
    if !edits.list.is_empty() && base.version != new.version {
        match orig.field("version") {
            Some(v) => edits.list.push((v.value.span.clone(), new.version.to_string())),
            None => return Err("the file has no version".into()),
        }
    }
    Ok(apply(orig_text, edits.list))
}

fn apply(text: &str, mut list: Vec<(Range<usize>, String)>) -> String {
    // Stable sort: insertions at one position keep the order they were made in.
    list.sort_by_key(|(r, _)| (r.start, r.end));
    let mut out = String::with_capacity(text.len() + 256);
    let mut at = 0;
    for (range, with) in list {
        if range.start < at {
            continue; // inside a value already replaced as a whole (cannot happen by construction)
        }
        out.push_str(&text[at..range.start]);
        out.push_str(&with);
        at = range.end;
    }
    out.push_str(&text[at..]);
    out
}

/// Makes `orig` say what `new` says where it differs from `base`.
fn diff(e: &mut Edits, orig: &Node, b: &Canon, base: &Node, n: &Canon, new: &Node) {
    if b.show(base) == n.show(new) {
        return;
    }
    let name = |t: &str, r: &Option<Range<usize>>| r.clone().map(|r| t[r].to_string());
    match (&orig.kind, &base.kind, &new.kind) {
        (Kind::Struct { .. }, Kind::Struct { .. }, Kind::Struct { .. }) => {
            return diff_fields(e, orig, b, base, n, new, &[]);
        }
        (Kind::Tuple { items, name: on, .. }, Kind::Struct { .. }, Kind::Struct { .. })
            if items.is_empty() && on.is_none() =>
        {
            return diff_fields(e, orig, b, base, n, new, &[]);
        }
        (
            Kind::Tuple { name: on, items: oi, .. },
            Kind::Tuple { name: bn, items: bi, .. },
            Kind::Tuple { name: nn, items: ni, .. },
        ) if name(e.text, on) == name(&b.text, bn)
            && name(&b.text, bn) == name(&n.text, nn)
            && oi.len() == bi.len()
            && bi.len() == ni.len() =>
        {
            for ((o, bb), nn) in oi.iter().zip(bi).zip(ni) {
                diff(e, o, b, bb, n, nn);
            }
            return;
        }
        _ => {}
    }
    // Lists and unnamed tuples are both sequences in RON (`[1, 2]` and `(1, 2)` read alike).
    if let (Some(oi), Some(bi), Some(ni)) = (sequence(orig), sequence(base), sequence(new)) {
        if oi.len() == bi.len() && bi.len() == ni.len() {
            for ((o, bb), nn) in oi.iter().zip(bi).zip(ni) {
                diff(e, o, b, bb, n, nn);
            }
            return;
        }
    }
    e.list.push((orig.span.clone(), n.show(new)));
}

fn sequence(node: &Node) -> Option<&[Node]> {
    match &node.kind {
        Kind::List { items, .. } | Kind::Tuple { items, name: None, .. } => Some(items),
        _ => None,
    }
}

fn diff_fields(e: &mut Edits, orig: &Node, b: &Canon, base: &Node, n: &Canon, new: &Node, skip: &[&str]) {
    let fields = |node: &Node| match &node.kind {
        Kind::Struct { fields, .. } => fields.clone(),
        _ => Vec::new(),
    };
    let (of, bf, nf) = (fields(orig), fields(base), fields(new));
    let find = |list: &[Field], name: &str| list.iter().position(|f| f.name == name);
    let spans: Vec<Range<usize>> = of.iter().map(|f| f.span.clone()).collect();
    // Fields the scene no longer has (back at their defaults) go first, so that what is
    // inserted is placed after a field that stays.
    let mut deleted = vec![false; of.len()];
    for f in bf.iter().filter(|f| !skip.contains(&f.name.as_str())) {
        if find(&nf, &f.name).is_none() {
            if let Some(o) = find(&of, &f.name) {
                delete_item(e, &spans, o);
                deleted[o] = true;
            }
        }
    }
    let kept: Vec<Field> = of.iter().zip(&deleted).filter(|(_, d)| !**d).map(|(f, _)| f.clone()).collect();
    for f in nf.iter().filter(|f| !skip.contains(&f.name.as_str())) {
        match (find(&of, &f.name), find(&bf, &f.name)) {
            (Some(o), Some(bb)) => diff(e, &of[o].value, b, &bf[bb].value, n, &f.value),
            // Written out in the file though the canonical form leaves it out (a default).
            (Some(o), None) => e.list.push((of[o].value.span.clone(), n.show(&f.value))),
            (None, Some(bb)) if b.show(&bf[bb].value) == n.show(&f.value) => {}
            (None, _) => insert_field(e, orig, &kept, &f.name, &n.show(&f.value)),
        }
    }
}

/// The byte of `(`, `[` or `{` that opens a container.
fn open_of(node: &Node) -> usize {
    match &node.kind {
        Kind::Struct { open, .. }
        | Kind::Tuple { open, .. }
        | Kind::List { open, .. }
        | Kind::Map { open, .. } => *open,
        Kind::Atom => node.span.start,
    }
}

/// The whitespace that starts the line `at` is on.
fn indent_at(text: &str, at: usize) -> &str {
    let line = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let ws = text[line..].len() - text[line..].trim_start_matches([' ', '\t']).len();
    &text[line..line + ws]
}

/// Whether the items of a container sit on lines of their own.
fn multiline(text: &str, open: usize, first: usize) -> bool {
    text[open + 1..first].contains('\n')
}

/// After the item ending at `end`: past its comma if one follows (on the line, or after blank
/// lines and comments, as RON allows), and past the rest of the line when that holds only blanks
/// or a `//` comment (the comment stays with it). Returns (position, whether a comma was there).
fn after_item(text: &str, end: usize) -> (usize, bool) {
    let rest = &text[end..];
    let blank = rest.len() - rest.trim_start_matches([' ', '\t']).len();
    let separator = super::ron_text::skip_blanks(text, end);
    let (comma, at) = if rest[blank..].starts_with(',') {
        (true, end + blank + 1)
    } else if text[separator..].starts_with(',') {
        // A comma after a line break or a comment: insert past it, never before it.
        (true, separator + 1)
    } else {
        (false, end + blank)
    };
    let line_end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    let tail = text[at..line_end].trim();
    if tail.is_empty() || tail.starts_with("//") {
        (line_end, comma)
    } else {
        (at, comma)
    }
}

fn insert_field(e: &mut Edits, orig: &Node, fields: &[Field], name: &str, value: &str) {
    let item = format!("{name}: {value}");
    let spans: Vec<Range<usize>> = fields.iter().map(|f| f.span.clone()).collect();
    insert_item(e, orig, &spans, &item);
}

/// Appends `item` to a container whose items span `spans`, in its style.
fn insert_item(e: &mut Edits, container: &Node, spans: &[Range<usize>], item: &str) {
    let text = e.text;
    let open = open_of(container);
    let (Some(first), Some(last)) = (spans.first(), spans.last()) else {
        e.list.push((open + 1..open + 1, item.to_string()));
        return;
    };
    if multiline(text, open, first.start) {
        let indent = indent_at(text, first.start);
        let (at, comma) = after_item(text, last.end);
        if !comma {
            e.list.push((last.end..last.end, ",".into()));
        }
        e.list.push((at..at, format!("\n{indent}{item},")));
    } else {
        e.list.push((last.end..last.end, format!(", {item}")));
    }
}

/// Deletes item `i` of a container whose items span `spans`, with its comma, and its whole
/// line when it has one of its own.
fn delete_item(e: &mut Edits, spans: &[Range<usize>], i: usize) {
    let text = e.text;
    let span = &spans[i];
    let line_start = text[..span.start].rfind('\n').map_or(0, |p| p + 1);
    let own_line = text[line_start..span.start].trim().is_empty();
    let (after, _) = after_item(text, span.end);
    let rest_of_line_blank = text[after..].starts_with('\n') || after == text.len();
    if own_line && rest_of_line_blank {
        let end = if after < text.len() { after + 1 } else { after };
        e.list.push((line_start..end, String::new()));
    } else if i + 1 < spans.len() {
        e.list.push((span.start..spans[i + 1].start, String::new()));
    } else if i > 0 {
        e.list.push((spans[i - 1].end..span.end, String::new()));
    } else {
        e.list.push((span.clone(), String::new()));
    }
}

/// The entity list: entities are matched by `id`; changed ones are diffed field by field,
/// removed ones deleted, new ones appended in the list's style.
///
/// Entities are matched by the value of their id, however the file spells it (`2`, `0x2`, `+2`).
fn diff_entities(
    e: &mut Edits,
    orig: &Node,
    b: &Canon,
    base: &Node,
    n: &Canon,
    new: &Node,
) -> Result<(), String> {
    let (Some(oi), Some(bi), Some(ni)) = (orig.items(), base.items(), new.items()) else {
        return Err("the entity list is not a list".into());
    };
    let id = |text: &str, node: &Node| -> Option<u32> {
        node.field("id").and_then(|f| ron_integer(&text[f.value.span.clone()]))
    };
    let orig_ids: HashMap<u32, usize> =
        oi.iter().enumerate().filter_map(|(i, node)| Some((id(e.text, node)?, i))).collect();
    let base_ids: HashMap<u32, usize> =
        bi.iter().enumerate().filter_map(|(i, node)| Some((id(&b.text, node)?, i))).collect();
    let new_ids: HashMap<u32, usize> =
        ni.iter().enumerate().filter_map(|(i, node)| Some((id(&n.text, node)?, i))).collect();
    let spans: Vec<Range<usize>> = oi.iter().map(|node| node.span.clone()).collect();
    for (i, node) in oi.iter().enumerate() {
        let Some(entity) = id(e.text, node) else { continue };
        match (new_ids.get(&entity), base_ids.get(&entity)) {
            (Some(&k), Some(&j)) => diff(e, node, b, &bi[j], n, &ni[k]),
            (Some(&k), None) => e.list.push((node.span.clone(), n.show(&ni[k]))),
            (None, _) => delete_item(e, &spans, i),
        }
    }
    let indent =
        oi.first().map_or("        ".to_string(), |first| indent_at(e.text, first.span.start).to_string());
    let field_indent = oi
        .first()
        .and_then(|first| match &first.kind {
            Kind::Struct { fields, open, .. }
                if !fields.is_empty() && multiline(e.text, *open, fields[0].span.start) =>
            {
                Some(indent_at(e.text, fields[0].span.start).to_string())
            }
            _ => None,
        })
        .unwrap_or_else(|| format!("{indent}    "));
    for node in ni {
        if id(&n.text, node).is_some_and(|i| orig_ids.contains_key(&i)) {
            continue;
        }
        let block = entity_block(n, node, &indent, &field_indent);
        match oi.last() {
            Some(last) => {
                let (at, comma) = after_item(e.text, last.span.end);
                if !comma {
                    e.list.push((last.span.end..last.span.end, ",".into()));
                }
                e.list.push((at..at, format!("\n{}", block.trim_end_matches('\n'))));
            }
            None => {
                let open = open_of(orig);
                e.list.push((open + 1..open + 1, format!("\n{block}{}", indent_at(e.text, open))));
            }
        }
    }
    Ok(())
}

/// An entity on lines of its own: `(`, a field a line, `),`.
fn entity_block(n: &Canon, node: &Node, indent: &str, field_indent: &str) -> String {
    let mut out = format!("{indent}(\n");
    if let Kind::Struct { fields, .. } = &node.kind {
        for f in fields {
            out.push_str(&format!("{field_indent}{}: {},\n", f.name, n.show(&f.value)));
        }
    }
    out.push_str(&format!("{indent}),\n"));
    out
}

/// A new scene file in the style of the shipped ones: the document's fields a line each, the
/// environment and settings a field a line, each entity a block with a field a line.
pub(crate) fn pretty_document(doc: &SceneDoc) -> Result<String, String> {
    let n = Canon::of(doc)?;
    let mut out = String::from("(\n");
    let Kind::Struct { fields, .. } = &n.root.kind else { return Err("not a struct".into()) };
    for f in fields {
        match (&f.value.kind, f.name.as_str()) {
            (Kind::List { items, .. }, "entities") => {
                out.push_str("    entities: [\n");
                for item in items {
                    out.push_str(&entity_block(&n, item, "        ", "            "));
                }
                out.push_str("    ],\n");
            }
            (Kind::Struct { fields: inner, .. }, _) if !inner.is_empty() => {
                out.push_str(&format!("    {}: (\n", f.name));
                for g in inner {
                    out.push_str(&format!("        {}: {},\n", g.name, n.show(&g.value)));
                }
                out.push_str("    ),\n");
            }
            _ => out.push_str(&format!("    {}: {},\n", f.name, n.show(&f.value))),
        }
    }
    out.push_str(")\n");
    Ok(out)
}

/// The value of a RON unsigned integer literal: decimal, `0x`, `0o` or `0b`, with `_` separators
/// and an optional sign (`-` only of a zero), as the `ron` crate reads it.
fn ron_integer(literal: &str) -> Option<u32> {
    let literal = literal.trim();
    if let Some(negated) = literal.strip_prefix('-') {
        return ron_integer(negated).filter(|&v| v == 0);
    }
    let digits: String = literal.trim_start_matches('+').chars().filter(|&c| c != '_').collect();
    let (radix, body) = match digits.get(..2) {
        Some("0x") => (16, &digits[2..]),
        Some("0o") => (8, &digits[2..]),
        Some("0b") => (2, &digits[2..]),
        _ => (10, &digits[..]),
    };
    u32::from_str_radix(body, radix).ok()
}
