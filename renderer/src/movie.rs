//! Movies assembled from the frames of an animation: GIF (the `gif` crate), APNG (the `png`
//! crate) and MP4 (the `ffmpeg` program, which must be on `PATH`).
//!
//! Invariant: a [`MovieWriter`] writes into the temporary file of its destination
//! ([`output::create_staged`]) frame by frame as the frames come, and renames it into place
//! only in [`MovieWriter::finish`], after the last of the promised frames; dropped before that
//! (an error, a failed frame), it removes the temporary file (and stops `ffmpeg`), so a movie
//! is never half written.

use crate::output::{self, OutputError, Staged};
use image::RgbImage;
use std::fs::File;
use std::io::{self, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

/// The kinds of movie, by the destination's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MovieFormat {
    /// `.gif`: 256 colours per frame, delays in hundredths of a second; plays in a loop.
    Gif,
    /// `.apng`: animated PNG, lossless; plays in a loop.
    Apng,
    /// `.mp4`: H.264 or whatever `ffmpeg` picks for MP4, made by `ffmpeg`.
    Mp4,
}

fn movie_error(dest: &Path, reason: impl Into<String>) -> OutputError {
    OutputError {
        path: dest.to_owned(),
        reason: reason.into(),
    }
}

/// The movie format of `dest` by its extension (any case): `.gif`, `.apng` or `.mp4`; for
/// `.mp4`, also that `ffmpeg` is on `PATH`. Errors name the allowed extensions, or ffmpeg.
pub fn movie_format(dest: &Path) -> Result<MovieFormat, OutputError> {
    let ext = dest
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let allowed = "the movie format follows the extension: expected .gif, .apng or .mp4 (with \
                   ffmpeg)";
    match ext.as_deref() {
        Some("gif") => Ok(MovieFormat::Gif),
        Some("apng") => Ok(MovieFormat::Apng),
        Some("mp4") => match find_program("ffmpeg") {
            Some(_) => Ok(MovieFormat::Mp4),
            None => Err(movie_error(
                dest,
                "an .mp4 movie is made by ffmpeg, and there is no `ffmpeg` on PATH; install \
                 ffmpeg, or write a .gif or .apng movie",
            )),
        },
        Some(e) => Err(movie_error(
            dest,
            format!("`.{e}` is not a movie format this renderer writes; {allowed}"),
        )),
        None => Err(movie_error(dest, format!("no extension; {allowed}"))),
    }
}

/// The first executable file called `name` in the directories of `PATH`.
pub fn find_program(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(name))
        .find(|p| is_executable(p))
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(not(unix))]
fn is_executable(p: &Path) -> bool {
    p.is_file() || p.with_extension("exe").is_file()
}

enum Encoder {
    Gif(gif::Encoder<BufWriter<File>>),
    Apng(png::Writer<BufWriter<File>>),
    Mp4 {
        ffmpeg: Child,
        stdin: Option<ChildStdin>,
    },
}

/// A movie being written, one frame at a time (see the module's invariant).
pub struct MovieWriter {
    staged: Option<Staged>,
    encoder: Option<Encoder>,
    size: (u32, u32),
    frames: u32,
    written: u32,
    /// The GIF frame delay in hundredths of a second.
    gif_delay: u16,
}

fn other(reason: impl Into<String>) -> io::Error {
    io::Error::new(io::ErrorKind::Other, reason.into())
}

/// An APNG frame delay as the fraction `(numerator, denominator)` of a second: exactly
/// `1 / fps` for a whole `fps`, else to the millisecond.
fn apng_delay(fps: f64) -> (u16, u16) {
    if fps.fract() == 0.0 && fps >= 1.0 && fps <= f64::from(u16::MAX) {
        (1, fps as u16)
    } else {
        (
            (1000.0 / fps).round().clamp(1.0, f64::from(u16::MAX)) as u16,
            1000,
        )
    }
}

impl MovieWriter {
    /// Starts a movie of `frames` frames of `width` x `height` at `fps` frames per second in
    /// the temporary file of `dest` (for MP4, starts `ffmpeg` writing it).
    pub fn create(
        dest: &Path,
        format: MovieFormat,
        (width, height): (u32, u32),
        frames: u32,
        fps: f64,
    ) -> io::Result<MovieWriter> {
        let (staged, file) = output::create_staged(dest)?;
        let encoder = match format {
            MovieFormat::Gif => {
                let (w, h) = match (u16::try_from(width), u16::try_from(height)) {
                    (Ok(w), Ok(h)) => (w, h),
                    _ => return Err(other("a GIF is at most 65535 pixels each way")),
                };
                let mut e = gif::Encoder::new(BufWriter::new(file), w, h, &[])
                    .map_err(|e| other(e.to_string()))?;
                e.set_repeat(gif::Repeat::Infinite)
                    .map_err(|e| other(e.to_string()))?;
                Encoder::Gif(e)
            }
            MovieFormat::Apng => {
                let mut e = png::Encoder::new(BufWriter::new(file), width, height);
                e.set_color(png::ColorType::Rgb);
                e.set_depth(png::BitDepth::Eight);
                let png_error = |e: png::EncodingError| other(e.to_string());
                e.set_animated(frames, 0).map_err(png_error)?;
                let (num, den) = apng_delay(fps);
                e.set_frame_delay(num, den).map_err(png_error)?;
                Encoder::Apng(e.write_header().map_err(png_error)?)
            }
            MovieFormat::Mp4 => {
                drop(file);
                let program =
                    find_program("ffmpeg").ok_or_else(|| other("there is no `ffmpeg` on PATH"))?;
                let mut ffmpeg = Command::new(program)
                    .args(["-hide_banner", "-loglevel", "error", "-y"])
                    .args(["-f", "rawvideo", "-pix_fmt", "rgb24"])
                    .args(["-s", &format!("{width}x{height}")])
                    .args(["-framerate", &fps.to_string(), "-i", "-"])
                    // H.264 in 4:2:0 needs an even size: pad by a pixel if need be.
                    .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
                    .args(["-pix_fmt", "yuv420p", "-f", "mp4"])
                    .arg(staged.temp())
                    .stdin(Stdio::piped())
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn()
                    .map_err(|e| other(format!("cannot start ffmpeg: {e}")))?;
                let stdin = ffmpeg.stdin.take();
                Encoder::Mp4 { ffmpeg, stdin }
            }
        };
        Ok(MovieWriter {
            staged: Some(staged),
            encoder: Some(encoder),
            size: (width, height),
            frames,
            written: 0,
            gif_delay: (100.0 / fps).round().clamp(1.0, f64::from(u16::MAX)) as u16,
        })
    }

    /// Adds the next frame, which must have the movie's size.
    pub fn push(&mut self, frame: &RgbImage) -> io::Result<()> {
        if frame.dimensions() != self.size {
            return Err(other(format!(
                "a frame of {} x {} in a movie of {} x {}",
                frame.width(),
                frame.height(),
                self.size.0,
                self.size.1
            )));
        }
        if self.written == self.frames {
            return Err(other(format!(
                "more frames than the {} promised",
                self.frames
            )));
        }
        match self.encoder.as_mut() {
            Some(Encoder::Gif(e)) => {
                let (w, h) = (self.size.0 as u16, self.size.1 as u16);
                let mut f = gif::Frame::from_rgb_speed(w, h, frame.as_raw(), 10);
                f.delay = self.gif_delay;
                e.write_frame(&f).map_err(|e| other(e.to_string()))?;
            }
            Some(Encoder::Apng(w)) => w
                .write_image_data(frame.as_raw())
                .map_err(|e| other(e.to_string()))?,
            Some(Encoder::Mp4 {
                stdin: Some(stdin), ..
            }) => stdin
                .write_all(frame.as_raw())
                .map_err(|e| other(format!("ffmpeg stopped reading frames: {e}")))?,
            _ => return Err(other("the movie was already finished")),
        }
        self.written += 1;
        Ok(())
    }

    /// Completes the movie after its last frame and renames it into place.
    pub fn finish(mut self) -> io::Result<()> {
        if self.written != self.frames {
            return Err(other(format!(
                "{} of the {} frames were given",
                self.written, self.frames
            )));
        }
        let sync = |w: BufWriter<File>| -> io::Result<()> {
            let file = w.into_inner().map_err(|e| e.into_error())?;
            file.sync_all()
        };
        match self.encoder.take() {
            Some(Encoder::Gif(e)) => sync(e.into_inner().map_err(|e| other(e.to_string()))?)?,
            Some(Encoder::Apng(w)) => {
                // `finish` writes the end and flushes; the file is closed when it returns.
                w.finish().map_err(|e| other(e.to_string()))?
            }
            Some(Encoder::Mp4 { mut ffmpeg, stdin }) => {
                drop(stdin);
                let mut errors = String::new();
                if let Some(mut e) = ffmpeg.stderr.take() {
                    let _ = e.read_to_string(&mut errors);
                }
                let status = ffmpeg.wait()?;
                if !status.success() {
                    return Err(other(format!(
                        "ffmpeg failed ({status}): {}",
                        errors.trim()
                    )));
                }
            }
            None => return Err(other("the movie was already finished")),
        }
        output::commit(self.staged.take().into_iter().collect())
    }
}

impl Drop for MovieWriter {
    fn drop(&mut self) {
        if let Some(Encoder::Mp4 { mut ffmpeg, stdin }) = self.encoder.take() {
            drop(stdin);
            let _ = ffmpeg.kill();
            let _ = ffmpeg.wait();
        }
    }
}
