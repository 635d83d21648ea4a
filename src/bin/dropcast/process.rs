//! What the command line asks of the process: a file-size limit reported as any failed
//! write, and running out of memory as an exit with a message.

/// A write past the file-size limit (`ulimit -f`) would kill the process with SIGXFSZ, with
/// no message and its staging folder left behind. Ignored, the write fails with EFBIG,
/// which is reported as any failed write: exit 1, the file named, the previous output kept.
#[cfg(target_os = "linux")]
pub fn ignore_file_size_signal() {
    // SAFETY: sets one signal's disposition to "ignore" before any other thread exists;
    // no handler is installed, so nothing runs in signal context.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

#[cfg(not(target_os = "linux"))]
pub fn ignore_file_size_signal() {}

/// The system's allocator, which ends the process with a message instead of an abort when
/// memory runs out: an allocation the estimate missed (reading a scene of a million plants
/// under a tight `ulimit -v`, say) is then an exit 1 that says what happened, and a run
/// stopped so leaves what a killed run leaves (a hidden staging folder without a marker).
struct Allocator;

#[global_allocator]
static ALLOCATOR: Allocator = Allocator;

// SAFETY: every call is passed on to `System` unchanged; only a null result, which `System`
// returns when it has no memory, is turned into the end of the process.
unsafe impl std::alloc::GlobalAlloc for Allocator {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc` is `System.alloc`'s.
        let p = unsafe { std::alloc::System.alloc(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
        // SAFETY: as for `alloc`.
        let p = unsafe { std::alloc::System.alloc_zeroed(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, size: usize) -> *mut u8 {
        // SAFETY: as for `alloc`; `ptr` came from this allocator, that is from `System`.
        let p = unsafe { std::alloc::System.realloc(ptr, layout, size) };
        if p.is_null() {
            out_of_memory(size);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        // SAFETY: `ptr` came from `System` through this allocator, with this layout.
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
}

/// Says that an allocation of `bytes` failed and ends the process with exit 1, allocating
/// nothing on the way (the message is formatted on the stack).
fn out_of_memory(bytes: usize) -> ! {
    struct Line {
        bytes: [u8; 320],
        len: usize,
    }
    impl std::fmt::Write for Line {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            let n = s.len().min(self.bytes.len() - self.len);
            self.bytes[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
            self.len += n;
            Ok(())
        }
    }
    let mut line = Line { bytes: [0; 320], len: 0 };
    let _ = std::fmt::Write::write_fmt(
        &mut line,
        format_args!(
            "error: out of memory: an allocation of {bytes} bytes failed beyond what the run's estimate foresaw; give the process more memory (ulimit -v, the job's allocation) or make the scene smaller\n"
        ),
    );
    // SAFETY: writes bytes of a live stack buffer to standard error, then ends the process
    // at once: nothing that could allocate runs after the allocator failed.
    #[cfg(target_os = "linux")]
    unsafe {
        libc::write(2, line.bytes.as_ptr().cast(), line.len);
        libc::_exit(1)
    }
    #[cfg(not(target_os = "linux"))]
    std::process::abort()
}
