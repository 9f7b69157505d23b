//! libFuzzer entry point of [`octopath_fuzz::pandar_packet`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| octopath_fuzz::pandar_packet(data));
