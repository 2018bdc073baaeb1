//! The allocator setting of `dem_core::memory`, alone in its test binary: `mallopt`
//! is MT-Unsafe, and this is the only test here, so no other test thread allocates
//! while it runs.

#[test]
#[cfg(all(target_os = "linux", target_env = "gnu"))]
#[allow(unsafe_code)]
fn glibc_takes_the_setting() {
    // SAFETY: the only test of this binary; nothing else allocates concurrently.
    assert!(unsafe { dem_core::memory::map_large_blocks() });
    // Allocation still works after it, above and below the threshold.
    let big = vec![1u8; 1 << 20];
    let small: Vec<u8> = (0..100).collect();
    assert_eq!(big.iter().map(|&b| b as usize).sum::<usize>(), 1 << 20);
    assert_eq!(small[99], 99);
}
