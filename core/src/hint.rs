//! Hints to the processor: they change no result.

/// Asks the processor to start loading the cache line that holds
/// `data[i]`, so that a load of it a little later finds it there. An index
/// past the end asks for nothing useful and does no harm: a prefetch reads
/// nothing the program sees and cannot fault.
#[inline(always)]
pub(crate) fn prefetch<T>(data: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = data.as_ptr().wrapping_add(i).cast::<i8>();
        // SAFETY: see above; the pointer is never dereferenced.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(p) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (data, i);
    }
}
