//! A raw shared pointer for writing disjoint parts of one array from rayon tasks where the
//! parts are not contiguous chunks (z sweeps, ghost lines). Every use states why the accesses
//! of different tasks are disjoint.

/// Pointer to the start of an `f64` array that tasks access at disjoint indices.
/// It borrows the array mutably for `'a`, so no slice it hands out outlives the array.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ptr<'a> {
    p: *mut f64,
    len: usize,
    _borrow: std::marker::PhantomData<&'a mut [f64]>,
}

// SAFETY: the pointer is only dereferenced at indices that no other task touches at the same
// time (documented at each use), and the array outlives the parallel region.
unsafe impl Send for Ptr<'_> {}
unsafe impl Sync for Ptr<'_> {}

impl<'a> Ptr<'a> {
    pub(crate) fn new(v: &'a mut [f64]) -> Self {
        Self {
            p: v.as_mut_ptr(),
            len: v.len(),
            _borrow: std::marker::PhantomData,
        }
    }

    /// # Safety
    /// No other task writes index `i` concurrently.
    #[inline(always)]
    pub(crate) unsafe fn read(self, i: usize) -> f64 {
        debug_assert!(i < self.len);
        *self.p.add(i)
    }

    /// # Safety
    /// No other task accesses index `i` concurrently.
    #[inline(always)]
    pub(crate) unsafe fn write(self, i: usize, x: f64) {
        debug_assert!(i < self.len);
        *self.p.add(i) = x;
    }

    /// # Safety
    /// No other task accesses `start..start + len` concurrently, and no other live reference
    /// overlaps it.
    #[inline(always)]
    pub(crate) unsafe fn slice_mut(self, start: usize, len: usize) -> &'a mut [f64] {
        assert!(start + len <= self.len);
        std::slice::from_raw_parts_mut(self.p.add(start), len)
    }
}
