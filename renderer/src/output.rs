//! Writing results without leaving half-written files: every output is first written in full
//! to a temporary file beside its destination, and only when all of them are complete are they
//! renamed into place. On any error the temporary files are removed and no destination is
//! touched.

use std::io;
use std::path::{Path, PathBuf};

/// A complete temporary file waiting to be renamed to its destination.
#[derive(Debug)]
pub struct Staged {
    tmp: PathBuf,
    dest: PathBuf,
}

impl Drop for Staged {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.tmp);
    }
}

fn temp_path(dest: &Path) -> PathBuf {
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    dest.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `bytes` to a temporary file next to `dest`.
pub fn stage(dest: &Path, bytes: &[u8]) -> io::Result<Staged> {
    if dest.file_name().is_none() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("`{}` is not a file name", dest.display()),
        ));
    }
    let staged = Staged {
        tmp: temp_path(dest),
        dest: dest.to_owned(),
    };
    std::fs::write(&staged.tmp, bytes)?;
    Ok(staged)
}

/// Renames every staged file into place.
pub fn commit(staged: Vec<Staged>) -> io::Result<()> {
    for s in staged {
        std::fs::rename(&s.tmp, &s.dest)?;
    }
    Ok(())
}

/// Stages all `(destination, bytes)` pairs and commits them only if every one was written.
pub fn write_all(outputs: &[(&Path, Vec<u8>)]) -> io::Result<()> {
    let mut staged = Vec::new();
    for (dest, bytes) in outputs {
        staged.push(
            stage(dest, bytes)
                .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", dest.display())))?,
        );
    }
    commit(staged)
}

/// Encodes an image for `dest`, choosing PNG or JPEG by its extension (PNG when unknown).
pub fn encode_image(img: &image::RgbImage, dest: &Path) -> Result<Vec<u8>, image::ImageError> {
    let format = match image::ImageFormat::from_path(dest) {
        Ok(f @ (image::ImageFormat::Png | image::ImageFormat::Jpeg)) => f,
        _ => image::ImageFormat::Png,
    };
    let mut bytes = io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, format)?;
    Ok(bytes.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_lands_when_one_output_fails() {
        let dir = std::env::temp_dir().join(format!("renderer-output-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("a.txt");
        let bad = dir.join("missing-dir").join("b.txt");
        assert!(write_all(&[
            (good.as_path(), b"x".to_vec()),
            (bad.as_path(), b"y".to_vec())
        ])
        .is_err());
        assert!(!good.exists());
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "temporary files are cleaned up"
        );
        write_all(&[(good.as_path(), b"x".to_vec())]).unwrap();
        assert_eq!(std::fs::read(&good).unwrap(), b"x");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
