//! The `nanoservo` command line.

fn main() {
    std::process::exit(nanoservo_cli::main());
}
