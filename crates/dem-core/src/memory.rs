//! The process's memory policy, for programs that run large scenes.

/// Asks the C allocator to serve every block of 128 KiB or more from a mapping of its
/// own, which goes back to the system when the block is freed. glibc otherwise raises
/// that threshold to the size of each large block freed (up to 32 MiB) and serves
/// later blocks up to that size from its heap, whose freed pages stay resident: a list
/// rebuild frees and reallocates the per-pair arrays, and a run's peak resident memory
/// grew by what the heap kept (79 bytes per particle on the 46,400-disk benchmark, 19
/// at 1e6 disks). A fresh mapping costs page faults when first written, a few
/// milliseconds per rebuild of a million disks.
///
/// Call it once, at the start of a program, before large allocations: the `granhet`
/// command and the benchmarks do; a library embedding the engine decides for its
/// process. Returns whether the allocator took the setting (false where the C library
/// is not glibc).
///
/// # Safety
///
/// glibc documents `mallopt` as MT-Unsafe: no other thread may allocate, free or
/// call `mallopt` while it runs. Call it from `main` before any thread is spawned
/// (the `granhet` command calls it before its thread pool exists).
#[allow(unsafe_code)]
pub unsafe fn map_large_blocks() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        /// `M_MMAP_THRESHOLD` of glibc's `<malloc.h>`.
        const M_MMAP_THRESHOLD: i32 = -3;
        unsafe extern "C" {
            fn mallopt(param: i32, value: i32) -> i32;
        }
        // SAFETY: `mallopt` is glibc's documented tuning call (`int mallopt(int,
        // int)`); it changes only the allocator's parameters and returns 1 on
        // success. The caller guarantees no other thread uses the allocator now.
        unsafe { mallopt(M_MMAP_THRESHOLD, 128 * 1024) == 1 }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}
