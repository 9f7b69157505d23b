//! libFuzzer entry point of [`octopath_fuzz::calibration_csv`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| octopath_fuzz::calibration_csv(data));
