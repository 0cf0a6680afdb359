//! `nanoservo generate`: the man page and the shell completions, generated from the command
//! definitions themselves (clap_mangen, clap_complete), so they cannot drift from the flags.

use super::CliResult;
use clap::{Args, CommandFactory, ValueEnum};

/// What to generate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Artefact {
    /// The man page (roff), `nanoservo.1`.
    Man,
    /// Completions for bash.
    Bash,
    /// Completions for zsh.
    Zsh,
    /// Completions for fish.
    Fish,
    /// Completions for PowerShell.
    Powershell,
    /// Completions for elvish.
    Elvish,
}

/// Arguments of `generate`.
#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// The man page or a shell's completions, written to standard output.
    #[arg(value_enum)]
    what: Artefact,
}

/// Writes the artefact to standard output.
pub fn run(a: &GenerateArgs) -> CliResult {
    use clap_complete::Shell;
    let mut cmd = super::Cli::command();
    let mut bytes: Vec<u8> = Vec::new();
    let shell = match a.what {
        Artefact::Man => {
            clap_mangen::Man::new(cmd.clone())
                .render(&mut bytes)
                .map_err(super::CliError::Output)?;
            None
        }
        Artefact::Bash => Some(Shell::Bash),
        Artefact::Zsh => Some(Shell::Zsh),
        Artefact::Fish => Some(Shell::Fish),
        Artefact::Powershell => Some(Shell::PowerShell),
        Artefact::Elvish => Some(Shell::Elvish),
    };
    if let Some(shell) = shell {
        clap_complete::generate(shell, &mut cmd, "nanoservo", &mut bytes);
    }
    out_raw!("{}", String::from_utf8_lossy(&bytes));
    Ok(())
}
