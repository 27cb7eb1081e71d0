//! Reading the files that scenes, OBJs and MTLs refer to.
//!
//! Such a path comes from inside another file, so it may name anything: `/dev/zero` or
//! `/dev/urandom` would be read until memory runs out, a FIFO would block the load forever
//! and a folder only gives an obscure OS error. Only regular files (or links to them) are
//! read; anything else is an [`AssetError::Io`] saying what the path is.

use crate::error::AssetError;
use std::path::Path;

/// Reads a whole asset file, refusing anything that is not a regular file.
pub(crate) fn read_asset_file(path: &Path) -> Result<Vec<u8>, AssetError> {
    let io_error = |source| AssetError::Io { path: path.to_path_buf(), source };
    // Checked on the path, before opening: opening a FIFO for reading already blocks until a
    // writer appears. (`metadata` follows links, so a link to a plain file is fine.)
    let kind = std::fs::metadata(path).map_err(io_error)?.file_type();
    if !kind.is_file() {
        let what = if kind.is_dir() { "a folder" } else { "a device, pipe or socket" };
        return Err(io_error(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("is {what}, not a regular file; refusing to read it as an asset"),
        )));
    }
    std::fs::read(path).map_err(io_error)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_is_refused_by_name_instead_of_read_forever() {
        let e = read_asset_file(Path::new("/dev/zero")).unwrap_err();
        let message = e.to_string();
        assert!(message.starts_with("/dev/zero: ") && message.contains("not a regular file"), "{message}");
    }

    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let dir = std::env::temp_dir().join(format!("coal-asset-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("texture.png");
        let _ = std::fs::remove_file(&fifo);
        // No libc dependency for mkfifo(3): the coreutils tool makes the same node.
        let made = std::process::Command::new("mkfifo").arg(&fifo).status().expect("mkfifo runs");
        assert!(made.success());
        let e = read_asset_file(&fifo).unwrap_err();
        assert!(e.to_string().contains("texture.png") && e.to_string().contains("pipe"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_folder_is_refused_and_a_regular_file_is_read() {
        let e = read_asset_file(&std::env::temp_dir()).unwrap_err();
        assert!(e.to_string().contains("a folder"), "{e}");
        let file = std::env::temp_dir().join(format!("coal-asset-file-{}.txt", std::process::id()));
        std::fs::write(&file, b"v 0 0 0\n").unwrap();
        assert_eq!(read_asset_file(&file).unwrap(), b"v 0 0 0\n");
        std::fs::remove_file(&file).unwrap();
    }
}
