//! A line-aware pre-pass over OBJ and MTL text.
//!
//! tobj reports errors without a line number and panics (or overflows) on a
//! few malformed inputs: huge relative indices, colour statements with fewer
//! than three numbers. This pass mirrors tobj's grammar, so it finds every
//! problem tobj would reject, first, with its line, before tobj runs.

/// A problem at a 1-based line.
#[derive(Debug, PartialEq)]
pub(crate) struct LineError {
    pub line: usize,
    pub message: String,
}

/// What the OBJ pre-pass learned besides errors.
#[derive(Debug, Default)]
pub(crate) struct ObjFacts {
    /// `l` statements, which tobj would turn into filled polygons.
    pub polyline_lines: Vec<usize>,
    /// `usemtl` names with their lines.
    pub used_materials: Vec<(usize, String)>,
    /// First line whose faces name texture coordinates or normals although
    /// the file defines none; tobj (like tinyobjloader) ignores those.
    pub dangling_attribute_refs: Vec<(usize, &'static str)>,
}

fn err(line: usize, message: impl Into<String>) -> LineError {
    LineError { line, message: message.into() }
}

/// Counts of each attribute seen so far, for resolving face indices.
#[derive(Default)]
struct Counts {
    positions: usize,
    texcoords: usize,
    normals: usize,
    /// Whether the whole file has any `vt` / `vn` at all.
    any_texcoords: bool,
    any_normals: bool,
}

/// Checks `numbers` holds at least `n` tokens that parse as `f32`, as tobj's
/// `parse_floatn` requires.
fn check_floats<'a>(
    words: &mut impl Iterator<Item = &'a str>,
    n: usize,
    what: &str,
    line: usize,
) -> Result<(), LineError> {
    for k in 0..n {
        match words.next() {
            Some(w) if w.parse::<f32>().is_ok() => {}
            Some(w) => return Err(err(line, format!("{what}: '{w}' is not a number"))),
            None => return Err(err(line, format!("{what} needs {n} numbers, found {k}"))),
        }
    }
    Ok(())
}

/// Checks a `v` statement: x y z, then nothing, a w, or an r g b colour.
fn check_position<'a>(mut words: impl Iterator<Item = &'a str>, line: usize) -> Result<(), LineError> {
    check_floats(&mut words, 3, "vertex position", line)?;
    let rest: Vec<&str> = words.collect();
    match rest.as_slice() {
        [] => Ok(()),
        [w] => match w.parse::<f32>() {
            Ok(0.0) => Err(err(line, "vertex w component is zero")),
            Ok(_) => Ok(()),
            Err(_) => Err(err(line, format!("vertex w: '{w}' is not a number"))),
        },
        [_, _, _] => Ok(()),
        _ => Err(err(
            line,
            format!("vertex has {} values after x y z; expected 0, 1 (w) or 3 (colour)", rest.len()),
        )),
    }
}

/// Resolves one face index the way tobj does (1-based, negative = relative)
/// and checks it against the attributes defined so far.
fn check_index(raw: &str, count: usize, what: &str, line: usize) -> Result<(), LineError> {
    let x: isize =
        raw.parse().map_err(|_| err(line, format!("face {what} index '{raw}' is not an integer")))?;
    if x == 0 {
        return Err(err(line, format!("face {what} index 0 is invalid (OBJ indices start at 1)")));
    }
    // Positive indices count from the first attribute, negative ones back
    // from the last one defined so far: either way |x| must not exceed it.
    if x.unsigned_abs() <= count {
        Ok(())
    } else {
        Err(err(line, format!("face {what} index {x} out of range ({count} defined so far)")))
    }
}

fn check_face<'a>(
    words: impl Iterator<Item = &'a str>,
    counts: &Counts,
    line: usize,
    facts: &mut ObjFacts,
) -> Result<(), LineError> {
    let mut corners = 0;
    for token in words {
        corners += 1;
        for (k, part) in token.split('/').enumerate() {
            if part.is_empty() {
                continue;
            }
            let (count, what, any) = match k {
                0 => (counts.positions, "vertex", true),
                1 => (counts.texcoords, "texture coordinate", counts.any_texcoords),
                2 => (counts.normals, "normal", counts.any_normals),
                _ => return Err(err(line, format!("face corner '{token}' has more than v/vt/vn"))),
            };
            if !any {
                // Still reject what tobj cannot parse, but not the range.
                if part.parse::<isize>().is_err() {
                    return Err(err(line, format!("face {what} index '{part}' is not an integer")));
                }
                if !facts.dangling_attribute_refs.iter().any(|(_, w)| *w == what) {
                    facts.dangling_attribute_refs.push((line, what));
                }
                continue;
            }
            check_index(part, count, what, line)?;
        }
        if token.split('/').next() == Some("") {
            return Err(err(line, format!("face corner '{token}' has no vertex index")));
        }
    }
    if corners == 0 {
        return Err(err(line, "face has no vertices"));
    }
    Ok(())
}

/// Validates OBJ text; `Err` is the first line tobj would reject (or that
/// would make it panic).
pub(crate) fn scan_obj(text: &str) -> Result<ObjFacts, LineError> {
    let mut counts = Counts {
        any_texcoords: text.lines().any(|l| l.split_whitespace().next() == Some("vt")),
        any_normals: text.lines().any(|l| l.split_whitespace().next() == Some("vn")),
        ..Counts::default()
    };
    let mut facts = ObjFacts::default();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let mut words = raw.split_whitespace();
        match words.next() {
            Some("v") => {
                check_position(words, line)?;
                counts.positions += 1;
            }
            Some("vt") => {
                check_floats(&mut words, 2, "texture coordinate", line)?;
                counts.texcoords += 1;
            }
            Some("vn") => {
                check_floats(&mut words, 3, "normal", line)?;
                counts.normals += 1;
            }
            Some("f") => check_face(words, &counts, line, &mut facts)?,
            Some("l") => facts.polyline_lines.push(line),
            Some("usemtl") => {
                // tobj splits at the first space only; mirror it exactly.
                let name = raw.split_once(' ').unwrap_or_default().1.trim();
                if name.is_empty() {
                    return Err(err(line, "usemtl has no material name"));
                }
                facts.used_materials.push((line, name.to_owned()));
            }
            _ => {}
        }
    }
    Ok(facts)
}

/// Validates MTL text; `Err` is the first line tobj would reject or panic on.
pub(crate) fn scan_mtl(text: &str) -> Result<(), LineError> {
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let mut words = raw.split_whitespace();
        match words.next() {
            Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) => check_floats(&mut words, 3, key, line)?,
            Some(key @ ("Ns" | "Ni" | "d")) => check_floats(&mut words, 1, key, line)?,
            Some("illum") if words.next().is_none_or(|w| w.parse::<u8>().is_err()) => {
                return Err(err(line, "illum needs an integer 0-255"));
            }
            Some("newmtl") if raw.trim()["newmtl".len()..].trim().is_empty() => {
                return Err(err(line, "newmtl has no name"));
            }
            Some(
                key @ ("map_Ka" | "map_Kd" | "map_Ks" | "map_Bump" | "map_bump" | "map_Ns" | "map_ns"
                | "map_NS" | "bump" | "map_d"),
            ) if words.next().is_none() => {
                return Err(err(line, format!("{key} has no file name")));
            }
            _ => {}
        }
    }
    Ok(())
}

/// Finds the line behind an error tobj returned although the pre-pass
/// passed; `None` when it cannot be pinned down.
pub(crate) fn locate_tobj_error(text: &str, error: tobj::LoadError) -> Option<usize> {
    if let Err(e) = scan_obj(text) {
        return Some(e.line);
    }
    match error {
        tobj::LoadError::FaceColorOutOfBounds => first_face_past_vertex_colours(text),
        _ => None,
    }
}

/// tobj keeps one colour list for the file; once any `v` has a colour, a face
/// using a vertex past the last coloured one fails.
fn first_face_past_vertex_colours(text: &str) -> Option<usize> {
    let (mut positions, mut coloured) = (0usize, 0usize);
    for (i, raw) in text.lines().enumerate() {
        let mut words = raw.split_whitespace();
        match words.next() {
            Some("v") => {
                positions += 1;
                if words.count() == 6 {
                    coloured += 1;
                }
            }
            Some("f") if coloured > 0 => {
                let past = words.filter_map(|t| t.split('/').next()?.parse::<isize>().ok()).any(|x| {
                    let index = if x < 0 { positions as isize + x } else { x - 1 };
                    index >= coloured as isize
                });
                if past {
                    return Some(i + 1);
                }
            }
            _ => {}
        }
    }
    None
}

/// The 1-based line holding byte `offset` of `bytes`.
pub(crate) fn line_of_offset(bytes: &[u8], offset: usize) -> usize {
    1 + bytes[..offset.min(bytes.len())].iter().filter(|&&b| b == b'\n').count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first_error(text: &str) -> (usize, String) {
        let e = scan_obj(text).expect_err("should be rejected");
        (e.line, e.message)
    }

    #[test]
    fn zero_face_index_is_reported_at_its_line() {
        let (line, msg) = first_error("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 0 1 2\n");
        assert_eq!(line, 5);
        assert!(msg.contains("index 0"), "{msg}");
    }

    #[test]
    fn out_of_range_positive_and_relative_indices_are_reported() {
        assert_eq!(first_error("v 0 0 0\nf 1 2 3\n").0, 2);
        assert_eq!(first_error("f -4 -3 -2\n").0, 1);
        assert_eq!(first_error("vt 0 0\nv 0 0 0\nf 1/-1 1/-1 1/-2\n").0, 3);
        assert_eq!(first_error("v 0 0 0\nv 0 0 0\nv 0 0 0\nvn 0 0 1\nf 1//2 2//1 3//1\n").0, 5);
    }

    #[test]
    fn huge_relative_index_is_an_error_not_an_overflow() {
        let text = format!("v 0 0 0\nvt 0 0\nf 1/{} 1/1 1/1\n", isize::MIN + 1);
        assert_eq!(first_error(&text).0, 3);
    }

    #[test]
    fn malformed_vertex_statements_are_reported() {
        assert_eq!(first_error("v 1 2\n").0, 1);
        assert_eq!(first_error("\nv 1 2 x\n").0, 2);
        assert_eq!(first_error("v 1 2 3 0\n").1, "vertex w component is zero");
        assert_eq!(first_error("v 1 2 3 4 5\n").0, 1);
        assert_eq!(first_error("vn 0 1\n").0, 1);
        assert_eq!(first_error("vt 0\n").0, 1);
        assert_eq!(first_error("v 0 0 0\nf 1/x 1 1\n").0, 2);
        assert_eq!(first_error("v 0 0 0\nf 1/1/1/1 1 1\n").0, 2);
        assert_eq!(first_error("f\n").0, 1);
        assert_eq!(first_error("usemtl\n").0, 1);
    }

    #[test]
    fn valid_statements_pass_and_polylines_are_noted() {
        let facts = scan_obj(
            "v 0 0 0 1\nv 1 0 0 1 0 0\nv 0 1 0\nvt 0 0 0\nvn 0 0 1\nf 1/1/1 2//1 -1\nl 1 2\nusemtl a b\n",
        )
        .expect("valid");
        assert_eq!(facts.polyline_lines, vec![7]);
        assert_eq!(facts.used_materials, vec![(8, "a b".to_owned())]);
    }

    #[test]
    fn normal_indices_into_a_file_without_normals_are_noted_not_rejected() {
        let facts = scan_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//2 3//3\nf 1//9 2//9 3//9\n")
            .expect("tobj ignores them");
        assert_eq!(facts.dangling_attribute_refs, vec![(4, "normal")]);
        assert_eq!(first_error("v 0 0 0\nf 1//x 1 1\n").0, 2);
    }

    #[test]
    fn mtl_colour_with_too_few_numbers_is_reported() {
        assert_eq!(scan_mtl("newmtl a\nKd 1 1\n").map_err(|e| e.line), Err(2));
        assert_eq!(scan_mtl("newmtl a\nNs\n").map_err(|e| e.line), Err(2));
        assert!(scan_mtl("newmtl a\nKd 1 1 1\nmap_Kd -bm 1 x.png\n").is_ok());
    }

    #[test]
    fn line_of_offset_counts_newlines() {
        assert_eq!(line_of_offset(b"a\nb\nc", 0), 1);
        assert_eq!(line_of_offset(b"a\nb\nc", 4), 3);
    }
}
