//! Animated GIFs of rollouts, written through a temporary file and renamed when finished.
//!
//! A rollout's frames share their colours (the same robot, table and boxes, the same light),
//! and from one frame to the next only the robot's arm and a box move. The default encoding
//! ([`GifEncoding::Differenced`]) uses that: one palette for the whole GIF, quantised (NeuQuant)
//! from the first frame; every later frame only as the rectangle that changed, its unchanged
//! pixels transparent. [`GifEncoding::PerFrame`] quantises and stores every frame whole with a
//! palette of its own, as the `gif` crate's `Frame::from_rgb_speed` does: faithful colours for
//! scenes whose colours change, several times the size and the encoding time (both figures:
//! `imitgym bench step`'s `gif`).

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use color_quant::NeuQuant;
use image::RgbImage;

use crate::{AtomicFile, SimError};

/// NeuQuant's sampling factor for the shared palette: 10, the `gif` crate's own default
/// speed (1 samples every pixel, 30 one in thirty). The palette is made once per GIF, so its
/// cost is that of one frame.
const PALETTE_SAMPLE_FACTOR: i32 = 10;
/// Colours of the shared palette: 255, the 256th index is the transparent one.
const PALETTE_COLOURS: usize = 255;
/// The transparent index of differenced frames.
const TRANSPARENT: u8 = 255;

/// How frames are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GifEncoding {
    /// One palette for the GIF, each later frame only where it changed (see the module docs).
    #[default]
    Differenced,
    /// Every frame whole, with its own palette.
    PerFrame,
}

/// The shared palette and the map from colours to its indices.
struct Palette {
    quantiser: NeuQuant,
    /// RGB bytes, [`PALETTE_COLOURS`] colours and the transparent slot.
    rgb: Vec<u8>,
    /// The index of each colour at 5 bits a channel (`u16::MAX`: not looked up yet).
    lookup: Vec<u16>,
}

impl Palette {
    fn of(frame: &RgbImage) -> Self {
        let rgba: Vec<u8> = frame
            .as_raw()
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 0xFF])
            .collect();
        let quantiser = NeuQuant::new(PALETTE_SAMPLE_FACTOR, PALETTE_COLOURS, &rgba);
        let mut rgb = quantiser.color_map_rgb();
        rgb.resize(3 * (PALETTE_COLOURS + 1), 0);
        Palette {
            quantiser,
            rgb,
            lookup: vec![u16::MAX; 1 << 15],
        }
    }

    /// The palette index of a colour: the nearest palette colour to the middle of its 5-bit
    /// cell, looked up once per cell.
    #[inline]
    fn index(&mut self, p: &[u8]) -> u8 {
        let key =
            (usize::from(p[0] >> 3) << 10) | (usize::from(p[1] >> 3) << 5) | usize::from(p[2] >> 3);
        let slot = &mut self.lookup[key];
        if *slot == u16::MAX {
            let mid = |c: u8| (c & !7) | 4;
            *slot = self
                .quantiser
                .index_of(&[mid(p[0]), mid(p[1]), mid(p[2]), 0xFF]) as u16;
        }
        *slot as u8
    }
}

/// Writes RGB frames into an animated, looping GIF.
pub struct GifWriter {
    /// Made at the first frame (the shared palette is the GIF's global one, written in its
    /// header); until then, the temporary file.
    encoder: Option<gif::Encoder<BufWriter<File>>>,
    file: Option<File>,
    /// The temporary file (its handle owned by the encoder): removed if the GIF is never
    /// finished.
    target: AtomicFile,
    path: PathBuf,
    size: (u32, u32),
    delay_cs: u16,
    frames: usize,
    encoding: GifEncoding,
    palette: Option<Palette>,
    /// The last frame's palette indices, and this frame's (differenced encoding).
    previous: Vec<u8>,
    current: Vec<u8>,
}

impl std::fmt::Debug for GifWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GifWriter")
            .field("path", &self.path)
            .field("frames", &self.frames)
            .field("encoding", &self.encoding)
            .finish()
    }
}

impl GifWriter {
    /// Starts a GIF of `width` × `height` frames at `fps` frames per second (GIF timing is in
    /// 1/100 s, so the rate is rounded to a whole number of centiseconds per frame), in the
    /// default encoding ([`GifEncoding::Differenced`]).
    pub fn create(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: f64,
    ) -> Result<Self, SimError> {
        Self::with_encoding(path, width, height, fps, GifEncoding::default())
    }

    /// [`GifWriter::create`] with another encoding.
    pub fn with_encoding(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: f64,
        encoding: GifEncoding,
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
        let mut target = AtomicFile::create(&path).map_err(|e| SimError::Write {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        let file = target.take_file();
        Ok(GifWriter {
            encoder: None,
            file: Some(file),
            target,
            path,
            size: (width, height),
            delay_cs: (100.0 / fps).round().max(1.0) as u16,
            frames: 0,
            encoding,
            palette: None,
            previous: Vec::new(),
            current: Vec::new(),
        })
    }

    fn error(&self, e: &dyn std::fmt::Display) -> SimError {
        SimError::Write {
            path: self.path.clone(),
            reason: e.to_string(),
        }
    }

    /// Makes the encoder at the first frame, with the shared palette (if any) as the GIF's
    /// global one.
    fn start_encoder(&mut self) -> Result<(), SimError> {
        if self.encoder.is_some() {
            return Ok(());
        }
        let file = self
            .file
            .take()
            .ok_or_else(|| self.error(&"the file is gone"))?;
        let global = self.palette.as_ref().map_or(&[][..], |p| &p.rgb[..]);
        let (w, h) = (self.size.0 as u16, self.size.1 as u16);
        let mut encoder =
            gif::Encoder::new(BufWriter::new(file), w, h, global).map_err(|e| self.error(&e))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| self.error(&e))?;
        self.encoder = Some(encoder);
        Ok(())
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
        let gif_frame = match self.encoding {
            GifEncoding::PerFrame => {
                let mut f = gif::Frame::from_rgb_speed(
                    self.size.0 as u16,
                    self.size.1 as u16,
                    frame.as_raw(),
                    PALETTE_SAMPLE_FACTOR,
                );
                f.delay = self.delay_cs;
                f
            }
            GifEncoding::Differenced => self.differenced(frame),
        };
        self.start_encoder()?;
        let written = match self.encoder.as_mut() {
            Some(encoder) => encoder.write_frame(&gif_frame).map_err(|e| e.to_string()),
            None => Err("no encoder".to_string()),
        };
        written.map_err(|e| self.error(&e))?;
        self.frames += 1;
        Ok(())
    }

    /// The next frame of the differenced encoding: the first whole, then the rectangle of the
    /// pixels whose palette index changed, the others in it transparent.
    fn differenced(&mut self, frame: &RgbImage) -> gif::Frame<'static> {
        let palette = self.palette.get_or_insert_with(|| Palette::of(frame));
        self.current.clear();
        self.current
            .extend(frame.as_raw().chunks_exact(3).map(|p| palette.index(p)));
        let (w, h) = (self.size.0 as usize, self.size.1 as usize);
        let mut f = if self.previous.is_empty() {
            gif::Frame::from_indexed_pixels(w as u16, h as u16, self.current.clone(), None)
        } else {
            // The changed rectangle (one transparent pixel when nothing changed: the frame
            // still holds its delay).
            let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
            for y in 0..h {
                let row = y * w..(y + 1) * w;
                let (now, before) = (&self.current[row.clone()], &self.previous[row]);
                if let Some(first) = now.iter().zip(before).position(|(a, b)| a != b) {
                    let last = now
                        .iter()
                        .zip(before)
                        .rposition(|(a, b)| a != b)
                        .unwrap_or(first);
                    (x0, x1) = (x0.min(first), x1.max(last + 1));
                    (y0, y1) = (y0.min(y), y + 1);
                }
            }
            if x0 >= x1 {
                (x0, y0, x1, y1) = (0, 0, 1, 1);
            }
            let mut pixels = Vec::with_capacity((x1 - x0) * (y1 - y0));
            for y in y0..y1 {
                for x in x0..x1 {
                    let (now, before) = (self.current[y * w + x], self.previous[y * w + x]);
                    pixels.push(if now == before { TRANSPARENT } else { now });
                }
            }
            let mut f = gif::Frame::from_indexed_pixels(
                (x1 - x0) as u16,
                (y1 - y0) as u16,
                pixels,
                Some(TRANSPARENT),
            );
            f.left = x0 as u16;
            f.top = y0 as u16;
            f
        };
        f.dispose = gif::DisposalMethod::Keep;
        f.delay = self.delay_cs;
        std::mem::swap(&mut self.previous, &mut self.current);
        f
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
        let encoder = encoder.ok_or_else(|| err(&"no encoder after a frame"))?;
        let writer = encoder.into_inner().map_err(|e| err(&e))?;
        let file = writer.into_inner().map_err(|e| err(&e.error()))?;
        target.commit_file(file).map_err(|e| err(&e))
    }
}
