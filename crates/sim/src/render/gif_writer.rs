//! Animated GIFs of rollouts, written through a temporary file and renamed when finished.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use image::RgbImage;

use crate::{AtomicFile, SimError};

/// Writes RGB frames into an animated, looping GIF.
pub struct GifWriter {
    encoder: gif::Encoder<BufWriter<File>>,
    /// The temporary file (its handle owned by the encoder): removed if the GIF is never
    /// finished.
    target: AtomicFile,
    path: PathBuf,
    size: (u32, u32),
    delay_cs: u16,
    frames: usize,
}

impl std::fmt::Debug for GifWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GifWriter")
            .field("path", &self.path)
            .field("frames", &self.frames)
            .finish()
    }
}

impl GifWriter {
    /// Starts a GIF of `width` × `height` frames at `fps` frames per second (GIF timing is in
    /// 1/100 s, so the rate is rounded to a whole number of centiseconds per frame).
    pub fn create(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: f64,
    ) -> Result<Self, SimError> {
        let path = path.as_ref().to_path_buf();
        if !(fps.is_finite() && fps > 0.0 && fps <= 100.0) {
            return Err(SimError::OutOfRange {
                what: "fps",
                value: fps.to_string(),
                allowed: "0 < fps <= 100".into(),
            });
        }
        if width == 0 || height == 0 || width > u32::from(u16::MAX) || height > u32::from(u16::MAX)
        {
            return Err(SimError::OutOfRange {
                what: "GIF size",
                value: format!("{width}x{height}"),
                allowed: "1..=65535 per side".into(),
            });
        }
        let err = |e: &dyn std::fmt::Display| SimError::Write {
            path: path.clone(),
            reason: e.to_string(),
        };
        let mut target = AtomicFile::create(&path).map_err(|e| err(&e))?;
        let file = target.take_file();
        let mut encoder = gif::Encoder::new(BufWriter::new(file), width as u16, height as u16, &[])
            .map_err(|e| err(&e))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| err(&e))?;
        Ok(GifWriter {
            encoder,
            target,
            path,
            size: (width, height),
            delay_cs: (100.0 / fps).round().max(1.0) as u16,
            frames: 0,
        })
    }

    /// Appends a frame; it must have the GIF's size.
    pub fn push(&mut self, frame: &RgbImage) -> Result<(), SimError> {
        if frame.dimensions() != self.size {
            return Err(SimError::OutOfRange {
                what: "frame size",
                value: format!("{:?}", frame.dimensions()),
                allowed: format!("{:?}", self.size),
            });
        }
        let mut f =
            gif::Frame::from_rgb_speed(self.size.0 as u16, self.size.1 as u16, frame.as_raw(), 10);
        f.delay = self.delay_cs;
        self.encoder.write_frame(&f).map_err(|e| SimError::Write {
            path: self.path.clone(),
            reason: e.to_string(),
        })?;
        self.frames += 1;
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Finishes the file and moves it into place. A GIF of no frames (which no image reader
    /// opens) is an error, and nothing is written.
    pub fn finish(self) -> Result<PathBuf, SimError> {
        if self.frames == 0 {
            return Err(SimError::Write {
                path: self.path.clone(),
                reason: "no frame was pushed (a GIF of no frames opens in no reader)".into(),
            });
        }
        let GifWriter {
            encoder,
            target,
            path,
            ..
        } = self;
        let err = |e: &dyn std::fmt::Display| SimError::Write {
            path: path.clone(),
            reason: e.to_string(),
        };
        let writer = encoder.into_inner().map_err(|e| err(&e))?;
        let file = writer.into_inner().map_err(|e| err(&e.error()))?;
        target.commit_file(file).map_err(|e| err(&e))
    }
}
