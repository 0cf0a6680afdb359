#![no_main]
//! `nanoservo::fuzz_checks::params_toml` on arbitrary bytes.

libfuzzer_sys::fuzz_target!(|data: &[u8]| nanoservo::fuzz_checks::params_toml(data));
