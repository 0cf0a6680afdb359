#![no_main]
//! `nanoservo::fuzz_checks::record_csv` on arbitrary bytes.

libfuzzer_sys::fuzz_target!(|data: &[u8]| nanoservo::fuzz_checks::record_csv(data));
