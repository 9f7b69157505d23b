//! libFuzzer entry point of [`octopath_fuzz::octree_bt`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| octopath_fuzz::octree_bt(data));
