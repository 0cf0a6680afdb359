//! Reading the host's files over semihosting (SYS_OPEN, SYS_READ, SYS_CLOSE), line by line.

use cortex_m_semihosting::{nr, syscall};

/// An open host file with a read buffer.
pub struct HostFile {
    fd: usize,
    buf: [u8; 4096],
    start: usize,
    end: usize,
    eof: bool,
}

impl HostFile {
    /// Opens `path` (relative to QEMU's working directory) for binary reading.
    pub fn open(path: &str) -> Option<Self> {
        let mut name = [0u8; 256];
        let n = path.len();
        if n >= name.len() {
            return None;
        }
        name[..n].copy_from_slice(path.as_bytes()); // NUL-terminated
        // SAFETY: the argument block points at a NUL-terminated name that outlives the call.
        let fd = unsafe { syscall!(OPEN, name.as_ptr(), nr::open::R_BINARY, n) };
        (fd != usize::MAX).then_some(Self {
            fd,
            buf: [0; 4096],
            start: 0,
            end: 0,
            eof: false,
        })
    }

    /// Refills the buffer; false at the end of the file.
    fn fill(&mut self) -> bool {
        if self.eof {
            return false;
        }
        // keep the unread tail at the front
        self.buf.copy_within(self.start..self.end, 0);
        self.end -= self.start;
        self.start = 0;
        let room = self.buf.len() - self.end;
        // SAFETY: the block names a writable buffer of `room` bytes inside `self.buf`.
        let not_read = unsafe { syscall!(READ, self.fd, self.buf[self.end..].as_mut_ptr(), room) };
        let got = room - not_read.min(room);
        self.end += got;
        if got == 0 {
            self.eof = true;
        }
        got > 0
    }

    /// The whole rest of the file into `out`; its length, or `None` if it does not fit.
    pub fn read_all(&mut self, out: &mut [u8]) -> Option<usize> {
        let mut n = 0;
        loop {
            let chunk = &self.buf[self.start..self.end];
            out.get_mut(n..n + chunk.len())?.copy_from_slice(chunk);
            n += chunk.len();
            self.start = self.end;
            if !self.fill() {
                return Some(n);
            }
        }
    }

    /// The next line (without its end), `None` at the end of the file or for a line longer
    /// than the buffer.
    pub fn line(&mut self) -> Option<&str> {
        loop {
            if let Some(i) = self.buf[self.start..self.end]
                .iter()
                .position(|&b| b == b'\n')
            {
                let line = self.start..self.start + i;
                self.start += i + 1;
                let s = core::str::from_utf8(&self.buf[line]).ok()?;
                return Some(s.trim_end_matches('\r'));
            }
            if self.start == 0 && self.end == self.buf.len() {
                return None; // no newline in a full buffer
            }
            if !self.fill() {
                // a last line without its newline
                if self.start < self.end {
                    let line = self.start..self.end;
                    self.start = self.end;
                    return core::str::from_utf8(&self.buf[line]).ok();
                }
                return None;
            }
        }
    }
}

impl Drop for HostFile {
    fn drop(&mut self) {
        // SAFETY: closes the descriptor this value owns.
        unsafe {
            syscall!(CLOSE, self.fd);
        }
    }
}
