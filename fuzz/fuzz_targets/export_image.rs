#![no_main]
//! `nanoservo::fuzz_checks::export_image` on arbitrary bytes.

libfuzzer_sys::fuzz_target!(|data: &[u8]| nanoservo::fuzz_checks::export_image(data));
