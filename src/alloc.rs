//! The allocator of the binary and the benchmarks (feature `mimalloc`): mimalloc.
//!
//! Requests whose alignment a plain `mi_malloc` gives anyway (at most 16 bytes, and not more
//! than the size, as the standard library's system allocator decides) go to mimalloc's plain
//! entry points; the rest to its aligned ones. The `mimalloc` crate sends every request to the
//! aligned entry points, which in mimalloc 3 cost about 60 instructions more per allocation
//! (measured with callgrind: allocation was 14% of the instructions of evaluating a tree of
//! modules).

use std::alloc::{GlobalAlloc, Layout};
use std::ffi::c_void;

use libmimalloc_sys as mi;

/// The largest alignment every block of `mi_malloc` has (of 16 bytes or more).
const PLAIN_ALIGN: usize = 16;

/// mimalloc 3's `mi_option_purge_delay` (its place in `mi_option_e`, `mimalloc.h`; the
/// bindings name only mimalloc 2's options).
const MI_OPTION_PURGE_DELAY: mi::mi_option_t = 15;

/// mimalloc as the global allocator: `#[global_allocator] static A: Allocator = Allocator;`.
pub struct Allocator;

impl Allocator {
    /// Keeps freed memory mapped instead of returning it to the operating system after a
    /// second (mimalloc's purge). A model's tree is freed and built again by each evaluation
    /// (watch mode, benchmarks); on the VMs measured here faulting the pages in again cost up
    /// to 15% of evaluating a model of 100,000 primitives, and varied by as much from run to
    /// run. The price is that a process keeps its largest footprint. Call it first in `main`.
    pub fn keep_memory() {
        // SAFETY: setting an option is thread-safe and takes effect for later purges.
        unsafe { mi::mi_option_set(MI_OPTION_PURGE_DELAY, -1) }
    }
}

#[inline]
fn plain(layout: &Layout) -> bool {
    layout.align() <= PLAIN_ALIGN && layout.align() <= layout.size()
}

// SAFETY: mimalloc's functions are thread-safe allocators; plain blocks are used only where
// their alignment suffices (`plain`), the aligned entry points otherwise.
unsafe impl GlobalAlloc for Allocator {
    #[inline]
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarding to mimalloc with the layout's size and alignment.
        unsafe {
            if plain(&layout) {
                mi::mi_malloc(layout.size()) as *mut u8
            } else {
                mi::mi_malloc_aligned(layout.size(), layout.align()) as *mut u8
            }
        }
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as `alloc`.
        unsafe {
            if plain(&layout) {
                mi::mi_zalloc(layout.size()) as *mut u8
            } else {
                mi::mi_zalloc_aligned(layout.size(), layout.align()) as *mut u8
            }
        }
    }

    #[inline]
    unsafe fn dealloc(&self, ptr: *mut u8, _layout: Layout) {
        // SAFETY: `ptr` came from this allocator (mimalloc frees blocks of either kind).
        unsafe { mi::mi_free(ptr as *mut c_void) }
    }

    #[inline]
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: `ptr` came from this allocator with `layout`; the new block keeps the
        // alignment (the plain rule is checked against the new size too).
        unsafe {
            let new = Layout::from_size_align_unchecked(new_size, layout.align());
            if plain(&layout) && plain(&new) {
                mi::mi_realloc(ptr as *mut c_void, new_size) as *mut u8
            } else {
                mi::mi_realloc_aligned(ptr as *mut c_void, new_size, layout.align()) as *mut u8
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The option set by `keep_memory` is mimalloc 3's purge delay: its neighbours in the enum
    /// have their documented defaults (eager-commit delay 1, NUMA nodes 0) and it is the
    /// default 1000 ms or the -1 set.
    #[test]
    fn the_purge_delay_option_is_where_mimalloc_3_has_it() {
        // SAFETY: reading options is thread-safe.
        let (before, at, after) = unsafe {
            (
                mi::mi_option_get(MI_OPTION_PURGE_DELAY - 1),
                mi::mi_option_get(MI_OPTION_PURGE_DELAY),
                mi::mi_option_get(MI_OPTION_PURGE_DELAY + 1),
            )
        };
        assert_eq!((before, after), (1, 0));
        assert!(at == 1000 || at == -1, "purge delay {at}");
        Allocator::keep_memory();
        // SAFETY: as above.
        assert_eq!(unsafe { mi::mi_option_get(MI_OPTION_PURGE_DELAY) }, -1);
    }

    /// Every block has the alignment asked for, keeps its bytes through `realloc` and is freed.
    #[test]
    fn blocks_are_aligned_and_realloc_keeps_contents() {
        let a = Allocator;
        for align in [1, 2, 4, 8, 16, 32, 64, 4096] {
            for size in [1, 3, 4, 8, 12, 16, 24, 100, 4097, 1 << 20] {
                let Ok(layout) = Layout::from_size_align(size, align) else {
                    continue;
                };
                // SAFETY: the block is used within its layout and freed once.
                unsafe {
                    let p = a.alloc(layout);
                    assert!(!p.is_null());
                    assert_eq!(p as usize % align, 0, "size {size} align {align}");
                    for i in 0..size {
                        *p.add(i) = (i % 251) as u8;
                    }
                    let grown = a.realloc(p, layout, size * 3);
                    assert_eq!(grown as usize % align, 0);
                    for i in 0..size {
                        assert_eq!(*grown.add(i), (i % 251) as u8);
                    }
                    a.dealloc(grown, Layout::from_size_align(size * 3, align).unwrap());
                    let z = a.alloc_zeroed(layout);
                    assert_eq!(z as usize % align, 0);
                    assert!((0..size).all(|i| *z.add(i) == 0));
                    a.dealloc(z, layout);
                }
            }
        }
    }
}
