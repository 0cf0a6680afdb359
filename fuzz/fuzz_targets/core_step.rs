#![no_main]
//! `nanoservo::fuzz_checks::core_step` on arbitrary bytes.

libfuzzer_sys::fuzz_target!(|data: &[u8]| nanoservo::fuzz_checks::core_step(data));
