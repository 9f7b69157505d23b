//! libFuzzer entry point of [`octopath_fuzz::octree_ot`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| octopath_fuzz::octree_ot(data));
