//! Replays the host's closed-loop vectors through exported nanoservo controllers on a
//! Cortex-M7 and counts the instructions of each control step.
//!
//! Run by `scripts/qemu-m7.sh` under `qemu-system-arm -M mps2-an500 -icount shift=0` from a
//! folder holding `manifest.txt`: one line per case, `controller sensing image.nsv
//! vectors.csv` (the files `nanoservo export --out --vectors` writes). For each case it loads
//! the image with `Deployment::from_bytes` (no allocation), or, for an image that carries a
//! learned feedforward (`export --learn`), with `LearnedDeployment::<LEARNER_CAPACITY>`, feeds
//! it the vectors' sensor volts (and, under ideal sensing, the true derivatives), compares each
//! command with the host's and prints one JSON line:
//!
//! ```text
//! {"controller": "fotsmc", "sensing": "measured", "steps": 4000, "max_abs_diff_v": 0e0,
//!  "insns_per_step": ..., "insns_max_step": ..., "insns_reference_per_step": ...,
//!  "faulted_steps": 0, "state_bytes": ...}
//! ```
//!
//! `insns_per_step` is the controller's step (the law, from the sensor reading to the
//! command; with a learner, its update included) averaged over the replay, `insns_max_step`
//! the costliest single step (to a SysTick tick, 40 instructions);
//! `insns_reference_per_step` the reference generator's evaluation beside it; `state_bytes`
//! the size of the loaded deployment (parameters and state). The exit status is a failure if a
//! case cannot be loaded, replays fewer than 2000 steps or differs from the host by more than
//! 1e-12 V.
//!
//! The learner's capacity is a const generic; this firmware builds it for [`LEARNER_CAPACITY`]
//! samples per period.
#![no_std]
#![no_main]

mod host_file;
mod insn_counter;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use host_file::HostFile;
use insn_counter::InsnCounter;
use nanoservo_core::deploy::{Deployable, DeployedLoop, Deployment, LearnedDeployment, LoadError};

/// Most samples per period of a learned feedforward this firmware holds: 1024, a scan of
/// 19.5 Hz and faster at 20 kHz (every frequency of Table 1: 25 Hz is 800 samples). The
/// learner keeps `4 x 1024` doubles of state and a 1024-tap update filter: a learned
/// deployment is 52,680 bytes with the controller (`state_bytes` in the output, 9,496
/// without a learner), so it fits the 128 KiB DTCM of a Cortex-M7 such as the STM32H7's with
/// room for the stack, where the host's 4096 (about 170 KiB) would not; QEMU's board has 4 MB.
const LEARNER_CAPACITY: usize = 1024;

/// Largest |u - u_host| accepted (V).
const TOLERANCE_V: f64 = 1e-12;
/// Fewest steps a replay must have.
const MIN_STEPS: u64 = 2000;

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("{{\"error\": \"firmware panic: {}\"}}", info.message());
    exit(false)
}

/// Ends the emulation with success or failure as QEMU's exit status.
fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi(); // not reached under QEMU
    }
}

/// One case's outcome.
struct Replay {
    steps: u64,
    max_abs_diff_v: f64,
    law_ticks: u64,
    max_law_ticks: u32,
    reference_ticks: u64,
    faulted: u64,
    state_bytes: usize,
}

fn replay<C: Deployable>(
    d: &mut DeployedLoop<C>,
    vectors: &mut HostFile,
) -> Result<Replay, &'static str> {
    let header = vectors.line().ok_or("empty vectors file")?;
    if !header.starts_with("k,y_v,u_v") {
        return Err("vectors header is not k,y_v,u_v");
    }
    let n_deriv = header.split(',').count() - 3;
    if n_deriv > 11 {
        return Err("more than 11 derivative columns");
    }
    let mut r = Replay {
        steps: 0,
        max_abs_diff_v: 0.0,
        law_ticks: 0,
        max_law_ticks: 0,
        reference_ticks: 0,
        faulted: 0,
        state_bytes: core::mem::size_of::<DeployedLoop<C>>(),
    };
    let mut deriv = [0.0f64; 11];
    d.reset().map_err(|_| "reset refused")?;
    while let Some(line) = vectors.line() {
        if line.is_empty() {
            continue;
        }
        let mut fields = line.split(',');
        let mut next = || -> Result<f64, &'static str> {
            fields
                .next()
                .ok_or("short row")?
                .parse::<f64>()
                .map_err(|_| "not a number")
        };
        let _k = next()?;
        let y_v = next()?;
        let u_host = next()?;
        for v in deriv.iter_mut().take(n_deriv) {
            *v = next()?;
        }
        let derivatives = (n_deriv > 0).then_some(&deriv[..n_deriv]);
        let t0 = InsnCounter::now();
        d.prepare();
        let t1 = InsnCounter::now();
        let out = d.step_prepared(y_v, derivatives);
        let t2 = InsnCounter::now();
        r.reference_ticks += InsnCounter::elapsed(t0, t1) as u64;
        let law = InsnCounter::elapsed(t1, t2);
        r.law_ticks += law as u64;
        r.max_law_ticks = r.max_law_ticks.max(law);
        r.steps += 1;
        r.faulted += u64::from(out.fault.is_some());
        let diff = libm_abs(out.u_v - u_host);
        r.max_abs_diff_v = if diff.is_nan() {
            f64::INFINITY
        } else {
            r.max_abs_diff_v.max(diff)
        };
    }
    Ok(r)
}

fn libm_abs(x: f64) -> f64 {
    f64::from_bits(x.to_bits() & !(1u64 << 63))
}

#[entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().expect("taken once");
    let counter = InsnCounter::start(&mut cp.SYST);
    let Some(mut manifest) = HostFile::open("manifest.txt") else {
        // a literal alone is written as it is (no formatting): single braces
        hprintln!("{\"error\": \"no manifest.txt in the working directory\"}");
        exit(false)
    };
    let mut ok = true;
    let mut image = [0u8; 16 * 1024];
    let mut cases = 0;
    // one case at a time: the manifest's line is copied out before the next file is opened
    loop {
        let mut line_buf = [0u8; 512];
        let len = match manifest.line() {
            Some(l) if l.len() <= line_buf.len() => {
                line_buf[..l.len()].copy_from_slice(l.as_bytes());
                l.len()
            }
            Some(_) => {
                hprintln!("{\"error\": \"manifest line too long\"}");
                ok = false;
                continue;
            }
            None => break,
        };
        let line = core::str::from_utf8(&line_buf[..len]).unwrap_or("");
        let mut parts = line.split_whitespace();
        let (Some(name), Some(sensing), Some(image_path), Some(vectors_path)) =
            (parts.next(), parts.next(), parts.next(), parts.next())
        else {
            continue;
        };
        cases += 1;
        let case = Case {
            name,
            sensing,
            image_path,
            vectors_path,
        };
        ok &= run_case(&case, &mut image, &counter);
    }
    ok &= cases > 0;
    exit(ok)
}

/// One manifest line: the controller, its sensing mode and its two files.
struct Case<'a> {
    name: &'a str,
    sensing: &'a str,
    image_path: &'a str,
    vectors_path: &'a str,
}

impl Case<'_> {
    /// Prints the case's error line.
    fn fail(&self, why: &str) {
        hprintln!(
            "{{\"controller\": \"{}\", \"sensing\": \"{}\", \"error\": \"{}\"}}",
            self.name,
            self.sensing,
            why
        );
    }
}

/// Loads the case's image (into `image`), replays its vectors and prints its line: whether it
/// passed (loaded, enough steps, within [`TOLERANCE_V`] of the host, no fault). Inlined into
/// `main`, its one caller, so the replay loops are compiled there as one body.
#[inline(always)]
fn run_case(case: &Case, image: &mut [u8], counter: &InsnCounter) -> bool {
    let Some(n) = HostFile::open(case.image_path).and_then(|mut f| f.read_all(image)) else {
        case.fail("cannot read the image");
        return false;
    };
    let bytes = &image[..n];
    let Some(mut vectors) = HostFile::open(case.vectors_path) else {
        case.fail("cannot open the vectors");
        return false;
    };
    let result = match Deployment::from_bytes(bytes) {
        Ok(mut d) => Ok(replay(&mut d, &mut vectors)),
        Err(LoadError::LearnerMismatch {
            image_has_learner: true,
        }) => LearnedDeployment::<LEARNER_CAPACITY>::from_bytes(bytes)
            .map(|mut d| replay(&mut d, &mut vectors)),
        Err(e) => Err(e),
    };
    match result {
        Ok(Ok(r)) => {
            print_replay(case, &r, counter);
            r.steps >= MIN_STEPS && r.max_abs_diff_v <= TOLERANCE_V && r.faulted == 0
        }
        Ok(Err(why)) => {
            case.fail(why);
            false
        }
        Err(e) => {
            let mut msg = heapless_msg::Msg::new();
            let _ = core::fmt::write(&mut msg, format_args!("{e}"));
            case.fail(msg.as_str());
            false
        }
    }
}

/// Prints a replayed case's JSON line.
fn print_replay(case: &Case, r: &Replay, counter: &InsnCounter) {
    hprintln!(
        "{{\"controller\": \"{}\", \"sensing\": \"{}\", \"steps\": {}, \"max_abs_diff_v\": {:e}, \"insns_per_step\": {:.1}, \"insns_max_step\": {:.0}, \"insns_reference_per_step\": {:.1}, \"faulted_steps\": {}, \"state_bytes\": {}}}",
        case.name,
        case.sensing,
        r.steps,
        r.max_abs_diff_v,
        counter.insns(r.law_ticks, r.steps),
        counter.insns(u64::from(r.max_law_ticks), 1),
        counter.insns(r.reference_ticks, r.steps),
        r.faulted,
        r.state_bytes
    );
}

/// A fixed buffer that `core::fmt` can write an error message into.
mod heapless_msg {
    pub struct Msg {
        buf: [u8; 200],
        len: usize,
    }
    impl Msg {
        pub fn new() -> Self {
            Self {
                buf: [0; 200],
                len: 0,
            }
        }
        pub fn as_str(&self) -> &str {
            core::str::from_utf8(&self.buf[..self.len]).unwrap_or("(message not UTF-8)")
        }
    }
    impl core::fmt::Write for Msg {
        fn write_str(&mut self, s: &str) -> core::fmt::Result {
            // keep what fits, drop quotes (the message goes into a JSON string)
            for b in s.bytes().filter(|b| *b != b'"' && *b != b'\\') {
                if self.len < self.buf.len() {
                    self.buf[self.len] = b;
                    self.len += 1;
                }
            }
            Ok(())
        }
    }
}
