//! Caller-owned, fixed-capacity storage for the kernel's arrays.
//!
//! The kernel never allocates. A [`Storage`] names the buffer types it runs over: [`Fixed`] keeps
//! everything in `heapless` vectors sized at compile time (for small devices), and, with the
//! `std` feature, [`Heap`] takes one allocation per array at construction and never grows it
//! (for specimens of tens of thousands of disks, too large for any stack). A full buffer is a
//! [`CapacityError`], never a panic and never a reallocation.

use core::ops::{Deref, DerefMut};

/// A buffer was full, or a request exceeded what a buffer can ever hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CapacityError {
    /// Which buffer (for example `"particles"` or `"contacts"`).
    pub what: &'static str,
    /// Its capacity.
    pub capacity: usize,
    /// How many entries were needed (at least).
    pub needed: usize,
}

impl core::fmt::Display for CapacityError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} buffer full: capacity {}, needed at least {}",
            self.what, self.capacity, self.needed
        )
    }
}

/// A vector of fixed capacity: `push` fails instead of growing.
pub trait Buffer<T: Copy>: Deref<Target = [T]> + DerefMut + Send + Sync {
    /// Maximum number of elements.
    fn capacity(&self) -> usize;
    /// Appends, or gives the value back when full.
    fn try_push(&mut self, v: T) -> Result<(), T>;
    /// Removes every element.
    fn clear(&mut self);
    /// Grows or shrinks to `len`, filling with `fill`; fails when `len > capacity`.
    fn resize(&mut self, len: usize, fill: T) -> Result<(), CapacityError>;
}

impl<T: Copy + Send + Sync, const N: usize> Buffer<T> for heapless::Vec<T, N> {
    #[inline]
    fn capacity(&self) -> usize {
        N
    }
    #[inline]
    fn try_push(&mut self, v: T) -> Result<(), T> {
        self.push(v)
    }
    #[inline]
    fn clear(&mut self) {
        heapless::Vec::clear(self)
    }
    fn resize(&mut self, len: usize, fill: T) -> Result<(), CapacityError> {
        heapless::Vec::resize(self, len, fill).map_err(|_| CapacityError {
            what: "buffer",
            capacity: N,
            needed: len,
        })
    }
}

/// A family of buffer types: one for per-particle arrays, one for per-contact arrays.
pub trait Storage {
    /// Per-particle arrays (bodies, forces, grid cells).
    type Particles<T: Copy + Send + Sync>: Buffer<T>;
    /// Per-contact arrays (contacts, wall contacts, adjacency).
    type Contacts<T: Copy + Send + Sync>: Buffer<T>;
    /// An empty per-particle buffer able to hold `cap` entries.
    fn particles<T: Copy + Send + Sync>(cap: usize) -> Result<Self::Particles<T>, CapacityError>;
    /// An empty per-contact buffer able to hold `cap` entries.
    fn contacts<T: Copy + Send + Sync>(cap: usize) -> Result<Self::Contacts<T>, CapacityError>;
}

/// Compile-time capacity in `heapless` vectors: `P` particles, `C` contacts. No heap at all.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fixed<const P: usize, const C: usize>;

impl<const P: usize, const C: usize> Storage for Fixed<P, C> {
    type Particles<T: Copy + Send + Sync> = heapless::Vec<T, P>;
    type Contacts<T: Copy + Send + Sync> = heapless::Vec<T, C>;
    fn particles<T: Copy + Send + Sync>(cap: usize) -> Result<Self::Particles<T>, CapacityError> {
        if cap > P {
            return Err(CapacityError {
                what: "particles",
                capacity: P,
                needed: cap,
            });
        }
        Ok(heapless::Vec::new())
    }
    fn contacts<T: Copy + Send + Sync>(cap: usize) -> Result<Self::Contacts<T>, CapacityError> {
        if cap > C {
            return Err(CapacityError {
                what: "contacts",
                capacity: C,
                needed: cap,
            });
        }
        Ok(heapless::Vec::new())
    }
}

#[cfg(feature = "std")]
mod heap {
    use super::*;
    extern crate std;
    // The only heap type in the crate, and only with the `std` feature.
    type Vec<T> = std::vec::Vec<T>;

    /// A `Vec` allocated once at its final capacity and never grown.
    #[derive(Debug, Clone)]
    pub struct HeapBuf<T> {
        v: Vec<T>,
        cap: usize,
    }

    impl<T> Deref for HeapBuf<T> {
        type Target = [T];
        #[inline(always)]
        fn deref(&self) -> &[T] {
            &self.v
        }
    }
    impl<T> DerefMut for HeapBuf<T> {
        #[inline(always)]
        fn deref_mut(&mut self) -> &mut [T] {
            &mut self.v
        }
    }

    impl<T: Copy + Send + Sync> Buffer<T> for HeapBuf<T> {
        #[inline]
        fn capacity(&self) -> usize {
            self.cap
        }
        #[inline]
        fn try_push(&mut self, v: T) -> Result<(), T> {
            if self.v.len() == self.cap {
                return Err(v);
            }
            self.v.push(v);
            Ok(())
        }
        #[inline]
        fn clear(&mut self) {
            self.v.clear()
        }
        fn resize(&mut self, len: usize, fill: T) -> Result<(), CapacityError> {
            if len > self.cap {
                return Err(CapacityError {
                    what: "buffer",
                    capacity: self.cap,
                    needed: len,
                });
            }
            self.v.resize(len, fill);
            Ok(())
        }
    }

    /// Heap arrays sized at construction (one allocation each, never grown).
    #[derive(Debug, Clone, Copy, Default)]
    pub struct Heap;

    impl Storage for Heap {
        type Particles<T: Copy + Send + Sync> = HeapBuf<T>;
        type Contacts<T: Copy + Send + Sync> = HeapBuf<T>;
        fn particles<T: Copy + Send + Sync>(cap: usize) -> Result<HeapBuf<T>, CapacityError> {
            Ok(HeapBuf {
                v: Vec::with_capacity(cap),
                cap,
            })
        }
        fn contacts<T: Copy + Send + Sync>(cap: usize) -> Result<HeapBuf<T>, CapacityError> {
            Ok(HeapBuf {
                v: Vec::with_capacity(cap),
                cap,
            })
        }
    }
}

#[cfg(feature = "std")]
pub use heap::{Heap, HeapBuf};
