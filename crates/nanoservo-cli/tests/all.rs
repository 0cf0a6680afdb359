//! All integration tests in one binary (one link, shared helpers), as nalgebra does.

mod analysis;
mod audit;
mod cli;
mod contract;
mod control;
mod docs;
mod docs_numbers;
mod ensemble;
mod export;
mod fuzz_corpus;
mod golden;
mod ident;
mod learn;
mod lti;
mod observer;
mod own_stage;
mod precomputed;
mod records;
mod sampled_law;
mod sim;
mod smc;
mod stage;
mod structure;

/// Median (the 50th percentile with the library's interpolation; 0 for no value).
pub fn median(v: &[f64]) -> f64 {
    nanoservo::analysis::quantile(v, 0.5).unwrap_or(0.0)
}

/// The integration tests' scratch directory: one per process under the system temp dir (each
/// test uses its own file names in it).
pub fn scratch_dir() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("nanoservo-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `text` written to `scratch_dir()/name`.
pub fn scratch_file(name: &str, text: &str) -> std::path::PathBuf {
    let p = scratch_dir().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The reference stage with `from` replaced once by `to` (which must occur), written to
/// `scratch_dir()/name`.
pub fn reference_stage_with(name: &str, from: &str, to: &str) -> std::path::PathBuf {
    let reference = nanoservo::stage::REFERENCE_STAGE_TOML;
    let text = reference.replacen(from, to, 1);
    assert_ne!(text, reference, "`{from}` is not in the reference stage");
    scratch_file(name, &text)
}

/// Runs the `nanoservo` binary: (exit code, stdout, stderr).
pub fn run_cli(args: &[&str]) -> (i32, String, String) {
    run_cli_env(args, &[])
}

/// [`run_cli`] in the working directory `dir` (relative paths in `args` are read and
/// written there).
pub fn run_cli_in(dir: &std::path::Path, args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// [`run_cli`] with environment variables set.
pub fn run_cli_env(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Counts heap allocations per thread, so a test can assert that a control step makes none.
pub mod alloc_counter {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static COUNT: Cell<usize> = const { Cell::new(0) };
    }

    /// The counting allocator (delegates to the system allocator).
    pub struct Counting;

    // SAFETY: delegates every call unchanged to `System`; only bumps a thread-local counter.
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            COUNT.with(|c| c.set(c.get() + 1));
            unsafe { System.alloc(layout) }
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            unsafe { System.dealloc(ptr, layout) }
        }
        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            COUNT.with(|c| c.set(c.get() + 1));
            unsafe { System.realloc(ptr, layout, new_size) }
        }
    }

    /// Allocations made by this thread so far.
    pub fn allocations() -> usize {
        COUNT.with(|c| c.get())
    }
}

#[global_allocator]
static GLOBAL: alloc_counter::Counting = alloc_counter::Counting;
