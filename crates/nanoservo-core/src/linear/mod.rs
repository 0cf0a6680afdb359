//! The linear benchmarks of section 5.3 (PID, PPF+I), the commercial notch-PID and the
//! literature's damping-plus-tracking baseline, IRC with integral tracking.

#[cfg(test)]
mod frequency_response;
pub mod irc;
pub mod notch_pid;
pub mod pid;
pub mod ppf_i;

pub use irc::{Irc, IrcParams};
pub use notch_pid::{Notch, NotchPid, NotchPidParams};
pub use pid::{Pid, PidParams};
pub use ppf_i::{PpfI, PpfIParams};
