//! A minimal OSMesa (Mesa's off-screen software OpenGL) context: no display, no GPU.

use std::ffi::c_void;

use crate::SimError;

const OSMESA_RGBA: u32 = 0x1908;
const GL_UNSIGNED_BYTE: u32 = 0x1401;

#[link(name = "OSMesa")]
unsafe extern "C" {
    fn OSMesaCreateContextExt(
        format: u32,
        depth_bits: i32,
        stencil_bits: i32,
        accum_bits: i32,
        share: *mut c_void,
    ) -> *mut c_void;
    fn OSMesaMakeCurrent(
        ctx: *mut c_void,
        buffer: *mut c_void,
        kind: u32,
        width: i32,
        height: i32,
    ) -> u8;
    fn OSMesaDestroyContext(ctx: *mut c_void);
}

/// An OSMesa context with its own colour buffer. Not `Send`: an OpenGL context is current on
/// one thread, so each thread makes its own.
#[derive(Debug)]
pub(crate) struct OsMesaContext {
    ctx: *mut c_void,
    // MuJoCo renders into its own offscreen framebuffer object; this is only the default
    // framebuffer OSMesa needs to make the context current.
    buffer: Vec<u8>,
    width: i32,
    height: i32,
}

impl OsMesaContext {
    /// Creates a context (24-bit depth, 8-bit stencil) and makes it current on this thread.
    pub(crate) fn new(width: u32, height: u32) -> Result<Self, SimError> {
        // SAFETY: plain constructor call with valid constants; a null share pointer is allowed.
        let ctx = unsafe { OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, std::ptr::null_mut()) };
        if ctx.is_null() {
            return Err(SimError::Render {
                backend: "osmesa",
                reason: "OSMesaCreateContextExt returned NULL".into(),
            });
        }
        let (w, h) = (width.max(1) as i32, height.max(1) as i32);
        let mut c = OsMesaContext {
            ctx,
            buffer: vec![0u8; (w * h * 4) as usize],
            width: w,
            height: h,
        };
        c.make_current()?;
        Ok(c)
    }

    /// Makes this context current on the calling thread.
    pub(crate) fn make_current(&mut self) -> Result<(), SimError> {
        // SAFETY: `ctx` is a live context; `buffer` holds width*height RGBA bytes and lives as
        // long as the context (it is freed only after OSMesaDestroyContext in Drop).
        let ok = unsafe {
            OSMesaMakeCurrent(
                self.ctx,
                self.buffer.as_mut_ptr().cast(),
                GL_UNSIGNED_BYTE,
                self.width,
                self.height,
            )
        };
        if ok == 0 {
            return Err(SimError::Render {
                backend: "osmesa",
                reason: "OSMesaMakeCurrent failed".into(),
            });
        }
        Ok(())
    }
}

impl Drop for OsMesaContext {
    fn drop(&mut self) {
        // SAFETY: `ctx` came from OSMesaCreateContextExt and is destroyed exactly once.
        unsafe { OSMesaDestroyContext(self.ctx) };
    }
}
