//! Resolving and reading the MTL files an OBJ names.

use super::scan;
use crate::error::AssetError;
use std::cell::RefCell;
use std::path::{Path, PathBuf};

/// The material loader handed to tobj. tobj takes an `Fn`, hence the cells.
pub(crate) struct MaterialLibraries<'a> {
    obj_dir: &'a Path,
    warnings: RefCell<Vec<String>>,
    /// Directory of the MTL each loaded material came from, in tobj's order,
    /// so texture paths resolve against their own library.
    material_dirs: RefCell<Vec<PathBuf>>,
}

impl<'a> MaterialLibraries<'a> {
    pub(crate) fn new(obj_dir: &'a Path) -> Self {
        MaterialLibraries { obj_dir, warnings: RefCell::default(), material_dirs: RefCell::default() }
    }

    /// Warnings and per-material directories collected so far.
    pub(crate) fn finish(self) -> (Vec<String>, Vec<PathBuf>) {
        (self.warnings.into_inner(), self.material_dirs.into_inner())
    }

    /// Loads one `mtllib` statement. tobj passes its whole argument as one
    /// path; when no such file exists it is read as a list of names (with
    /// `\ ` escaping spaces), each loaded in turn. Every problem is a warning;
    /// returning `Err` just tells tobj this statement added nothing.
    pub(crate) fn load(&self, requested: &Path) -> tobj::MTLLoadResult {
        let raw = requested.to_string_lossy();
        let names = if self.obj_dir.join(requested).is_file() {
            vec![raw.trim().to_owned()]
        } else {
            split_library_names(&raw)
        };
        if names.is_empty() {
            self.warn("mtllib without a file name".to_owned());
        }
        let mut merged = None;
        for name in names {
            let file = self.obj_dir.join(&name);
            let Ok((materials, map)) = self.load_one(&name, &file) else {
                continue;
            };
            let dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
            self.material_dirs.borrow_mut().extend(std::iter::repeat_n(dir, materials.len()));
            match merged {
                None => merged = Some((materials, map)),
                Some((ref mut all, ref mut all_map)) => {
                    let offset = all.len();
                    all.extend(materials);
                    for (key, index) in map {
                        all_map.insert(key, index + offset);
                    }
                }
            }
        }
        merged.ok_or(tobj::LoadError::OpenFileFailed)
    }

    /// Reads one library; `Err` after warning why.
    fn load_one(&self, name: &str, file: &Path) -> tobj::MTLLoadResult {
        let bytes = match crate::asset_file::read_asset_file(file) {
            Ok(bytes) => bytes,
            Err(e) => {
                let missing = matches!(&e, AssetError::Io { source, .. }
                    if source.kind() == std::io::ErrorKind::NotFound);
                let what = if missing { "not found" } else { "not read" };
                self.warn(format!("material library '{name}' {what} ({e})"));
                return Err(tobj::LoadError::OpenFileFailed);
            }
        };
        let text = match std::str::from_utf8(&bytes) {
            Ok(text) => text,
            Err(e) => {
                let line = scan::line_of_offset(&bytes, e.valid_up_to());
                self.warn(format!("{}:{line}: not valid UTF-8 text; materials ignored", file.display()));
                return Err(tobj::LoadError::ReadError);
            }
        };
        if let Err(e) = scan::scan_mtl(text) {
            self.warn(format!("{}:{}: {}; materials ignored", file.display(), e.line, e.message));
            return Err(tobj::LoadError::MaterialParseError);
        }
        tobj::load_mtl_buf(&mut text.as_bytes()).inspect_err(|e| {
            self.warn(format!("{}: {e}; materials ignored", file.display()));
        })
    }

    fn warn(&self, message: String) {
        self.warnings.borrow_mut().push(message);
    }
}

/// Splits an `mtllib` argument into file names at unescaped whitespace.
fn split_library_names(raw: &str) -> Vec<String> {
    let mut names = Vec::new();
    let mut current = String::new();
    let mut chars = raw.chars();
    while let Some(c) = chars.next() {
        match c {
            '\\' => match chars.next() {
                Some(next) if next.is_whitespace() => current.push(next),
                Some(next) => {
                    current.push('\\');
                    current.push(next);
                }
                None => current.push('\\'),
            },
            c if c.is_whitespace() => {
                if !current.is_empty() {
                    names.push(std::mem::take(&mut current));
                }
            }
            c => current.push(c),
        }
    }
    if !current.is_empty() {
        names.push(current);
    }
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn library_names_split_at_unescaped_whitespace() {
        assert_eq!(
            split_library_names(r"a.mtl invalid\ file\ with\ spaces.mtl  c.mtl"),
            vec!["a.mtl", "invalid file with spaces.mtl", "c.mtl"]
        );
        assert!(split_library_names("  ").is_empty());
    }
}
