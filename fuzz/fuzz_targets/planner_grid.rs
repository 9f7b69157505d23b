//! libFuzzer entry point of [`octopath_fuzz::planner_grid`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| octopath_fuzz::planner_grid(data));
