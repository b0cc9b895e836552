//! Ctrl-C during `cargo xtask gen`. Until the files are written the generation is only in
//! memory, so the process stops at once and nothing is changed. Once writing begins, a Ctrl-C is
//! held: while the files are still being staged beside their targets the generation gives up
//! (the temporaries are removed, every checked-in file stays as it was); once they are being
//! renamed into place it lets every rename finish, so the generated crate is never half old,
//! half new.

use std::sync::atomic::{AtomicBool, Ordering};

/// Whether the files are being written (a Ctrl-C is then held, not obeyed at once).
static WRITING: AtomicBool = AtomicBool::new(false);
/// Whether a Ctrl-C came while the files were being written.
static REQUESTED: AtomicBool = AtomicBool::new(false);

/// The exit status of a process stopped by Ctrl-C (128 + SIGINT), as shells report it.
pub const EXIT_STATUS: u8 = 130;

/// Installs the handler. Without one (another handler set first) Ctrl-C keeps its default,
/// which stops the process and, before writing, changes nothing either.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        if WRITING.load(Ordering::SeqCst) {
            REQUESTED.store(true, Ordering::SeqCst);
            eprintln!("interrupted: finishing the files being written, then stopping");
        } else {
            eprintln!("interrupted: nothing was written");
            std::process::exit(i32::from(EXIT_STATUS));
        }
    });
}

/// The writing phase, while it lives: a Ctrl-C is held until [`requested`] is asked.
pub struct Writing(());

impl Writing {
    pub fn begin() -> Writing {
        WRITING.store(true, Ordering::SeqCst);
        Writing(())
    }
}

impl Drop for Writing {
    fn drop(&mut self) {
        WRITING.store(false, Ordering::SeqCst);
    }
}

/// Whether a Ctrl-C came while writing.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}
