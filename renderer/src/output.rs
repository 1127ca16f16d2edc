//! Writing results all or nothing.
//!
//! Before any work, [`check`] makes sure every output can be written: its name is a file name,
//! its directory exists and is writable, it is not a directory (nor anything else that is not
//! a regular file), no two outputs are the same file and none is one of the inputs. Then every
//! output is first written in full to a temporary file beside its destination
//! (`.NAME.PID.tmp`), and only when all of them are complete are they renamed into place. On any
//! error the temporary files are removed and no destination is touched.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

/// An output that cannot be written: the path as given and why.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputError {
    /// The output path as given.
    pub path: PathBuf,
    /// Why it cannot be written.
    pub reason: String,
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot write `{}`: {}", self.path.display(), self.reason)
    }
}

impl std::error::Error for OutputError {}

fn output_error(path: &Path, reason: impl Into<String>) -> OutputError {
    OutputError {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

/// The image formats [`encode_image`] writes, by extension (compared case-insensitively).
pub const IMAGE_EXTENSIONS: [&str; 3] = ["png", "jpg", "jpeg"];

/// The image format of `dest` by its extension: PNG for `.png`, JPEG for `.jpg` and `.jpeg`;
/// any other extension, or none, is an error naming the allowed ones.
pub fn image_format(dest: &Path) -> Result<image::ImageFormat, OutputError> {
    let ext = dest
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("png") => Ok(image::ImageFormat::Png),
        Some("jpg" | "jpeg") => Ok(image::ImageFormat::Jpeg),
        other => {
            let allowed =
                "the image format follows the extension: expected .png (PNG), .jpg or .jpeg (JPEG)";
            Err(output_error(
                dest,
                match other {
                    Some(e) => {
                        format!("`.{e}` is not an image format this renderer writes; {allowed}")
                    }
                    None => format!("no extension; {allowed}"),
                },
            ))
        }
    }
}

/// Where `dest` will land: its directory, canonicalised, joined with its file name (what a
/// rename replaces).
fn landing(dest: &Path) -> Result<PathBuf, OutputError> {
    let ends_with_separator = dest
        .as_os_str()
        .to_string_lossy()
        .ends_with(std::path::is_separator);
    let name = match dest.file_name() {
        Some(n) if !ends_with_separator => n,
        _ => return Err(output_error(dest, "not a file name")),
    };
    let dir = match dest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(output_error(
                dest,
                format!("`{}` is not a directory", dir.display()),
            ))
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(output_error(
                dest,
                format!("the directory `{}` does not exist", dir.display()),
            ))
        }
        Err(e) => {
            return Err(output_error(
                dest,
                format!("cannot use the directory `{}`: {e}", dir.display()),
            ))
        }
    }
    let dir = std::fs::canonicalize(dir).map_err(|e| {
        output_error(
            dest,
            format!("cannot resolve the directory `{}`: {e}", dir.display()),
        )
    })?;
    Ok(dir.join(name))
}

/// Checks, before any work is done, that every path of `outputs` can be written and that they
/// are distinct from each other and from every path of `inputs` (compared as canonicalised
/// directory plus file name). Probes each directory by creating and removing the temporary
/// file [`stage`] will use, so it leaves no file behind.
pub fn check(outputs: &[&Path], inputs: &[&Path]) -> Result<(), OutputError> {
    let mut input_keys = Vec::new();
    for input in inputs {
        if let Ok(key) = landing(input) {
            input_keys.push((*input, key));
        }
        if let Ok(key) = std::fs::canonicalize(input) {
            input_keys.push((*input, key));
        }
    }
    let mut seen: Vec<(&Path, PathBuf)> = Vec::new();
    for dest in outputs {
        let key = landing(dest)?;
        match std::fs::metadata(dest) {
            Ok(m) if m.is_dir() => return Err(output_error(dest, "it is a directory")),
            Ok(m) if !m.is_file() => return Err(output_error(dest, "it is not a regular file")),
            _ => {}
        }
        if let Some((other, _)) = seen.iter().find(|(_, k)| *k == key) {
            return Err(output_error(
                dest,
                format!(
                    "it is the same file as the output `{}`; every output needs its own file",
                    other.display()
                ),
            ));
        }
        if let Some((input, _)) = input_keys.iter().find(|(_, k)| *k == key) {
            return Err(output_error(
                dest,
                format!(
                    "it is the input `{}`; an output may not replace an input",
                    input.display()
                ),
            ));
        }
        let probe = temp_path(dest);
        std::fs::write(&probe, b"").map_err(|e| {
            output_error(dest, format!("cannot create a file in its directory: {e}"))
        })?;
        let _ = std::fs::remove_file(&probe);
        seen.push((dest, key));
    }
    Ok(())
}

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

impl Staged {
    /// The temporary file.
    pub fn temp(&self) -> &Path {
        &self.tmp
    }
}

/// Creates the (empty) temporary file of `dest` to be written bit by bit, as a large output
/// written while it is computed (a movie); [`commit`] renames it into place, dropping the
/// [`Staged`] removes it.
pub fn create_staged(dest: &Path) -> io::Result<(Staged, std::fs::File)> {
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
    let file = std::fs::File::create(&staged.tmp)?;
    Ok((staged, file))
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

/// Renames every staged file into place, after checking again that no destination has become
/// a directory (the one way a rename fails that [`check`] cannot rule out in advance).
pub fn commit(staged: Vec<Staged>) -> io::Result<()> {
    for s in &staged {
        if s.dest.is_dir() {
            return Err(io::Error::new(
                io::ErrorKind::Other,
                format!("{}: it is a directory", s.dest.display()),
            ));
        }
    }
    for s in &staged {
        std::fs::rename(&s.tmp, &s.dest)
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", s.dest.display())))?;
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

/// Encodes an image in the format of `dest`'s extension ([`image_format`]).
pub fn encode_image(img: &image::RgbImage, dest: &Path) -> Result<Vec<u8>, OutputError> {
    let format = image_format(dest)?;
    let mut bytes = io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, format)
        .map_err(|e| output_error(dest, format!("cannot encode the image: {e}")))?;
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
