//! Cache prefetch hints.

/// Asks for `LINES` cache lines from `slice[first]` on to be brought into cache: from
/// the element's address, whether or not `first` or the lines lie within the slice. Only
/// a hint: a prefetch never faults, and changes no value.
#[inline(always)]
pub(crate) fn prefetch_lines<const LINES: usize, T>(slice: &[T], first: usize) {
    let base = slice
        .as_ptr()
        .cast::<u8>()
        .wrapping_add(first.wrapping_mul(std::mem::size_of::<T>()));
    for line in 0..LINES {
        hint(base.wrapping_add(64 * line));
    }
}

#[inline(always)]
fn hint(p: *const u8) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `prefetcht0` is a hint: it never faults (not even on an unmapped address),
    // and reads or writes nothing the program sees.
    unsafe {
        core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(p.cast())
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}
